"""Shared checks for the Blender suite."""

import types
from contextlib import contextmanager

import bpy
import numpy as np
import pytest

DATA_COLLECTIONS = ("objects", "meshes", "armatures", "actions", "collections", "materials")


def snapshot(scene=None):
    """Names of every data block that matters, and the scene settings an import may change."""
    scene = scene or bpy.context.scene
    state = {name: sorted(i.name for i in getattr(bpy.data, name)) for name in DATA_COLLECTIONS}
    state["scene"] = (scene.render.fps, scene.render.fps_base, scene.frame_start, scene.frame_end,
                      scene.frame_current, sorted((m.name, m.frame) for m in scene.timeline_markers))
    return state


def world_locations(objects, frames):
    """(len(frames), len(objects), 3) world positions evaluated by Blender at scene frames."""
    scene = bpy.context.scene
    out = np.empty((len(frames), len(objects), 3))
    for i, f in enumerate(frames):
        scene.frame_set(int(f))
        for k, ob in enumerate(objects):
            out[i, k] = ob.matrix_world.translation
    return out


def fcurve(ob, ext, data_path, index=0):
    for fc in ext.blender.anim.fcurve_list(ob):
        if fc.data_path == data_path and fc.array_index == index:
            return fc
    return None


def keys(fc):
    """(K, 2) frame/value pairs of an F-curve."""
    co = np.empty(len(fc.keyframe_points) * 2, np.float32)
    fc.keyframe_points.foreach_get("co", co)
    return co.reshape(-1, 2)


class RecordingLayout:
    """Stands in for UILayout when calling a panel's draw() headless; records every call."""

    def __init__(self, calls=None):
        self.calls = [] if calls is None else calls

    def __getattr__(self, name):
        def record(*args, **kwargs):
            self.calls.append((name, args, kwargs))
            if name in ("column", "row", "box", "split", "column_flow", "grid_flow"):
                return RecordingLayout(self.calls)
            if name == "operator":
                props = types.SimpleNamespace()
                self.calls.append(("operator_properties", (args[0],), props.__dict__))
                return props
            return None
        return record

    def __setattr__(self, name, value):
        if name == "calls":
            object.__setattr__(self, name, value)
        else:
            self.calls.append(("set", (name,), {"value": value}))


@contextmanager
def raises_exactly(text):
    """The operator call inside raises a RuntimeError whose whole text is ``text``: a traceback that
    merely carries the message does not pass."""
    with pytest.raises(RuntimeError) as info:
        yield
    assert str(info.value) == text


def reports_error(message):
    """The operator inside fails with exactly this ERROR report (Blender raises 'Error: ...')."""
    return raises_exactly(f"Error: {message}\n")


def refused_by_poll(operator, reason):
    """The operator is refused by its poll with exactly this reason."""
    return raises_exactly(f"Operator bpy.ops.rotation_points.{operator}.poll() {reason}")
