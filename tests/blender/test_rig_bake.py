"""Bake onto the user's own armature (target='ARMATURE'): a Mixamo-named rig 10% taller under a
scaled, turned object, an Unreal-named rig in an A-pose and a Rigify metarig, against the solved
segments as Blender evaluates them; bone maps saved, read back and changed in the panel;
refusals that leave the scene as it was; the rig's own action and constraints kept."""

import importlib

import bpy
import mathutils
import numpy as np
import pytest
from helpers import reports_error, snapshot
from rig import ASSETS


@pytest.fixture
def m(ext):
    return {name.rpartition(".")[2]: importlib.import_module(f"{ext.__name__}.core.{name}")
            for name in ("synthetic.synth", "synthetic.rigs", "formats.atm", "formats.markerset", "formats.c3d",
                         "maths.retarget", "formats.bone_map", "maths.onto_rig")}


@pytest.fixture
def solved_scene(ext, m, tmp_path):
    fig = m["atm"].read(ASSETS / "human16.atm")
    cap, _ = m["synth"].figure_capture(fig, m["markerset"].read(ASSETS / "cmu41.txt"), frames=400, seed=3)
    m["c3d"].write(tmp_path / "walk.c3d", cap)
    bpy.ops.rotation_points.import_c3d(filepath=str(tmp_path / "walk.c3d"))
    bpy.ops.rotation_points.solve()
    return fig


def _make(ext, m, fig, convention, height=1.0, arms=0.0, world=None):
    """The synthetic rig of a convention as a Blender armature (the object's transform set after)."""
    rig, carries = m["rigs"].build(fig, convention, height=height, arms=arms)
    bones = [(name, rig.heads[k], rig.tails[k], rig.bones[rig.parents[k]] if rig.parents[k] is not None else None,
              rig.matrices[k][:, 2]) for k, name in enumerate(rig.bones)]
    ob = ext.blender.armature.new_armature(bpy.context, f"{convention} rig", bpy.context.scene.collection, bones)
    if world is not None:
        W = np.asarray(world)
        ob.matrix_world = mathutils.Matrix(W.tolist())
        bpy.context.view_layer.update()
        inv = np.linalg.inv(W)
        with ext.blender.armature._editing(bpy.context, ob) as edit:      # keep the rig standing where it did
            for eb in edit:
                eb.head = list(inv[:3, :3] @ np.array(eb.head) + inv[:3, 3])
                eb.tail = list(inv[:3, :3] @ np.array(eb.tail) + inv[:3, 3])
    return ob, carries


def _directions(ext, ob, carries, fig, every=23):
    """Degrees between each carrying bone as Blender evaluates it and its solved segment."""
    solved = ext.blender.workflow.last(bpy.context)
    H = ext.blender.bake.heads(solved)
    frames = solved.frames[0]
    out = []
    for f in range(0, len(frames), every):
        bpy.context.scene.frame_set(int(frames[f]))
        for seg in fig.segments:
            if not seg.children or seg.name not in carries:
                continue
            pb = ob.pose.bones[carries[seg.name]]
            got = np.array((ob.matrix_world @ pb.tail)[:]) - np.array((ob.matrix_world @ pb.head)[:])
            want = H[f, seg.children[0]] - H[f, seg.index]
            c = got @ want / np.linalg.norm(got) / np.linalg.norm(want)
            out.append(np.degrees(np.arccos(np.clip(c, -1, 1))))
    return np.array(out)


RIGS = {"mixamo 10% taller, scaled and turned": ("mixamo", 1.1, 90.0, "mixamo"),
        "unreal in an A-pose": ("unreal", 1.0, 45.0, None), "rigify metarig": ("rigify", 0.9, 0.0, None)}


