"""Solve, bake, Taylor expansions, motion files, exports and the run command, in Blender."""

import importlib
import json
import math

import bpy
import numpy as np
import pytest
from helpers import fcurve, keys, refused_by_poll, reports_error, snapshot, world_locations
from rig import ASSETS


@pytest.fixture
def core_mods(ext):
    return {name.rpartition(".")[2]: importlib.import_module(f"{ext.__name__}.core.{name}")
            for name in ("synthetic.synth", "synthetic.subjects", "formats.atm", "formats.markerset", "formats.c3d",
                         "formats.motion", "maths.angles")}


def synthetic_take(m, path, frames, seed, subject=""):
    """A synthetic capture of human16 written to ``path``: (figure, capture, truth)."""
    fig = m["atm"].read(ASSETS / "human16.atm")
    ms = m["markerset"].read(ASSETS / "cmu41.txt")
    cap, truth = m["synth"].figure_capture(fig, ms, frames=frames, seed=seed, subject=subject)
    m["c3d"].write(path, cap)
    return fig, cap, truth


def import_both(path):
    bpy.ops.rotation_points.import_figure(filepath=str(ASSETS / "human16.atm"))
    bpy.ops.rotation_points.import_c3d(filepath=str(path))


@pytest.fixture
def scene_with_capture(ext, core_mods, tmp_path):
    path = tmp_path / "walk.c3d"
    fig, cap, truth = synthetic_take(core_mods, path, 600, 3, "Ann")
    import_both(path)
    return fig, cap, truth, path


def _solved(ext):
    return ext.blender.workflow.last(bpy.context)


def test_solve_lists_joints_and_builds_the_data_skeleton(ext, scene_with_capture):
    fig, cap, truth, _ = scene_with_capture
    bpy.ops.rotation_points.solve()
    joints = bpy.context.scene.rotation_points.joints
    assert len(joints) == 15 and all(j.solved for j in joints)
    knee = next(j for j in joints if j.name == "LeftKnee")
    # a hinge's centre slides along its axis as far as the motion can tell: the two measured
    # directions come from the data, the third from anatomy (the lateral marker's spread along the
    # fitted axis)
    along = importlib.import_module(f"{ext.__name__}.core.tolerances").PRIOR_AXIS_SD[0]
    assert knee.kind == "hinge" and along < knee.std_error < 0.02
    assert 0.6 < knee.data_share < 0.7 and knee.method == "sphere" and not knee.implausible
    empty = bpy.data.objects["Joint LeftKnee"]
    assert empty.empty_display_size == pytest.approx(max(3 * knee.std_error, 0.005), rel=1e-6)
    assert bpy.data.objects["Axis LeftKnee"].empty_display_type == 'SINGLE_ARROW'
    got = world_locations([empty], [1, 300, 600])[:, 0]
    want = truth["centres"][[0, 299, 599], fig.segment("LeftShin").index]
    assert np.linalg.norm(got - want, axis=1).max() < 0.01
    arrow = bpy.data.objects["Axis LeftKnee"]
    bpy.context.scene.frame_set(200)
    z = np.array(arrow.matrix_world.to_3x3().col[2][:])
    true_axis = truth["rotations"][199, fig.segment("LeftThigh").index] @ fig.segment("LeftShin").joint.dofs[0].axis
    assert abs(z @ true_axis) > math.cos(math.radians(2))


def test_solve_without_capture_fails_cleanly(ext):
    before = snapshot()
    with refused_by_poll("solve", "no capture in the scene: import a C3D file first"):
        bpy.ops.rotation_points.solve()
    assert snapshot() == before


def test_a_solve_of_nothing_reports_its_causes_and_stores_nothing(ext, scene_with_capture):
    """The lower-body Plug-in Gait set names the take's leg markers but none of its pelvis: the
    report is the core's reason for the same take, and the scene keeps no joint."""
    fig, cap, _, _ = scene_with_capture
    pig = ext.core.formats.markerset.read(ASSETS / "pig_lowerbody.txt")
    why = ext.core.solving.unsolved(ext.core.maths.skeleton.solve(cap, fig, pig))
    assert why.startswith("no joint could be solved: the root segment 'Hips' has 0 of the 3 markers its frame needs")
    before = snapshot()
    with reports_error(why):
        bpy.ops.rotation_points.solve(markerset=str(ASSETS / "pig_lowerbody.txt"))
    assert snapshot() == before and len(bpy.context.scene.rotation_points.joints) == 0


def test_bake_new_heads_are_the_solved_centres(ext, scene_with_capture):
    fig, cap, truth, _ = scene_with_capture
    bpy.ops.rotation_points.solve()
    bpy.ops.rotation_points.bake(target='NEW')
    arm = bpy.data.objects["walk Skeleton"]
    assert _evaluated(ext, arm, _solved(ext), every=37)[0] < 1e-6
    action = arm.animation_data.action
    assert action.name.startswith("walk|")
    q = keys(fcurve(arm, ext, 'pose.bones["LeftShin"].rotation_quaternion', 0))
    assert len(q) == cap.n_frames


def _evaluated(ext, arm, solved, every=7, counts=lambda f, name: True):
    """Worst head distance (m) and bone direction error (degrees) of the evaluated armature
    against the solve, over every ``every``-th frame, for the (frame index, bone) pairs
    ``counts`` keeps."""
    fig = solved.figure
    H = ext.blender.bake.heads(solved)
    frames = solved.frames[0]
    worst_head = worst_angle = 0.0
    for f in range(0, len(frames), every):
        bpy.context.scene.frame_set(int(frames[f]))
        for seg in fig.segments:
            pb = arm.pose.bones[seg.name]
            if not np.isfinite(H[f, seg.index]).all() or not counts(f, seg.name):
                continue
            worst_head = max(worst_head, np.linalg.norm(np.array((arm.matrix_world @ pb.head)[:]) - H[f, seg.index]))
            if seg.children and np.isfinite(H[f, seg.children[0]]).all():
                want = H[f, seg.children[0]] - H[f, seg.index]
                got = np.array(pb.tail - pb.head)
                c = want @ got / np.linalg.norm(want) / np.linalg.norm(got)
                worst_angle = max(worst_angle, np.degrees(np.arccos(np.clip(c, -1, 1))))
    return worst_head, worst_angle


@pytest.mark.parametrize("calibration", ["REFERENCE", "FIGURE"])
def test_bake_figure_puts_heads_on_the_solved_centres(ext, scene_with_capture, calibration):
    fig, cap, truth, _ = scene_with_capture
    bpy.ops.rotation_points.solve()
    bpy.ops.rotation_points.bake(target='FIGURE', calibration=calibration)
    arm = bpy.data.objects["human16"]
    head, angle = _evaluated(ext, arm, _solved(ext))
    assert head < 0.001 and angle < 2.0
    assert all(not c.enabled for pb in arm.pose.bones for c in pb.constraints)   # limits: KEEP


