"""All-or-nothing scene changes: on an exception, remove what was added and restore settings."""

import contextlib

import bpy

# Removal order: users before the data they use.
ID_COLLECTIONS = ("objects", "meshes", "armatures", "curves", "materials", "actions",
                  "collections", "texts", "images", "node_groups")


def _pointers(name):
    return {id_.as_pointer() for id_ in getattr(bpy.data, name)}


def _scene_state(scene):
    return {
        "fps": scene.render.fps, "fps_base": scene.render.fps_base,
        "frame_start": scene.frame_start, "frame_end": scene.frame_end,
        "frame_current": scene.frame_current,
        "markers": {m.as_pointer() for m in scene.timeline_markers},
        "props": {k: scene[k] for k in scene.keys() if k.startswith("rotation_points")},
    }


def _restore(scene, state):
    for marker in [m for m in scene.timeline_markers if m.as_pointer() not in state["markers"]]:
        scene.timeline_markers.remove(marker)
    scene.render.fps, scene.render.fps_base = state["fps"], state["fps_base"]
    scene.frame_start, scene.frame_end = state["frame_start"], state["frame_end"]
    scene.frame_current = state["frame_current"]
    for key in [k for k in scene.keys() if k.startswith("rotation_points")]:
        if key not in state["props"]:
            del scene[key]
    for key, value in state["props"].items():
        scene[key] = value


@contextlib.contextmanager
def rollback(context):
    """Run the block; if it raises, the blend data and scene settings are as they were."""
    scene = context.scene
    before = {name: _pointers(name) for name in ID_COLLECTIONS}
    state = _scene_state(scene)
    try:
        yield
    except BaseException:
        for name in ID_COLLECTIONS:
            coll = getattr(bpy.data, name)
            for id_ in [i for i in coll if i.as_pointer() not in before[name]]:
                coll.remove(id_)
        _restore(scene, state)
        raise
