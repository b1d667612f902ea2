"""Bake the solve to bones: a new armature, or the imported figure."""

import bpy
from bpy.props import BoolProperty, EnumProperty, IntProperty, StringProperty

from ..blender import bake, rig, workflow
from ..blender.figure import FIGURE_TAG, figure_armature
from ..blender.oprun import Loaded, run
from ..core.errors import CoreError
from . import requires


def rig_name(context, armature):
    """The armature a rig operation works on: named, else the panel's Rig, else the active
    armature when it is not an imported figure."""
    if armature:
        return armature
    settings = context.scene.rotation_points
    if settings.rig is not None:
        return settings.rig.name
    ob = context.active_object
    if ob is not None and ob.type == 'ARMATURE' and not ob.get(FIGURE_TAG):
        return ob.name
    raise CoreError("no armature chosen: give armature=<object name>, or choose the Rig in the panel")


def _bake(context, target, calibration, take, limits, retarget, armature, bone_map, progress):
    solved = workflow.last(context)
    if not 0 <= take < len(solved.takes):
        raise CoreError(f"take {take} does not exist; the solve has {len(solved.takes)}")
    if target == 'ARMATURE':
        ob, report = rig.bake_rig(context, solved, rig_name(context, armature), bone_map, take, calibration,
                                  progress)
        return Loaded((ob, report), rig.warnings(report))
    if target == 'NEW':
        ob = bake.bake_new(context, solved, take, progress)
        return Loaded(ob, [] if bake.keyed(ob) else [f"nothing baked onto {ob.name}: no segment has data"])
    arm = figure_armature(context.scene)
    if arm is None:
        raise CoreError("no imported figure to bake onto (Add Figure first, or bake to a new armature)")
    arm, report = bake.bake_figure(context, solved, arm, take, calibration, limits, retarget, progress)
    return Loaded((arm, report), bake.figure_warnings(report))


class ROTATION_POINTS_OT_bake(requires.Requires, bpy.types.Operator):
    """Write the solved motion as bone keys"""

    bl_idname = "rotation_points.bake"
    bl_label = "Bake to Bones"
    bl_options = {'REGISTER', 'UNDO'}
    requires = (requires.solve,)

    target: EnumProperty(name="Target", default='FIGURE', items=[
        ('FIGURE', "Figure", "Turn the imported figure's bones so its segments follow the data"),
        ('NEW', "New Armature", "A new armature whose bone heads are the solved joint centres"),
        ('ARMATURE', "Your Armature", "Your own rig: each mapped bone points along its solved segment, the root "
                                      "travels scaled by the legs")])
    calibration: EnumProperty(name="Calibration", default='REFERENCE', items=[
        ('REFERENCE', "Reference Frame",
         "The subject stands in the figure's rest pose at the take's most rest-like frame"),
        ('FIGURE', "Marker Set", "The marker set's positions give the data's frames at the rest pose")])
    take: IntProperty(name="Take", default=0, min=0, description="Which solved take to bake")
    limits: EnumProperty(name="Limits", default='KEEP', items=[
        ('KEEP', "Keep", "Write the rotations as solved and switch the figure's limit constraints off"),
        ('CLAMP', "Clamp", "Hold every rotation within the figure's limits and locks (only the root moves)")])
    retarget: BoolProperty(name="Scale to Subject", default=True,
                           description="Scale the figure's segments to the subject's solved segment lengths first")
    armature: StringProperty(name="Armature", default="",
                             description="Your armature object (target Your Armature; default: the panel's Rig)")
    bone_map: StringProperty(name="Bone Map", default="", subtype='FILE_PATH',
                             description="A bone map file (default: the panel's map, else found by name and "
                                         "structure)")

    def execute(self, context):
        return run(self, context, _bake, self.as_keywords(), _summary, _details)


def _summary(result):
    if isinstance(result, tuple) and isinstance(result[1], rig.RigBakeReport):
        return rig.summary(*result)
    return bake.summary(result)


def _details(result):
    if isinstance(result, tuple) and isinstance(result[1], rig.RigBakeReport):
        return rig.details(result[1])
    return bake.details(result)


classes = (ROTATION_POINTS_OT_bake,)