def test_bake_figure_follows_the_true_motion(ext, scene_with_capture):
    fig, cap, truth, _ = scene_with_capture
    bpy.ops.rotation_points.solve()
    bpy.ops.rotation_points.bake(target='FIGURE', calibration='FIGURE')
    arm = bpy.data.objects["human16"]
    for f in (50, 400):
        bpy.context.scene.frame_set(f)
        for name in ("LeftThigh", "RightUpperArm", "Chest", "LeftShin"):
            pb = arm.pose.bones[name]
            R = np.array(pb.matrix.to_3x3()) @ np.array(pb.bone.matrix_local.to_3x3()).T
            Rt = truth["rotations"][f - 1, fig.segment(name).index]
            assert np.degrees(np.arccos(np.clip((np.trace(R.T @ Rt) - 1) / 2, -1, 1))) < 3.0, name
            head = np.array((arm.matrix_world @ pb.head)[:])
            assert np.linalg.norm(head - truth["centres"][f - 1, fig.segment(name).index]) < 0.01


# The hands' two freedoms follow them less closely (their markers sit near the wrist): median
# error 5-9 degrees on this capture; the feet's second freedom 1.2; every other within 0.5.
SIGN_TOLERANCE = {"LeftHand": 12.0, "RightHand": 12.0, "LeftFoot": 2.0, "RightFoot": 2.0}


@pytest.mark.parametrize("calibration", ["FIGURE", "REFERENCE"])
def test_baked_channels_and_limits_share_the_solved_angles_sign(ext, scene_with_capture, calibration):
    """Joint by joint: each freedom's baked channel, read through its sign on the bone's axis,
    follows the synthetic truth (positive where the figure's angle is positive), and no key of
    a capture that stays within the figure's limits falls outside them."""
    fig, cap, truth, _ = scene_with_capture
    bpy.ops.rotation_points.solve()
    bpy.ops.rotation_points.bake(target='FIGURE', calibration=calibration)
    arm = bpy.data.objects["human16"]
    solved = _solved(ext)
    baked = ext.blender.expansions.baked_series(arm, solved)
    checked = 0
    for seg in fig.segments:
        if seg.joint is None or not seg.joint.rotations or seg.parent is None:
            continue
        hinge = len(seg.joint.rotations) == 1
        if calibration == "REFERENCE" and not hinge:
            continue   # the reference frame's pose is the rest: only hinges keep absolute angles
        for k in range(len(seg.joint.rotations)):
            got, want = baked[seg.name][:, k], truth["angles"][seg.index][:, k]
            ok = np.isfinite(got)
            err = np.median(np.abs(got[ok] - want[ok]))
            assert err < SIGN_TOLERANCE.get(seg.name, 1.0), (seg.name, k, err)
            assert np.corrcoef(got[ok], want[ok])[0, 1] > 0.5, (seg.name, k)
            checked += 1
    hinges = sum(1 for seg in fig.segments if seg.parent is not None and seg.joint is not None
                 and len(seg.joint.rotations) == 1)
    freedoms = sum(len(seg.joint.rotations) for seg in fig.segments if seg.parent is not None and seg.joint)
    assert checked == (freedoms if calibration == "FIGURE" else hinges)
    if calibration == "FIGURE":
        assert json.loads(arm["rp_outside_limits"]) == {}


def test_bake_figure_counts_and_clamps_keys_outside_the_limits(ext, scene_with_capture):
    fig, cap, truth, _ = scene_with_capture
    bpy.ops.rotation_points.solve()
    arm = bpy.data.objects["human16"]
    limit = next(c for c in arm.pose.bones["LeftShin"].constraints if c.type == 'LIMIT_ROTATION')
    limit.max_x = math.radians(60)
    bpy.ops.rotation_points.bake(target='FIGURE', calibration='FIGURE')
    knee = keys(fcurve(arm, ext, 'pose.bones["LeftShin"].rotation_euler', 0))[:, 1]
    over = int((knee > math.radians(60) + 1e-4).sum())
    assert over > 50
    assert json.loads(arm["rp_outside_limits"]) == {"LeftShin": over}
    assert not limit.enabled
    bpy.ops.rotation_points.bake(target='FIGURE', calibration='FIGURE', limits='CLAMP')
    clamped = keys(fcurve(arm, ext, 'pose.bones["LeftShin"].rotation_euler', 0))[:, 1]
    assert clamped.max() <= math.radians(60) + 1e-6 and clamped.min() >= -1e-6
    assert limit.enabled
    assert fcurve(arm, ext, 'pose.bones["LeftShin"].rotation_euler', 1) is None   # locked channel
    assert fcurve(arm, ext, 'pose.bones["LeftShin"].location', 0) is None         # only the root moves
    assert json.loads(arm["rp_outside_limits"])["LeftShin"] == over


def test_bake_figure_scales_the_figure_to_the_subject(ext, core_mods, tmp_path):
    m = core_mods
    fig = m["atm"].read(ASSETS / "human16.atm")
    ms = m["markerset"].read(ASSETS / "cmu41.txt")
    # a person 0.9 of the figure's size, wearing the marker set at their own size
    subject = m["subjects"].make_subject(fig, ms, seed=5, proportions=0.0, height=0.9, asymmetry=0.0,
                                         placement=0.0)
    small = subject.figure
    cap, truth = m["synth"].figure_capture(small, subject.markerset, frames=400, seed=5)
    m["c3d"].write(tmp_path / "small.c3d", cap)
    import_both(tmp_path / "small.c3d")
    arm = bpy.data.objects["human16"]
    before = {b.name: b.length for b in arm.data.bones}
    shin = next(o for o in arm.children if o.type == 'MESH' and "LeftShin" in o.vertex_groups)
    z_before = np.array([v.co.z for v in shin.data.vertices])
    bpy.ops.rotation_points.solve()
    bpy.ops.rotation_points.bake(target='FIGURE')
    lengths = json.loads(arm["rp_subject_lengths"])
    for seg in fig.segments:
        if seg.parent is None or seg.name not in lengths:
            continue
        want = np.linalg.norm(small.segments[seg.index].joint.center - small.segments[seg.parent].joint.center)
        # solved centres lie within 2-3 mm of the truth on this short capture (core measures 0.7-2.5);
        # the root's point is the figure's offset from the pelvis markers, 6 mm off here
        assert lengths[seg.name] == pytest.approx(want, abs=0.012), seg.name
    for name in ("LeftThigh", "LeftShin", "RightUpperArm", "RightForearm"):
        assert arm.data.bones[name].length / before[name] == pytest.approx(0.9, abs=0.01), name
    z_after = np.array([v.co.z for v in shin.data.vertices])
    assert np.ptp(z_after) / np.ptp(z_before) == pytest.approx(0.9, abs=0.01)   # the mesh follows
    stored = json.loads(arm.pose.bones["LeftShin"]["rotation_points_segment"])
    assert np.allclose(stored["joint"]["center"], arm.data.bones["LeftShin"].head_local, atol=1e-6)
    head, angle = _evaluated(ext, arm, _solved(ext))
    assert head < 0.001 and angle < 2.0
    # baking again finds nothing left to scale
    bpy.ops.rotation_points.bake(target='FIGURE')
    again = {b.name: b.length for b in arm.data.bones}
    bpy.ops.rotation_points.bake(target='FIGURE')
    assert all(abs(arm.data.bones[n].length - again[n]) < 1e-5 for n in again)