@pytest.mark.parametrize("name", RIGS)
def test_each_limb_points_along_its_solved_segment(ext, m, solved_scene, name):
    convention, height, arms, world = RIGS[name]
    world = m["rigs"].mixamo_world() if world == "mixamo" else None
    ob, carries = _make(ext, m, solved_scene, convention, height, arms, world)
    bpy.ops.rotation_points.bake(target='ARMATURE', armature=ob.name)
    errors = _directions(ext, ob, carries, solved_scene)
    assert np.median(errors) <= 2.0 and np.percentile(errors, 95) <= 5.0
    assert ob.animation_data.action.name == f"walk|{ob.name}"
    settings = bpy.context.scene.rotation_points
    assert settings.rig_name == ob.name
    assert {i.segment: i.bone for i in settings.bone_map if i.bone} == carries


def test_the_root_travels_scaled_by_the_legs(ext, m, solved_scene):
    ob, carries = _make(ext, m, solved_scene, "mixamo", 1.1, 90.0, m["rigs"].mixamo_world())
    bpy.ops.rotation_points.bake(target='ARMATURE', armature=ob.name)
    solved = ext.blender.workflow.last(bpy.context)
    H = ext.blender.bake.heads(solved)
    hips = ob.pose.bones[carries["Hips"]]
    path = []
    for f in solved.frames[0]:
        bpy.context.scene.frame_set(int(f))
        path.append(np.array((ob.matrix_world @ hips.head)[:]))
    travel = np.linalg.norm(np.diff(path, axis=0), axis=1).sum()
    solved_travel = np.linalg.norm(np.diff(H[:, 0], axis=0), axis=1).sum()
    assert travel == pytest.approx(1.1 * solved_travel, rel=0.15)


def test_a_saved_bone_map_reads_back_to_the_same_bake(ext, m, solved_scene, tmp_path):
    ob, _ = _make(ext, m, solved_scene, "unreal", arms=45.0)
    bpy.ops.rotation_points.bake(target='ARMATURE', armature=ob.name)
    first = _keys(ext, ob)
    bpy.ops.rotation_points.save_bone_map(filepath=str(tmp_path / "map.txt"), armature=ob.name)
    text = (tmp_path / "map.txt").read_text()
    assert text.splitlines()[:3] == ["ROTATION_POINTS BONE MAP", 'ARMATURE "unreal rig"', "Hips = pelvis    # by name"]
    bpy.context.scene.rotation_points.bone_map.clear()
    bpy.ops.rotation_points.bake(target='ARMATURE', armature=ob.name, bone_map=str(tmp_path / "map.txt"))
    again = _keys(ext, ob)
    assert again.keys() == first.keys() and all(np.array_equal(first[k], again[k]) for k in first)


def _keys(ext, ob):
    return {(fc.data_path, fc.array_index): ext.blender.anim.key_data(fc)["co"]
            for fc in ext.blender.anim.fcurve_list(ob)}


def test_a_bone_changed_in_the_panel_is_what_the_bake_uses(ext, m, solved_scene):
    ob, carries = _make(ext, m, solved_scene, "mixamo")
    bpy.ops.rotation_points.map_bones(armature=ob.name)
    items = {i.segment: i for i in bpy.context.scene.rotation_points.bone_map}
    items["LeftHand"].bone = ""
    assert items["LeftHand"].found == "hand"
    bpy.ops.rotation_points.bake(target='ARMATURE', armature=ob.name)
    paths = {fc.data_path for fc in ext.blender.anim.fcurve_list(ob)}
    assert not any(carries["LeftHand"] in p for p in paths)
    assert any(carries["RightHand"] in p for p in paths)


def test_a_rig_without_legs_is_refused_and_the_scene_is_unchanged(ext, m, solved_scene):
    ob, _ = _make(ext, m, solved_scene, "mixamo")
    with ext.blender.armature._editing(bpy.context, ob) as edit:
        for eb in [b for b in edit if "Leg" in b.name or "Foot" in b.name or "Toe" in b.name]:
            edit.remove(eb)
    before = snapshot()
    with reports_error("armature 'mixamo rig': no legs found (no bone for LeftThigh, LeftShin, RightThigh, "
                       "RightShin); name them as a known convention does or map them in a bone map file"):
        bpy.ops.rotation_points.bake(target='ARMATURE', armature=ob.name)
    assert snapshot() == before and ob.animation_data is None


