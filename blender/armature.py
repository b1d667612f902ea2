"""Armatures from bone lists: the one place that enters and leaves edit mode."""

import contextlib

import bpy


def new_armature(context, name, collection, bones):
    """A new armature object in ``collection``.

    bones: [(name, head (3,), tail (3,), parent name or None, z_axis (3,) or None)], parents
    before or after their children; z_axis sets the roll (the bone's local Z points that way).
    """
    arm = bpy.data.armatures.new(name)
    ob = bpy.data.objects.new(name, arm)
    collection.objects.link(ob)
    with _editing(context, ob) as edit:
        made = {}
        for bone, head, tail, _parent, z_axis in bones:
            eb = edit.new(bone)
            eb.head, eb.tail = list(map(float, head)), list(map(float, tail))
            if z_axis is not None:
                eb.align_roll(list(map(float, z_axis)))
            made[bone] = eb
        for bone, _head, _tail, parent, _z in bones:
            if parent:
                made[bone].parent = made[parent]
                made[bone].use_connect = False
    return ob


@contextlib.contextmanager
def _editing(context, arm_ob):
    """Edit mode on ``arm_ob`` for the duration (shown, active); afterwards its visibility, the
    active object and the armature's object or pose mode come back."""
    view_layer = context.view_layer
    previous = view_layer.objects.active
    mode = arm_ob.mode if arm_ob.mode in {'OBJECT', 'POSE'} else 'OBJECT'
    hidden = arm_ob.hide_get()
    arm_ob.hide_set(False)
    view_layer.objects.active = arm_ob
    bpy.ops.object.mode_set(mode='EDIT')
    try:
        yield arm_ob.data.edit_bones
    finally:
        bpy.ops.object.mode_set(mode=mode)
        view_layer.objects.active = previous
        arm_ob.hide_set(hidden)


def set_rest(context, arm_ob, bones):
    """Move bones of ``arm_ob``'s rest pose: {name: (head (3,), tail (3,))} in armature space.
    A bone keeps its roll (its direction does not change when only lengths do)."""
    with _editing(context, arm_ob) as edit:
        for name, (head, tail) in bones.items():
            eb = edit[name]
            roll = eb.roll
            eb.head, eb.tail = list(map(float, head)), list(map(float, tail))
            eb.roll = roll


@contextlib.contextmanager
def rest_moved(context, arm_ob, offsets):
    """For the duration: bones of ``arm_ob``'s rest pose translated by ``offsets`` {name: (3,)
    metres, armature space}. Afterwards each comes back exactly (head, tail and roll as read)."""
    kept = {}
    with _editing(context, arm_ob) as edit:
        for name, offset in offsets.items():
            eb = edit[name]
            kept[name] = tuple(eb.head), tuple(eb.tail), eb.roll
            eb.head, eb.tail = [h + float(o) for h, o in zip(eb.head, offset)], \
                [t + float(o) for t, o in zip(eb.tail, offset)]
            eb.roll = kept[name][2]
    try:
        yield
    finally:
        with _editing(context, arm_ob) as edit:
            for name, (head, tail, roll) in kept.items():
                edit[name].head, edit[name].tail, edit[name].roll = head, tail, roll
