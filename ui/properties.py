"""Scene settings of the Rotation Points sidebar (``scene.rotation_points``)."""

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from ..blender import defaults, workflow


def _redraw_display(self, context):
    from ..blender import display
    display.apply(context.scene, context)


class RotationPointsJoint(bpy.types.PropertyGroup):
    """One solved joint, as listed in the panel."""

    segment: StringProperty(name="Segment")
    kind: StringProperty(name="Kind")
    solved: BoolProperty(name="Solved")
    center: FloatVectorProperty(name="Centre", size=3, subtype='TRANSLATION', unit='LENGTH',
                                description="Centre in the parent segment's frame")
    axis: FloatVectorProperty(name="Axis", size=3, description="Hinge (least-variance) axis, parent frame")
    rms: FloatProperty(name="RMS", subtype='DISTANCE', unit='LENGTH')
    std_error: FloatProperty(name="Std Error", subtype='DISTANCE', unit='LENGTH')
    samples: IntProperty(name="Samples")
    data_share: FloatProperty(name="Data Share", subtype='FACTOR', min=0.0, max=1.0,
                              description="How much of the centre the motion determined (the rest is anatomy)")
    method: StringProperty(name="Method", description="sphere (one-sided), score (symmetric), figure")
    prior_source: StringProperty(name="Prior", description="The anatomical rule the rest of the centre came from")
    implausible: BoolProperty(name="Implausible", description="Anatomically implausible: see the warnings")
    warnings: StringProperty(name="Warnings")


class RotationPointsBone(bpy.types.PropertyGroup):
    """One figure segment and the rig bone that carries it, as listed in the panel."""

    segment: StringProperty(name="Segment")
    bone: StringProperty(name="Bone", description="The rig's bone that carries the segment (empty: none)",
                         update=lambda self, context: setattr(self, "found", "hand") if self.found != "hand" else None)
    found: StringProperty(name="Found", description="How the bone was found: name, structure, file or by hand")


def _armature_not_figure(self, ob):
    from ..blender.figure import FIGURE_TAG
    return ob.type == 'ARMATURE' and not ob.get(FIGURE_TAG)


class RotationPointsSettings(bpy.types.PropertyGroup):
    show_takes: BoolProperty(name="Show Takes", default=True,
                             description="List the imported captures in the sidebar")
    markerset_dir: StringProperty(name="Marker Set Dir", subtype='DIR_PATH',
                                  description="Folder of marker-set files (default: the bundled ones)")
    markerset_file: StringProperty(name="Marker Set", default="",
                                   description="Marker-set file in that folder (default: the bundled set "
                                               "that names most of the capture's labels)",
                                   search=lambda self, context, edit_text: workflow.markerset_names(self, edit_text))
    figure_path: StringProperty(name="Figure", subtype='FILE_PATH',
                                description="ATM figure when none is in the scene (default: human16)")
    motion_path: StringProperty(name="Motion Data", subtype='FILE_PATH', description="C3D capture to import")
    correlation_path: StringProperty(name="Correlation", subtype='FILE_PATH',
                                     description="Marker association file (default: match labels)")
    replace_figure: BoolProperty(name="Replace", default=defaults.REPLACE_FIGURE,
                                 description="Adding a figure replaces the scene's figure")
    feet_to_metres: BoolProperty(name="ft->m", default=False, description="The capture is in feet")
    double_rate: BoolProperty(name="x2", default=False, description="Double the capture's frame rate")
    data_height: FloatProperty(name="Data Height", default=defaults.HEIGHT, min=0.0, subtype='DISTANCE', unit='LENGTH',
                               description="Scale the capture to this height (0 = as stored)")
    figure_height: FloatProperty(name="Figure Height", default=defaults.HEIGHT, min=0.0, subtype='DISTANCE',
                                 unit='LENGTH', description="Scale the figure to this height (0 = as stored)")
    show_data_paths: BoolProperty(name="Show Data Paths", default=False, update=_redraw_display,
                                  description="Motion paths of the markers, lighter for correlated ones")
    show_figures: BoolProperty(name="Show Figures", default=True, update=_redraw_display)
    draw_floor: BoolProperty(name="Draw Floor", default=False, update=_redraw_display)
    show_joint_spheres: BoolProperty(name="Joint Spheres", default=True, update=_redraw_display)
    show_joint_axes: BoolProperty(name="Joint Axes", default=True, update=_redraw_display)
    joints: CollectionProperty(type=RotationPointsJoint)
    rig: PointerProperty(type=bpy.types.Object, name="Rig", poll=_armature_not_figure,
                         description="Your own armature to bake the motion onto")
    rig_name: StringProperty(name="Mapped Rig", description="The armature the bone map below is for")
    bone_map: CollectionProperty(type=RotationPointsBone)
    joint_index: IntProperty(name="Joint", default=0)
    taylor_start: IntProperty(name="Start", default=defaults.TAYLOR_START,
                              description="First scene frame of the window")
    taylor_end: IntProperty(name="End", default=defaults.TAYLOR_END, description="Last scene frame of the window")
    taylor_dof: IntProperty(name="Freedom", default=0, min=0, description="The joint's freedom to expand")
    taylor_freedoms: EnumProperty(name="Freedoms", default='ONE', items=[
        ('ONE', "One", "The joint's chosen freedom"), ('JOINT', "Joint", "Every freedom of the joint"),
        ('ALL', "All Joints", "Every freedom of every solved joint")])
    taylor_order: IntProperty(name="Order", default=defaults.TAYLOR_ORDER, min=0, max=defaults.TAYLOR_MAX_ORDER)
    taylor_window: FloatProperty(name="Window", default=defaults.TAYLOR_WINDOW, min=0.01, unit='TIME_ABSOLUTE',
                                 description="Seconds per window for the whole take")
    taylor_tolerance: FloatProperty(name="Tolerance", default=defaults.TAYLOR_TOLERANCE, min=0.0,
                                    description="Whole take: degrees a window may miss the bake by before it is "
                                                "halved (0: fixed windows)")


def register():
    bpy.types.Scene.rotation_points = PointerProperty(type=RotationPointsSettings)


def unregister():
    del bpy.types.Scene.rotation_points


classes = (RotationPointsJoint, RotationPointsBone, RotationPointsSettings)