def test_no_armature_of_that_name_is_refused(ext, solved_scene):
    with reports_error("no armature named 'Nobody' (give armature=<an armature object's name>)"):
        bpy.ops.rotation_points.bake(target='ARMATURE', armature="Nobody")


def test_the_rigs_own_action_and_constraints_are_kept(ext, m, solved_scene):
    ob, carries = _make(ext, m, solved_scene, "mixamo")
    own = bpy.data.actions.new("Idle")
    ob.animation_data_create().action = own
    con = ob.pose.bones[carries["Head"]].constraints.new('LIMIT_ROTATION')
    con.use_limit_x = True
    bpy.ops.rotation_points.bake(target='ARMATURE', armature=ob.name)
    assert bpy.data.actions.get("Idle") is own and own.use_fake_user
    assert ob.animation_data.action is not own
    assert con.enabled and con.use_limit_x


def _rigify_generated(ext, m, fig):
    """A rig wired as Rigify generates one: each limb's FK controls ('thigh_fk.L'), a property bone
    ('thigh_parent.L') with IK_FK = 0 (Rigify's default: IK), and ORG bones copying the FK control
    and then a still IK bone with influence 1 - IK_FK (Rigify's driver)."""
    ob, carries = _make(ext, m, fig, "rigify")
    limbs = {"thigh": ("shin", "foot"), "upper_arm": ("forearm", "hand")}
    renamed = {}
    with ext.blender.armature._editing(bpy.context, ob) as edit:
        for first, rest in limbs.items():
            for side in (".L", ".R"):
                chain = [edit[f"{first}{side}"]] + [edit[f"{b}{side}"] for b in rest]
                parent = chain[0].parent
                prop = edit.new(f"{first}_parent{side}")
                prop.head, prop.parent = chain[0].head, parent
                prop.tail = chain[0].head + (chain[0].tail - chain[0].head) * 0.2
                above = parent
                for eb in chain:
                    old = eb.name
                    org = edit.new(f"ORG-{old}")
                    org.head, org.tail, org.roll, org.parent = eb.head, eb.tail, eb.roll, above
                    above = org
                    ik = edit.new(f"{old.rsplit('.', 1)[0]}_ik{side}")
                    ik.head, ik.tail, ik.roll, ik.parent = eb.head, eb.tail, eb.roll, parent
                    eb.name = f"{old.rsplit('.', 1)[0]}_fk{side}"
                    renamed[old] = (eb.name, org.name, ik.name)
    for first in limbs:
        for side in (".L", ".R"):
            ob.pose.bones[f"{first}_parent{side}"]["IK_FK"] = 0.0
    for fk, org, ik in renamed.values():
        pb = ob.pose.bones[org]
        follow = pb.constraints.new('COPY_TRANSFORMS')
        follow.target, follow.subtarget = ob, fk
        still = pb.constraints.new('COPY_TRANSFORMS')
        still.target, still.subtarget = ob, ik
        side = org[-2:]
        first = next(f for f, rest in limbs.items() if org[4:].startswith((f, *rest)))
        driver = still.driver_add("influence").driver
        driver.type = 'SCRIPTED'
        var = driver.variables.new()
        var.name, var.type = "ik_fk", 'SINGLE_PROP'
        var.targets[0].id = ob
        var.targets[0].data_path = f'pose.bones["{first}_parent{side}"]["IK_FK"]'
        driver.expression = "1 - ik_fk"
    orgs = {seg: renamed[bone][1] if bone in renamed else bone for seg, bone in carries.items()}
    return ob, orgs