def test_bake_figure_refuses_a_scaled_armature(ext, scene_with_capture):
    bpy.ops.rotation_points.solve()
    arm = bpy.data.objects["human16"]
    arm.scale = (2.0, 2.0, 2.0)
    bpy.context.view_layer.update()
    before = snapshot()
    lengths = {b.name: b.length for b in arm.data.bones}
    with pytest.raises(RuntimeError) as err:
        bpy.ops.rotation_points.bake(target='FIGURE')
    assert str(err.value) == ("Error: the figure 'human16' is scaled or sheared (scale (2.0, 2.0, 2.0)); "
                              "apply its scale (Object > Apply > Scale) before baking\n")
    assert snapshot() == before and {b.name: b.length for b in arm.data.bones} == lengths
    assert arm.animation_data is None or arm.animation_data.action is None


def _armature_state(ext, arm):
    """Rest matrices, pose locations, and every F-curve's key data (keys, handles, their types,
    interpolation) of ``arm``."""
    curves = {(fc.data_path, fc.array_index): ext.blender.anim.key_data(fc) for fc in ext.blender.anim.fcurve_list(arm)}
    rest = {b.name: np.array(b.matrix_local) for b in arm.data.bones}
    return curves, rest, {pb.name: tuple(pb.location) for pb in arm.pose.bones}


def _assert_same_state(a, b):
    assert a[0].keys() == b[0].keys()
    assert all(a[0][k].keys() == b[0][k].keys() and all(np.array_equal(a[0][k][f], b[0][k][f]) for f in a[0][k])
               for k in a[0])
    assert a[1].keys() == b[1].keys() and all(np.array_equal(a[1][k], b[1][k]) for k in a[1])
    assert a[2] == b[2]


def test_taylor_expansion_lies_on_the_baked_keys_in_its_own_action(ext, scene_with_capture):
    bpy.ops.rotation_points.solve()
    bpy.ops.rotation_points.bake(target='FIGURE')
    arm = bpy.data.objects["human16"]
    bake = arm.animation_data.action
    path = 'pose.bones["LeftShin"].rotation_euler'
    baked = keys(fcurve(arm, ext, path, 0)).copy()
    bpy.ops.rotation_points.fit_taylor(joint="LeftKnee", dof=0, frame_start=101, frame_end=161, order=3)
    taylor_action = arm.animation_data.action
    assert taylor_action.name == "walk|human16 Taylor" and bake.use_fake_user
    fc = fcurve(arm, ext, path, 0)
    assert not fc.modifiers
    (exp,) = ext.blender.expansions.stored_expansions(bpy.context.scene)
    sign = ext.blender.expansions.channel(arm, _solved(ext).figure, exp.segment, 0)[2]
    for f in np.linspace(101, 161, 47):
        want = sign * math.radians(exp(np.array([(f - 1) / 120.0]))[0])
        assert fc.evaluate(f) == pytest.approx(want, abs=math.radians(0.001)), f
        assert abs(fc.evaluate(f) - np.interp(f, baked[:, 0], baked[:, 1])) < math.radians(3.0)
    drawn = keys(fc)
    assert len(drawn) == len(baked) - 61 + 2 and np.array_equal(drawn[drawn[:, 0] < 101], baked[baked[:, 0] < 101])
    # the bake itself is untouched, and Show Motion switches between the two
    bpy.ops.rotation_points.show_motion(source='BAKE')
    assert arm.animation_data.action == bake
    assert np.array_equal(keys(fcurve(arm, ext, path, 0)), baked)
    bpy.ops.rotation_points.show_motion(source='TAYLOR')
    assert arm.animation_data.action == taylor_action
    # refitting the window replaces it
    bpy.ops.rotation_points.fit_taylor(joint="LeftKnee", dof=0, frame_start=101, frame_end=161, order=5)
    drawn = keys(fcurve(arm, ext, path, 0))
    stored = ext.blender.expansions.stored_expansions(bpy.context.scene)
    assert len(drawn) == len(baked) and [e.order for e in stored] == [5]
    assert arm.animation_data.action == taylor_action and len([a for a in bpy.data.actions if "Taylor" in a.name]) == 1


def test_whole_take_motion_round_trip_and_data(ext, scene_with_capture, core_mods, tmp_path):
    fig, cap, truth, _ = scene_with_capture
    bpy.ops.rotation_points.solve()
    bpy.ops.rotation_points.bake(target='FIGURE')
    bpy.ops.rotation_points.fit_taylor(joint="RightElbow", dof=0, whole_take=True, window=0.5, tolerance=0.0)
    exps = ext.blender.expansions.stored_expansions(bpy.context.scene)
    assert len(exps) == 10 and exps[0].start == 0.0
    bpy.ops.rotation_points.save_motion(filepath=str(tmp_path / "m.txt"))
    name, figure_name, back = core_mods["motion"].read(tmp_path / "m.txt")
    assert figure_name == "human16" and len(back) == 10
    bpy.ops.rotation_points.save_data(filepath=str(tmp_path / "a.csv"))
    times, cols, table = core_mods["motion"].read_angles_csv(tmp_path / "a.csv")
    assert table.shape == (cap.n_frames, len(core_mods["angles"].columns(fig)))
    k = cols.index("RightForearm:0")
    assert np.nanstd(table[:, k]) > 5
    # Get Motion on a fresh figure: the expansions alone animate it, two keys per cubic window
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.rotation_points.import_figure(filepath=str(ASSETS / "human16.atm"))
    bpy.ops.rotation_points.load_motion(filepath=str(tmp_path / "m.txt"))
    arm = bpy.data.objects["human16"]
    fc = fcurve(arm, ext, 'pose.bones["RightForearm"].rotation_euler', 0)
    assert len(fc.keyframe_points) == 20 and not fc.modifiers
    fps = bpy.context.scene.render.fps / bpy.context.scene.render.fps_base
    sign = ext.blender.expansions.channel(arm, fig, back[3].segment, back[3].dof)[2]
    for e in back:
        for t in np.linspace(e.start, e.end - 1.0 / fps, 5):
            f = 1 + t * fps
            assert fc.evaluate(f) == pytest.approx(sign * math.radians(e(np.array([t]))[0]), abs=1e-5)


