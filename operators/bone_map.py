"""Bone maps of the user's armature: find them into the panel, save them to a file."""

import bpy
from bpy.props import StringProperty
from bpy_extras.io_utils import ExportHelper

from ..blender import rig, workflow
from ..blender.oprun import Loaded, run
from .bake import rig_name


def _figure(context):
    return workflow.inputs(context)[0]


def _map(context, armature):
    ob = rig.armature_object(rig_name(context, armature))
    _, found = rig.mapping(context, _figure(context), ob)
    rig.show_map(context.scene, ob, found)
    missing = [s for s, b in found.bones.items() if b is None]
    return Loaded((ob, found), [f"no bone carries {', '.join(missing)}"] if missing else [])


class ROTATION_POINTS_OT_map_bones(bpy.types.Operator):
    """Find which bone of your armature carries each figure segment (by name, then structure)"""

    bl_idname = "rotation_points.map_bones"
    bl_label = "Map Bones"
    bl_options = {'REGISTER', 'UNDO'}

    armature: StringProperty(name="Armature", default="", description="Default: the panel's Rig")

    def execute(self, context):
        context.scene.rotation_points.rig_name = ""     # find afresh: not the panel's earlier map
        return run(self, context, _map, self.as_keywords(),
                   lambda r: f"Mapped {len(r[1].mapped())} segments onto {r[0].name}")


def _save(context, filepath, armature):
    ob = rig.armature_object(rig_name(context, armature))
    return ob, rig.save_map(context, _figure(context), ob, filepath)


class ROTATION_POINTS_OT_save_bone_map(bpy.types.Operator, ExportHelper):
    """Write your armature's bone map (the panel's, else found) as a text file bake(bone_map=) reads"""

    bl_idname = "rotation_points.save_bone_map"
    bl_label = "Save Bone Map"
    bl_options = {'REGISTER', 'UNDO'}
    filename_ext = ".txt"
    filter_glob: StringProperty(default="*.txt", options={'HIDDEN'})
    armature: StringProperty(name="Armature", default="", description="Default: the panel's Rig")

    def execute(self, context):
        return run(self, context, _save, self.as_keywords(ignore=("filter_glob", "check_existing")),
                   lambda r: f"Saved the bone map of {r[0].name} ({len(r[1].mapped())} segments)")


classes = (ROTATION_POINTS_OT_map_bones, ROTATION_POINTS_OT_save_bone_map)
