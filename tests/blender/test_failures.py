"""Every operator is transactional: a failing call leaves every data block as it was."""

import bpy
import pytest
from helpers import snapshot
from rig import ROOT


def _full_snapshot():
    state = snapshot()
    scene = bpy.context.scene
    state["joints"] = [j.name for j in scene.rotation_points.joints]
    state["props"] = sorted(k for k in scene.keys())
    return state


CALLS = [
    ("import_c3d", {"filepath": "/nonexistent/x.c3d"}, "cannot read"),
    ("import_figure", {"filepath": "/nonexistent/x.atm"}, "cannot read"),
    ("export_figure", {"filepath": "/tmp/rp_fail/x.atm"}, "no imported figure"),
    ("solve", {}, "no capture"),
    ("save_correlation", {"filepath": "/tmp/rp_fail/c.txt"}, "no capture"),
    ("load_correlation", {"filepath": "/nonexistent/c.txt"}, "cannot read"),
    ("bake", {"target": 'NEW'}, "no capture"),
    ("fit_taylor", {"joint": "LeftKnee"}, "no capture"),
    ("save_motion", {"filepath": "/tmp/rp_fail/m.txt"}, "no imported figure"),
    ("load_motion", {"filepath": "/nonexistent/m.txt"}, "no imported figure"),
    ("save_data", {"filepath": "/tmp/rp_fail/a.csv"}, "no capture"),
    ("export_bvh", {"filepath": "/tmp/rp_fail/a.bvh"}, "no armature"),
    ("export_fbx", {"filepath": "/tmp/rp_fail/a.fbx"}, "no armature"),
    ("export_c3d", {"filepath": "/tmp/rp_fail/a.c3d"}, "no capture"),
]


@pytest.mark.parametrize("name,kwargs,match", CALLS, ids=[c[0] for c in CALLS])
def test_failing_calls_change_nothing(ext, name, kwargs, match):
    before = _full_snapshot()
    with pytest.raises(RuntimeError, match=match):
        getattr(bpy.ops.rotation_points, name)(**kwargs)
    assert _full_snapshot() == before


def test_every_operator_has_a_failing_call_above():
    assert sorted(c[0] for c in CALLS) == sorted(dir(bpy.ops.rotation_points))


def test_failing_export_keeps_the_old_file(ext, tmp_path, monkeypatch):
    import types
    target = tmp_path / "keep.bvh"
    target.write_text("old")
    bpy.ops.rotation_points.import_figure(filepath=str(ROOT / "assets" / "human16.atm"))
    bpy.context.view_layer.objects.active = bpy.data.objects["human16"]

    def boom(**kwargs):
        with open(kwargs["filepath"], "w") as fh:      # a half-written file, then a failure
            fh.write("HIERARCHY")
        raise ext.core.errors.CoreError("simulated exporter failure")

    fake = types.SimpleNamespace(ops=types.SimpleNamespace(export_anim=types.SimpleNamespace(bvh=boom)))
    monkeypatch.setattr(ext.blender.exports, "bpy", fake)
    with pytest.raises(RuntimeError, match="simulated exporter failure"):
        bpy.ops.rotation_points.export_bvh(filepath=str(target))
    assert target.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["keep.bvh"]