@pytest.mark.parametrize("limits", ["KEEP", "CLAMP"])
def test_exports(ext, scene_with_capture, core_mods, tmp_path, limits):
    fig, cap, truth, _ = scene_with_capture
    bpy.ops.rotation_points.solve()
    bpy.ops.rotation_points.bake(target='FIGURE', calibration='FIGURE', limits=limits)
    arm = bpy.data.objects["human16"]
    bpy.context.view_layer.objects.active = arm
    bpy.ops.object.mode_set(mode='POSE')
    scene = bpy.context.scene
    kept = _armature_state(ext, arm), scene.frame_start, scene.frame_end
    bpy.ops.rotation_points.export_bvh(filepath=str(tmp_path / "f.bvh"))
    bpy.ops.rotation_points.export_fbx(filepath=str(tmp_path / "f.fbx"))
    bpy.ops.rotation_points.export_c3d(filepath=str(tmp_path / "f.c3d"))
    _assert_same_state(kept[0], _armature_state(ext, arm))
    assert (scene.frame_start, scene.frame_end) == kept[1:] and arm.mode == 'POSE'
    bpy.ops.object.mode_set(mode='OBJECT')
    assert (tmp_path / "f.fbx").stat().st_size > 10000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.bvh", "f.c3d", "f.fbx", "walk.c3d"]
    out = core_mods["c3d"].read(tmp_path / "f.c3d")
    k = out.labels.index("RP:LeftKnee")
    take = _solved(ext).solution.takes[0]
    j = _solved(ext).solution.joint_names.index("LeftKnee")
    assert np.allclose(out.positions[:, k], take.centres[:, j], atol=1e-5, equal_nan=True)
    frames = [10, 250, 500]
    want = {}
    for f in frames:
        bpy.context.scene.frame_set(f)
        want[f] = {pb.name: np.array((arm.matrix_world @ pb.head)[:]) for pb in arm.pose.bones}
    bpy.ops.import_anim.bvh(filepath=str(tmp_path / "f.bvh"), frame_start=1, use_fps_scale=False,
                            rotate_mode='NATIVE', axis_forward='Y', axis_up='Z')  # the exporter writes Z-up
    bvh = [o for o in bpy.data.objects if o.type == 'ARMATURE' and o is not arm][0]
    before = set(bpy.data.objects)
    # the importer's defaults: the file's time 0 lands on frame 1
    bpy.ops.import_scene.fbx(filepath=str(tmp_path / "f.fbx"), automatic_bone_orientation=False)
    fbx = [o for o in bpy.data.objects if o not in before and o.type == 'ARMATURE'][0]
    assert tuple(fbx.animation_data.action.frame_range) == (1.0, float(cap.n_frames))
    assert tuple(bvh.animation_data.action.frame_range) == (1.0, float(cap.n_frames))
    for f in frames:
        bpy.context.scene.frame_set(f)
        for other in (bvh, fbx):
            for pb in other.pose.bones:
                got = np.array((other.matrix_world @ pb.head)[:])
                assert np.linalg.norm(got - want[f][pb.name]) < 1e-4, (other.name, f, pb.name)
    located = {fc.data_path for fc in ext.blender.anim.fcurve_list(arm) if fc.data_path.endswith(".location")}
    # the KEEP bake's stretching children carry location keys, which the importer keeps only for
    # bones it does not connect to their parents
    assert (len(located) > 5) == (limits == "KEEP")
    assert not any(fbx.data.bones[p.split('"')[1]].use_connect for p in located)


def test_run_command(ext, core_mods, tmp_path):
    synthetic_take(core_mods, tmp_path / "t.c3d", 300, 4)
    args = ["run", str(tmp_path / "t.c3d"), "--out", str(tmp_path / "t.blend"), "--bvh", str(tmp_path / "t.bvh"),
            "--fbx", str(tmp_path / "t.fbx"), "--c3d", str(tmp_path / "o.c3d"), "--motion", str(tmp_path / "t.txt"),
            "--data", str(tmp_path / "t.csv"), "--taylor-window", "0.5"]
    assert ext.blender.cli.main(args) == 0
    for name in ("t.blend", "t.bvh", "t.fbx", "o.c3d", "t.txt", "t.csv"):
        assert (tmp_path / name).is_file(), name
    assert ext.blender.cli.main(["run", str(tmp_path / "missing.c3d")]) == 2
    assert ext.blender.cli.main(["run", str(tmp_path / "t.c3d"), "--figure", str(tmp_path / "nope.atm")]) == 2


def test_correlation_operators(ext, scene_with_capture, tmp_path):
    bpy.ops.rotation_points.save_correlation(filepath=str(tmp_path / "c.txt"))
    text = (tmp_path / "c.txt").read_text()
    assert text.startswith("41 WANDS\nMARKERSET cmu41.txt\n") and "Ann:LKNE = LKNE" in text
    bpy.ops.rotation_points.load_correlation(filepath=str(tmp_path / "c.txt"))
    assert bpy.context.scene.rotation_points.correlation_path == str(tmp_path / "c.txt")
    bpy.ops.rotation_points.solve()
    assert all(j.solved for j in bpy.context.scene.rotation_points.joints)
    (tmp_path / "bad.txt").write_text("41 WANDS\nMARKERSET ../../../etc/passwd\n")
    with reports_error(f"{tmp_path / 'bad.txt'}: MARKERSET '../../../etc/passwd' points outside the marker-set "
                       f"directory {ASSETS}"):
        bpy.ops.rotation_points.load_correlation(filepath=str(tmp_path / "bad.txt"))


def test_drawing_options(ext, scene_with_capture):
    s = bpy.context.scene.rotation_points
    s.show_data_paths = True
    markers = [o for o in bpy.data.objects if "c3d_label" in o]
    assert all(o.motion_path is not None and len(o.motion_path.points) == 600 for o in markers)
    assert {tuple(round(c, 2) for c in o.motion_path.color) for o in markers} == {(0.75, 0.9, 1.0)}
    s.show_data_paths = False
    assert all(o.motion_path is None for o in markers)
    s.draw_floor = True
    assert any(o.get("rotation_points_floor") for o in bpy.context.scene.objects)
    s.draw_floor = False
    assert not any(o.get("rotation_points_floor") for o in bpy.context.scene.objects)
    s.show_figures = False
    assert bpy.data.objects["human16"].hide_viewport and bpy.data.objects["LeftShin"].hide_render
    s.show_figures = True
    bpy.ops.rotation_points.solve()
    s.show_joint_spheres = False
    assert bpy.data.objects["Joint LeftKnee"].hide_viewport
    assert not bpy.data.objects["Axis LeftKnee"].hide_viewport


