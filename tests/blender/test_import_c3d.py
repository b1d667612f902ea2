"""rotation_points.import_c3d: empties, keys, gaps, options, several files, errors."""

import bpy
import numpy as np
import pytest
from helpers import fcurve, keys, reports_error, snapshot, world_locations
from rig import ASSETS


def _write(ext, tmp_path, name="take.c3d", **kw):
    from fixtures_blender import sample_capture
    cap = sample_capture(ext, **kw)
    path = tmp_path / name
    ext.core.formats.c3d.write(path, cap)
    return path, ext.core.formats.c3d.read(path)


def _by_label(coll_name):
    return {ob["c3d_label"]: ob for ob in bpy.data.collections[coll_name].objects if "c3d_label" in ob}


def test_cmu_capture_matches_core(ext, shared_c3d):
    path = shared_c3d / "cmu_85_12.c3d"
    bpy.ops.rotation_points.import_c3d(filepath=str(path))
    cap = ext.core.formats.c3d.read(path)
    coll = bpy.data.collections["cmu_85_12"]
    assert len(coll.objects) == cap.n_markers == 41
    assert coll["c3d_rate"] == 120.0 and coll["c3d_frames"] == 4499 and coll["c3d_units"] == "mm"
    assert coll["c3d_processor"] == "intel" and coll["c3d_source"] == str(path)
    scene = bpy.context.scene
    assert scene.render.fps / scene.render.fps_base == pytest.approx(120.0)
    assert (scene.frame_start, scene.frame_end) == (1, 4499)
    by_label = _by_label("cmu_85_12")
    obs = [by_label[label] for label in cap.labels]
    for k, ob in enumerate(obs):
        assert ob.name == cap.labels[k].split(":")[-1]
        assert len(fcurve(ob, ext, "location", 0).keyframe_points) == int(cap.valid[:, k].sum())
    matrix, _ = ext.core.formats.axes.capture_matrix(cap.parameters)
    frames = [1, 2, 1000, 2250, 4499]
    got = world_locations(obs, frames)
    want = cap.positions[[f - 1 for f in frames]] @ matrix.T
    assert np.allclose(got, want, atol=1e-5)


def test_gaps_have_no_keys_and_valid_is_keyed(ext, tmp_path):
    path, cap = _write(ext, tmp_path)
    bpy.ops.rotation_points.import_c3d(filepath=str(path), hide_invalid=True)
    k = 2  # the fixture's marker with a gap over frames 10..19
    ob = _by_label("take")[cap.labels[k]]
    key_frames = keys(fcurve(ob, ext, "location", 0))[:, 0]
    assert not np.isin(np.arange(11, 21), key_frames).any()
    assert len(key_frames) == int(cap.valid[:, k].sum())
    valid_curve = fcurve(ob, ext, '["valid"]')
    assert {kp.interpolation for kp in valid_curve.keyframe_points} == {'CONSTANT'}
    hide = fcurve(ob, ext, "hide_viewport")
    for frame in range(1, cap.n_frames + 1):
        assert valid_curve.evaluate(frame) == pytest.approx(float(cap.valid[frame - 1, k]))
        assert hide.evaluate(frame) == pytest.approx(float(not cap.valid[frame - 1, k]))
    assert fcurve(_by_label("take")[cap.labels[0]], ext, "hide_render") is not None


def test_subject_prefix_kept(ext, tmp_path):
    path, cap = _write(ext, tmp_path)
    bpy.ops.rotation_points.import_c3d(filepath=str(path))
    ob = bpy.data.objects["M0"]
    assert ob["subject"] == "Sub" and ob["c3d_label"] == "Sub:M0"


def test_scene_rate_kept_places_keys_at_capture_times(ext, tmp_path):
    path, cap = _write(ext, tmp_path)
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 24, 1.0
    bpy.ops.rotation_points.import_c3d(filepath=str(path), use_scene_rate=False, start_frame=10)
    assert scene.render.fps == 24
    ob = _by_label("take")[cap.labels[0]]
    frames = keys(fcurve(ob, ext, "location", 0))[:, 0]
    valid = np.flatnonzero(cap.valid[:, 0])
    assert np.allclose(frames, 10 + valid * 24 / 120.0, atol=1e-4)


