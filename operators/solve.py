"""Analyze: solve the scene's takes; Save Temp Correlation / Get Correlation."""

import bpy
from bpy.props import StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from ..blender import workflow
from ..blender.oprun import progress, run
from ..core import correlation
from ..core.errors import CoreError
from ..core.files import ASSETS


class ROTATION_POINTS_OT_solve(bpy.types.Operator):
    """Find every joint's rotation centre (and hinge axis) from the scene's captures"""

    bl_idname = "rotation_points.solve"
    bl_label = "Solve"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        def solve(context):
            with progress(context, 32) as step:
                solved, warnings = workflow.solve(context, progress=step)
            return solved, warnings
        return run(self, context, solve, {}, lambda s: f"Solved {sum(j.solved for j in s.solution.joints)} "
                                                       f"of {len(s.solution.joints)} joints ({s.solution.matched})")


def _save_correlation(context, filepath):
    colls = workflow.takes(context.scene)
    if not colls:
        raise CoreError("no capture in the scene to correlate")
    from ..blender.markers import scene_capture
    capture, _ = scene_capture(colls[0])
    settings = context.scene.rotation_points
    from ..core import markerset
    path = workflow.markerset_path(settings)
    if path is None:
        ms = markerset.detect(capture.labels, capture.point_kinds, source=colls[0].name).markerset
        corr = correlation.template(capture.labels, ms, f"{ms.name}.txt", capture.point_kinds)
    else:
        corr = correlation.template(capture.labels, markerset.read(path), path.name, capture.point_kinds)
    correlation.write(filepath, corr)
    return corr


def _load_correlation(context, filepath):
    corr = correlation.read(filepath)
    settings = context.scene.rotation_points
    folder = bpy.path.abspath(settings.markerset_dir) if settings.markerset_dir else str(ASSETS)
    path = correlation.markerset_path(corr, folder)
    if not path.is_file():
        raise CoreError(f"{filepath}: MARKERSET {corr.markerset!r} not found in {folder}")
    settings.correlation_path = str(filepath)
    return corr


class ROTATION_POINTS_OT_save_correlation(bpy.types.Operator, ExportHelper):
    """Save Temp Correlation: a correlation file for the first take, labels matched to the marker set"""

    bl_idname = "rotation_points.save_correlation"
    bl_label = "Save Temp Correlation"
    bl_options = {'REGISTER', 'UNDO'}
    filename_ext = ".txt"
    filter_glob: StringProperty(default="*.txt", options={'HIDDEN'})

    def execute(self, context):
        return run(self, context, _save_correlation, {"filepath": self.filepath},
                   lambda c: f"Wrote {self.filepath}: {sum(1 for p in c.pairs if p[1])} of {c.count} matched")


class ROTATION_POINTS_OT_load_correlation(bpy.types.Operator, ImportHelper):
    """Get Correlation: use this marker association file for the next solve"""

    bl_idname = "rotation_points.load_correlation"
    bl_label = "Get Correlation"
    bl_options = {'REGISTER', 'UNDO'}
    filename_ext = ".txt"
    filter_glob: StringProperty(default="*.txt", options={'HIDDEN'})

    def execute(self, context):
        return run(self, context, _load_correlation, {"filepath": self.filepath},
                   lambda c: f"Correlation {self.filepath}: {len(c.mapping())} markers mapped")


classes = (ROTATION_POINTS_OT_solve, ROTATION_POINTS_OT_save_correlation, ROTATION_POINTS_OT_load_correlation)
