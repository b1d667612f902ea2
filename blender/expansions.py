"""Taylor expansions in Blender: Bezier keys on the figure's bone channels, motion files in and
out, and the joint-angle table.

An expansion is fitted to the figure's baked channel where the figure holds a bake of the take,
else to the solve's joint angles. Expansions are drawn on their own action, a copy of the bake
named "<bake> Taylor" (the bake itself is kept with a fake user; Show Motion switches between
them). A cubic window is one Bezier segment with its handles at the thirds, exact at any time;
higher orders put a key on every frame with the expansion's value and slope.
"""

import json
from dataclasses import dataclass

import bpy
import numpy as np

from ..core.errors import CoreError
from ..core.formats import motion
from ..core.maths import angles, taylor
from . import anim
from .bake import TAYLOR_OF, keep, reference_of
from .oprun import QUIET, Loaded

STORE = "rotation_points_expansions"
HANDLE_FREE = 0


def channel(arm_ob, figure, segment_index, dof):
    """(data path, array index, sign) of a rotational freedom's Euler channel on the armature."""
    seg = figure.segments[segment_index]
    pb = arm_ob.pose.bones.get(seg.name)
    if pb is None:
        raise CoreError(f"the armature {arm_ob.name!r} has no bone {seg.name!r}")
    if pb.rotation_mode in ('QUATERNION', 'AXIS_ANGLE'):
        raise CoreError(f"bone {seg.name!r} rotates by quaternion: its freedoms have no Euler channel")
    if seg.joint is None or not 0 <= dof < len(seg.joint.rotations):
        raise CoreError(f"segment {seg.name!r} has no rotational freedom {dof}")
    G = np.array(arm_ob.data.bones[seg.name].matrix_local.to_3x3())
    local = G.T @ seg.joint.rotations[dof].axis
    i = int(np.argmax(np.abs(local)))
    return f'pose.bones["{bpy.utils.escape_identifier(seg.name)}"].rotation_euler', i, float(np.sign(local[i]))


def draw(arm_ob, path, index, pieces, fps, frame_at_zero, sign):
    """Rewrite the channel ``path[index]`` with the Bezier keys of each (expansion, frames) in
    ``pieces`` on the frames it covers (degrees drawn as radians times ``sign``); the keys
    outside them stay. Returns the F-curve."""
    old = anim.key_data(next((fc for fc in anim.fcurve_list(arm_ob)
                              if fc.data_path == path and fc.array_index == index), None))
    keep = np.ones(len(old["co"]), bool)
    parts = []
    scale = sign * np.pi / 180.0
    for expansion, frames in pieces:
        keep &= (old["co"][:, 0] < frames[0] - 1e-3) | (old["co"][:, 0] > frames[-1] + 1e-3)
        co, left, right = taylor.bezier_keys(expansion, frames, fps, frame_at_zero)
        parts.append({"co": co * [1, scale], "handle_left": left * [1, scale], "handle_right": right * [1, scale],
                      "interpolation": np.full(len(co), anim.INTERPOLATION["BEZIER"]),
                      "handle_left_type": np.full(len(co), HANDLE_FREE),
                      "handle_right_type": np.full(len(co), HANDLE_FREE)})
    parts.append({k: v[keep] for k, v in old.items()})
    merged = {name: np.concatenate([p[name] for p in parts]).astype(dtype) for name, _, dtype in anim.KEY_FIELDS}
    order = np.argsort(merged["co"][:, 0], kind="stable")
    fc = anim.fresh_fcurve(arm_ob, path, index, f"{arm_ob.name} Taylor")
    fc.keyframe_points.add(len(order))
    for name, values in merged.items():
        fc.keyframe_points.foreach_set(name, np.ascontiguousarray(values[order]).ravel())
    fc.update()
    return fc


