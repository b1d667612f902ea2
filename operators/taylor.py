"""Taylor expansions on the figure's channels; Save/Get Motion; Save Data."""

import bpy
import numpy as np
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from ..blender import defaults, expansions, jobs, workflow
from ..blender.figure import figure_armature, figure_from_armature
from ..blender.oprun import QUIET, Loaded, run
from ..core.errors import CoreError
from . import requires


def _figure(context):
    arm = figure_armature(context.scene)
    if arm is None:
        raise CoreError("no imported figure in the scene (Add Figure first)")
    return arm


def _targets(solved, joint, dof, freedoms):
    """The (segment name, freedom) pairs an operator's settings name."""
    if freedoms == 'ALL':
        targets = [(j.segment, k) for j in solved.solution.joints if j.solved
                   for k in range(len(solved.figure.segment(j.segment).joint.rotations))]
    else:
        segment = solved.solution.joint(joint).segment if joint else None
        if segment is None:
            raise CoreError("name the joint to expand")
        count = len(solved.figure.segment(segment).joint.rotations)
        targets = [(segment, k) for k in range(count)] if freedoms == 'JOINT' else [(segment, dof)]
    if not targets:
        raise CoreError("no solved joint with rotational freedoms to expand")
    return targets


def _prepare(context, joint, dof, frame_start, frame_end, order, whole_take, window, freedoms, tolerance):
    solved = workflow.last(context)
    arm = _figure(context)
    targets = _targets(solved, joint, dof, freedoms)
    return solved, arm, expansions.fit_inputs(context, solved, arm, targets, frame_start, frame_end, order,
                                              whole_take, window, tolerance=tolerance), _stamp(context)


def _stamp(context):
    """What the fit was read from: the current solve, the figure and the action it shows."""
    arm = figure_armature(context.scene)
    action = arm.animation_data.action if arm is not None and arm.animation_data is not None else None
    return (id(workflow.last(context)), arm.as_pointer() if arm is not None else None,
            action.name if action is not None else None)


def _drawn(context, prepared, computed, progress=QUIET):
    solved, arm, inputs, stamp = prepared
    if _stamp(context) != stamp:
        raise CoreError("the solve, the figure or its action changed while the expansions were being fitted: "
                        "nothing was drawn; press Fit Taylor again")
    reports, warnings = expansions.draw_fits(context, arm, inputs, computed, progress)
    names = {s.index: s.joint.name if s.joint is not None else s.name for s in solved.figure.segments}
    return Loaded((reports, len(inputs.targets), names), warnings)


def _fit(context, progress, **settings):
    prepared = _prepare(context, **settings)
    progress.steps = 2 * len(prepared[2].targets)
    progress.stage(f"fitting {len(prepared[2].targets)} freedom(s)")
    return _drawn(context, prepared, expansions.compute_fits(prepared[2], progress.step), progress)


def _summary(result, joint, dof, freedoms):
    """One INFO line: how many windows of which freedoms, over which times, their fit residuals
    and how well each predicts the next (RMS degrees)."""
    reports, count, _ = result
    what = {"ONE": f"{joint} freedom {dof}", "JOINT": f"{joint}'s {count} freedom(s)",
            "ALL": f"{count} freedom(s) of every solved joint"}[freedoms]
    if not reports:
        return f"no expansion of {what}"
    fits = np.array([r.residual for r in reports])
    nexts = np.array([r.prediction for r in reports if np.isfinite(r.prediction)])
    start = min(r.expansion.start for r in reports)
    end = max(r.expansion.end for r in reports)
    text = (f"{len(reports)} expansion(s) of {what}, {start:.2f}-{end:.2f} s: fit RMS "
            f"{fits.min():.2f}-{fits.max():.2f} deg")
    if nexts.size:
        text += f", next-window prediction median {np.median(nexts):.2f} deg"
    worst = max(r.worst for r in reports)
    return text + f", worst miss {worst:.2f} deg"


def worst_per_joint(result):
    """Info-log lines: each expanded joint's worst miss of the bake and its windows."""
    reports, _, names = result
    per = {}
    for r in reports:
        name = names[r.expansion.segment]
        worst, count = per.get(name, (0.0, 0))
        per[name] = (max(worst, r.worst), count + 1)
    return [f"{name}: worst miss {worst:.2f} deg over {count} window(s)" for name, (worst, count) in per.items()]


