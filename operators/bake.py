"""Bake the solve to bones: a new armature, or the imported figure."""

import bpy
from bpy.props import EnumProperty, IntProperty

from ..blender import bake, workflow
from ..blender.figure import figure_armature
from ..blender.oprun import run
from ..core.errors import CoreError
from . import requires


def _bake(context, target, calibration, take):
    solved = workflow.last(context)
    if not 0 <= take < len(solved.takes):
        raise CoreError(f"take {take} does not exist; the solve has {len(solved.takes)}")
    if target == 'NEW':
        return bake.bake_new(context, solved, take)
    arm = figure_armature(context.scene)
    if arm is None:
        raise CoreError("no imported figure to bake onto (Add Figure first, or bake to a new armature)")
    return bake.bake_figure(context, solved, arm, take, calibration)


class ROTATION_POINTS_OT_bake(requires.Requires, bpy.types.Operator):
    """Write the solved motion as bone keys"""

    bl_idname = "rotation_points.bake"
    bl_label = "Bake to Bones"
    bl_options = {'REGISTER', 'UNDO'}
    requires = (requires.solve,)

    target: EnumProperty(name="Target", default='FIGURE', items=[
        ('FIGURE', "Figure", "Turn the imported figure's bones so its segments follow the data"),
        ('NEW', "New Armature", "A new armature whose bone heads are the solved joint centres")])
    calibration: EnumProperty(name="Calibration", default='REFERENCE', items=[
        ('REFERENCE', "Reference Frame", "The figure's rest pose is the data's pose at the reference frame"),
        ('FIGURE', "Marker Set", "The marker set's positions give the data's frames at the rest pose")])
    take: IntProperty(name="Take", default=0, min=0, description="Which solved take to bake")

    def execute(self, context):
        return run(self, context, _bake, self.as_keywords(), lambda ob: f"Baked onto {ob.name}")


classes = (ROTATION_POINTS_OT_bake,)