def _taylor_action(arm_ob):
    """The figure's expansions action, made where missing: a copy of the action it shows, or an
    empty action when it shows none (both kept with a fake user, so Show Motion can switch)."""
    shown = anim.action_of(arm_ob)
    if shown is not None and shown.get(TAYLOR_OF) is not None:
        return shown
    if shown is None:
        anim.fcurves_for(arm_ob, f"{arm_ob.name} Taylor")
        action = anim.action_of(arm_ob)
        action[TAYLOR_OF] = ""
        keep(action)
        return action
    action = shown.copy()
    action.name = f"{shown.name} Taylor"
    action[TAYLOR_OF] = shown.name
    keep(shown, action)
    anim.assign(arm_ob, action)
    return action


def show(arm_ob, source):
    """Show the bake ('BAKE') or its expansions ('TAYLOR') on the figure; returns the action.

    Raises
    ------
    CoreError
        When the figure has no such action.
    """
    shown = anim.action_of(arm_ob)
    if shown is None:
        raise CoreError(f"the figure {arm_ob.name!r} shows no motion: bake or fit first")
    base = shown.get(TAYLOR_OF)
    if source == 'BAKE':
        if base is None:
            return shown
        target = bpy.data.actions.get(base)
        if target is None:
            raise CoreError(f"the expansions on {arm_ob.name!r} were not drawn over a bake")
    else:
        if base is not None:
            return shown
        target = next((a for a in bpy.data.actions if a.get(TAYLOR_OF) == shown.name), None)
        if target is None:
            raise CoreError(f"no expansions fitted over {shown.name!r}: Fit Taylor first")
    anim.assign(arm_ob, target)
    return target


def series(solved, take_index=0, calibration="REFERENCE"):
    """(times (F,) seconds, {segment name: (F, k) degrees}) with a bake's calibration."""
    cap = solved.captures[take_index]
    values = angles.joint_angles(solved.solution, solved.figure, take_index,
                                 reference=reference_of(calibration))
    return np.arange(cap.n_frames) / cap.rate, values


def baked_series(arm_ob, solved, take_index=0):
    """{segment name: (F, k) degrees} of each freedom's baked channel on ``arm_ob`` at the take's
    frames (NaN where unkeyed, and where the segment or its parent has no marker frame: the bake
    holds a pose through a gap, the expansion must not), or None when the figure holds no bake of
    this take."""
    action = anim.action_of(arm_ob)
    if action is not None and action.get(TAYLOR_OF):
        action = bpy.data.actions.get(action[TAYLOR_OF])
    if action is None or not action.name.startswith(f"{solved.takes[take_index]}|"):
        return None
    curves = {(fc.data_path, fc.array_index): fc for fc in anim.action_fcurves(action, arm_ob)}
    frames = solved.frames[take_index]
    axes = solved.solution.takes[take_index].axes
    out = {}
    for seg in solved.figure.segments:
        if seg.joint is None or not seg.joint.rotations:
            continue
        seen = np.isfinite(axes[:, seg.index]).all(axis=(1, 2))
        if seg.parent is not None:
            seen &= np.isfinite(axes[:, seg.parent]).all(axis=(1, 2))
        values = np.full((len(frames), len(seg.joint.rotations)), np.nan)
        for k in range(len(seg.joint.rotations)):
            try:
                path, index, sign = channel(arm_ob, solved.figure, seg.index, k)
            except CoreError:
                continue
            fc = curves.get((path, index))
            if fc is None or not len(fc.keyframe_points):
                continue
            co = np.empty(2 * len(fc.keyframe_points), np.float32)
            fc.keyframe_points.foreach_get("co", co)
            keyed, at = np.rint(co[0::2]).astype(np.int64), np.asarray(frames).astype(np.int64)
            i = np.clip(np.searchsorted(keyed, at), 0, len(keyed) - 1)
            values[:, k] = np.where(keyed[i] == at, sign * np.degrees(co[1::2][i].astype(np.float64)), np.nan)
        values[~seen] = np.nan
        out[seg.name] = values
    return out


def _stored(scene):
    return json.loads(scene.get(STORE, "[]"))