def test_units_rate_scale_start_and_axes(ext, tmp_path):
    path, cap = _write(ext, tmp_path)
    bpy.ops.rotation_points.import_c3d(filepath=str(path), units='FT', rate=50.0, rate_scale=2.0,
                                       global_scale=2.0, start_frame=5, use_screen_axes=False,
                                       axis_forward='Z', axis_up='Y')
    scene = bpy.context.scene
    assert scene.render.fps / scene.render.fps_base == pytest.approx(100.0)
    assert scene.frame_start == 5 and scene.frame_end == 5 + cap.n_frames - 1
    ob = _by_label("take")[cap.labels[0]]
    got = world_locations([ob], [5])[0, 0]
    lab = cap.positions[0, 0] / 1e-3 * 0.3048 * 2.0
    from bpy_extras.io_utils import axis_conversion
    want = np.array(axis_conversion(from_forward='Z', from_up='Y').to_3x3()) @ lab
    assert np.allclose(got, want, atol=1e-4)
    assert np.isclose(want[2], lab[1])  # the file's +Y is Blender's up


def test_residual_limit(ext, tmp_path):
    path, cap = _write(ext, tmp_path)
    bpy.ops.rotation_points.import_c3d(filepath=str(path), residual_limit=0.001)
    limited = cap.with_residual_limit(float(np.float32(0.001)))  # the property is single precision
    for k, label in enumerate(cap.labels):
        count = len(fcurve(_by_label("take")[label], ext, "location", 0).keyframe_points)
        assert count == int(limited.valid[:, k].sum())
    assert limited.valid.sum() < cap.valid.sum()


def test_analog_and_events(ext, tmp_path):
    path, cap = _write(ext, tmp_path)
    bpy.ops.rotation_points.import_c3d(filepath=str(path), import_analog=True)
    analog = bpy.data.objects["Analog"]
    assert analog.users_collection[0].name == "take"
    fc = fcurve(analog, ext, '["ch1"]')
    values = keys(fc)
    assert len(values) == cap.analog.shape[0]
    assert np.allclose(values[:, 1], cap.analog[:, 1], atol=1e-5)
    assert np.allclose(values[:4, 0], 1 + np.arange(4) / 4)
    markers = sorted((m.frame, m.name) for m in bpy.context.scene.timeline_markers)
    # 0.05 s after frame 1 of the recording; the take starts at frame 7 (0.05 s = frame 7's time)
    assert markers[0] == (1, "Left Foot Strike")
    assert len(markers) == 2


def test_analog_off_by_default(ext, tmp_path):
    path, _ = _write(ext, tmp_path)
    bpy.ops.rotation_points.import_c3d(filepath=str(path), import_events=False)
    assert "Analog" not in bpy.data.objects
    assert len(bpy.context.scene.timeline_markers) == 0


def test_several_files(ext, tmp_path):
    a, _ = _write(ext, tmp_path, "a.c3d")
    b, _ = _write(ext, tmp_path, "b.c3d", seed=5)
    bpy.ops.rotation_points.import_c3d(directory=str(tmp_path), files=[{"name": "a.c3d"}, {"name": "b.c3d"}])
    assert {"a", "b"} <= set(bpy.data.collections.keys())
    assert len(bpy.data.collections["a"].objects) == len(bpy.data.collections["b"].objects) == 5


def test_bad_file_leaves_scene_as_it_was(ext, tmp_path):
    good, _ = _write(ext, tmp_path, "good.c3d")
    bad = tmp_path / "bad.c3d"
    bad.write_bytes(b"\x02\x51" + bytes(2000))
    before = snapshot()
    with reports_error(f"{bad}: byte 1: the C3D key 0x50 (80), got 81"):
        bpy.ops.rotation_points.import_c3d(directory=str(tmp_path),
                                           files=[{"name": "good.c3d"}, {"name": "bad.c3d"}])
    assert snapshot() == before


def test_failure_while_building_rolls_back(ext, tmp_path, monkeypatch):
    path, _ = _write(ext, tmp_path)
    bpy.context.scene.timeline_markers.new("keep", frame=3)
    before = snapshot()
    calls = []

    def fail_on_third(ob, *args):
        calls.append(ob.name)
        if len(calls) == 3:
            raise ext.core.errors.CoreError("simulated failure")
        return original(ob, *args)

    original = ext.blender.markers._animate_marker
    monkeypatch.setattr(ext.blender.markers, "_animate_marker", fail_on_third)
    with reports_error("simulated failure"):
        bpy.ops.rotation_points.import_c3d(filepath=str(path))
    assert len(calls) == 3
    assert snapshot() == before


