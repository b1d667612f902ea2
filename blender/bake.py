"""Bake a solve to bones: a new armature whose bone heads are the solved joint centres, or the
imported figure's armature turned so each segment follows the data. Keys are written in bulk.
"""

import json
from dataclasses import dataclass, field

import bpy
import numpy as np

from ..core.errors import CoreError
from ..core.maths import angles, retarget, rotations
from . import anim
from .armature import new_armature, set_rest
from .figure import reshape
from .oprun import QUIET


def heads(solved, take_index=0):
    """(F, S, 3) world head of every segment's bone (:func:`core.maths.retarget.heads`)."""
    return retarget.heads(solved.figure, solved.solution, take_index)


def _new_armature(context, solved, name, head0, Q0):
    fig = solved.figure
    bones = []
    for seg in fig.segments:
        h = head0[seg.index]
        if seg.children and np.isfinite(head0[seg.children[0]]).all():
            t = head0[seg.children[0]]
        else:
            t = h + Q0[seg.index] @ np.array([0, 0, -0.1])
        if np.linalg.norm(t - h) < 1e-3:
            t = h + np.array([0, 0, 0.05])
        parent = fig.segments[seg.parent].name if seg.parent is not None else None
        bones.append((seg.name, h, t, parent, None))
    return new_armature(context, name, context.scene.collection, bones)


def bake_new(context, solved, take_index=0, progress=QUIET):
    """A new armature from the solved skeleton: every frame, each bone's world head is the
    solved joint centre (a bone turns through a gap from its pose before it to its pose after it,
    as in Bake Figure). Returns the armature object."""
    sol = solved.solution
    frames = solved.frames[take_index]
    fig = solved.figure
    H = heads(solved, take_index)
    Q = angles.segment_rotations(sol, take_index, reference="frame")
    t0 = sol.reference_frame
    head0 = H[t0]
    for s in range(len(fig.segments)):
        if not np.isfinite(head0[s]).all():
            finite = np.flatnonzero(np.isfinite(H[:, s]).all(axis=1))
            head0[s] = H[finite[0], s] if finite.size else 0.0
    Q0 = np.where(np.isfinite(Q[t0]), Q[t0], np.eye(3))
    name = f"{solved.takes[take_index]} Skeleton"
    ob = _new_armature(context, solved, name, head0, Q0)
    ob["rp_baked_from"] = solved.takes[take_index]
    bones = ob.data.bones
    order = [fig.segment(pb.name).index for pb in ob.pose.bones]
    rest = np.stack([np.array(bones[fig.segments[s].name].matrix_local) for s in order])
    posed = np.full((len(frames), len(order), 4, 4), np.nan)
    for k, s in enumerate(order):
        posed[:, k, :3, :3] = Q[:, s] @ rest[k, :3, :3]
        posed[:, k, :3, 3] = H[:, s]
        posed[:, k, 3] = [0, 0, 0, 1]
    pos_index = {s: k for k, s in enumerate(order)}
    parents = [None if fig.segments[s].parent is None else pos_index[fig.segments[s].parent] for s in order]
    preorder = [pos_index[seg.index] for seg in fig.preorder()]
    progress.steps = 2 * len(order)
    channels = retarget.pose_channels(rest, posed, parents, ["QUATERNION"] * len(order), order=preorder,
                                      step=progress.step)
    fcurves = anim.fcurves_for(ob, f"{solved.takes[take_index]}|{name}")
    progress.stage(f"writing {len(channels)} bones x {len(frames)} frames")
    for pb, ch in zip(ob.pose.bones, channels):
        pb.rotation_mode = 'QUATERNION'
        write_bone(fcurves, pb, ch, frames, clamp=False)
        progress.step()
    _replace_earlier(ob, name)
    return ob


def _replace_earlier(ob, name):
    """Baking a take to a new armature again replaces the armature it made before (removed only
    now that the new one is complete, so a failed bake keeps it)."""
    for old in [o for o in bpy.data.objects if o is not ob and o.type == 'ARMATURE'
                and o.get("rp_baked_from") == ob["rp_baked_from"]]:
        data, action = old.data, (old.animation_data.action if old.animation_data else None)
        bpy.data.objects.remove(old, do_unlink=True)
        if data.users == 0:
            bpy.data.armatures.remove(data)
        if action is not None and action.users == 0:
            bpy.data.actions.remove(action)
    ob.name = ob.data.name = name


@dataclass(frozen=True)
class BakeReport:
    """What Bake Figure did.

    Attributes
    ----------
    bones : int
        Bones keyed.
    frames : int
    limits : str
        'KEEP' or 'CLAMP'.
    outside : dict of str to int
        Segment: frames whose keys fall outside its rotation limits.
    scaled : dict of str to (float, float)
        Segment: (scale factor, the subject's length in metres), where the figure was scaled.
    """

    bones: int
    frames: int
    limits: str
    outside: dict = field(default_factory=dict)
    scaled: dict = field(default_factory=dict)


