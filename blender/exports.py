"""Exports to other tools: BVH and FBX through Blender's exporters with lossless settings, and
C3D with the solved joint centres as virtual markers. Every file goes through the one atomic
writer (core.formats.atomic), so a failure leaves an old file intact; the user's selection is kept."""

import contextlib
from dataclasses import replace

import bpy
import numpy as np

from ..core.formats import c3d
from ..core.formats.atomic import atomic_path
from . import anim, fbx
from .oprun import QUIET


@contextlib.contextmanager
def _only_selected(context, obs):
    """Select just ``obs`` (the first active) for an exporter; the user's selection and active
    object come back afterwards, whatever happens."""
    view_layer = context.view_layer
    selected = [o for o in view_layer.objects if o.select_get()]
    active = view_layer.objects.active
    try:
        for o in view_layer.objects:
            o.select_set(False)
        for o in obs:
            o.select_set(True)
        view_layer.objects.active = obs[0]
        yield
    finally:
        for o in view_layer.objects:
            o.select_set(o in selected)
        view_layer.objects.active = active


@contextlib.contextmanager
def _frames_said(progress, start, end):
    """Progress for each frame an exporter sets while it bakes the animation (Blender's exporters
    call ``scene.frame_set`` frame by frame and run the frame-change handlers): a handler for the
    block, removed however it ends."""
    progress.steps = max(int(end) - int(start) + 1, 1)

    def said(scene, depsgraph=None):
        progress.step(f"writing frame {scene.frame_current} of {start}-{end}", quiet=True)

    bpy.app.handlers.frame_change_post.append(said)
    try:
        yield
    finally:
        bpy.app.handlers.frame_change_post.remove(said)


def export_bvh(context, arm_ob, filepath, progress=QUIET):
    """BVH of ``arm_ob`` over its action's frames: native rotation orders, every frame."""
    start, end = anim.action_range(arm_ob, context.scene)
    with _only_selected(context, [arm_ob]), atomic_path(filepath) as tmp, \
            _frames_said(progress, start, end):
        bpy.ops.export_anim.bvh(filepath=str(tmp), check_existing=False, frame_start=start, frame_end=end,
                                global_scale=1.0, rotate_mode='NATIVE', root_transform_only=False)
    return start, end


def export_fbx(context, arm_ob, filepath, progress=QUIET):
    """FBX of the armature and its skinned meshes: every frame baked, no simplification, no leaf
    bones, -Z forward / Y up as most tools expect; arranged (blender.fbx) so that Blender's importer
    brings every frame back where it was."""
    obs = [arm_ob, *[o for o in arm_ob.children if o.type == 'MESH']]
    start, end = anim.action_range(arm_ob, context.scene)
    with atomic_path(filepath) as tmp, _only_selected(context, obs), \
            fbx.prepared(context, arm_ob, fbx.skinned(obs, arm_ob)), _frames_said(progress, start, end):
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