def _store(scene, expansions):
    """Keep ``expansions`` with the stored ones, dropping stored windows of the same freedom that
    overlap a new one."""
    new = {}
    for e in expansions:
        new.setdefault((e.segment, e.dof), []).append((e.start, e.end))

    def replaced(d):
        return any(a < d["end"] and d["start"] < b for a, b in new.get((d["segment"], d["dof"]), ()))

    data = [d for d in _stored(scene) if not replaced(d)]
    data += [{"segment": e.segment, "dof": e.dof, "origin": e.origin, "start": e.start, "end": e.end,
              "order": e.order, "coefficients": e.coefficients.tolist()} for e in expansions]
    scene[STORE] = json.dumps(sorted(data, key=lambda d: (d["segment"], d["dof"], d["start"])))


def stored_expansions(scene):
    return [taylor.Expansion(d["segment"], d["dof"], d["origin"], d["start"], d["end"], d["order"],
                             np.array(d["coefficients"])) for d in _stored(scene)]


@dataclass(eq=False)
class FitInputs:
    """What a fit reads from the scene before it runs (:func:`fit_inputs`): no Blender object, so
    the fitting may run on another thread."""

    figure: object
    targets: list          # (segment name, freedom)
    channels: list         # (data path, index, sign) per target
    times: np.ndarray      # (F,) seconds
    values: dict           # {segment name: (F, k) degrees}
    fps: float
    frame0: float
    frame_start: int
    frame_end: int
    order: int
    whole_take: bool
    window: float
    tolerance: float


def fit_inputs(context, solved, arm_ob, targets, frame_start, frame_end, order=3, whole_take=False, window=0.5,
               take_index=0, tolerance=0.0):
    """The bake's (or the solve's) angle series and each target's channel on ``arm_ob``: a
    :class:`FitInputs`.

    Raises
    ------
    CoreError
        A target segment without rotational freedoms, or a freedom it lacks.
    """
    times, values = series(solved, take_index, arm_ob.get("rp_calibration", "REFERENCE"))
    values = baked_series(arm_ob, solved, take_index) or values
    channels = []
    for segment, dof in targets:
        seg = solved.figure.segment(segment)
        if seg.name not in values:
            raise CoreError(f"segment {seg.name!r} has no rotational freedoms")
        if not 0 <= dof < values[seg.name].shape[1]:
            raise CoreError(f"segment {seg.name!r} has {values[seg.name].shape[1]} freedoms; asked for {dof}")
        channels.append(channel(arm_ob, solved.figure, seg.index, dof))
    return FitInputs(solved.figure, list(targets), channels, times, values, anim.scene_fps(context.scene),
                     float(solved.frames[take_index][0]), frame_start, frame_end, order, whole_take, window,
                     tolerance)


def compute_fits(prepared, progress=None):
    """Every target's expansions (no Blender data touched): (per target its WindowReports, warnings).

    Raises
    ------
    CoreError
        A window the order cannot fit.
    """
    say = progress or (lambda message=None: None)
    out, warnings = [], []
    for segment, dof in prepared.targets:
        say(f"fitting {segment} freedom {dof}")
        seg = prepared.figure.segment(segment)
        mine, skipped = _fit_one(prepared.times, prepared.values[seg.name][:, dof], seg, dof, prepared.frame_start,
                                 prepared.frame_end, prepared.order, prepared.whole_take, prepared.window,
                                 prepared.fps, prepared.frame0, prepared.tolerance)
        if skipped:
            warnings.append(f"{seg.name} freedom {dof}: {len(skipped)} window(s) inside gaps skipped "
                            f"({', '.join(f'{a:.2f}-{b:.2f} s' for a, b in skipped[:5])}"
                            f"{', ...' if len(skipped) > 5 else ''})")
        out.append(mine)
    return out, warnings


