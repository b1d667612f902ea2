"""Figures as bones: where each segment's bone goes, and how its joint's freedoms map onto a
pose bone's channels (Euler order, locks, limits). Numpy only; ``blender/figure.py`` builds the
armature from it.
"""

from dataclasses import dataclass

import numpy as np

ALIGNED = 1e-6            # |cos| tolerance for a DOF axis to count as a bone-local axis


@dataclass(frozen=True, eq=False)
class BoneSpec:
    """Where a segment's bone goes.

    Attributes
    ----------
    name : str
    parent : str or None
    head, tail : (3,) ndarray
        Metres.
    x_axis : (3,) ndarray
        Unit, perpendicular to tail - head: the bone's local X.
    """

    name: str
    parent: str
    head: np.ndarray
    tail: np.ndarray
    x_axis: np.ndarray


def _perpendicular(v, y):
    p = v - (v @ y) * y
    n = np.linalg.norm(p)
    return p / n if n > 1e-9 else None


def bone_layout(figure, geometries):
    """One bone per segment: head at the joint centre (the mesh's centre of mass where a segment has
    no joint), tail at the first child's joint or, for leaves, along the mesh's principal axis by
    its extent. The local X axis is the first rotational freedom's axis where it is not along the
    bone, so a hinge turns about bone X.

    Parameters
    ----------
    figure : Figure
    geometries : sequence of SegmentGeometry
        In segment order.

    Returns
    -------
    list of BoneSpec
        In segment order, armature space metres.
    """
    specs = []
    for seg, geo in zip(figure.segments, geometries):
        head = _head(seg, geo)
        if seg.children:
            tail = _head(figure.segments[seg.children[0]], geometries[seg.children[0]])
        else:
            axis = _leaf_axis(geo.vertices, head)
            extent = np.ptp((geo.vertices - head) @ axis) if len(geo.vertices) else 0.1
            tail = head + axis * max(extent, 1e-3)
        if np.linalg.norm(tail - head) < 1e-4:
            tail = head + np.array([0, 0, 0.1])
        y = (tail - head) / np.linalg.norm(tail - head)
        x = None
        if seg.joint is not None:
            for dof in seg.joint.rotations:
                x = _perpendicular(dof.axis, y)
                if x is not None:
                    break
        if x is None:
            x = _perpendicular(np.array([1.0, 0, 0]), y)
            if x is None:
                x = _perpendicular(np.array([0, 1.0, 0]), y)
        parent = None if seg.parent is None else figure.segments[seg.parent].name
        specs.append(BoneSpec(seg.name, parent, head, tail, x))
    return specs


def _leaf_axis(vertices, head):
    """Principal axis of a leaf's mesh, pointing away from its joint.

    Among the axes whose variance is at least half the largest (a box-like head has two), the
    one best aligned with joint -> centroid wins, so the bone follows the limb.
    """
    if len(vertices) < 2:
        return np.array([0, 0, -1.0])
    d = vertices - vertices.mean(axis=0)
    values, vectors = np.linalg.eigh(d.T @ d)
    outward = vertices.mean(axis=0) - head
    candidates = [vectors[:, k] for k in range(3) if values[k] >= 0.5 * values[-1]]
    axis = max(candidates, key=lambda v: abs(v @ outward))
    far = (vertices - head) @ axis
    return axis if far.max() >= -far.min() else -axis


def _head(seg, geo):
    if seg.joint is not None:
        return np.asarray(seg.joint.center, float)
    if geo.props is not None:
        return geo.props.centre
    return geo.vertices.mean(axis=0) if len(geo.vertices) else np.zeros(3)


def bone_matrix(spec):
    """A bone's local axes.

    Parameters
    ----------
    spec : BoneSpec

    Returns
    -------
    (3, 3) ndarray
        Columns: local X, Y (head to tail), Z in armature space.
    """
    y = (spec.tail - spec.head) / np.linalg.norm(spec.tail - spec.head)
    x = spec.x_axis
    return np.column_stack([x, y, np.cross(x, y)])


@dataclass(frozen=True, eq=False)
class Channels:
    """How a joint's freedoms map onto a pose bone.

    Attributes
    ----------
    rotation_mode : str
        An Euler order such as 'XZY' when every rotation axis is a bone-local axis, else
        'QUATERNION'.
    rotation_locks : (bool, bool, bool)
        Per local axis: no freedom there.
    rotation_limits : tuple of 3 (lo, hi) or None
        Radians in local space (with the sign of the freedom's axis on the bone's).
    rotation_values : (3,) tuple
        The initial pose, radians.
    location_locks : (bool, bool, bool)
    location_limits : tuple of 3 (lo, hi) or None
        Metres.
    location_values : (3,) tuple
        Metres.
    exact : bool
        Every freedom lies along a bone-local axis.
    """

    rotation_mode: str
    rotation_locks: tuple
    rotation_limits: tuple
    rotation_values: tuple
    location_locks: tuple
    location_limits: tuple
    location_values: tuple
    exact: bool


def _map(dofs, basis):
    """DOFs -> per local axis (index, sign, dof) or None; exact False if an axis is oblique."""
    slots, exact = [None, None, None], True
    for dof in dofs:
        local = basis.T @ dof.axis
        k = int(np.argmax(np.abs(local)))
        if abs(abs(local[k]) - 1.0) > ALIGNED or slots[k] is not None:
            exact = False
            continue
        slots[k] = (np.sign(local[k]), dof)
    return slots, exact


def channels(segment, spec):
    """How a segment's freedoms map onto its pose bone's channels.

    Parameters
    ----------
    segment : Segment
    spec : BoneSpec

    Returns
    -------
    Channels
    """
    basis = bone_matrix(spec)
    joint = segment.joint
    rot = joint.rotations if joint else ()
    tr = joint.translations if joint else ()
    rslots, rexact = _map(rot, basis)
    tslots, texact = _map(tr, basis)

    def limits(slots, scale):
        out = []
        for slot in slots:
            if slot is None:
                out.append(None)
                continue
            sign, dof = slot
            lo, hi = sorted((sign * dof.lower * scale, sign * dof.upper * scale))
            out.append((lo, hi))
        return tuple(out)

    def values(slots, scale):
        return tuple(0.0 if s is None else s[0] * s[1].value * scale for s in slots)

    order = [int(np.argmax(np.abs(basis.T @ d.axis))) for d in rot]
    if rexact and len(rot) >= 1:
        # R_local = R(a1) R(a2) R(a3) applies a3 first; Blender's order string names the axis
        # applied first, so it is the DOF order reversed (a missing axis, angle 0, anywhere).
        rest = [k for k in range(3) if k not in order]
        mode = "".join("XYZ"[k] for k in reversed(order + rest))
    else:
        mode = "QUATERNION" if rot else "XYZ"
    rlocks = tuple(s is None for s in rslots) if rexact else (False, False, False)
    return Channels(
        rotation_mode=mode, rotation_locks=rlocks,
        rotation_limits=limits(rslots, np.pi / 180) if rexact else (None, None, None),
        rotation_values=values(rslots, np.pi / 180),
        location_locks=tuple(s is None for s in tslots),
        location_limits=limits(tslots, 1.0), location_values=values(tslots, 1.0),
        exact=rexact and texact)
