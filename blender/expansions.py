"""Taylor expansions in Blender: Generator modifiers on the figure's bone channels, motion
files in and out, and the joint-angle table.

An expansion is fitted to the figure's baked channel where the figure holds a bake of the take
(so it lies on the baked keys in the Graph Editor), else to the solve's joint angles.
"""

import json
from math import pi

import bpy
import numpy as np

from ..core import angles, motion, taylor
from ..core.errors import CoreError
from . import anim
from .bake import reference_of

STORE = "rotation_points_expansions"
# Generator coefficients are single precision and expanded about frame 0, so their rounding grows
# with the window's frame number cubed; past this many degrees a fit warns.
GENERATOR_TOLERANCE_DEG = 0.1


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


def add_generator(fc, expansion, fps, frame_at_zero, sign):
    """A Generator modifier holding ``expansion`` (degrees) as radians on scene frames, restricted
    to its window."""
    coeffs = taylor.frame_polynomial(expansion, fps, frame_at_zero) * sign * pi / 180.0
    mod = fc.modifiers.new('GENERATOR')
    mod.mode = 'POLYNOMIAL'
    mod.poly_order = expansion.order
    mod.use_additive = False
    for k, c in enumerate(coeffs):
        mod.coefficients[k] = float(c)
    mod.use_restricted_range = True
    mod.frame_start = frame_at_zero + expansion.start * fps
    mod.frame_end = frame_at_zero + expansion.end * fps
    return mod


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
    if action is None or not action.name.startswith(f"{solved.takes[take_index]}|"):
        return None
    curves = {(fc.data_path, fc.array_index): fc for fc in anim.fcurve_list(arm_ob)}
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
            at = {int(round(f)): v for f, v in zip(co[0::2], co[1::2])}
            values[:, k] = [sign * np.degrees(at[int(f)]) if int(f) in at else np.nan for f in frames]
        values[~seen] = np.nan
        out[seg.name] = values
    return out


def _stored(scene):
    return json.loads(scene.get(STORE, "[]"))


def _store(scene, expansions):
    data = _stored(scene)
    for e in expansions:
        data = [d for d in data if not (d["segment"] == e.segment and d["dof"] == e.dof
                                        and d["start"] < e.end and e.start < d["end"])]
        data.append({"segment": e.segment, "dof": e.dof, "origin": e.origin, "start": e.start,
                     "end": e.end, "order": e.order, "coefficients": e.coefficients.tolist()})
    scene[STORE] = json.dumps(sorted(data, key=lambda d: (d["segment"], d["dof"], d["start"])))


def stored_expansions(scene):
    return [taylor.Expansion(d["segment"], d["dof"], d["origin"], d["start"], d["end"], d["order"],
                             np.array(d["coefficients"])) for d in _stored(scene)]


def fit(context, solved, arm_ob, segment, dof, frame_start, frame_end, order=3, whole_take=False,
        window=0.5, take_index=0):
    """Fit expansions of one freedom and draw them on its bone channel; returns the reports."""
    scene = context.scene
    fps = anim.scene_fps(scene)
    seg = solved.figure.segment(segment)
    times, values = series(solved, take_index, arm_ob.get("rp_calibration", "REFERENCE"))
    values = baked_series(arm_ob, solved, take_index) or values
    if seg.name not in values:
        raise CoreError(f"segment {seg.name!r} has no rotational freedoms")
    if not 0 <= dof < values[seg.name].shape[1]:
        raise CoreError(f"segment {seg.name!r} has {values[seg.name].shape[1]} freedoms; asked for {dof}")
    v = values[seg.name][:, dof]
    frame0 = float(solved.frames[take_index][0])
    skipped = []
    if whole_take:
        reports = taylor.windows(times, v, window, order, seg.index, dof, skipped=skipped)
        if not reports:
            raise CoreError(f"{seg.name} freedom {dof}: no window of {window:g} s holds the {order + 1} valid "
                            "samples an expansion needs")
    else:
        start, end = (frame_start - frame0) / fps, (frame_end - frame0) / fps
        exp, res = taylor.fit_window(times, v, start, end, order, seg.index, dof)
        inside = (times > end) & (times <= end + (end - start)) & np.isfinite(v)
        pred = float(np.sqrt(np.mean((exp(times[inside]) - v[inside]) ** 2))) if inside.any() else float("nan")
        reports = [taylor.WindowReport(exp, res, pred)]
    path, index, sign = channel(arm_ob, solved.figure, seg.index, dof)
    fc = anim.ensure_fcurve(arm_ob, path, index, f"{arm_ob.name}|motion")
    warnings = [f"{seg.name} freedom {dof}: {len(skipped)} window(s) inside gaps skipped "
                f"({', '.join(f'{a:.2f}-{b:.2f} s' for a, b in skipped[:5])}"
                f"{', ...' if len(skipped) > 5 else ''})"] if skipped else []
    for r in reports:
        add_generator(fc, r.expansion, fps, frame0, sign)
        lost = generator_error(fc, r.expansion, fps, frame0, sign)
        if lost > GENERATOR_TOLERANCE_DEG:
            warnings.append(f"{seg.name} freedom {dof}, {r.expansion.start:.2f}-{r.expansion.end:.2f} s: Blender's "
                            f"single-precision Generator coefficients are off by {lost:.2f} deg this far into "
                            "the take; the motion file keeps full precision")
    _store(scene, [r.expansion for r in reports])
    return reports, warnings


def generator_error(fc, expansion, fps, frame_at_zero, sign):
    """Largest |Blender's evaluation - the expansion| in degrees over the window's frames."""
    first = frame_at_zero + expansion.start * fps
    last = frame_at_zero + expansion.end * fps
    frames = np.linspace(first, last, 9)[1:-1]
    want = sign * expansion((frames - frame_at_zero) / fps)
    got = np.degrees([fc.evaluate(float(f)) for f in frames])
    return float(np.abs(got - want).max())


def save_motion(context, filepath, figure, name="motion"):
    exps = stored_expansions(context.scene)
    if not exps:
        raise CoreError("no Taylor expansions to save: fit some first")
    motion.write(filepath, name, figure.name, exps)
    return exps


def load_motion(context, filepath, figure, arm_ob):
    """Animate the figure from a motion file's expansions alone (a new action of Generators)."""
    name, fig_name, exps = motion.read(filepath)
    motion.check_against(exps, figure, filepath)
    fcurves = anim.fcurves_for(arm_ob, f"{name}|{arm_ob.name}")
    fps = anim.scene_fps(context.scene)
    frame0 = float(context.scene.frame_start)
    curves = {}
    for e in exps:
        path, index, sign = channel(arm_ob, figure, e.segment, e.dof)
        fc = curves.get((path, index)) or fcurves.new(path, index=index)
        curves[(path, index)] = fc
        add_generator(fc, e, fps, frame0, sign)
    context.scene[STORE] = json.dumps([])
    _store(context.scene, exps)
    return exps


def save_data(filepath, solved, take_index=0, calibration="REFERENCE"):
    times, values = series(solved, take_index, calibration)
    cols = angles.columns(solved.figure)
    motion.write_angles_csv(filepath, times, cols, angles.table(values, solved.figure))
    return cols