def test_loader_reports_warnings(ext, shared_c3d):
    _, warnings = ext.blender.markers.load(bpy.context, str(shared_c3d / "ezc3dtf_Optotrak.c3d"))
    assert any("claims 1149 frames but holds 29" in w for w in warnings)
    assert any("Optotrak" in w for w in warnings)


def test_operator_supports_undo_and_presets():
    op = bpy.types.ROTATION_POINTS_OT_import_c3d
    assert {'REGISTER', 'UNDO'} <= set(op.bl_options)


def test_model_outputs_are_not_shown_as_markers(ext, shared_c3d):
    """Sample23 stores Plug-in Gait's moments, angles and bone points as C3D points: quantities
    are hidden (their values are not places), model points drawn as axes, markers as spheres;
    motion paths are drawn for markers only."""
    path = shared_c3d / "c3dio_Sample23_Vicon_analysis.c3d"
    bpy.ops.rotation_points.import_c3d(filepath=str(path))
    by_label = _by_label("c3dio_Sample23_Vicon_analysis")
    moment, angle, bone, marker = (by_label[k] for k in ("LHipMoment", "LHipAngles", "LFEP", "LASI"))
    assert (moment["c3d_kind"], angle["c3d_kind"], bone["c3d_kind"], marker["c3d_kind"]) == (
        "moment", "angle", "model", "marker")
    cap = ext.core.formats.c3d.read(path)
    seen = int(np.flatnonzero(cap.valid[:, cap.labels.index("LASI")] & cap.valid[:, cap.labels.index("LFEP")])[0])
    bpy.context.scene.frame_set(seen + 1)      # markers are hidden only during their gaps
    assert moment.hide_viewport and moment.hide_render and angle.hide_viewport
    assert not bone.hide_viewport and bone.empty_display_type == 'PLAIN_AXES'
    assert not marker.hide_viewport and marker.empty_display_type == 'SPHERE'
    import importlib
    display = importlib.import_module(f"{ext.__name__}.blender.display")
    assert sorted(ob["c3d_label"] for ob in display._markers(bpy.context.scene)) == sorted(
        lb for lb, kind in zip(ext.core.formats.c3d.read(path).labels, ext.core.formats.c3d.read(path).point_kinds)
        if kind == "marker")


def test_an_upside_down_capture_is_told(ext, tmp_path):
    """A Z-up capture carrying Qualisys's POINT:X_SCREEN -X / Y_SCREEN -Z lands below the floor
    through those axes: the import says so and how to override; with the axes that make it stand
    (Use Screen Axes off) nothing is said."""
    import importlib
    from dataclasses import replace

    synth, atm, markerset = (importlib.import_module(f"{ext.__name__}.core.{m}")
                             for m in ("synthetic.synth", "formats.atm", "formats.markerset"))
    fig = atm.read(ASSETS / "human16.atm")
    cap, _ = synth.figure_capture(fig, markerset.read(ASSETS / "cmu41.txt"), frames=60, seed=1)
    path = tmp_path / "qualisys.c3d"
    ext.core.formats.c3d.write(path, replace(cap, parameters={"POINT": {"X_SCREEN": "-X", "Y_SCREEN": "-Z"}}))
    _, warnings = ext.blender.markers.load(bpy.context, str(path))
    problem = [w for w in warnings if "seems upside down" in w]
    assert len(problem) == 1 and problem[0].startswith("qualisys: the capture seems upside down: most markers "
                                                       "lie below the floor (median height -")
    assert problem[0].endswith("with POINT:X_SCREEN '-X', Y_SCREEN '-Z'; import it again with Use Screen "
                               "Axes off and the Forward/Up axes that make it stand")
    import shutil
    again = tmp_path / "again.c3d"                # a file is imported into a scene once
    shutil.copy(path, again)
    _, warnings = ext.blender.markers.load(bpy.context, str(again), axis_matrix=np.eye(3))
    assert not any("seems" in w for w in warnings)
    sideways = replace(cap, positions=cap.positions[..., [2, 1, 0]], parameters={})   # height along X
    ext.core.formats.c3d.write(tmp_path / "side.c3d", sideways)
    _, warnings = ext.blender.markers.load(bpy.context, str(tmp_path / "side.c3d"))
    assert "side: the capture seems to lie on its side: the markers spread wider across the floor than upward " \
           "in most frames with POINT:X_SCREEN '+X', Y_SCREEN '+Z'; import it again with Use Screen Axes off " \
           "and the Forward/Up axes that make it stand" in warnings


