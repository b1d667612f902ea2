"""The solved motion onto a user's rig, in core: bone maps by name and by structure, bone map
files, the rig's pose against the solved segments (forward kinematics of the channels, a second
method), the root's travel, and no frame flips."""

import numpy as np
import pytest

from core.errors import FormatError
from core.formats import bone_map as bone_map_file
from core.maths import bone_map, onto_rig, retarget, rotations, skeleton
from core.model.rig import BoneMap, Rig
from core.synthetic import rigs, synth


@pytest.fixture(scope="module")
def solved(figure, marker_set):
    cap, truth = synth.figure_capture(figure, marker_set, frames=1200, seed=3)
    return skeleton.solve(cap, figure, marker_set), truth


@pytest.fixture(scope="module")
def rest(figure):
    return onto_rig.figure_rest(figure)


GOAL_RIGS = {"rigify metarig": ("rigify", 1.0, 0.0, None),
             "mixamo 10% taller": ("mixamo", 1.1, 90.0, rigs.mixamo_world()),
             "unreal in an A-pose": ("unreal", 0.95, 45.0, None)}


@pytest.mark.parametrize("convention", rigs.CONVENTIONS)
@pytest.mark.parametrize("arms", [0.0, 45.0, 90.0])
def test_every_convention_maps_each_segment_to_its_bone(figure, rest, convention, arms):
    rig, carries = rigs.build(figure, convention, height=1.1, arms=arms, rest=rest)
    found = bone_map.find(rig, figure)
    assert found.mapped() == carries
    assert set(found.found.values()) == ({"structure"} if convention == "unnamed" else {"name"})


def _forward(rig, channels):
    """(F, B, 4, 4) armature-space bone matrices from the channels, as Blender poses them."""
    rest4 = np.zeros((len(rig.bones), 4, 4))
    rest4[:, :3, :3], rest4[:, :3, 3], rest4[:, 3, 3] = rig.matrices, rig.heads, 1.0
    frames = len(channels[0]["rotation"])
    out = np.zeros((frames, len(rig.bones), 4, 4))
    for b, ch in enumerate(channels):
        basis = np.broadcast_to(np.eye(4), (frames, 4, 4)).copy()
        if ch["keyed"].any():
            basis[:, :3, :3] = rotations.quaternions_to_matrices(ch["rotation"])
            if ch["location"] is not None:
                basis[:, :3, 3] = ch["location"]
        p = rig.parents[b]
        ref = rest4[b] if p is None else out[:, p] @ np.linalg.inv(rest4[p]) @ rest4[b]
        out[:, b] = ref @ basis
    return out


def _bake(figure, solution, rest, rig, found):
    pose = onto_rig.rig_pose(figure, solution, rest, rig, found)
    rest4 = np.zeros((len(rig.bones), 4, 4))
    rest4[:, :3, :3], rest4[:, :3, 3], rest4[:, 3, 3] = rig.matrices, rig.heads, 1.0
    channels = retarget.pose_channels(rest4, pose.posed, list(rig.parents), ["QUATERNION"] * len(rig.bones),
                                      locations=[b == pose.root for b in range(len(rig.bones))])
    return pose, _forward(rig, channels)


@pytest.mark.parametrize("name", GOAL_RIGS)
def test_limbs_point_along_the_solved_segments_and_the_root_travels_scaled_by_the_legs(figure, solved, rest, name):
    convention, height, arms, world = GOAL_RIGS[name]
    rig, _ = rigs.build(figure, convention, height=height, arms=arms, world=world, rest=rest)
    found = bone_map.find(rig, figure)
    pose, M = _bake(figure, solved[0], rest, rig, found)
    W = rig.world
    R = W[:3, :3] / np.linalg.norm(W[:3, :3], axis=0)
    H = retarget.heads(figure, solved[0], 0)
    errors = []
    for seg in figure.segments:
        if not seg.children:
            continue
        y = np.einsum("ij,fj->fi", R, M[:, rig.index(found.bones[seg.name]), :3, 1])
        d = H[:, seg.children[0]] - H[:, seg.index]
        cos = np.einsum("fi,fi->f", y / np.linalg.norm(y, axis=1, keepdims=True),
                        d / np.linalg.norm(d, axis=1, keepdims=True))
        errors.append(np.degrees(np.arccos(np.clip(cos, -1, 1))))
    errors = np.concatenate(errors)
    assert np.isfinite(errors).all()
    assert np.median(errors) <= 2.0 and np.percentile(errors, 95) <= 5.0
    assert pose.leg_ratio == pytest.approx(height, rel=0.02)
    root = M[:, pose.root, :3, 3] @ W[:3, :3].T + W[:3, 3]
    travel = np.linalg.norm(np.diff(root, axis=0), axis=1).sum()
    solved_travel = np.linalg.norm(np.diff(H[:, 0], axis=0), axis=1).sum()
    assert travel == pytest.approx(pose.leg_ratio * solved_travel, rel=0.15)


