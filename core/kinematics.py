"""Forward kinematics of an ATM figure and the decomposition of rotations into its DOFs.

Convention (shared by ``core.synth``, ``core.angles`` and the Blender bake): a joint's local
rotation is the sequence of rotations about its DOF axes in file order,
``R_local = R(a1, t1) @ R(a2, t2) @ R(a3, t3)``, axes in the figure's rest frame; a segment's
world rotation is ``R_parent @ R_local``; its joint sits at
``o_parent + R_parent @ (c - c_parent)``.
"""

import numpy as np

from .rotations import rotvec_to_matrix


def axis_rotation(axis, angles):
    """Rotations (F, 3, 3) about unit ``axis`` (3,) by ``angles`` (F,) radians."""
    return rotvec_to_matrix(np.asarray(angles)[:, None] * np.asarray(axis)[None, :])


def local_rotations(joint, values):
    """(F, 3, 3) R_local from ``values`` (F, n_rot) radians of the joint's rotational DOFs."""
    frames = len(values)
    R = np.broadcast_to(np.eye(3), (frames, 3, 3)).copy()
    for k, dof in enumerate(joint.rotations):
        R = R @ axis_rotation(dof.axis, values[:, k])
    return R


def forward(figure, rotations, root_translation):
    """World pose of every segment.

    rotations: {segment index: (F, n_rot) radians}; root_translation: (F, 3) metres added to
    the root's joint centre. Returns joint origins (F, S, 3) and rotations (F, S, 3, 3).
    """
    frames = len(root_translation)
    S = len(figure.segments)
    origins = np.zeros((frames, S, 3))
    world = np.zeros((frames, S, 3, 3))
    for seg in figure.preorder():
        joint = seg.joint
        values = rotations.get(seg.index, np.zeros((frames, 0)))
        R_local = local_rotations(joint, values) if joint is not None and joint.rotations \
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


def vee(M):
    """(..., 3, 3) skew part -> (..., 3) axial vector of (M - M^T) / 2."""
    return 0.5 * np.stack([M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0],
                           M[..., 1, 0] - M[..., 0, 1]], axis=-1)


def angle_about(R, axis):
    """(F,) radians of rotations (F, 3, 3) about unit ``axis`` (exact for pure rotations about it)."""
    a = np.asarray(axis, dtype=np.float64)
    s = vee(R) @ a
    c = 0.5 * (np.trace(R, axis1=-2, axis2=-1) - np.einsum("i,...ij,j->...", a, R, a))
    return np.arctan2(s, c)


def decompose(R, axes):
    """Sequential angles (F, k) radians with ``R = R(a1, t1) R(a2, t2) [R(a3, t3)]``.

    axes: (k, 3) unit DOF axes, k = 1, 2 or 3, mutually orthogonal for k > 1. For k = 2 the
    third angle (about a1 x a2) is what the two freedoms cannot express; it is dropped.
    """
    axes = np.asarray(axes, dtype=np.float64)
    k = len(axes)
    if k == 1:
        return angle_about(R, axes[0])[:, None]
    a1, a2 = axes[0], axes[1]
    a3 = axes[2] if k == 3 else np.cross(a1, a2)
    flip = np.linalg.det(np.stack([a1, a2, a3])) < 0
    if flip:
        a3 = -a3
    B = np.stack([a1, a2, a3], axis=1)            # columns: the DOF axes
    Rp = np.einsum("ji,fjk,kl->fil", B, R, B)     # B^T R B: intrinsic X-Y-Z about e1, e2, e3
    t2 = np.arcsin(np.clip(Rp[:, 0, 2], -1.0, 1.0))
    t1 = np.arctan2(-Rp[:, 1, 2], Rp[:, 2, 2])
    t3 = np.arctan2(-Rp[:, 0, 1], Rp[:, 0, 0])
    if flip:
        t3 = -t3
    out = np.stack([t1, t2, t3], axis=1)
    return out[:, :k]