LIMIT_TYPES = ('LIMIT_ROTATION', 'LIMIT_LOCATION')
# An action holding expansions names the action they were drawn over ("" when none).
TAYLOR_OF = "rotation_points_taylor_of"
# Marks a fake user set here (not by the user): a bake and its expansions, so Show Motion can switch.
KEPT = "rotation_points_kept"


def keep(*actions):
    """Give ``actions`` a fake user, marked as ours."""
    for action in actions:
        action.use_fake_user = True
        action[KEPT] = True


def _replace_shown(shown, action, name):
    """After a bake: the bake and the expansions the figure showed before (``shown``, or None)
    lose the fake users ``keep`` gave them and go when nothing else uses them (the user's own
    fake user keeps one); the new ``action`` then takes ``name``."""
    if shown is not None:
        base = shown.get(TAYLOR_OF)
        pair = {a.as_pointer(): a for a in (shown, bpy.data.actions.get(base) if base else None,
                                            *(a for a in bpy.data.actions if a.get(TAYLOR_OF) == shown.name))
                if a is not None and a != action}
        for old in pair.values():
            if old.get(KEPT):
                old.use_fake_user = False
                del old[KEPT]
            if old.users == 0:
                bpy.data.actions.remove(old)
    action.name = name


def armature_rest(arm_ob, fig):
    """The figure armature's rest (armature space) in segment order.

    Raises
    ------
    CoreError
        When a segment has no bone.
    """
    bones = arm_ob.data.bones
    missing = [seg.name for seg in fig.segments if seg.name not in bones]
    if missing:
        raise CoreError(f"the figure {arm_ob.name!r} has no bone for segment(s) {', '.join(missing)}; "
                        "import the figure again")
    heads = np.array([bones[seg.name].head_local[:] for seg in fig.segments])
    tails = np.array([bones[seg.name].tail_local[:] for seg in fig.segments])
    G = np.array([np.array(bones[seg.name].matrix_local.to_3x3()) for seg in fig.segments])
    return retarget.Rest(heads, tails, G)


def _limits(pb):
    """Per local axis (lo, hi) radians of the bone's rotation limits, or None."""
    out = [None, None, None]
    for con in pb.constraints:
        if con.type == 'LIMIT_ROTATION' and con.owner_space == 'LOCAL':
            for i, a in enumerate("xyz"):
                if getattr(con, f"use_limit_{a}"):
                    out[i] = (getattr(con, f"min_{a}"), getattr(con, f"max_{a}"))
    return tuple(out)


def _locks(pb):
    """Per local axis the value a locked Euler channel without limits is held at, or None."""
    if pb.rotation_mode not in rotations.EULER_ORDERS:
        return (None, None, None)
    limits = _limits(pb)
    return tuple(pb.rotation_euler[i] if pb.lock_rotation[i] and limits[i] is None else None for i in range(3))


def _in_armature(solution, take_index, arm_ob):
    W = np.array(arm_ob.matrix_world)
    if not np.allclose(W[:3, :3].T @ W[:3, :3], np.eye(3), atol=1e-6):
        raise CoreError(f"the figure {arm_ob.name!r} is scaled or sheared (scale "
                        f"{tuple(round(v, 4) for v in arm_ob.matrix_world.to_scale())}); apply its scale "
                        "(Object > Apply > Scale) before baking")
    return retarget.moved(solution, take_index, np.linalg.inv(W))


