"""Analyze: solve the scene's takes; Save Temp Correlation / Get Correlation."""

import bpy
from bpy.props import BoolProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from ..blender import jobs, workflow
from ..blender.oprun import run
from ..core.errors import CoreError
from ..core.formats import correlation
from . import requires


class ROTATION_POINTS_OT_solve(jobs.ModalOperator, requires.Requires, bpy.types.Operator):
    """Find every joint's rotation centre (and hinge axis) from the scene's captures (Esc cancels)"""

    bl_idname = "rotation_points.solve"
    bl_label = "Solve"
    bl_options = {'REGISTER', 'UNDO'}
    requires = (requires.take,)
    work_steps = 32         # progress reports of a solve: a segment and stage each, with room

    figure: StringProperty(name="Figure", subtype='FILE_PATH',
                           description="ATM figure when none is in the scene (default: the bundled human16)")
    markerset: StringProperty(name="Marker Set", subtype='FILE_PATH',
                              description="Marker-set file (default: the bundled set that names most labels)")
    markerset_dir: StringProperty(name="Marker Set Dir", subtype='DIR_PATH',
                                  description="Folder a correlation file's MARKERSET is looked up in "
                                              "(default: the bundled marker sets)")
    correlation: StringProperty(name="Correlation", subtype='FILE_PATH',
                                description="Marker association file (default: match the labels)")

    def execute(self, context):
        def solve(context, progress, **inputs):
            progress.steps = self.work_steps
            return workflow.solve(context, progress=progress.step, **inputs)
        return run(self, context, solve, self.as_keywords(), _solved)

    def prepare(self, context):
        return workflow.solve_inputs(context, **self.as_keywords())

    work = staticmethod(workflow.compute)

    def finish(self, context, prepared, solution):
        return run(self, context, lambda context: workflow.store(context, prepared, solution), {}, _solved)


def _solved(s):
    joints = s.solution.joints
    return f"Solved {sum(j.solved for j in joints)} of {len(joints)} joints ({s.solution.matched})"


def _save_correlation(context, filepath, markerset="", from_motion=False):
    from ..blender.markers import scene_capture
    from ..core.formats import markerset as markerset_file
    colls = workflow.takes(context.scene)
    if not colls:
        raise CoreError("no capture in the scene to correlate")
    capture, _ = scene_capture(colls[0])
    if from_motion:
        from ..core.maths import tracks
        captures = [capture] + [scene_capture(c)[0] for c in colls[1:]]
        found, labels, columns, _ = tracks.found_columns(captures, workflow.inputs(context)[0],
                                                         part=workflow.found_part(context.scene))
        corr, _ = correlation.write_found(filepath, labels, columns, found.markerset, found.reasons())
        return corr
    path = workflow.markerset_path(markerset)
    if path is None:
        ms = markerset_file.detect(capture.labels, capture.point_kinds, source=colls[0].name,
                                   descriptions=capture.point_descriptions).markerset
        corr = correlation.template(capture.labels, ms, f"{ms.name}.txt", capture.point_kinds,
                                    capture.point_descriptions)
    else:
        corr = correlation.template(capture.labels, markerset_file.read(path), path.name, capture.point_kinds,
                                    capture.point_descriptions)
    correlation.write(filepath, corr)
    return corr


def _load_correlation(context, filepath, markerset_dir=""):
    corr = correlation.read(filepath)
    settings = context.scene.rotation_points
    folder = workflow.markerset_folder(markerset_dir)
    path = correlation.markerset_path(corr, folder)
    if not path.is_file():
        raise CoreError(f"{filepath}: MARKERSET {corr.markerset!r} not found in {folder}")
    settings.correlation_path = str(filepath)
    return corr


class ROTATION_POINTS_OT_save_correlation(requires.Requires, bpy.types.Operator, ExportHelper):
    """Save Temp Correlation: a correlation file for the first take, labels matched to the marker set (or the
    segments found from the motion)"""

    bl_idname = "rotation_points.save_correlation"
    bl_label = "Save Temp Correlation"
    bl_options = {'REGISTER', 'UNDO'}
    requires = (requires.take,)
    filename_ext = ".txt"
    filter_glob: StringProperty(default="*.txt", options={'HIDDEN'})
    markerset: StringProperty(name="Marker Set", subtype='FILE_PATH',
                              description="Marker-set file (default: the bundled set that names most labels)")
    from_motion: BoolProperty(name="From Motion", default=False,
                              description="The segments found from the motion, with their marker set written "
                                          "beside the file as <name>.markerset.txt")

    def execute(self, context):
        return run(self, context, _save_correlation,
                   {"filepath": self.filepath, "markerset": self.markerset, "from_motion": self.from_motion},
                   lambda c: f"Wrote {self.filepath}: {sum(1 for p in c.pairs if p[1])} of {c.count} matched")


class ROTATION_POINTS_OT_load_correlation(bpy.types.Operator, ImportHelper):
    """Get Correlation: use this marker association file for the next solve"""

    bl_idname = "rotation_points.load_correlation"
    bl_label = "Get Correlation"
    bl_options = {'REGISTER', 'UNDO'}
    filename_ext = ".txt"
    filter_glob: StringProperty(default="*.txt", options={'HIDDEN'})
    markerset_dir: StringProperty(name="Marker Set Dir", subtype='DIR_PATH',
                                  description="Folder the file's MARKERSET is looked up in (default: the bundled sets)")

    def execute(self, context):
        return run(self, context, _load_correlation,
                   {"filepath": self.filepath, "markerset_dir": self.markerset_dir},
                   lambda c: f"Correlation {self.filepath}: {len(c.mapping())} markers mapped")


classes = (ROTATION_POINTS_OT_solve, ROTATION_POINTS_OT_save_correlation, ROTATION_POINTS_OT_load_correlation)
