"""Exports to other tools: BVH and FBX through Blender's exporters with lossless settings, and
C3D with the solved joint centres as virtual markers. Every file is written under a temporary
name and renamed into place, so a failure leaves an old file intact."""

import contextlib
import os
from dataclasses import replace
from pathlib import Path

import bpy
import numpy as np

from ..core import c3d
from ..core.errors import CoreError


@contextlib.contextmanager
def _temporary(filepath):
    path = Path(filepath).resolve()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp-{os.getpid()}{path.suffix}")
    try:
        yield tmp
        if not tmp.is_file():
            raise CoreError(f"{path}: the exporter wrote nothing")
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def _only_selected(context, obs):
    view_layer = context.view_layer
    for o in view_layer.objects:
        o.select_set(False)
    for o in obs:
        o.select_set(True)
    view_layer.objects.active = obs[0]


def _action_range(arm_ob, scene):
    anim = arm_ob.animation_data
    if anim and anim.action:
        start, end = anim.action.frame_range
        return int(np.floor(start)), int(np.ceil(end))
    return scene.frame_start, scene.frame_end


def export_bvh(context, arm_ob, filepath):
    """BVH of ``arm_ob`` over its action's frames: native rotation orders, every frame."""
    start, end = _action_range(arm_ob, context.scene)
    _only_selected(context, [arm_ob])
    with _temporary(filepath) as tmp:
        bpy.ops.export_anim.bvh(filepath=str(tmp), check_existing=False, frame_start=start, frame_end=end,
                                global_scale=1.0, rotate_mode='NATIVE', root_transform_only=False)
    return start, end


def export_fbx(context, arm_ob, filepath):
    """FBX of the armature and its skinned meshes: every frame baked, no simplification, no leaf
    bones, -Z forward / Y up as most tools expect."""
    obs = [arm_ob, *[o for o in arm_ob.children if o.type == 'MESH']]
    _only_selected(context, obs)
    with _temporary(filepath) as tmp:
        bpy.ops.export_scene.fbx(
            filepath=str(tmp), check_existing=False, use_selection=True,
            object_types={'ARMATURE', 'MESH'}, bake_anim=True, bake_anim_use_all_bones=True,
            bake_anim_use_nla_strips=False, bake_anim_use_all_actions=False,
            bake_anim_force_startend_keying=True, bake_anim_step=1.0, bake_anim_simplify_factor=0.0,
            add_leaf_bones=False, axis_forward='-Z', axis_up='Y', primary_bone_axis='Y',
            secondary_bone_axis='X', use_armature_deform_only=False, apply_unit_scale=True)


def export_c3d(filepath, solved, take_index=0):
    """The take's markers plus each solved joint centre as a virtual marker 'RP:<joint>', in the
    scene's axes (+Z up), millimetres."""
    cap = solved.captures[take_index]
    centres = solved.solution.takes[take_index].centres
    names = [f"RP:{j.name}" for j in solved.solution.joints]
    out = replace(cap, labels=cap.labels + tuple(names),
                  positions=np.concatenate([cap.positions, centres], axis=1),
                  residuals=np.concatenate([cap.residuals, np.where(np.isfinite(centres).all(2), 0.0, np.nan)], 1),
                  camera_masks=np.concatenate([cap.camera_masks, np.zeros(centres.shape[:2], np.uint8)], 1),
                  parameters={"POINT": {"X_SCREEN": "+X", "Y_SCREEN": "+Z"}})
    c3d.write(filepath, out, units="mm")
    return names
