"""Forward kinematics of an ATM figure and the decomposition of rotations into its DOFs.

Convention (shared by ``core.synthetic.synth``, ``core.maths.angles`` and the Blender bake): a joint's local
rotation is the sequence of rotations about its DOF axes in file order,
``R_local = R(a1, t1) @ R(a2, t2) @ R(a3, t3)``, axes in the figure's rest frame; a segment's
world rotation is ``R_parent @ R_local``; its joint sits at
``o_parent + R_parent @ (c - c_parent)``.
"""

import numpy as np

from .rotations import axis_rotation


def dof_rotations(joint, values):
    """A joint's local rotations from its rotational freedoms' values, in file order.

    Parameters
    ----------
    joint : Joint
    values : (F, n_rot) array_like
        Radians.

    Returns
    -------
    (F, 3, 3) ndarray
    """
    frames = len(values)
    R = np.broadcast_to(np.eye(3), (frames, 3, 3)).copy()
    for k, dof in enumerate(joint.rotations):
        R = R @ axis_rotation(dof.axis, values[:, k])
    return R


def forward(figure, rotations, root_translation):
    """World pose of every segment (forward kinematics).

    Parameters
    ----------
    figure : Figure
    rotations : dict
        {segment index: (F, n_rot) radians}.
    root_translation : (F, 3) array_like
        Metres added to the root's joint centre.

    Returns
    -------
    (origins, rotations) : ((F, S, 3), (F, S, 3, 3)) ndarrays
        Joint centres in metres and segment rotations from rest.
    """
    frames = len(root_translation)
    S = len(figure.segments)
    origins = np.zeros((frames, S, 3))
    world = np.zeros((frames, S, 3, 3))
    for seg in figure.preorder():
        joint = seg.joint
        values = rotations.get(seg.index, np.zeros((frames, 0)))
        R_local = dof_rotations(joint, values) if joint is not None and joint.rotations \
            else np.broadcast_to(np.eye(3), (frames, 3, 3))
        centre = joint.center if joint is not None else np.zeros(3)
        if seg.parent is None:
            origins[:, seg.index] = centre + root_translation
            world[:, seg.index] = R_local
        else:
            p = figure.segments[seg.parent]
            pc = p.joint.center if p.joint is not None else np.zeros(3)
            origins[:, seg.index] = origins[:, p.index] + np.einsum(
                "fij,j->fi", world[:, p.index], centre - pc)
            world[:, seg.index] = world[:, p.index] @ R_local
    return origins, world


