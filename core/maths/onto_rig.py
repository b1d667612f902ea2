"""The solved motion on a user's armature (docs/METHOD.md section 18): each mapped bone turns as
its segment's bone does in Bake Figure (pointing along the solved segment, twisted by its hinge
axis or its markers), from the rig's own rest, whatever that rest (T-pose, A-pose) and whatever
the rig's proportions; the root travels with the solved pelvis, scaled by the legs' lengths."""

from dataclasses import dataclass

import numpy as np

from ..errors import CoreError
from . import retarget


@dataclass(frozen=True, eq=False)
class RigPose:
    """Where a rig's bones go.

    Attributes
    ----------
    posed : (F, B, 4, 4) ndarray
        Armature-space bone matrices; NaN for bones that follow their parent at rest.
    root : int or None
        The bone that travels (the one carrying the figure's root segment).
    leg_ratio : float
        The rig's leg length over the subject's: the root's travel is scaled by it.
    segments : dict of int to int
        Bone index: the figure segment index it carries.
    """

    posed: np.ndarray
    root: int
    leg_ratio: float
    segments: dict


def figure_rest(figure):
    """The figure's bones at rest as Add Figure builds them (figure at the world origin).

    Parameters
    ----------
    figure : Figure

    Returns
    -------
    retarget.Rest
    """
    from .. import bones, figures
    specs = bones.bone_layout(figure, [figures.segment_geometry(figure, i) for i in range(len(figure.segments))])
    return retarget.Rest(np.array([s.head for s in specs]), np.array([s.tail for s in specs]),
                         np.array([bones.bone_matrix(s) for s in specs]))


def _uniform(rig):
    """(rotation (3, 3), scale) of the rig's world matrix.

    Raises
    ------
    CoreError
        For a sheared or unevenly scaled armature.
    """
    M = rig.world[:3, :3]
    scales = np.linalg.norm(M, axis=0)
    R = M / scales
    if not (np.allclose(scales, scales[0], rtol=1e-5) and np.allclose(R.T @ R, np.eye(3), atol=1e-6)):
        raise CoreError(f"armature {rig.name!r} is scaled unevenly or sheared (scale "
                        f"{tuple(round(float(v), 4) for v in scales)}); apply its scale (Object > Apply > Scale) "
                        "before baking")
    return R, float(scales[0])


def _least_turn(a, b, across):
    """(3, 3) the least rotation taking unit a onto unit b; half a turn about ``across`` (a unit
    vector square to a) when they are opposite (a bone pointing the other way at rest)."""
    if a @ b < -1 + 1e-6:
        return 2 * np.outer(across, across) - np.eye(3)
    return retarget.swing(a, b)


def _leg(lengths):
    values = [v for v in lengths if np.isfinite(v) and v > 0]
    return float(np.mean(values)) if values else np.nan


def leg_lengths(figure, rig, bone_indices, H):
    """The rig's and the subject's leg lengths, hip to knee to ankle, metres (both legs' mean).

    Parameters
    ----------
    figure : Figure
    rig : Rig
    bone_indices : dict of str to int
        Segment name: rig bone index.
    H : (F, S, 3) ndarray
        Solved bone heads, world metres.

    Returns
    -------
    (float, float)
    """
    heads = rig.world_heads()
    rig_legs, subject_legs = [], []
    for side in ("Left", "Right"):
        names = [f"{side}Thigh", f"{side}Shin", f"{side}Foot"]
        if not all(n in bone_indices for n in names):
            continue
        b = [bone_indices[n] for n in names]
        rig_legs.append(np.linalg.norm(heads[b[1]] - heads[b[0]]) + np.linalg.norm(heads[b[2]] - heads[b[1]]))
        s = [figure.segment(n).index for n in names]
        subject = np.linalg.norm(H[:, s[1]] - H[:, s[0]], axis=1) + np.linalg.norm(H[:, s[2]] - H[:, s[1]], axis=1)
        subject_legs.append(np.nanmedian(subject) if np.isfinite(subject).any() else np.nan)
    return _leg(rig_legs), _leg(subject_legs)


def rig_pose(figure, solution, rest, rig, bone_map, take=0, calibration="REFERENCE", step=None):
    """Bone matrices that carry the solved motion onto a rig.

    Each mapped bone's world rotation is the figure bone's turn from its rest in Bake Figure
    (:func:`core.maths.retarget.targets`), applied to the rig's rest bone after the least swing
    that lays it along the figure's rest bone. Unmapped bones keep their rest against their
    parent. The root bone's head is the solved root's, times the rig's leg length over the
    subject's.

    Parameters
    ----------
    figure : Figure
    solution : Solution
    rest : retarget.Rest
        The figure's rest (:func:`figure_rest`, or the imported figure's armature at the origin).
    rig : Rig
    bone_map : BoneMap
        Checked (:func:`core.maths.bone_map.check`).
    take : int
    calibration : {'REFERENCE', 'FIGURE'}
    step : callable() or None
        Called as the work goes on (progress).

    Returns
    -------
    RigPose

    Raises
    ------
    CoreError
        An unevenly scaled armature, or legs whose length the solve does not measure.
    """
    step = step or (lambda: None)
    R, scale = _uniform(rig)
    H = retarget.heads(figure, solution, take)
    Q = retarget.calibration_rotations(figure, solution, rest, H, take, calibration)
    step()
    fig_posed = retarget.targets(figure, solution, rest, H, Q, take)
    step()
    turn = np.einsum("fsij,skj->fsik", fig_posed[..., :3, :3], rest.matrices)    # world, from rest to posed
    indices = {seg: rig.index(bone) for seg, bone in bone_map.mapped().items()}
    rig_leg, subject_leg = leg_lengths(figure, rig, indices, H)
    ratio = rig_leg / subject_leg
    if not np.isfinite(ratio):
        raise CoreError(f"armature {rig.name!r}: the solve measures no leg (hip, knee and ankle centres) to scale "
                        "the root's travel by")
    frames, B = len(H), len(rig.bones)
    posed = np.full((frames, B, 4, 4), np.nan)
    segments = {b: figure.segment(seg).index for seg, b in indices.items()}
    root_seg = next(s.index for s in figure.segments if s.parent is None)
    root = next((b for b, s in segments.items() if s == root_seg), None)
    for b, s in segments.items():
        rest_world = R @ rig.matrices[b]
        swing = _least_turn(rest_world[:, 1], rest.matrices[s][:, 1], rest_world[:, 0])
        world = turn[:, s] @ swing @ rest_world
        posed[:, b, :3, :3] = np.einsum("ji,fjk->fik", R, world)
        posed[:, b, :3, 3] = rig.heads[b]
        posed[:, b, 3] = [0.0, 0.0, 0.0, 1.0]
        step()
    if root is not None:
        travel = ratio * H[:, root_seg]
        posed[:, root, :3, 3] = (travel - rig.world[:3, 3]) @ R / scale
    posed[~np.isfinite(posed).all(axis=(2, 3))] = np.nan
    return RigPose(posed, root, float(ratio), segments)
