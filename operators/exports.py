"""Export the baked figure to BVH and FBX, and the capture with joint centres to C3D."""

import bpy
from bpy.props import StringProperty
from bpy_extras.io_utils import ExportHelper

from ..blender import exports, workflow
from ..blender.figure import target_armature
from ..blender.oprun import QUIET, Loaded, run
from ..core.errors import CoreError
from . import requires


def _unanimated(arm):
    """A warning list for an armature with nothing baked on it (the file holds its rest pose)."""
    anim = arm.animation_data
    if anim is None or anim.action is None:
        return [f"{arm.name} has no animation (bake first): the file holds its rest pose only"]
    return []


def _export(writer):
    """A loader calling ``writer(context, armature, filepath, progress)``, warning when nothing is
    baked."""
    def load(context, filepath, progress=QUIET):
        arm = _armature(context)
        progress.stage(f"writing {filepath}")
        return Loaded(writer(context, arm, filepath, progress), _unanimated(arm))
    return load


def _armature(context):
    arm = target_armature(context)
    if arm is None:
        raise CoreError("no armature to export: bake first")
    return arm


class _Export(requires.Requires, ExportHelper):
    bl_options = {'REGISTER', 'UNDO'}
    requires = (requires.armature,)


class ROTATION_POINTS_OT_export_bvh(bpy.types.Operator, _Export):
    """Export the figure's (or active) armature as BVH, every frame"""

    bl_idname = "rotation_points.export_bvh"
    bl_label = "Export BVH"
    filename_ext = ".bvh"
    filter_glob: StringProperty(default="*.bvh", options={'HIDDEN'})

    def execute(self, context):
        return run(self, context, _export(exports.export_bvh), {"filepath": self.filepath},
                   lambda r: f"Wrote {self.filepath} (frames {r[0]}-{r[1]})")


class ROTATION_POINTS_OT_export_fbx(bpy.types.Operator, _Export):
    """Export the figure with its meshes as FBX, every frame baked"""

    bl_idname = "rotation_points.export_fbx"
    bl_label = "Export FBX"
    filename_ext = ".fbx"
    filter_glob: StringProperty(default="*.fbx", options={'HIDDEN'})

    def execute(self, context):
        return run(self, context, _export(exports.export_fbx), {"filepath": self.filepath},
                   lambda r: f"Wrote {self.filepath}")


class ROTATION_POINTS_OT_export_c3d(bpy.types.Operator, _Export):
    """Export the first take with the solved joint centres as virtual markers"""

    bl_idname = "rotation_points.export_c3d"
    bl_label = "Export C3D"
    requires = (requires.solve,)
    filename_ext = ".c3d"
    filter_glob: StringProperty(default="*.c3d", options={'HIDDEN'})

    def execute(self, context):
        return run(self, context, lambda c, filepath: exports.export_c3d(filepath, workflow.last(c)),
                   {"filepath": self.filepath}, lambda names: f"Wrote {self.filepath} with {len(names)} centres")


def menu_export(self, context):
    self.layout.operator(ROTATION_POINTS_OT_export_c3d.bl_idname, text="C3D with Joint Centres (.c3d)")


menus = (("TOPBAR_MT_file_export", menu_export),)
classes = (ROTATION_POINTS_OT_export_bvh, ROTATION_POINTS_OT_export_fbx, ROTATION_POINTS_OT_export_c3d)