class ROTATION_POINTS_OT_fit_taylor(jobs.ModalOperator, requires.Requires, bpy.types.Operator):
    """Fit Taylor expansions to joint angles over time windows and draw them as exact Bezier keys on
    their own action (the bake is kept; Esc cancels)"""

    bl_idname = "rotation_points.fit_taylor"
    bl_label = "Fit Taylor"
    bl_options = {'REGISTER', 'UNDO'}
    requires = (requires.solve, requires.figure)

    joint: StringProperty(name="Joint", description="Solved joint (its segment's freedom is expanded)")
    dof: IntProperty(name="Freedom", default=0, min=0)
    frame_start: IntProperty(name="Start", default=defaults.TAYLOR_START)
    frame_end: IntProperty(name="End", default=defaults.TAYLOR_END)
    order: IntProperty(name="Order", default=defaults.TAYLOR_ORDER, min=0, max=defaults.TAYLOR_MAX_ORDER)
    whole_take: BoolProperty(name="Whole Take", default=False,
                             description="Cover the take with consecutive windows")
    window: FloatProperty(name="Window", default=defaults.TAYLOR_WINDOW, min=0.01, description="Seconds per window")
    freedoms: EnumProperty(name="Freedoms", default='ONE', items=[
        ('ONE', "One", "The joint's freedom 'dof'"),
        ('JOINT', "Joint", "Every freedom of the joint"),
        ('ALL', "All Joints", "Every freedom of every solved joint")])
    tolerance: FloatProperty(name="Tolerance", default=defaults.TAYLOR_TOLERANCE, min=0.0,
                             description="Whole take: degrees a window may miss the bake by before it is halved "
                                         "(0: fixed windows)")

    def execute(self, context):
        return run(self, context, _fit, self.as_keywords(), self._done, worst_per_joint)

    def _done(self, result):
        return _summary(result, self.joint, self.dof, self.freedoms)

    def prepare(self, context):
        prepared = _prepare(context, **self.as_keywords())
        self.work_steps = len(prepared[2].targets)
        return prepared

    @staticmethod
    def work(prepared, progress):
        return expansions.compute_fits(prepared[2], progress)

    def finish(self, context, prepared, computed):
        return run(self, context, lambda context: _drawn(context, prepared, computed), {}, self._done,
                   worst_per_joint)


def _show(context, source):
    return expansions.show(_figure(context), source)


class ROTATION_POINTS_OT_show_motion(requires.Requires, bpy.types.Operator):
    """Show the baked keys or the Taylor expansions on the figure (both are kept)"""

    bl_idname = "rotation_points.show_motion"
    bl_label = "Show Motion"
    bl_options = {'REGISTER', 'UNDO'}
    requires = (requires.figure,)

    source: EnumProperty(name="Source", default='TAYLOR', items=[
        ('BAKE', "Bake", "The baked keys"), ('TAYLOR', "Taylor", "The Taylor expansions drawn over them")])

    def execute(self, context):
        return run(self, context, _show, self.as_keywords(), lambda action: f"Showing {action.name}")


class ROTATION_POINTS_OT_save_motion(requires.Requires, bpy.types.Operator, ExportHelper):
    """Save Motion: the Taylor expansions as a motion file"""

    bl_idname = "rotation_points.save_motion"
    bl_label = "Save Motion"
    bl_options = {'REGISTER', 'UNDO'}
    requires = (requires.figure,)
    filename_ext = ".txt"
    filter_glob: StringProperty(default="*.txt", options={'HIDDEN'})

    def execute(self, context):
        def save(context, filepath):
            figure, _ = figure_from_armature(_figure(context))
            return expansions.save_motion(context, filepath, figure, name=bpy.path.display_name_from_filepath(
                filepath).replace(" ", "_") or "motion")
        return run(self, context, save, {"filepath": self.filepath},
                   lambda e: f"Wrote {len(e)} expansions to {self.filepath}")


class ROTATION_POINTS_OT_load_motion(requires.Requires, bpy.types.Operator, ImportHelper):
    """Get Motion: animate the figure from a motion file's expansions alone"""

    bl_idname = "rotation_points.load_motion"
    bl_label = "Get Motion"
    bl_options = {'REGISTER', 'UNDO'}
    requires = (requires.figure,)
    filename_ext = ".txt"
    filter_glob: StringProperty(default="*.txt", options={'HIDDEN'})

    def execute(self, context):
        def load(context, filepath):
            arm = _figure(context)
            figure, _ = figure_from_armature(arm)
            return expansions.load_motion(context, filepath, figure, arm)
        return run(self, context, load, {"filepath": self.filepath},
                   lambda e: f"Animated the figure from {len(e)} expansions")


class ROTATION_POINTS_OT_save_data(requires.Requires, bpy.types.Operator, ExportHelper):
    """Save Data: the joint angles as CSV (time, then one column per freedom, degrees)"""

    bl_idname = "rotation_points.save_data"
    bl_label = "Save Data"
    bl_options = {'REGISTER', 'UNDO'}
    requires = (requires.solve,)
    filename_ext = ".csv"
    filter_glob: StringProperty(default="*.csv", options={'HIDDEN'})

    def execute(self, context):
        def save(context, filepath):
            arm = figure_armature(context.scene)
            calibration = arm.get("rp_calibration", "REFERENCE") if arm is not None else "REFERENCE"
            return expansions.save_data(filepath, workflow.last(context), calibration=calibration)
        return run(self, context, save, {"filepath": self.filepath},
                   lambda cols: f"Wrote {len(cols)} angle columns to {self.filepath}")


classes = (ROTATION_POINTS_OT_fit_taylor, ROTATION_POINTS_OT_show_motion, ROTATION_POINTS_OT_save_motion,
           ROTATION_POINTS_OT_load_motion,
           ROTATION_POINTS_OT_save_data)