def test_a_generated_rigify_rig_is_switched_to_the_fk_controls_it_is_baked_on(ext, m, solved_scene):
    """The bake keys the FK controls and the limbs' IK/FK switch to FK, so the ORG (and deforming)
    bones, as Blender evaluates the drivers and constraints, point along the solved segments (with
    the switch left at IK, as before, they stay where the IK bones hold them)."""
    ob, orgs = _rigify_generated(ext, m, solved_scene)
    assert bpy.ops.rotation_points.bake(target='ARMATURE', armature=ob.name) == {'FINISHED'}
    found = ext.blender.rig.mapping(bpy.context, solved_scene, ob)[1]
    assert found.bones["LeftThigh"] == "thigh_fk.L" and found.bones["RightUpperArm"] == "upper_arm_fk.R"
    props = [f"{b}_parent{s}" for b in ("thigh", "upper_arm") for s in (".L", ".R")]
    bpy.context.scene.frame_set(int(ext.blender.workflow.last(bpy.context).frames[0][5]))
    assert all(ob.pose.bones[name]["IK_FK"] == 1.0 for name in props)
    paths = {fc.data_path for fc in ext.blender.anim.fcurve_list(ob)}
    assert {f'pose.bones["{name}"]["IK_FK"]' for name in props} <= paths
    limbs = {seg: bone for seg, bone in orgs.items() if bone.startswith("ORG-")}
    assert len(limbs) == 12
    angles = _directions(ext, ob, limbs, solved_scene)
    assert np.median(angles) < 2.0 and np.percentile(angles, 95) < 5.0, (np.median(angles), angles.max())
    for fc in ext.blender.anim.fcurve_list(ob):
        if fc.data_path.endswith('["IK_FK"]'):
            fc.keyframe_points[0].co.y = 0.0
    assert np.median(_directions(ext, ob, limbs, solved_scene)) > 10.0


def _heads(ob, frames, world=True):
    """(frames, bones, 3) pose-bone heads, in world space or in the armature's own."""
    out = []
    for f in frames:
        bpy.context.scene.frame_set(int(f))
        W = np.array(ob.matrix_world) if world else np.eye(4)
        out.append([W[:3, :3] @ np.array(pb.head[:]) + W[:3, 3] for pb in sorted(ob.pose.bones, key=lambda b: b.name)])
    return np.array(out)


@pytest.mark.parametrize("name", RIGS)
def test_a_rig_bake_comes_back_exact_through_blenders_fbx_and_bvh_importers(ext, m, solved_scene, tmp_path, name):
    """FBX carries the object's transform (Mixamo's 0.01 scale and turn): every bone head comes back
    where it was in the world; BVH holds none, so the heads come back in the armature's own space."""
    convention, height, arms, kind = RIGS[name]
    ob, _ = _make(ext, m, solved_scene, convention, height, arms, m["rigs"].mixamo_world() if kind else None)
    bpy.ops.rotation_points.bake(target='ARMATURE', armature=ob.name)
    frames = ext.blender.workflow.last(bpy.context).frames[0][::40]
    scale = float(np.linalg.norm(np.array(ob.matrix_world)[:3, 0]))
    for suffix, load, world in (
            (".fbx", lambda p: bpy.ops.import_scene.fbx(filepath=p, automatic_bone_orientation=False), True),
            (".bvh", lambda p: bpy.ops.import_anim.bvh(filepath=p, frame_start=1, use_fps_scale=False,
                                                       rotate_mode='NATIVE', axis_forward='Y', axis_up='Z'), False)):
        want = _heads(ob, frames, world)
        bpy.context.view_layer.objects.active = ob
        path = str(tmp_path / f"rig{suffix}")
        export = bpy.ops.rotation_points.export_fbx if suffix == ".fbx" else bpy.ops.rotation_points.export_bvh
        assert export(filepath=path) == {'FINISHED'}
        before = set(bpy.data.objects)
        load(path)
        back = next(o for o in bpy.data.objects if o not in before and o.type == 'ARMATURE')
        got = _heads(back, frames, world)
        worst = np.linalg.norm(got - want, axis=2).max() * (1.0 if world else scale)
        assert worst < 1e-5, (suffix, worst)
        bpy.data.objects.remove(back)
