"""All-or-nothing scene changes: on an exception, remove what was added, and put back the
settings, the existing objects' actions, slots, F-curve modifiers and custom properties, and
the selection; on success, remove the actions the change left unused."""

import contextlib

import bpy

# Removal order: users before the data they use.
ID_COLLECTIONS = ("objects", "meshes", "armatures", "curves", "materials", "actions",
                  "collections", "texts", "images", "node_groups")


def _pointers(name):
    return {id_.as_pointer() for id_ in getattr(bpy.data, name)}


def _rna_properties(group):
    return [p for p in group.bl_rna.properties if p.identifier != "rna_type"]


def snapshot_group(group):
    """{property: value} of a PropertyGroup through its RNA properties; collections as lists of
    such dicts, pointers to groups recursively (IDs by reference)."""
    out = {}
    for prop in _rna_properties(group):
        value = getattr(group, prop.identifier)
        if prop.type == 'COLLECTION':
            out[prop.identifier] = [snapshot_group(item) for item in value]
        elif prop.type == 'POINTER' and isinstance(value, bpy.types.PropertyGroup):
            out[prop.identifier] = snapshot_group(value)
        elif getattr(prop, "is_array", False):
            out[prop.identifier] = tuple(value)
        else:
            out[prop.identifier] = value
    return out


def restore_group(group, state):
    """Put back what :func:`snapshot_group` recorded (read-only properties are left alone)."""
    props = {p.identifier: p for p in _rna_properties(group)}
    for name, value in state.items():
        prop = props.get(name)
        if prop is None:
            continue
        if prop.type == 'COLLECTION':
            items = getattr(group, name)
            items.clear()
            for item_state in value:
                restore_group(items.add(), item_state)
        elif prop.type == 'POINTER' and isinstance(value, dict):
            restore_group(getattr(group, name), value)
        elif not prop.is_readonly and getattr(group, name) != value:
            setattr(group, name, value)


def _scene_state(scene):
    return {
        "fps": scene.render.fps, "fps_base": scene.render.fps_base,
        "frame_start": scene.frame_start, "frame_end": scene.frame_end,
        "frame_current": scene.frame_current,
        "markers": {m.as_pointer() for m in scene.timeline_markers},
        # plain custom properties by value; the registered settings group through its RNA
        # properties (assigning an IDPropertyGroup back fails on Blender 4.2-4.5)
        "props": _custom(scene),
        "settings": snapshot_group(scene.rotation_points),
    }


def _custom(id_data):
    """The extension's custom properties of an ID (plain values only)."""
    return {k: id_data[k] for k in id_data.keys()
            if k.startswith(("rp_", "rotation_points")) and not hasattr(id_data[k], "to_dict")}


def _restore_custom(id_data, saved):
    """Put back the custom properties :func:`_custom` recorded, deleting ones added since."""
    for key in [k for k in _custom(id_data) if k not in saved]:
        del id_data[key]
    for key, value in saved.items():
        id_data[key] = value


def _objects_state(context):
    """What operators change on data that existed before them: each object's assigned action and
    slot, its extension custom properties, the modifiers on its action's F-curves, and the
    selection and active object."""
    out = {}
    for ob in bpy.data.objects:
        anim = ob.animation_data
        action = anim.action if anim else None
        slot = getattr(anim, "action_slot", None) if anim else None
        curves = []
        if action is not None:
            from .anim import fcurve_list
            curves = [(fc, len(fc.modifiers)) for fc in fcurve_list(ob)]
        out[ob.as_pointer()] = {"object": ob, "action": action, "slot": slot, "custom": _custom(ob),
                                "modifiers": curves, "selected": ob.select_get()}
    active = context.view_layer.objects.active
    return {"objects": out, "active": active.as_pointer() if active else None}


def _restore_objects(context, state):
    objects = {ob.as_pointer(): ob for ob in bpy.data.objects}
    for pointer, saved in state["objects"].items():
        ob = objects.get(pointer)
        if ob is None:
            continue
        action = saved["action"]
        if action is not None and action.as_pointer() in {a.as_pointer() for a in bpy.data.actions}:
            anim = ob.animation_data or ob.animation_data_create()
            if anim.action != action:
                anim.action = action
            if saved["slot"] is not None and getattr(anim, "action_slot", None) != saved["slot"]:
                anim.action_slot = saved["slot"]
            for fc, count in saved["modifiers"]:
                while len(fc.modifiers) > count:
                    fc.modifiers.remove(fc.modifiers[-1])
        elif action is None and ob.animation_data is not None and ob.animation_data.action is not None:
            ob.animation_data.action = None
        _restore_custom(ob, saved["custom"])
        if ob.name in context.view_layer.objects and ob.select_get() != saved["selected"]:
            ob.select_set(saved["selected"])
    active = objects.get(state["active"]) if state["active"] is not None else None
    context.view_layer.objects.active = active


def _restore(scene, state):
    for marker in [m for m in scene.timeline_markers if m.as_pointer() not in state["markers"]]:
        scene.timeline_markers.remove(marker)
    scene.render.fps, scene.render.fps_base = state["fps"], state["fps_base"]
    scene.frame_start, scene.frame_end = state["frame_start"], state["frame_end"]
    scene.frame_current = state["frame_current"]
    _restore_custom(scene, state["props"])
    restore_group(scene.rotation_points, state["settings"])


@contextlib.contextmanager
def rollback(context):
    """Run the block; if it raises, the blend data and scene settings are as they were; if it
    succeeds, the actions it left without users are removed."""
    scene = context.scene
    before = {name: _pointers(name) for name in ID_COLLECTIONS}
    state = _scene_state(scene)
    objects = _objects_state(context)
    used = {a.as_pointer() for a in bpy.data.actions if a.users > 0}
    try:
        yield
    except BaseException:
        _restore_objects(context, objects)
        for name in ID_COLLECTIONS:
            coll = getattr(bpy.data, name)
            for id_ in [i for i in coll if i.as_pointer() not in before[name]]:
                coll.remove(id_)
        _restore(scene, state)
        raise
    # no litter: actions the block left without users (a re-bake's previous keys, a removed data
    # skeleton's) go; an action the user protects with a fake user counts as used and stays
    for action in [a for a in bpy.data.actions if a.as_pointer() in used and a.users == 0]:
        bpy.data.actions.remove(action)