def test_every_operator_declares_undo():
    for name in dir(bpy.ops.rotation_points):
        op = getattr(bpy.types, f"ROTATION_POINTS_OT_{name}", None)
        assert op is not None and 'UNDO' in op.bl_options, name


def test_expansions_are_exact_far_into_long_takes(ext, core_mods, tmp_path):
    """On a 6000-frame take, Blender's evaluated curve of every window lies within 0.01 degree
    of its expansion at every frame and between frames, cubic and order 5 alike."""
    fig, _, _ = synthetic_take(core_mods, tmp_path / "long.c3d", 6000, 0)
    import_both(tmp_path / "long.c3d")
    bpy.ops.rotation_points.solve()
    bpy.ops.rotation_points.bake()
    arm = bpy.data.objects["human16"]
    bpy.ops.rotation_points.fit_taylor(joint="LeftKnee", dof=0, whole_take=True, window=0.5, tolerance=0.0)
    sign = ext.blender.expansions.channel(arm, fig, fig.segment("LeftShin").index, 0)[2]

    def worst(exps, owned):
        fc = fcurve(arm, ext, 'pose.bones["LeftShin"].rotation_euler', 0)   # a refit rebuilds the curve
        out = 0.0
        for i, frames in owned.items():
            f = np.concatenate([frames, frames[:-1] + 0.37])
            got = np.degrees([fc.evaluate(float(x)) for x in f]) * sign
            out = max(out, float(np.abs(got - exps[i]((f - 1) / 120.0)).max()))
        return out

    exps = ext.blender.expansions.stored_expansions(bpy.context.scene)
    owned = ext.core.maths.taylor.owned_frames(exps, 120.0, 1.0)
    assert len(exps) == 100 and sum(len(v) for v in owned.values()) == 6000
    assert worst(exps, owned) < 0.01
    # an order-5 window far into the take replaces the two cubic windows it overlaps
    bpy.ops.rotation_points.fit_taylor(joint="LeftKnee", dof=0, frame_start=5501, frame_end=5561, order=5)
    exps = ext.blender.expansions.stored_expansions(bpy.context.scene)
    (five,) = [e for e in exps if e.order == 5]
    assert len(exps) == 99
    assert worst([five], ext.core.maths.taylor.owned_frames([five], 120.0, 1.0)) < 0.01


def _misses(ext, arm, solved):
    """Per stored expansion: its largest miss of the baked channel over the frames it owns (degrees)
    and how many valid samples its window holds."""
    baked = ext.blender.expansions.baked_series(arm, solved)
    times = (np.asarray(solved.frames[0]) - solved.frames[0][0]) / 120.0
    exps = ext.blender.expansions.stored_expansions(bpy.context.scene)
    out = []
    for e in exps:
        v = baked[solved.figure.segments[e.segment].name][:, e.dof]
        inside = (times >= e.start) & (times <= e.end) & np.isfinite(v)
        out.append((float(np.abs(e(times[inside]) - v[inside]).max()), int(inside.sum()), e.order))
    return out


def test_whole_take_windows_halve_until_they_follow_the_bake(ext, scene_with_capture):
    """Every freedom of every joint over the whole take: with a 1 degree tolerance each window
    misses the bake by at most that, unless it is too short to halve; fixed windows miss more."""
    bpy.ops.rotation_points.solve()
    bpy.ops.rotation_points.bake(target='FIGURE')
    arm = bpy.data.objects["human16"]
    solved = _solved(ext)
    bpy.ops.rotation_points.fit_taylor(freedoms='ALL', whole_take=True, window=0.5, tolerance=0.0)
    fixed = _misses(ext, arm, solved)
    bpy.ops.rotation_points.show_motion(source='BAKE')
    bpy.ops.rotation_points.fit_taylor(freedoms='ALL', whole_take=True, window=0.5, tolerance=1.0)
    adapted = _misses(ext, arm, solved)
    assert max(m for m, _, _ in fixed) > 1.0 and len(adapted) > len(fixed)
    assert all(m <= 1.0 or n < 4 * (order + 1) for m, n, order in adapted)
    assert max(m for m, _, _ in adapted) <= 5.0


def test_exports_of_the_expansions_reimport_within_a_twentieth_of_a_degree(ext, scene_with_capture, tmp_path):
    bpy.ops.rotation_points.solve()
    bpy.ops.rotation_points.bake(target='FIGURE', limits='CLAMP')
    bpy.ops.rotation_points.fit_taylor(freedoms='ALL', whole_take=True, window=0.5)
    arm = bpy.data.objects["human16"]
    assert arm.animation_data.action.name.endswith(" Taylor")
    bpy.context.view_layer.objects.active = arm
    bpy.ops.rotation_points.export_bvh(filepath=str(tmp_path / "t.bvh"))
    bpy.ops.rotation_points.export_fbx(filepath=str(tmp_path / "t.fbx"))
    frames = [1, 137, 301, 599]

    def turns(ob):
        """{frame: {bone: rotation (3, 3) of the bone from frame 1}}: the same whatever the rest."""
        out = {}
        for f in frames:
            bpy.context.scene.frame_set(f)
            out[f] = {pb.name: np.array(pb.matrix.to_3x3().normalized()) for pb in ob.pose.bones}
        return {f: {n: M @ out[1][n].T for n, M in out[f].items()} for f in frames}

    want = turns(arm)
    before = set(bpy.data.objects)
    bpy.ops.import_anim.bvh(filepath=str(tmp_path / "t.bvh"), frame_start=1, use_fps_scale=False,
                            rotate_mode='NATIVE', axis_forward='Y', axis_up='Z')
    bvh = next(o for o in bpy.data.objects if o not in before and o.type == 'ARMATURE')
    before = set(bpy.data.objects)
    bpy.ops.import_scene.fbx(filepath=str(tmp_path / "t.fbx"), automatic_bone_orientation=False)
    fbx = next(o for o in bpy.data.objects if o not in before and o.type == 'ARMATURE')
    worst = 0.0
    for other in (bvh, fbx):
        got = turns(other)
        for f in frames:
            for name, R in got[f].items():
                # the angle of R^T W from |R^T W - I| = 2 sqrt(2) sin(angle / 2), well conditioned near 0
                gap = np.linalg.norm(R.T @ want[f][name] - np.eye(3))
                worst = max(worst, np.degrees(2 * np.arcsin(min(gap / np.sqrt(8), 1.0))))
    assert worst < 0.05