def bake_figure(context, solved, arm_ob, take_index=0, calibration="REFERENCE", limits="KEEP",
                retarget_figure=True, progress=QUIET):
    """Bake the solve onto the imported figure: scaled to the subject, each bone's head on its
    solved joint centre, aimed at its child's, twisted by its hinge axis or its markers.

    calibration: 'REFERENCE' (at the frame most like the figure's rest pose the subject stands
    in it, turned as a whole: :func:`core.maths.retarget.calibration_rotations`) or 'FIGURE'
    (the marker set's positions give the rest frames).
    limits: 'KEEP' writes the rotations as solved and switches the figure's limit constraints
    off; 'CLAMP' holds each rotation channel within its limit (locked channels where they
    are), only the root moves, and the constraints stay on. retarget_figure: scale the figure's
    segments (bones, meshes, stored joints) to the subject first. Returns ``(arm_ob, report)``:
    report holds 'bones', 'scaled' {segment: (factor, subject metres)}, 'outside' {segment:
    keys outside its limits} and 'frames'.
    """
    if limits not in ("KEEP", "CLAMP"):
        raise CoreError(f"limits must be 'KEEP' or 'CLAMP', got {limits!r}")
    fig = solved.figure
    frames = solved.frames[take_index]
    progress.stage(f"posing {len(fig.segments)} bones x {len(frames)} frames")
    sol = _in_armature(solved.solution, take_index, arm_ob)
    rest = armature_rest(arm_ob, fig)
    H = retarget.heads(fig, sol, take_index)
    Q = retarget.calibration_rotations(fig, sol, rest, H, take_index, calibration)
    scale = retarget.subject_scale(fig, rest, H, retarget.measured_heads(fig, sol)) if retarget_figure else None
    new_rest = retarget.scaled_rest(fig, rest, scale) if scale is not None else rest
    posed = retarget.targets(fig, sol, new_rest, H, Q, take_index)
    pbs = [arm_ob.pose.bones[seg.name] for seg in fig.segments]
    clamp = limits == "CLAMP"
    progress.steps = 2 * len(pbs)
    channels = retarget.pose_channels(
        new_rest.homogeneous(), posed, [seg.parent for seg in fig.segments], [pb.rotation_mode for pb in pbs],
        order=[seg.index for seg in fig.preorder()], limits=[_limits(pb) for pb in pbs], clamp=clamp,
        locks=[_locks(pb) for pb in pbs],
        locations=[True if seg.parent is None else (False if clamp else "stretch") for seg in fig.segments],
        step=progress.step)
    if scale is not None:
        moved = {seg.name: (rest.heads[seg.index], new_rest.heads[seg.index], scale.maps[seg.index])
                 for seg in fig.segments}
        set_rest(context, arm_ob, {seg.name: (new_rest.heads[seg.index], new_rest.tails[seg.index])
                                   for seg in fig.segments})
        reshape(arm_ob, moved)
    arm_ob["rp_calibration"] = calibration
    shown, name = anim.action_of(arm_ob), f"{solved.takes[take_index]}|{arm_ob.name}"
    fcurves = anim.fcurves_for(arm_ob, name)
    progress.stage("writing keys")
    for pb, ch in zip(pbs, channels):
        write_bone(fcurves, pb, ch, frames, clamp)
        progress.step()
    for pb in pbs:
        for con in pb.constraints:
            if con.type in LIMIT_TYPES:
                con.enabled = clamp
    outside = {seg.name: int(ch["outside"].any(axis=1).sum()) for seg, ch in zip(fig.segments, channels)
               if ch["outside"].any()}
    report = BakeReport(sum(1 for ch in channels if ch["valid"].any()), len(frames), limits, outside,
                        {} if scale is None else {
                            seg.name: (float(scale.factors[seg.index]), float(scale.subject[seg.index]))
                            for seg in fig.segments if scale.measured[seg.index]})
    arm_ob["rp_outside_limits"] = json.dumps(outside)
    arm_ob["rp_subject_lengths"] = json.dumps({k: v[1] for k, v in report.scaled.items()})
    _replace_shown(shown, anim.action_of(arm_ob), name)
    return arm_ob, report


def write_bone(fcurves, pb, ch, frames, clamp):
    """Write one bone's channels (:func:`core.maths.retarget.pose_channels`) at ``frames`` in bulk."""
    ok = ch["keyed"]
    if not ok.any():
        return
    path = f'pose.bones["{bpy.utils.escape_identifier(pb.name)}"]'
    if ch["location"] is not None:
        for i in range(3):
            anim.write_keys(fcurves, f"{path}.location", i, frames[ok], ch["location"][ok, i])
    rot = ch["rotation"]
    if pb.rotation_mode in rotations.EULER_ORDERS:
        for i in range(3):
            if not (clamp and pb.lock_rotation[i]):
                anim.write_keys(fcurves, f"{path}.rotation_euler", i, frames[ok], rot[ok, i])
    else:
        prop = "rotation_quaternion" if pb.rotation_mode == 'QUATERNION' else "rotation_axis_angle"
        for i in range(4):
            anim.write_keys(fcurves, f"{path}.{prop}", i, frames[ok], rot[ok, i])


def reference_of(calibration):
    """The angle reference of a bake calibration ('REFERENCE' or 'FIGURE')."""
    if calibration not in ("REFERENCE", "FIGURE"):
        raise ValueError(f"calibration must be 'REFERENCE' or 'FIGURE', got {calibration!r}")
    return "frame" if calibration == "REFERENCE" else "figure"



def keyed(ob):
    """Whether ``ob``'s action holds any F-curve."""
    return bool(anim.fcurve_list(ob))


def figure_warnings(report):
    """A Bake Figure report's warnings: nothing baked, keys outside the figure's limits."""
    out = []
    if not report.bones:
        out.append("nothing baked: no segment has data")
    for name, count in report.outside.items():
        verb = "clamped" if report.limits == "CLAMP" else "kept"
        out.append(f"{name}: {count} of {report.frames} frames' keys outside its rotation limits ({verb})")
    return out


def summary(result):
    """The one INFO line of a bake."""
    if not isinstance(result, tuple):
        return f"Baked onto {result.name}: {len(result.pose.bones)} bones"
    arm, report = result
    line = f"Baked onto {arm.name}: {report.bones} bones x {report.frames} frames"
    if report.scaled:
        f = [v[0] for v in report.scaled.values()]
        line += f", scaled to the subject ({len(f)} segments, x{min(f):.2f} to x{max(f):.2f})"
    if report.outside:
        line += f", {len(report.outside)} joints outside their limits"
    return line


def details(result):
    """Info-log lines of a bake: the subject's segment lengths and scale factors."""
    if not isinstance(result, tuple):
        return []
    _, report = result
    return [f"{name}: {length * 1000:.0f} mm from its parent's joint (x{factor:.3f})"
            for name, (factor, length) in report.scaled.items()]