def test_a_second_take_keeps_its_timing_and_the_scenes(ext, tmp_path):
    """A 120 Hz take sets the scene; a 50 Hz take imported next keeps the scene's rate and range
    and its own times (keys where its samples fall), and says so."""
    first, cap = _write(ext, tmp_path, "fast.c3d")
    bpy.ops.rotation_points.import_c3d(filepath=str(first))
    scene = bpy.context.scene
    setting = (scene.render.fps, scene.render.fps_base, scene.frame_start, scene.frame_end)
    from dataclasses import replace
    slow = tmp_path / "slow.c3d"
    ext.core.formats.c3d.write(slow, replace(cap, rate=50.0, analog=np.zeros((0, 0)), analog_labels=(), analog_units=(),
                                     analog_rate=0.0))
    _, warnings = ext.blender.markers.load(bpy.context, str(slow))
    assert (scene.render.fps, scene.render.fps_base, scene.frame_start, scene.frame_end) == setting
    assert "slow: 50 Hz differs from the scene's 120 fps; its keys are placed at its own times" in warnings
    ob = _by_label("slow")[cap.labels[0]]
    frames = keys(fcurve(ob, ext, "location", 0))[:, 0]
    valid = np.flatnonzero(cap.valid[:, 0])
    assert np.allclose(frames, 1 + valid * 120 / 50.0, atol=1e-4)


def test_a_file_is_never_imported_twice(ext, tmp_path):
    path, _ = _write(ext, tmp_path)
    bpy.ops.rotation_points.import_c3d(filepath=str(path))
    before = snapshot()
    with pytest.raises(RuntimeError) as info:
        bpy.ops.rotation_points.import_c3d(filepath=str(path))
    assert str(info.value) == (f"Error: {path}: already in the scene as the take 'take'; delete that collection "
                               "to import the file again\n")
    assert snapshot() == before


@pytest.mark.parametrize("gaps", ["HIDE", "HOLD", "BRIDGE"])
def test_gaps_look_like_gaps(ext, tmp_path, gaps):
    """By default a marker is hidden during its gap (viewport and render); HOLD keeps it where it
    was last seen; BRIDGE moves it straight across (the one choice that glides)."""
    path, cap = _write(ext, tmp_path)
    kwargs = {} if gaps == "HIDE" else {"gaps": gaps}
    bpy.ops.rotation_points.import_c3d(filepath=str(path), **kwargs)
    k = 2                                  # missing over frames 11..20 (indices 10..19)
    ob = _by_label("take")[cap.labels[k]]
    hide = fcurve(ob, ext, "hide_viewport")
    render = fcurve(ob, ext, "hide_render")
    matrix, _ = ext.core.formats.axes.capture_matrix(cap.parameters)
    last, after = cap.positions[9, k] @ matrix.T, cap.positions[20, k] @ matrix.T
    x = fcurve(ob, ext, "location", 0)
    if gaps == "HIDE":
        assert [hide.evaluate(f) for f in (10, 11, 20, 21)] == [0.0, 1.0, 1.0, 0.0]
        assert [render.evaluate(f) for f in (10, 15, 21)] == [0.0, 1.0, 0.0]
    else:
        assert hide is None and render is None
    if gaps == "HOLD":
        assert x.evaluate(15) == pytest.approx(last[0], abs=1e-6)
    if gaps == "BRIDGE":
        assert x.evaluate(15.5) == pytest.approx((last[0] + after[0]) / 2, abs=1e-6)
    # between samples Blender's default curve; across the gap what ``gaps`` says; through every sample
    modes = [kp.interpolation for kp in x.keyframe_points]
    assert modes[9] == {"HIDE": "BEZIER", "HOLD": "CONSTANT", "BRIDGE": "LINEAR"}[gaps]
    assert set(modes[:9] + modes[10:]) == {"BEZIER"}
    seen = np.flatnonzero(np.isfinite(cap.positions[:, k, 0]))
    got = [x.evaluate(float(f + 1)) for f in seen]
    np.testing.assert_allclose(got, (cap.positions[seen, k] @ matrix.T)[:, 0], atol=1e-6)