def test_a_solve_belongs_to_its_file_and_takes(ext, core_mods, tmp_path):
    """Solve a 300-frame take, start a new file, import a 500-frame take and bake: the old solve
    is not used; Solve, and the bake has 500 frames."""
    synthetic_take(core_mods, tmp_path / "short.c3d", 300, 1)
    synthetic_take(core_mods, tmp_path / "long.c3d", 500, 2)
    import_both(tmp_path / "short.c3d")
    bpy.ops.rotation_points.solve()
    bpy.ops.wm.read_homefile(use_empty=True)
    import_both(tmp_path / "long.c3d")
    with pytest.raises(RuntimeError) as info:
        bpy.ops.rotation_points.bake(target='NEW')
    assert str(info.value) == ("Operator bpy.ops.rotation_points.bake.poll() no current solve of the scene's "
                               "takes: press Solve (none yet, the takes changed, or the file was opened since "
                               "the last one)")
    bpy.ops.rotation_points.solve()
    bpy.ops.rotation_points.bake(target='NEW')
    q = keys(fcurve(bpy.data.objects["long Skeleton"], ext, 'pose.bones["LeftShin"].rotation_quaternion', 0))
    assert len(q) == 500


def test_takes_stay_in_memory_and_a_changed_file_is_told(ext, core_mods, tmp_path):
    """The samples are kept from the import: the solve does not need the file. Once the file is
    opened again (memory dropped), a C3D changed since its import is refused, naming it."""
    path = tmp_path / "walk.c3d"
    synthetic_take(core_mods, path, 300, 4)
    import_both(path)
    path.unlink()
    bpy.ops.rotation_points.solve()                 # from memory
    synthetic_take(core_mods, path, 310, 5)         # another capture under the same name
    state = importlib.import_module(f"{ext.__name__}.blender.state")
    state.forget()                                  # what opening the .blend again does
    with pytest.raises(RuntimeError) as info:
        bpy.ops.rotation_points.solve()
    assert str(info.value) == (f"Error: {path}: the take 'walk' changed on disk since it was imported; "
                               "import it again\n")
    with pytest.raises(RuntimeError) as info:
        bpy.ops.rotation_points.bake(target='NEW')
    assert str(info.value).startswith("Operator bpy.ops.rotation_points.bake.poll() no current solve of the "
                                      "scene's takes")


def _solved_gappy_take(core_mods, tmp_path):
    """(figure, capture) of a 600-frame take whose left shin markers are missing for 1.5 s (frames
    241-420), imported with the figure and solved."""
    fig = core_mods["atm"].read(ASSETS / "human16.atm")
    ms = core_mods["markerset"].read(ASSETS / "cmu41.txt")
    cap, _ = core_mods["synth"].figure_capture(fig, ms, frames=600, seed=3)
    pos = cap.positions.copy()
    for label in ("LSHN", "LANK"):
        pos[240:420, cap.labels.index(label)] = np.nan
    core_mods["c3d"].write(tmp_path / "gappy.c3d", core_mods["c3d"].Capture(cap.labels, pos, rate=cap.rate))
    import_both(tmp_path / "gappy.c3d")
    bpy.ops.rotation_points.solve()
    return fig, cap


def test_a_whole_take_fit_skips_windows_inside_gaps(ext, core_mods, tmp_path):
    """The left shin's markers missing for 1.5 s: the knee's windows there are skipped and
    counted, the others fitted; never fatal."""
    fig, cap = _solved_gappy_take(core_mods, tmp_path)
    bpy.ops.rotation_points.bake(target='FIGURE')
    expansions = importlib.import_module(f"{ext.__name__}.blender.expansions")
    solved = _solved(ext)
    reports, warnings = expansions.fit(bpy.context, solved, bpy.data.objects["human16"], [("LeftShin", 0)], 1, 60,
                                       whole_take=True, window=0.5)
    skipped = [w for w in warnings if "inside gaps skipped" in w]
    assert len(skipped) == 1 and skipped[0].startswith("LeftShin freedom 0: ")
    assert len(reports) >= 5 and all(not (2.0 < r.expansion.start < 3.5) for r in reports)


def test_bake_new_bridges_a_bone_through_its_gap(ext, core_mods, tmp_path):
    """The left shin's markers missing for 1.5 s: Bake New keys every frame, the shin turning through
    the gap from its last pose before it to its first after it at an even rate (Blender's own
    Quaternion.slerp is the second method), and every head with a solved centre still on it."""
    from mathutils import Quaternion
    fig, cap = _solved_gappy_take(core_mods, tmp_path)
    bpy.ops.rotation_points.bake(target='NEW')
    arm = bpy.data.objects["gappy Skeleton"]
    solved = _solved(ext)
    shin = fig.segment("LeftShin").index
    seen = np.isfinite(solved.solution.takes[0].axes[:, shin]).all(axis=(1, 2))
    gap = np.flatnonzero(~seen)
    assert 150 < len(gap) < 200 and np.array_equal(gap, np.arange(gap[0], gap[-1] + 1))
    q = np.stack([keys(fcurve(arm, ext, 'pose.bones["LeftShin"].rotation_quaternion', i))[:, 1] for i in range(4)], 1)
    assert len(q) == cap.n_frames
    before, after = Quaternion(q[gap[0] - 1]), Quaternion(q[gap[-1] + 1])
    span = gap[-1] + 2 - gap[0]
    for k, f in enumerate(gap, start=1):
        want = np.array(before.slerp(after, k / span))
        assert min(np.abs(q[f] - want).max(), np.abs(q[f] + want).max()) < 1e-5, (f, q[f], want)
    # through the gap the shin stays on the knee the thigh carries
    worst = _evaluated(ext, arm, solved, every=23, counts=lambda f, name: seen[f] or name == "LeftShin")[0]
    assert worst < 1e-5


def test_a_fit_that_fails_leaves_the_bake_shown_and_no_expansions(ext, scene_with_capture):
    bpy.ops.rotation_points.solve()
    bpy.ops.rotation_points.bake(target='FIGURE')
    arm = bpy.data.objects["human16"]
    bake = arm.animation_data.action
    actions = sorted(a.name for a in bpy.data.actions)
    with pytest.raises(RuntimeError) as err:
        bpy.ops.rotation_points.fit_taylor(joint="LeftKnee", freedoms='JOINT', frame_start=1, frame_end=2, order=3)
    assert str(err.value) == "Error: the window 0-0.00833333 s holds 2 valid samples; order 3 needs 4\n"
    assert arm.animation_data.action == bake and sorted(a.name for a in bpy.data.actions) == actions
    assert ext.blender.expansions.stored_expansions(bpy.context.scene) == []


