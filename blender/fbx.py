"""What Blender's FBX importer needs from an export to bring a take back exactly, arranged for the
duration of the export (``prepared``) and undone bit for bit afterwards.

- The first frame at FBX time 0: the importer puts time 0 on frame 1.
- No child with location keys on its parent's axis in the importer's rest. The importer gives a
  bone its tail on its children's mean offset along +Y and connects a child whose head meets that
  tail to 1e-6 relative; a connected bone drops its location keys. Its rest is the file's bind
  pose when a skinned mesh is exported (the armature's rest), else the bones' static transforms
  (the pose on the frame the export is made from). So:
  - with a bind pose, each such child's rest head moves FBX_OFF_AXIS across its parent's X axis
    and its location keys take the opposite offset: no pose matrix changes;
  - without one, the export is made from a frame before the take where each such child stands
    FBX_STATIC_OFF_AXIS off its parent's axis: no frame of the take changes.
"""

import contextlib

import bpy
import numpy as np

from ..core.tolerances import FBX_OFF_AXIS, FBX_STATIC_OFF_AXIS
from . import anim
from .armature import rest_moved


def skinned(meshes, arm_ob):
    """Whether any of ``meshes`` is deformed by ``arm_ob`` through vertex groups: then the FBX
    exporter writes a bind pose (the rest)."""
    return any(m.type == 'ARMATURE' and m.object == arm_ob and m.use_vertex_groups
               for ob in meshes if ob.type == 'MESH' for m in ob.modifiers)


def _move_keys(fc, axis, by):
    """Add ``by`` to every key and handle of ``fc``: axis 0 frames, 1 values. Handles are moved,
    not recalculated; the action is tagged so the depsgraph evaluates the new keys."""
    for name in ("co", "handle_left", "handle_right"):
        a = np.empty(2 * len(fc.keyframe_points), np.float32)
        fc.keyframe_points.foreach_get(name, a)
        a[axis::2] += by
        fc.keyframe_points.foreach_set(name, a)
    fc.id_data.update_tag()


@contextlib.contextmanager
def _keys_kept(curves):
    """For the duration the keys of ``curves`` may change and keys may be added; afterwards every
    curve holds exactly its keys as they were."""
    kept = [(fc, anim.key_data(fc)) for fc in curves]
    try:
        yield
    finally:
        for fc, data in kept:
            while len(fc.keyframe_points) > len(data["co"]):
                fc.keyframe_points.remove(fc.keyframe_points[0], fast=True)
            for name, _width, dtype in anim.KEY_FIELDS:
                fc.keyframe_points.foreach_set(name, np.ascontiguousarray(data[name], dtype).ravel())
            fc.id_data.update_tag()


def _location_curves(arm_ob):
    """{bone name: {channel index: F-curve}} of the armature's location keys."""
    out = {}
    for fc in anim.fcurve_list(arm_ob):
        if fc.data_path.startswith('pose.bones["') and fc.data_path.endswith('"].location'):
            bone = arm_ob.path_resolve(fc.data_path.rsplit(".", 1)[0])
            out.setdefault(bone.name, {})[fc.array_index] = fc
    return out


def _extent(arm_ob):
    """The armature's largest rest coordinate (m), at least 1."""
    return max([1.0, *(abs(c) for b in arm_ob.data.bones for v in (b.head_local, b.tail_local) for c in v)])


def _across(arm_ob, located):
    """Rest moves for the bones of ``located`` (names) and their descendants.

    Returns (moves, across): moves {bone name: (3,) metres, armature space}, each bone's move being
    its parent's plus, for a located unconnected child, FBX_OFF_AXIS of the armature's extent
    along the parent's rest X axis; across {located bone: (3,)} that extra part."""
    step = FBX_OFF_AXIS * _extent(arm_ob)
    moves, across = {}, {}

    def move(bone):
        if bone.name not in moves:
            if bone.parent is None:
                moves[bone.name] = np.zeros(3)
            else:
                extra = np.zeros(3)
                if bone.name in located and not bone.use_connect:
                    extra = across[bone.name] = step * np.array(bone.parent.matrix_local.col[0][:3])
                moves[bone.name] = move(bone.parent) + extra
        return moves[bone.name]
    for b in arm_ob.data.bones:
        move(b)
    return {name: m for name, m in moves.items() if m.any()}, across


