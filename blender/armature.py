"""Armatures from bone lists: the one place that enters and leaves edit mode."""

import bpy


def new_armature(context, name, collection, bones):
    """A new armature object in ``collection``.

    bones: [(name, head (3,), tail (3,), parent name or None, z_axis (3,) or None)], parents
    before or after their children; z_axis sets the roll (the bone's local Z points that way).
    """
    arm = bpy.data.armatures.new(name)
    ob = bpy.data.objects.new(name, arm)
    collection.objects.link(ob)
    view_layer = context.view_layer
    previous = view_layer.objects.active
    view_layer.objects.active = ob
    bpy.ops.object.mode_set(mode='EDIT')
    try:
        made = {}
        for bone, head, tail, _parent, z_axis in bones:
            eb = arm.edit_bones.new(bone)
            eb.head, eb.tail = list(map(float, head)), list(map(float, tail))
            if z_axis is not None:
                eb.align_roll(list(map(float, z_axis)))
            made[bone] = eb
        for bone, _head, _tail, parent, _z in bones:
            if parent:
                made[bone].parent = made[parent]
                made[bone].use_connect = False
    finally:
        bpy.ops.object.mode_set(mode='OBJECT')
        view_layer.objects.active = previous
    return ob


def set_rest(context, arm_ob, bones):
    """Move bones of ``arm_ob``'s rest pose: {name: (head (3,), tail (3,))} in armature space.
    A bone keeps its roll (its direction does not change when only lengths do)."""
    view_layer = context.view_layer
    previous = view_layer.objects.active
    hidden = arm_ob.hide_get()
    arm_ob.hide_set(False)
    view_layer.objects.active = arm_ob
    bpy.ops.object.mode_set(mode='EDIT')
    try:
        edit = arm_ob.data.edit_bones
        for name, (head, tail) in bones.items():
            eb = edit[name]
            roll = eb.roll
            eb.head, eb.tail = list(map(float, head)), list(map(float, tail))
            eb.roll = roll
    finally:
        bpy.ops.object.mode_set(mode='OBJECT')
        view_layer.objects.active = previous
        arm_ob.hide_set(hidden)