def test_numbered_markers_solve_from_the_motion_and_save_what_was_found(ext, core_mods, tmp_path):
    """A take whose labels are M01..M41 in random order: Solve finds the segments from the motion,
    the panel's text lists them, Save Correlation (From Motion) writes the correlation and its
    marker set, and solving through that file gives the same centres; Bake Figure follows."""
    from dataclasses import replace
    fig = core_mods["atm"].read(ASSETS / "human16.atm")
    ms = core_mods["markerset"].read(ASSETS / "cmu41.txt")
    cap, _ = core_mods["synth"].figure_capture(fig, ms, frames=1500, seed=5)
    order = np.random.default_rng(5).permutation(len(cap.labels))
    numbered = replace(cap, labels=tuple(f"M{order[i] + 1:02d}" for i in range(len(cap.labels))))
    core_mods["c3d"].write(tmp_path / "numbered.c3d", numbered)
    import_both(tmp_path / "numbered.c3d")
    bpy.ops.rotation_points.solve()
    solved = _solved(ext)
    assert solved.solution.found is not None and solved.markerset is solved.solution.used_markerset
    text = bpy.context.scene["rotation_points_found"].split("\n")
    assert text[0] == solved.solution.matched
    assert text[1:] == ext.core.maths.discovery.lines(solved.solution.found)
    truth = {m.label: m.segment for m in ms.markers}
    by_number = dict(zip(numbered.labels, cap.labels))
    assert {by_number[lbl]: seg for seg, lbls in solved.solution.found["segments"].items() for lbl in lbls} == truth
    first = {j.name: np.array(j.center) for j in bpy.context.scene.rotation_points.joints if j.solved}
    bpy.ops.rotation_points.save_correlation(filepath=str(tmp_path / "found.txt"), from_motion=True)
    assert (tmp_path / "found.txt").read_text().startswith("41 WANDS\nMARKERSET found.markerset.txt\n")
    assert (tmp_path / "found.markerset.txt").is_file()
    bpy.ops.rotation_points.load_correlation(filepath=str(tmp_path / "found.txt"), markerset_dir=str(tmp_path))
    bpy.context.scene.rotation_points.markerset_dir = str(tmp_path)
    bpy.ops.rotation_points.solve(correlation=str(tmp_path / "found.txt"), markerset_dir=str(tmp_path))
    again = {j.name: np.array(j.center) for j in bpy.context.scene.rotation_points.joints if j.solved}
    assert again.keys() == first.keys()
    assert all(np.allclose(again[k], first[k], atol=1e-9) for k in first)
    assert "rotation_points_found" not in bpy.context.scene
    bpy.ops.rotation_points.bake(target='FIGURE')


def test_a_walk_solved_as_its_lower_body_saves_the_lower_body(ext, core_mods, tmp_path):
    """A numbered walk with 15 mm of thigh soft tissue whose upper body the motion cannot tell
    apart: Solve gives the pelvis and legs alone and says why, the panel's text says so, and Save
    Correlation (From Motion) writes what was solved: the legs' markers on their segments, the rest
    unknown; solving through that file gives the same centres."""
    from dataclasses import replace
    fig = core_mods["atm"].read(ASSETS / "human16.atm")
    ms = core_mods["markerset"].read(ASSETS / "cmu41.txt")
    subject = core_mods["subjects"].make_subject(fig, ms, seed=5, proportions=0.05, placement=0.01)
    cap, _ = core_mods["subjects"].subject_capture(subject, frames=5000, seed=5, thigh_sta=0.015, gaps=0.02,
                                                   motion="gait")
    order = np.random.default_rng(5).permutation(len(cap.labels))
    numbered = replace(cap, labels=tuple(f"M{order[i] + 1:02d}" for i in range(len(cap.labels))))
    core_mods["c3d"].write(tmp_path / "walk.c3d", numbered)
    import_both(tmp_path / "walk.c3d")
    bpy.ops.rotation_points.solve()
    found = _solved(ext).solution.found
    assert found["part"] == "lower body"
    assert _solved(ext).solution.warnings[0].startswith(
        "the segments found from the motion are uncertain (confidence low): the lower body alone was laid and solved")
    text = bpy.context.scene["rotation_points_found"].split("\n")
    assert f"set aside, only the lower body laid (left out): {', '.join(found['set_aside'])}" in text
    first = {j.name: np.array(j.center) for j in bpy.context.scene.rotation_points.joints if j.solved}
    assert {"LeftKnee", "RightAnkle"} <= first.keys() and "LeftElbow" not in first
    bpy.ops.rotation_points.save_correlation(filepath=str(tmp_path / "found.txt"), from_motion=True)
    correlation = importlib.import_module(f"{ext.__name__}.core.formats.correlation")
    pairs = {left: right for left, right, _ in correlation.read(tmp_path / "found.txt").pairs}
    assert {left for left, right in pairs.items() if right is not None} == {
        label for laid in found["segments"].values() for label in laid}
    bpy.ops.rotation_points.solve(correlation=str(tmp_path / "found.txt"), markerset_dir=str(tmp_path))
    again = {j.name: np.array(j.center) for j in bpy.context.scene.rotation_points.joints if j.solved}
    assert again.keys() == first.keys()
    assert all(np.allclose(again[k], first[k], atol=1e-5) for k in first)