def _largest_turn(R):
    rel = np.einsum("fji,fjk->fik", R[:-1], R[1:])
    return float(np.nanmax(np.degrees(np.arccos(np.clip((np.trace(rel, axis1=1, axis2=2) - 1) / 2, -1, 1)))))


def test_no_baked_bone_turns_more_than_thirty_degrees_between_frames(figure, solved, rest):
    """The one-marker hands (CMU's RFIN, LFIN) swing with their forearms' twist. Built by
    Gram-Schmidt on the cap's axis, the right hand turned 83 degrees at 120 Hz on this take; the
    true motion turns no segment more than 5 degrees a frame."""
    solution, truth = solved
    assert max(_largest_turn(truth["rotations"][:, s]) for s in range(len(figure.segments))) < 5.0
    rig, _ = rigs.build(figure, "mixamo", arms=90.0, rest=rest)
    _, M = _bake(figure, solution, rest, rig, bone_map.find(rig, figure))
    for b in range(len(rig.bones)):
        assert _largest_turn(M[:, b, :3, :3]) <= 30.0, rig.bones[b]
    for seg in ("LeftHand", "RightHand"):
        assert _largest_turn(solution.takes[0].axes[:, figure.segment(seg).index]) <= 30.0


def _without(rig, names):
    keep = [k for k, b in enumerate(rig.bones) if b not in names]
    return Rig(rig.name, tuple(rig.bones[k] for k in keep),
               tuple(None if rig.parents[k] is None or rig.parents[k] not in keep else keep.index(rig.parents[k])
                     for k in keep),
               rig.heads[keep], rig.tails[keep], rig.matrices[keep], rig.world, tuple(False for _ in keep))


def test_a_rig_without_legs_is_refused(figure, rest):
    rig, carries = rigs.build(figure, "mixamo", rest=rest)
    legs = [b for b in rig.bones if "Leg" in b or "Foot" in b or "Toe" in b]
    with pytest.raises(bone_map.Unmappable) as info:
        bone_map.find(_without(rig, legs), figure)
    assert str(info.value) == ("armature 'mixamo rig': no legs found (no bone for LeftThigh, LeftShin, RightThigh, "
                               "RightShin); name them as a known convention does or map them in a bone map file")


def test_two_bones_claiming_one_segment_are_refused(figure, rest):
    rig, _ = rigs.build(figure, "mixamo", rest=rest)
    k = rig.index("mixamorig:LeftUpLeg")
    bones = list(rig.bones)
    bones.append("rig2:LeftUpLeg")
    twin = Rig(rig.name, tuple(bones), rig.parents + (rig.parents[k],), np.vstack([rig.heads, rig.heads[k]]),
               np.vstack([rig.tails, rig.tails[k]]), np.concatenate([rig.matrices, rig.matrices[k:k + 1]]), rig.world,
               tuple(False for _ in bones))
    with pytest.raises(bone_map.Unmappable) as info:
        bone_map.find(twin, figure)
    assert str(info.value) == ("armature 'mixamo rig': bones 'mixamorig:LeftUpLeg', 'rig2:LeftUpLeg' all claim the "
                               "segment LeftThigh; map it in a bone map file")


def test_a_constrained_bone_gives_way_to_its_free_control(figure, rest):
    """A generated Rigify rig: DEF- and ORG- bones copy their controls; the FK control is baked."""
    rig, _ = rigs.build(figure, "rigify", rest=rest)
    k = rig.index("thigh.L")
    names = list(rig.bones)
    names[k] = "ORG-thigh.L"
    extra = ("DEF-thigh.L", "thigh_fk.L")
    generated = Rig(rig.name, tuple(names) + extra, rig.parents + (rig.parents[k],) * 2,
                    np.vstack([rig.heads, rig.heads[[k, k]]]), np.vstack([rig.tails, rig.tails[[k, k]]]),
                    np.concatenate([rig.matrices, rig.matrices[[k, k]]]), rig.world,
                    tuple(n.startswith(("ORG-", "DEF-")) for n in tuple(names) + extra))
    assert bone_map.by_name(generated, ["LeftThigh"]) == {"LeftThigh": generated.index("thigh_fk.L")}


