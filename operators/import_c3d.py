"""File > Import > C3D, and dropping .c3d files on the 3D viewport."""

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    IntProperty,
    StringProperty,
)
from bpy_extras.io_utils import ImportHelper, axis_conversion, orientation_helper

from ..blender import defaults, markers
from ..blender.oprun import ViewportDrop, run


@orientation_helper(axis_forward='Y', axis_up='Z')
class ROTATION_POINTS_OT_import_c3d(bpy.types.Operator, ImportHelper):
    """Import C3D motion capture: one animated empty per marker"""

    bl_idname = "rotation_points.import_c3d"
    bl_label = "Import C3D"
    bl_options = {'REGISTER', 'UNDO', 'PRESET'}

    filename_ext = ".c3d"
    filter_glob: StringProperty(default="*.c3d", options={'HIDDEN'})
    files: CollectionProperty(type=bpy.types.OperatorFileListElement,
                              options={'HIDDEN', 'SKIP_SAVE'})
    directory: StringProperty(subtype='DIR_PATH', options={'HIDDEN', 'SKIP_SAVE'})

    units: EnumProperty(
        name="Units", default='AUTO',
        description="Length unit of the coordinates, for files that state it wrongly (ft->m)",
        items=[('AUTO', "From File", "POINT:UNITS, guessed from the data when missing"),
               ('MM', "Millimetres", ""), ('CM', "Centimetres", ""), ('M', "Metres", ""),
               ('IN', "Inches", ""), ('FT', "Feet", "")])
    rate: FloatProperty(name="Frame Rate", default=0.0, min=0.0, soft_max=1000.0,
                        description="Override the capture's frame rate in Hz (0 = from file)")
    rate_scale: FloatProperty(name="Rate Multiplier", default=1.0, min=0.001, soft_max=8.0,
                              description="Multiply the frame rate (2 for the x2 fix)")
    global_scale: FloatProperty(name="Scale", default=1.0, min=1e-6, soft_max=1000.0,
                                description="Scale positions after unit conversion")
    use_screen_axes: BoolProperty(
        name="Axes From File", default=True,
        description="Orient the lab with POINT:X_SCREEN/Y_SCREEN; off: use Forward/Up below")
    residual_limit: FloatProperty(
        name="Max Residual", default=0.0, min=0.0, subtype='DISTANCE', unit='LENGTH',
        description="Treat samples with a larger residual as gaps (0 = keep all)")
    use_scene_rate: BoolProperty(name="Set Scene Frame Rate", default=True,
                                 description="Set the scene's frame rate and range from the "
                                             "capture; off: place keys at the capture's times")
    start_frame: IntProperty(name="Start Frame", default=1,
                             description="Scene frame of the capture's first frame")
    hide_invalid: BoolProperty(name="Hide Invalid Markers", default=False,
                               description="Hide a marker while its samples are missing (as Gaps: Hide)")
    gaps: EnumProperty(name="Gaps", default='HIDE', items=[
        ('HIDE', "Hide", "A marker is hidden, in the viewport and in renders, while its samples are missing"),
        ('HOLD', "Hold", "A marker stays where it was last seen until it is seen again"),
        ('BRIDGE', "Bridge", "A marker moves straight from its last sample to its next")])
    import_analog: BoolProperty(name="Analog Channels", default=False,
                                description="Analog channels as F-curves on an 'Analog' empty")
    import_events: BoolProperty(name="Events as Markers", default=True,
                                description="C3D events as timeline markers")
    height: FloatProperty(name="Data Height", default=defaults.HEIGHT, min=0.0, subtype='DISTANCE', unit='LENGTH',
                          description="Scale the capture so its markers span this height (0 = as stored)")

    def execute(self, context):
        keywords = self.as_keywords(ignore=("filter_glob", "axis_forward", "axis_up",
                                            "use_screen_axes"))
        if not self.use_screen_axes:
            keywords["axis_matrix"] = axis_conversion(
                from_forward=self.axis_forward, from_up=self.axis_up).to_3x3()
        return run(self, context, markers.load, keywords,
                   lambda r: f"Imported {len(r)} take(s): " + ", ".join(c.name for c in r))


class ROTATION_POINTS_FH_c3d(ViewportDrop, bpy.types.FileHandler):
    bl_idname = "ROTATION_POINTS_FH_c3d"
    bl_label = "C3D motion capture"
    bl_import_operator = "rotation_points.import_c3d"
    bl_file_extensions = ".c3d"


def menu_import(self, context):
    self.layout.operator(ROTATION_POINTS_OT_import_c3d.bl_idname, text="C3D Motion Capture (.c3d)")


menus = (("TOPBAR_MT_file_import", menu_import),)
classes = (ROTATION_POINTS_OT_import_c3d, ROTATION_POINTS_FH_c3d)