def test_an_upper_body_study_solved_from_the_motion_saves_and_bakes_it(ext, core_mods, tmp_path):
    """A numbered take of the chest, head and arms alone (no pelvis or leg markers): Solve lays
    the upper body alone and says why, the panel's text says so, Save Correlation (From Motion)
    writes every marker on its segment, solving through that file gives the same centres, and
    Bake Figure keys the upper body's bones."""
    from dataclasses import replace
    fig = core_mods["atm"].read(ASSETS / "human16.atm")
    ms = core_mods["markerset"].read(ASSETS / "cmu41.txt")
    subject = core_mods["subjects"].make_subject(fig, ms, seed=4, proportions=0.05, placement=0.01)
    cap, _ = core_mods["subjects"].subject_capture(subject, frames=5000, seed=4, gaps=0.02, motion="random")
    segment = {m.label: m.segment for m in ms.markers}
    legs = {"Hips", "LeftThigh", "LeftShin", "LeftFoot", "RightThigh", "RightShin", "RightFoot"}
    keep = [k for k, label in enumerate(cap.labels) if segment[label] not in legs]
    order = np.random.default_rng(4).permutation(len(keep))
    upper = replace(cap, labels=tuple(f"M{order[i] + 1:02d}" for i in range(len(keep))),
                    positions=cap.positions[:, keep], residuals=cap.residuals[:, keep],
                    camera_masks=cap.camera_masks[:, keep])
    core_mods["c3d"].write(tmp_path / "upper.c3d", upper)
    import_both(tmp_path / "upper.c3d")
    bpy.ops.rotation_points.solve()
    found = _solved(ext).solution.found
    assert found["part"] == "upper body" and found["set_aside"] == []
    assert _solved(ext).solution.warnings[0].startswith(
        "the segments found from the motion are uncertain (confidence low): the upper body alone was laid and solved")
    text = bpy.context.scene["rotation_points_found"].split("\n")
    assert " of the upper body " in text[0]
    by_number = dict(zip(upper.labels, (cap.labels[k] for k in keep)))
    assert {by_number[lbl]: seg for seg, lbls in found["segments"].items() for lbl in lbls} == {
        cap.labels[k]: segment[cap.labels[k]] for k in keep}
    first = {j.name: np.array(j.center) for j in bpy.context.scene.rotation_points.joints if j.solved}
    assert {"UpperNeck", "LeftElbow", "RightWrist"} <= first.keys() and "LeftKnee" not in first
    bpy.ops.rotation_points.save_correlation(filepath=str(tmp_path / "found.txt"), from_motion=True)
    correlation = importlib.import_module(f"{ext.__name__}.core.formats.correlation")
    pairs = {left: right for left, right, _ in correlation.read(tmp_path / "found.txt").pairs}
    assert {left for left, right in pairs.items() if right is not None} == set(upper.labels)
    bpy.ops.rotation_points.solve(correlation=str(tmp_path / "found.txt"), markerset_dir=str(tmp_path))
    again = {j.name: np.array(j.center) for j in bpy.context.scene.rotation_points.joints if j.solved}
    assert again.keys() == first.keys()
    assert all(np.allclose(again[k], first[k], atol=1e-5) for k in first)
    bpy.ops.rotation_points.bake(target='FIGURE')
    arm = bpy.data.objects["human16"]
    keyed = {fc.data_path.split('"')[1] for fc in ext.blender.anim.fcurve_list(arm)
             if fc.data_path.startswith("pose.bones")}
    assert {"Hips", "Chest", "Head", "LeftUpperArm", "LeftForearm", "RightHand"} <= keyed
    # the unmarked pelvis carries the chest, which turns nowhere of its own; every solved centre is
    # a bone's head (the chest's: the figure's waist in the chest's own frame)
    for f in (1, 1700, 4999):
        bpy.context.scene.frame_set(f)
        turn = arm.pose.bones["Chest"].matrix_basis.to_quaternion()
        assert abs(abs(turn.w) - 1.0) < 1e-6, (f, turn)
    seen = np.isfinite(upper.positions).all(axis=(1, 2))
    head, angle = _evaluated(ext, arm, _solved(ext), every=97, counts=lambda f, name: seen[f])
    assert head < 0.001 and angle < 2.0


def test_a_static_trial_calibrates_the_clusters_found_in_a_walk(ext, core_mods, tmp_path):
    """A walk of technical clusters (labels no set names) and its static trial with landmarks,
    imported as two takes: Solve lists each segment's landmarks in the panel's text, Save
    Correlation (From Motion) writes them under their capture labels, and solving through that
    file gives the same centres."""
    clusters = importlib.import_module(f"{ext.__name__}.core.synthetic.clusters")
    fig = core_mods["atm"].read(ASSETS / "human16.atm")
    ms, walk_labels = clusters.with_clusters(core_mods["markerset"].read(ASSETS / "landmarks_lowerbody.txt"))
    subject = core_mods["subjects"].make_subject(fig, ms, seed=1, proportions=0.05, placement=0.01)
    walk, _ = core_mods["subjects"].subject_capture(subject, frames=1500, seed=1, motion="gait")
    static, _ = core_mods["subjects"].subject_capture(subject, frames=240, seed=2, motion="static")
    walk = clusters.walk_take(walk, walk_labels)
    core_mods["c3d"].write(tmp_path / "walk.c3d", walk)
    core_mods["c3d"].write(tmp_path / "static.c3d", static)
    import_both(tmp_path / "walk.c3d")
    bpy.ops.rotation_points.import_c3d(filepath=str(tmp_path / "static.c3d"))
    bpy.ops.rotation_points.solve()
    found = _solved(ext).solution.found
    assert found["landmarks"]["LeftThigh"] == ["LGRT", "LTHI", "LKNE", "LMKN"]
    text = bpy.context.scene["rotation_points_found"].split("\n")
    assert "LeftThigh: LTH1, LTH2, LTH3, LTH4; landmarks from another take: LGRT, LTHI, LKNE, LMKN" in text
    first = {j.name: np.array(j.center) for j in bpy.context.scene.rotation_points.joints if j.solved}
    bpy.ops.rotation_points.save_correlation(filepath=str(tmp_path / "found.txt"), from_motion=True)
    correlation = importlib.import_module(f"{ext.__name__}.core.formats.correlation")
    pairs = {left: right for left, right, _ in correlation.read(tmp_path / "found.txt").pairs}
    assert pairs["LMKN"] == "LMKN" and pairs["LTH1"] == "LTH1"
    bpy.ops.rotation_points.solve(correlation=str(tmp_path / "found.txt"), markerset_dir=str(tmp_path))
    again = {j.name: np.array(j.center) for j in bpy.context.scene.rotation_points.joints if j.solved}
    assert again.keys() == first.keys()
    # the places are written to six significant digits: the centres agree within 0.01 mm
    assert all(np.allclose(again[k], first[k], atol=1e-5) for k in first)


def test_a_y_up_lab_stated_by_its_screen_axes_is_found_upright_in_the_scene(ext, core_mods, tmp_path):
    """A numbered take from a lab whose Y is up, as its POINT:X_SCREEN/Y_SCREEN say: the import
    turns it upright, and the segments found from the motion are the labels' (the lab's axes are
    not applied twice)."""
    from dataclasses import replace
    fig = core_mods["atm"].read(ASSETS / "human16.atm")
    ms = core_mods["markerset"].read(ASSETS / "cmu41.txt")
    cap, _ = core_mods["synth"].figure_capture(fig, ms, frames=1500, seed=5)
    order = np.random.default_rng(5).permutation(len(cap.labels))
    turn = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])       # lab = turn @ Z-up world
    lab = replace(cap, labels=tuple(f"M{order[i] + 1:02d}" for i in range(len(cap.labels))),
                  positions=cap.positions @ turn.T, parameters={"POINT": {"X_SCREEN": "+X", "Y_SCREEN": "+Y"}})
    core_mods["c3d"].write(tmp_path / "lab.c3d", lab)
    import_both(tmp_path / "lab.c3d")
    bpy.ops.rotation_points.solve()
    found = _solved(ext).solution.found
    truth = {m.label: m.segment for m in ms.markers}
    by_number = dict(zip(lab.labels, cap.labels))
    assert {by_number[lbl]: seg for seg, lbls in found["segments"].items() for lbl in lbls} == truth
