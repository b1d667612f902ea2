"""FBX exports through Blender's own importer: every frame and joint comes back, on any armature,
and the armature exported is left exactly as it was, even when the exporter fails."""

import types

import bpy
import numpy as np
import pytest
from test_workflow import _armature_state, _assert_same_state

FRAMES = np.arange(1, 11, dtype=float)


def _chain(ext):
    """Four bones in a line up +Z (every child on its parent's axis, exact coordinates), the root
    turning; 'B' stretching 0..3 mm along itself (keys on Y only), 'C' keyed 2 mm along itself and
    sliding 0..1 mm across, 'D' offset 1 mm along itself by a location set without keys."""
    bones = [(name, (0.0, 0.0, 0.3 * i), (0.0, 0.0, 0.3 * (i + 1)), parent, None)
             for i, (name, parent) in enumerate([("A", None), ("B", "A"), ("C", "B"), ("D", "C")])]
    arm = ext.blender.armature.new_armature(bpy.context, "chain", bpy.context.scene.collection, bones)
    fcurves = ext.blender.anim.fcurves_for(arm, "chain motion")
    write = ext.blender.anim.write_keys
    for pb in arm.pose.bones:
        pb.rotation_mode = 'XYZ'
    write(fcurves, 'pose.bones["A"].rotation_euler', 0, FRAMES, np.linspace(0.0, 0.6, len(FRAMES)))
    write(fcurves, 'pose.bones["B"].rotation_euler', 2, FRAMES, np.linspace(0.0, 0.4, len(FRAMES)))
    write(fcurves, 'pose.bones["B"].location', 1, FRAMES, np.linspace(0.0, 0.003, len(FRAMES)))
    write(fcurves, 'pose.bones["C"].location', 0, FRAMES, np.linspace(0.0, 0.001, len(FRAMES)))
    write(fcurves, 'pose.bones["C"].location', 1, FRAMES, np.full(len(FRAMES), 0.002))
    arm.pose.bones["D"].location = (0.0, 0.001, 0.0)
    bpy.context.view_layer.objects.active = arm
    return arm


def _heads(arm):
    """{frame: {bone: (3,) world metres}} at FRAMES."""
    out = {}
    for f in FRAMES:
        bpy.context.scene.frame_set(int(f))
        out[f] = {pb.name: np.array((arm.matrix_world @ pb.head)[:]) for pb in arm.pose.bones}
    return out


def _skin(arm):
    """A mesh of one triangle per bone, each weighted to its bone, deformed by ``arm``."""
    verts, faces = [], []
    for k, b in enumerate(arm.data.bones):
        h = np.array(b.head_local[:])
        verts += [h + (0.05, 0, 0.1), h + (-0.05, 0, 0.1), h + (0, 0.05, 0.2)]
        faces.append((3 * k, 3 * k + 1, 3 * k + 2))
    me = bpy.data.meshes.new("skin")
    me.from_pydata([tuple(v) for v in verts], [], faces)
    ob = bpy.data.objects.new("skin", me)
    bpy.context.scene.collection.objects.link(ob)
    ob.parent = arm
    for k, b in enumerate(arm.data.bones):
        ob.vertex_groups.new(name=b.name).add([3 * k, 3 * k + 1, 3 * k + 2], 1.0, 'REPLACE')
    ob.modifiers.new("Armature", 'ARMATURE').object = arm


@pytest.mark.parametrize("skinned", [True, False])
def test_a_chain_on_its_axes_comes_back_with_its_locations(ext, tmp_path, skinned):
    """With a skinned mesh the file has a bind pose (the rest); without one Blender's importer
    takes its rest from the pose the file was exported from. Either way every frame comes back:
    B's only location keys run along A's axis, so its static pose needs a channel it has no keys on."""
    arm = _chain(ext)
    if skinned:
        _skin(arm)
    bpy.context.scene.frame_start, bpy.context.scene.frame_end = 1, 10
    want, kept = _heads(arm), _armature_state(ext, arm)
    bpy.ops.rotation_points.export_fbx(filepath=str(tmp_path / "chain.fbx"))
    _assert_same_state(kept, _armature_state(ext, arm))
    before = set(bpy.data.objects)
    bpy.ops.import_scene.fbx(filepath=str(tmp_path / "chain.fbx"), automatic_bone_orientation=False)
    back = next(o for o in bpy.data.objects if o not in before and o.type == 'ARMATURE')
    assert tuple(back.animation_data.action.frame_range) == (1.0, 10.0)
    assert len([o for o in bpy.data.objects if o not in before and o.type == 'MESH']) == int(skinned)
    got = _heads(back)
    assert max(np.linalg.norm(want[f]["D"] - want[1.0]["D"]) for f in FRAMES) > 0.5
    for f in FRAMES:
        for name in "ABCD":
            assert np.linalg.norm(got[f][name] - want[f][name]) < 1e-6, (f, name)
    assert not back.data.bones["B"].use_connect and not back.data.bones["C"].use_connect


@pytest.mark.parametrize("skinned", [True, False])
def test_a_failing_fbx_export_leaves_the_armature_and_the_old_file(ext, tmp_path, monkeypatch, skinned):
    arm = _chain(ext)
    if skinned:
        _skin(arm)
    bpy.context.view_layer.objects.active = arm
    bpy.ops.object.mode_set(mode='POSE')
    scene = bpy.context.scene
    scene.frame_set(5)
    target = tmp_path / "keep.fbx"
    target.write_text("old")
    kept = _armature_state(ext, arm), (scene.frame_start, scene.frame_end, scene.frame_current)
    seen = {}

    def boom(**kwargs):
        seen["rest B"] = tuple(arm.data.bones["B"].head_local)
        seen["frame"] = scene.frame_current
        seen["keys"] = _armature_state(ext, arm)[0]
        with open(kwargs["filepath"], "w") as fh:
            fh.write("Kaydara FBX Binary")
        raise ext.core.errors.CoreError("simulated exporter failure")

    fake = types.SimpleNamespace(ops=types.SimpleNamespace(export_scene=types.SimpleNamespace(fbx=boom)), app=bpy.app)
    monkeypatch.setattr(ext.blender.exports, "bpy", fake)
    with pytest.raises(RuntimeError) as info:
        bpy.ops.rotation_points.export_fbx(filepath=str(target))
    assert str(info.value) == "Error: simulated exporter failure\n"
    # what the exporter saw: keys a frame earlier; with a bind pose B's rest moved off A's axis,
    # else the frame before the take, with a temporary curve for B's location across A's axis
    assert seen["keys"][('pose.bones["A"].rotation_euler', 0)]["co"][0, 0] == 0.0
    assert (seen["rest B"] != tuple(arm.data.bones["B"].head_local)) == skinned
    assert seen["frame"] == (5 if skinned else -1)
    assert (('pose.bones["B"].location', 0) in seen["keys"]) == (not skinned)
    # afterwards rest, keys, locations, range, frame and mode are as they were
    _assert_same_state(kept[0], _armature_state(ext, arm))
    assert (scene.frame_start, scene.frame_end, scene.frame_current) == kept[1]
    assert arm.mode == 'POSE' and bpy.context.view_layer.objects.active == arm
    assert target.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["keep.fbx"]
    assert not [h for h in bpy.app.handlers.frame_change_post if h.__name__ == "said"]
