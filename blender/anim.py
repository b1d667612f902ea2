"""One way to write F-curves on Blender 4.2 (legacy actions), 4.4+ (slotted) and 5.0+.

Keys are written in bulk: ``keyframe_points.add`` + ``foreach_set``; never per-frame inserts.
"""

import bpy
import numpy as np

INTERPOLATION = {"CONSTANT": 0, "LINEAR": 1, "BEZIER": 2}


def scene_fps(scene):
    """Frames per second of ``scene`` (fps / fps_base)."""
    return scene.render.fps / scene.render.fps_base


def fcurves_for(id_data, action_name):
    """The F-curve collection of a new action assigned to ``id_data`` (object, scene ...)."""
    anim = id_data.animation_data or id_data.animation_data_create()
    action = bpy.data.actions.new(action_name)
    anim.action = action
    if not hasattr(action, "slots"):
        return action.fcurves
    slot = anim.action_slot
    if slot is None:
        slot = action.slots.new(id_type=id_data.id_type, name=id_data.name)
        anim.action_slot = slot
    try:
        from bpy_extras import anim_utils
        ensure = anim_utils.action_ensure_channelbag_for_slot
    except (ImportError, AttributeError):
        ensure = None
    if ensure is not None:
        return ensure(action, slot).fcurves
    layer = action.layers[0] if action.layers else action.layers.new("Layer")
    strip = layer.strips[0] if layer.strips else layer.strips.new(type='KEYFRAME')
    return strip.channelbag(slot, ensure=True).fcurves


def assign(id_data, action):
    """Show ``action`` on ``id_data`` (in its slot for this ID on 4.4+, made where missing)."""
    anim = id_data.animation_data or id_data.animation_data_create()
    anim.action = action
    if hasattr(action, "slots") and anim.action_slot is None:
        slot = next((s for s in action.slots if s.target_id_type == id_data.id_type), None)
        anim.action_slot = slot or action.slots.new(id_type=id_data.id_type, name=id_data.name)


def action_fcurves(action, id_data):
    """The F-curves ``action`` holds for ``id_data`` whether or not it is assigned (4.4+: the
    channel bags of the slot for the ID, or of its first slot)."""
    if not hasattr(action, "slots"):
        return list(action.fcurves)
    anim = id_data.animation_data
    ident = anim.action_slot.identifier if anim is not None and anim.action_slot is not None else None
    slots = [s for s in action.slots if s.identifier == ident] or list(action.slots[:1])
    bags = (strip.channelbag(slot) for slot in slots for layer in action.layers for strip in layer.strips)
    return [fc for bag in bags if bag is not None for fc in bag.fcurves]


def action_of(id_data):
    anim = id_data.animation_data
    return anim.action if anim else None


def write_keys(fcurves, data_path, index, frames, values, interpolation="LINEAR"):
    """Add one F-curve with keys at ``frames`` (K,) holding ``values`` (K,); ``interpolation`` None
    leaves Blender's default for added keys (BEZIER, auto-clamped handles)."""
    fc = fcurves.new(data_path, index=index)
    count = len(frames)
    if count:
        co = np.empty((count, 2), np.float32)
        co[:, 0] = frames
        co[:, 1] = values
        fc.keyframe_points.add(count)
        fc.keyframe_points.foreach_set("co", co.ravel())
        if interpolation is not None:
            fc.keyframe_points.foreach_set(
                "interpolation", np.full(count, INTERPOLATION[interpolation], np.int32))
        fc.update()
    return fc


def _collections(id_data):
    """The F-curve collections of ``id_data``'s assigned action (and slot, on 4.4+)."""
    action = action_of(id_data)
    if action is None:
        return []
    if not hasattr(action, "slots"):
        return [action.fcurves]
    slot = id_data.animation_data.action_slot
    bags = (strip.channelbag(slot) for layer in action.layers for strip in layer.strips)
    return [bag.fcurves for bag in bags if bag is not None]


def fcurve_list(id_data):
    """All F-curves animating ``id_data`` in its assigned action/slot (for reading back)."""
    return [fc for curves in _collections(id_data) for fc in curves]


def action_range(id_data, scene):
    """(first, last) whole frames of ``id_data``'s action, else the scene's range."""
    data = id_data.animation_data
    if data and data.action:
        start, end = data.action.frame_range
        return int(np.floor(start)), int(np.ceil(end))
    return scene.frame_start, scene.frame_end


def ensure_fcurve(id_data, data_path, index, action_name):
    """The F-curve ``data_path[index]`` of ``id_data``'s action, added where missing (to a new
    action named ``action_name`` when it has none)."""
    for fc in fcurve_list(id_data):
        if fc.data_path == data_path and fc.array_index == index:
            return fc
    found = _collections(id_data)
    curves = found[0] if found else fcurves_for(id_data, action_name)
    return curves.new(data_path, index=index)


def fresh_fcurve(id_data, data_path, index, action_name):
    """An empty F-curve ``data_path[index]`` on ``id_data``'s action in place of any it had (keys
    are rewritten in bulk; there is no way to clear a curve's keys short of removing them)."""
    for curves in _collections(id_data):
        old = curves.find(data_path, index=index)
        if old is not None:
            curves.remove(old)
            return curves.new(data_path, index=index)
    return ensure_fcurve(id_data, data_path, index, action_name)


KEY_FIELDS = (("co", 2, np.float32), ("handle_left", 2, np.float32), ("handle_right", 2, np.float32),
              ("interpolation", 1, np.int32), ("handle_left_type", 1, np.int32),
              ("handle_right_type", 1, np.int32))


def key_data(fc):
    """All key data of an F-curve (or None): {field: (K, 2) or (K,)} for KEY_FIELDS."""
    n = len(fc.keyframe_points) if fc is not None else 0
    out = {}
    for name, width, dtype in KEY_FIELDS:
        a = np.empty(n * width, dtype)
        if n:
            fc.keyframe_points.foreach_get(name, a)
        out[name] = a.reshape(n, width) if width > 1 else a
    return out


def remove_fcurve(id_data, fc):
    """Remove the F-curve ``fc`` from ``id_data``'s assigned action."""
    for curves in _collections(id_data):
        if curves.find(fc.data_path, index=fc.array_index) == fc:
            curves.remove(fc)
            return


def step_keys(mask):
    """Indices where a boolean (F,) series changes, starting with 0: keys for CONSTANT curves."""
    mask = np.asarray(mask, bool)
    if mask.size == 0:
        return np.zeros(0, np.int64)
    return np.concatenate([[0], np.flatnonzero(mask[1:] != mask[:-1]) + 1])
