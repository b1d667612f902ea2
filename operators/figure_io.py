"""File > Import / Export > Rotation Points figure (.atm; .mesh, .meshb, .ply as one segment)."""

import bpy
from bpy.props import BoolProperty, FloatProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from ..blender import defaults, figure
from ..blender.oprun import ViewportDrop, run
from . import requires


class ROTATION_POINTS_OT_import_figure(bpy.types.Operator, ImportHelper):
    """Import an articulated figure: an armature with one rigid mesh per segment"""

    bl_idname = "rotation_points.import_figure"
    bl_label = "Import Figure"
    bl_options = {'REGISTER', 'UNDO', 'PRESET'}

    filename_ext = ".atm"
    filter_glob: StringProperty(default="*.atm;*.mesh;*.meshb;*.ply", options={'HIDDEN'})
    replace: BoolProperty(name="Replace Figure", default=defaults.REPLACE_FIGURE,
                          description="Remove the scene's imported figures first")
    height: FloatProperty(name="Height", default=defaults.HEIGHT, min=0.0, subtype='DISTANCE', unit='LENGTH',
                          description="Scale the figure to this height (0 = as stored)")
    collection: StringProperty(name="Collection", default="",
                               description="Collection to put the figure in (default: a new one)")

    def execute(self, context):
        keywords = self.as_keywords(ignore=("filter_glob",))
        return run(self, context, figure.load, keywords,
                   lambda r: f"Imported figure {r.name} ({len(r.pose.bones)} segments)")


class ROTATION_POINTS_OT_export_figure(requires.Requires, bpy.types.Operator, ExportHelper):
    """Write the scene's figure as ATM with its MESH files beside it"""

    bl_idname = "rotation_points.export_figure"
    bl_label = "Export Figure"
    bl_options = {'REGISTER', 'UNDO'}
    requires = (requires.figure,)

    filename_ext = ".atm"
    filter_glob: StringProperty(default="*.atm", options={'HIDDEN'})

    def execute(self, context):
        keywords = self.as_keywords(ignore=("filter_glob", "check_existing"))
        return run(self, context, figure.export, keywords,
                   lambda fig: f"Wrote {self.filepath} ({len(fig.segments)} segments)")


class ROTATION_POINTS_FH_figure(ViewportDrop, bpy.types.FileHandler):
    bl_idname = "ROTATION_POINTS_FH_figure"
    bl_label = "Rotation Points figure"
    bl_import_operator = "rotation_points.import_figure"
    bl_file_extensions = ".atm"


def menu_import(self, context):
    self.layout.operator(ROTATION_POINTS_OT_import_figure.bl_idname, text="Rotation Points Figure (.atm)")


def menu_export(self, context):
    self.layout.operator(ROTATION_POINTS_OT_export_figure.bl_idname, text="Rotation Points Figure (.atm)")


menus = (("TOPBAR_MT_file_import", menu_import), ("TOPBAR_MT_file_export", menu_export))
classes = (ROTATION_POINTS_OT_import_figure, ROTATION_POINTS_OT_export_figure, ROTATION_POINTS_FH_figure)