def draw_fits(context, arm_ob, prepared, computed, progress=QUIET):
    """Draw computed expansions on their channels and keep them; returns ``Loaded(reports,
    warnings)``."""
    fitted, warnings = computed
    _taylor_action(arm_ob)
    progress.stage("drawing the expansions")
    for (path, index, sign), mine in zip(prepared.channels, fitted):
        progress.step()
        exps = [r.expansion for r in mine]
        owned = taylor.owned_frames(exps, prepared.fps, prepared.frame0)
        draw(arm_ob, path, index, [(exps[i], frames) for i, frames in owned.items()], prepared.fps, prepared.frame0,
             sign)
    reports = [r for mine in fitted for r in mine]
    _store(context.scene, [r.expansion for r in reports])
    return Loaded(reports, list(warnings))


def fit(context, solved, arm_ob, targets, frame_start, frame_end, order=3, whole_take=False, window=0.5,
        take_index=0, tolerance=0.0, progress=QUIET):
    """Fit expansions of each (segment name, freedom) in ``targets`` and draw them on their bone
    channels; over the whole take, windows that miss the bake by more than ``tolerance`` degrees
    are halved. Every fit comes first: a failure leaves the scene as it was. Returns ``(reports,
    warnings)``."""
    prepared = fit_inputs(context, solved, arm_ob, targets, frame_start, frame_end, order, whole_take, window,
                          take_index, tolerance)
    progress.steps = 2 * len(targets)
    progress.stage(f"fitting {len(targets)} freedom(s)")
    return draw_fits(context, arm_ob, prepared, compute_fits(prepared, progress.step), progress)


def _fit_one(times, v, seg, dof, frame_start, frame_end, order, whole_take, window, fps, frame0, tolerance):
    """(reports, skipped windows) of one freedom's angles v (F,) degrees."""
    skipped = []
    if whole_take:
        reports = taylor.windows(times, v, window, order, seg.index, dof, skipped=skipped, tolerance=tolerance)
        if not reports:
            raise CoreError(f"{seg.name} freedom {dof}: no window of {window:g} s holds the {order + 1} valid "
                            "samples an expansion needs")
        return reports, skipped
    start, end = (frame_start - frame0) / fps, (frame_end - frame0) / fps
    exp, res = taylor.fit_window(times, v, start, end, order, seg.index, dof)
    inside = (times > end) & (times <= end + (end - start)) & np.isfinite(v)
    pred = float(np.sqrt(np.mean((exp(times[inside]) - v[inside]) ** 2))) if inside.any() else float("nan")
    within = (times >= start) & (times <= end) & np.isfinite(v)
    worst = float(np.max(np.abs(exp(times[within]) - v[within])))
    return [taylor.WindowReport(exp, res, pred, worst)], skipped


def save_motion(context, filepath, figure, name="motion"):
    exps = stored_expansions(context.scene)
    if not exps:
        raise CoreError("no Taylor expansions to save: fit some first")
    motion.write(filepath, name, figure.name, exps)
    return exps


def load_motion(context, filepath, figure, arm_ob):
    """Animate the figure from a motion file's expansions alone (a new action of their keys)."""
    name, fig_name, exps = motion.read(filepath)
    motion.check_against(exps, figure, filepath)
    anim.fcurves_for(arm_ob, f"{name}|{arm_ob.name} Taylor")
    anim.action_of(arm_ob)[TAYLOR_OF] = ""
    fps = anim.scene_fps(context.scene)
    frame0 = float(context.scene.frame_start)
    for (segment, dof) in sorted({(e.segment, e.dof) for e in exps}):
        path, index, sign = channel(arm_ob, figure, segment, dof)
        mine = [e for e in exps if (e.segment, e.dof) == (segment, dof)]
        owned = taylor.owned_frames(mine, fps, frame0)
        draw(arm_ob, path, index, [(mine[i], frames) for i, frames in owned.items()], fps, frame0, sign)
    context.scene[STORE] = json.dumps([])
    _store(context.scene, exps)
    return exps


def save_data(filepath, solved, take_index=0, calibration="REFERENCE"):
    times, values = series(solved, take_index, calibration)
    cols = angles.columns(solved.figure)
    motion.write_angles_csv(filepath, times, cols, angles.table(values, solved.figure))
    return cols