@contextlib.contextmanager
def _bind_pose_off_axes(context, arm_ob, curves):
    """Every child whose location is keyed or set: its rest head FBX_OFF_AXIS across its parent's
    axis, its location channels offset by the opposite in its own rest frame."""
    located = {pb.name for pb in arm_ob.pose.bones
               if pb.parent is not None and (pb.name in curves or any(pb.location))}
    moves, across = _across(arm_ob, located)
    if not across:
        yield
        return
    with rest_moved(context, arm_ob, moves):
        pose = arm_ob.pose.bones  # edit mode rebuilt the pose
        for name, extra in across.items():
            offset = -np.array(arm_ob.data.bones[name].matrix_local.to_3x3()).T @ extra
            for i in range(3):
                fc = curves.get(name, {}).get(i)
                if fc is None:
                    pose[name].location[i] += float(offset[i])
                else:
                    _move_keys(fc, 1, offset[i])
        yield


def _static_pose_off_axes(scene, arm_ob, curves, made):
    """Key every unconnected child with location keys, on the frame before the scene's range,
    FBX_STATIC_OFF_AXIS of the extent off its parent's axis along whichever of its location
    channels leaves that axis most (on a temporary F-curve holding its location where that channel
    has none, appended to ``made`` as it is made), and go to that frame."""
    first = scene.frame_start
    step = FBX_STATIC_OFF_AXIS * _extent(arm_ob)
    for name, channels in curves.items():
        bone = arm_ob.data.bones[name]
        if bone.parent is None or bone.use_connect or not any(len(fc.keyframe_points) for fc in channels.values()):
            continue
        # column i: channel i's direction in the parent's rest frame; row 1: along its axis
        turn = np.array(bone.parent.matrix_local.to_3x3()).T @ np.array(bone.matrix_local.to_3x3())
        i = int(np.argmin(np.abs(turn[1])))
        fc = channels.get(i)
        if fc is None or not len(fc.keyframe_points):
            held = arm_ob.pose.bones[name].location[i]
            fc = anim.ensure_fcurve(arm_ob, f'pose.bones["{bpy.utils.escape_identifier(name)}"].location', i, "")
            made.append(fc)
            fc.keyframe_points.insert(first, held, options={'FAST'})
        held = fc.evaluate(first)
        if fc.keyframe_points[0].co[0] > first:
            fc.keyframe_points.insert(first, held, options={'FAST'}).interpolation = 'LINEAR'
        fc.keyframe_points.insert(first - 1, held + step, options={'FAST'}).interpolation = 'CONSTANT'
    scene.frame_set(first - 1)


@contextlib.contextmanager
def prepared(context, arm_ob, bound):
    """For the duration of an FBX export of ``arm_ob`` (``bound``: a skinned mesh goes with it):
    its keys one frame earlier and the scene's range on its action's frames less one, so FBX time
    0 holds the first frame (Blender's exporter writes frame numbers as times; shifting float32
    frames by one is exact), and no located child on its parent's axis in the importer's rest.
    Afterwards keys, rest, locations, the scene's range and frame are as they were."""
    scene = context.scene
    curves = anim.fcurve_list(arm_ob)
    kept = scene.frame_start, scene.frame_end, scene.frame_current
    held = {pb.name: tuple(pb.location) for pb in arm_ob.pose.bones}
    made = []
    start, end = anim.action_range(arm_ob, scene)
    try:
        with _keys_kept(curves):
            for fc in curves:
                _move_keys(fc, 0, -1.0)
            scene.frame_start, scene.frame_end = start - 1, end - 1
            located = _location_curves(arm_ob)
            if bound:
                with _bind_pose_off_axes(context, arm_ob, located):
                    yield
            else:
                _static_pose_off_axes(scene, arm_ob, located, made)
                yield
    finally:
        for fc in made:
            anim.remove_fcurve(arm_ob, fc)
        for name, location in held.items():  # moved by the offsets, or left by a removed curve
            arm_ob.pose.bones[name].location = location
        scene.frame_start, scene.frame_end = kept[0], kept[1]
        scene.frame_set(kept[2])