def test_a_bone_map_file_round_trips_and_gives_the_same_bake(figure, solved, rest, tmp_path):
    rig, _ = rigs.build(figure, "unreal", arms=45.0, rest=rest)
    found = bone_map.find(rig, figure)
    bones = dict(found.bones, LeftHand=None)
    edited = BoneMap('unreal "rig" 1', bones, found.found)
    bone_map_file.write(tmp_path / "map.txt", edited)
    back = bone_map_file.read(tmp_path / "map.txt")
    assert (back.armature, back.bones, set(back.found.values())) == ('unreal "rig" 1', bones, {"file"})
    bone_map.check(rig, figure, back)
    a = onto_rig.rig_pose(figure, solved[0], rest, rig, edited).posed
    b = onto_rig.rig_pose(figure, solved[0], rest, rig, back).posed
    assert np.array_equal(a, b, equal_nan=True)
    assert np.isnan(a[:, rig.index("hand_l")]).all()


@pytest.mark.parametrize("text, place, expected", [
    ("", "line 1", "'ROTATION_POINTS BONE MAP' on the first line"),
    ("ROTATION_POINTS BONE MAP\nHips = pelvis\n", "line 2", "'ARMATURE name' on the second line"),
    ("ROTATION_POINTS BONE MAP\nARMATURE a b\n", "line 2",
     "'ARMATURE name' (quoted if it has spaces), got 'ARMATURE a b'"),
    ("ROTATION_POINTS BONE MAP\nARMATURE rig\nHips pelvis\n", "line 3",
     "'segment = bone' or 'segment = -', got 'Hips pelvis'"),
    ("ROTATION_POINTS BONE MAP\nARMATURE rig\nHips = pelvis\n\nHips = root\n", "line 5",
     "each segment once; 'Hips' is on line 3"),
])
def test_a_damaged_bone_map_names_its_line(tmp_path, text, place, expected):
    (tmp_path / "map.txt").write_text(text)
    with pytest.raises(FormatError) as info:
        bone_map_file.read(tmp_path / "map.txt")
    assert str(info.value) == str(FormatError(tmp_path / "map.txt", place, expected))


def test_a_bone_map_naming_bones_the_rig_lacks_is_refused(figure, rest, tmp_path):
    rig, _ = rigs.build(figure, "vrm", rest=rest)
    (tmp_path / "map.txt").write_text("ROTATION_POINTS BONE MAP\nARMATURE rig\nHips = J_Bip_C_Hips\n"
                                      "LeftThigh = Thigh.L\nLeftShin = J_Bip_L_LowerLeg\n")
    with pytest.raises(bone_map.Unmappable) as info:
        bone_map.check(rig, figure, bone_map_file.read(tmp_path / "map.txt"))
    assert str(info.value) == (f"bone map ({tmp_path / 'map.txt'}): armature 'vrm rig' has no bone 'Thigh.L'")


def test_an_unevenly_scaled_armature_is_refused(figure, solved, rest):
    W = np.diag([1.0, 1.0, 2.0, 1.0])
    rig, _ = rigs.build(figure, "mixamo", world=W, rest=rest)
    with pytest.raises(Exception) as info:
        onto_rig.rig_pose(figure, solved[0], rest, rig, bone_map.find(rig, figure))
    assert str(info.value) == ("armature 'mixamo rig' is scaled unevenly or sheared (scale (1.0, 1.0, 2.0)); apply "
                               "its scale (Object > Apply > Scale) before baking")


def test_a_rig_standing_upside_down_at_rest_still_follows_the_segments(figure, solved, rest):
    """Bones pointing opposite to the figure's at rest take half a turn, not no turn."""
    rig, _ = rigs.build(figure, "vrm", rest=rest)
    flipped = Rig(rig.name, rig.bones, rig.parents, rig.heads, rig.tails, rig.matrices, np.diag([1.0, -1.0, -1.0, 1.0]),
                  rig.constrained)
    found = bone_map.find(rig, figure)
    _, M = _bake(figure, solved[0], rest, flipped, found)
    H = retarget.heads(figure, solved[0], 0)
    for seg in ("LeftThigh", "Chest", "RightUpperArm"):
        s = figure.segment(seg)
        y = M[:, flipped.index(found.bones[seg]), :3, 1] @ flipped.world[:3, :3].T
        d = H[:, s.children[0]] - H[:, s.index]
        cos = np.einsum("fi,fi->f", y, d / np.linalg.norm(d, axis=1, keepdims=True))
        assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() < 1e-3
