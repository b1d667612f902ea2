"""Every operator is transactional: a failing call leaves every data block as it was."""

import bpy
import pytest
from helpers import reports_error, snapshot
from rig import ASSETS


def _full_snapshot():
    state = snapshot()
    scene = bpy.context.scene
    state["joints"] = [j.name for j in scene.rotation_points.joints]
    state["props"] = sorted(k for k in scene.keys())
    return state


NO_TAKE = "no capture in the scene: import a C3D file first"
NO_FIGURE = "no imported figure in the scene (Add Figure first)"
# operator, arguments, what its failure on an empty scene says, and whether its poll says it
# (the button is greyed out with that tooltip) or its run reports it
CALLS = [
    ("import_c3d", {"filepath": "/nonexistent/x.c3d"}, "/nonexistent/x.c3d: cannot read: No such file or directory",
     False),
    ("import_figure", {"filepath": "/nonexistent/x.atm"},
     "/nonexistent/x.atm: cannot read: No such file or directory", False),
    ("export_figure", {"filepath": "/tmp/rp_fail/x.atm"}, NO_FIGURE, True),
    ("solve", {}, NO_TAKE, True),
    ("save_correlation", {"filepath": "/tmp/rp_fail/c.txt"}, NO_TAKE, True),
    ("load_correlation", {"filepath": "/nonexistent/c.txt"},
     "/nonexistent/c.txt: cannot read: No such file or directory", False),
    ("bake", {"target": 'NEW'}, NO_TAKE, True),
    ("map_bones", {}, "no armature chosen: give armature=<object name>, or choose the Rig in the panel", False),
    ("save_bone_map", {"filepath": "/tmp/rp_fail/b.txt"},
     "no armature chosen: give armature=<object name>, or choose the Rig in the panel", False),
    ("fit_taylor", {"joint": "LeftKnee"}, NO_TAKE, True),
    ("show_motion", {"source": 'BAKE'}, NO_FIGURE, True),
    ("save_motion", {"filepath": "/tmp/rp_fail/m.txt"}, NO_FIGURE, True),
    ("load_motion", {"filepath": "/nonexistent/m.txt"}, NO_FIGURE, True),
    ("save_data", {"filepath": "/tmp/rp_fail/a.csv"}, NO_TAKE, True),
    ("export_bvh", {"filepath": "/tmp/rp_fail/a.bvh"}, "no armature to export: bake first", True),
    ("export_fbx", {"filepath": "/tmp/rp_fail/a.fbx"}, "no armature to export: bake first", True),
    ("export_c3d", {"filepath": "/tmp/rp_fail/a.c3d"}, NO_TAKE, True),
]


def _settings(ext):
    import importlib
    transaction = importlib.import_module(f"{ext.__name__}.blender.transaction")
    return transaction.snapshot_group(bpy.context.scene.rotation_points)


@pytest.mark.parametrize("touched", [False, True], ids=["fresh", "settings-read"])
@pytest.mark.parametrize("name,kwargs,message,by_poll", CALLS, ids=[c[0] for c in CALLS])
def test_failing_calls_change_nothing(ext, name, kwargs, message, by_poll, touched):
    """The failure says the message alone (no traceback), also once the panel has read the
    settings group (which made Blender 4.2-4.5 refuse to restore it), and nothing changed.
    Operators that cannot run are greyed out by their poll, saying why."""
    if touched:
        bpy.context.scene.rotation_points.taylor_order = 4
    before, settings = _full_snapshot(), _settings(ext)
    op = getattr(bpy.ops.rotation_points, name)
    assert op.poll() is not by_poll
    with pytest.raises(RuntimeError) as info:
        op(**kwargs)
    if by_poll:
        assert str(info.value) == f"Operator bpy.ops.rotation_points.{name}.poll() {message}"
    else:
        assert str(info.value) == f"Error: {message}\n"
    assert _full_snapshot() == before and _settings(ext) == settings


def test_every_operator_has_a_failing_call_above():
    assert sorted(c[0] for c in CALLS) == sorted(dir(bpy.ops.rotation_points))


def test_failing_export_keeps_the_old_file(ext, tmp_path, monkeypatch):
    import types
    target = tmp_path / "keep.bvh"
    target.write_text("old")
    bpy.ops.rotation_points.import_figure(filepath=str(ASSETS / "human16.atm"))
    bpy.context.view_layer.objects.active = bpy.data.objects["human16"]

    def boom(**kwargs):
        with open(kwargs["filepath"], "w") as fh:      # a half-written file, then a failure
            fh.write("HIERARCHY")
        raise ext.core.errors.CoreError("simulated exporter failure")

    fake = types.SimpleNamespace(ops=types.SimpleNamespace(export_anim=types.SimpleNamespace(bvh=boom)), app=bpy.app)
    monkeypatch.setattr(ext.blender.exports, "bpy", fake)
    with reports_error("simulated exporter failure"):
        bpy.ops.rotation_points.export_bvh(filepath=str(target))
    assert target.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["keep.bvh"]


STATES = ("import", "solve", "bake", "fit")


def _worked_in(ext, tmp_path, upto):
    """A scene worked in up to ``upto``: figure and capture imported, then solved, baked, fitted."""
    import importlib
    synth, atm, markerset, c3d = (importlib.import_module(f"{ext.__name__}.core.{m}")
                                  for m in ("synthetic.synth", "formats.atm", "formats.markerset", "formats.c3d"))
    fig = atm.read(ASSETS / "human16.atm")
    cap, _ = synth.figure_capture(fig, markerset.read(ASSETS / "cmu41.txt"), frames=120, seed=7)
    c3d.write(tmp_path / "walk.c3d", cap)
    bpy.ops.rotation_points.import_figure(filepath=str(ASSETS / "human16.atm"))
    bpy.ops.rotation_points.import_c3d(filepath=str(tmp_path / "walk.c3d"))
    steps = STATES.index(upto)
    if steps >= 1:
        bpy.ops.rotation_points.solve()
    if steps >= 2:
        bpy.ops.rotation_points.bake(target='FIGURE')
    if steps >= 3:
        bpy.ops.rotation_points.fit_taylor(joint="LeftKnee", frame_start=1, frame_end=60)


def test_a_failed_rebake_keeps_the_previous_animation(ext, tmp_path, monkeypatch):
    """A second bake onto the figure that fails half way (after it assigned its new action and
    set the calibration) leaves the first bake's action, calibration and selection, and no
    orphan action."""
    import importlib
    _worked_in(ext, tmp_path, "bake")                   # baked with calibration REFERENCE
    arm = bpy.data.objects["human16"]
    first = arm.animation_data.action
    slot = getattr(arm.animation_data, "action_slot", None)
    for ob in bpy.context.view_layer.objects:
        ob.select_set(ob.name == "human16")
    bpy.context.view_layer.objects.active = arm
    before, settings = _full_snapshot(), _settings(ext)
    selected = sorted(ob.name for ob in bpy.context.view_layer.objects if ob.select_get())
    anim = importlib.import_module(f"{ext.__name__}.blender.anim")
    real = anim.write_keys
    calls = []

    def fail_later(*args, **kwargs):
        calls.append(1)
        if len(calls) > 5:
            raise ext.core.errors.CoreError("simulated failure while baking")
        return real(*args, **kwargs)
    monkeypatch.setattr(anim, "write_keys", fail_later)
    with pytest.raises(RuntimeError) as info:
        bpy.ops.rotation_points.bake(target='FIGURE', calibration='FIGURE')
    assert str(info.value) == "Error: simulated failure while baking\n" and len(calls) == 6
    assert arm.animation_data.action == first and arm["rp_calibration"] == "REFERENCE"
    assert getattr(arm.animation_data, "action_slot", None) == slot
    assert _full_snapshot() == before and _settings(ext) == settings
    assert sorted(ob.name for ob in bpy.context.view_layer.objects if ob.select_get()) == selected
    assert bpy.context.view_layer.objects.active == arm


@pytest.mark.parametrize("name", ["export_bvh", "export_fbx", "save_motion", "save_data", "export_c3d",
                                  "save_correlation", "export_figure"])
def test_write_errors_are_reports_naming_the_path(ext, tmp_path, name):
    """Writing below a file that is not a folder: the report names the path, nothing changed, and
    an export leaves the selection and active object as they were."""
    _worked_in(ext, tmp_path, "fit" if name == "save_motion" else "bake")
    arm = bpy.data.objects["human16"]
    marker = next(o for o in bpy.context.view_layer.objects if "c3d_label" in o)
    for ob in bpy.context.view_layer.objects:
        ob.select_set(ob == marker)
    bpy.context.view_layer.objects.active = arm if name in ("export_bvh", "export_fbx") else marker
    active = bpy.context.view_layer.objects.active
    (tmp_path / "plain").write_text("a file")
    target = tmp_path / "plain" / "out.txt"
    before, settings = _full_snapshot(), _settings(ext)
    with pytest.raises(RuntimeError) as info:
        getattr(bpy.ops.rotation_points, name)(filepath=str(target))
    assert str(info.value) == f"Error: {target}: cannot write: {tmp_path / 'plain'} is not a folder\n"
    assert _full_snapshot() == before and _settings(ext) == settings
    assert [o for o in bpy.context.view_layer.objects if o.select_get()] == [marker]
    assert bpy.context.view_layer.objects.active == active
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plain", "walk.c3d"]


def test_solving_and_baking_again_leave_no_orphans(ext, tmp_path):
    """The whole workflow twice on one take: the data-block counts after the second round are the
    counts after the first, no action is left without users, and one new armature is there."""
    _worked_in(ext, tmp_path, "import")
    counts = []
    for _ in range(2):
        bpy.ops.rotation_points.solve()
        bpy.ops.rotation_points.bake(target='FIGURE')
        bpy.ops.rotation_points.bake(target='FIGURE', calibration='FIGURE')
        bpy.ops.rotation_points.bake(target='NEW')               # replaces its earlier armature
        counts.append({name: len(getattr(bpy.data, name)) for name in ("objects", "actions", "collections",
                                                                           "armatures", "meshes")})
    assert counts[0] == counts[1]
    assert [a.name for a in bpy.data.actions if a.users == 0] == []
    assert [o.name for o in bpy.data.objects if o.get("rp_baked_from")] == ["walk Skeleton"]


def test_a_rebake_lets_the_earlier_bake_and_its_expansions_go(ext, tmp_path):
    """Fit Taylor keeps the bake and its expansions with fake users; baking again replaces both
    (same names, nothing left over), unless the user keeps an old bake with a fake user of their own."""
    _worked_in(ext, tmp_path, "import")
    bpy.ops.rotation_points.solve()
    arm = bpy.data.objects["human16"]

    def actions():
        return sorted(a.name for a in bpy.data.actions if "human16" in a.name)
    for _ in range(2):
        bpy.ops.rotation_points.bake(target='FIGURE')
        bpy.ops.rotation_points.fit_taylor(joint="LeftKnee", dof=0, frame_start=101, frame_end=161, order=3)
        assert actions() == ["walk|human16", "walk|human16 Taylor"]
        assert arm.animation_data.action.name == "walk|human16 Taylor"
    bpy.ops.rotation_points.bake(target='FIGURE')
    assert actions() == ["walk|human16"] and arm.animation_data.action.name == "walk|human16"
    assert not arm.animation_data.action.use_fake_user
    arm.animation_data.action.use_fake_user = True
    bpy.ops.rotation_points.bake(target='FIGURE')
    assert actions() == ["walk|human16", "walk|human16.001"]
    assert arm.animation_data.action.name == "walk|human16.001"


def _matrix_call(name, state, tmp_path):
    """(arguments, the exact failure text) of a failing call of ``name`` in a scene at ``state``."""
    below = tmp_path / "plain" / f"out.{name}"
    cannot_write = f"Error: {below}: cannot write: {tmp_path / 'plain'} is not a folder\n"
    missing = tmp_path / "missing.txt"
    cannot_read = f"Error: {missing}: cannot read: No such file or directory\n"
    no_solve = (f"Operator bpy.ops.rotation_points.{name}.poll() no current solve of the scene's takes: press "
                "Solve (none yet, the takes changed, or the file was opened since the last one)")
    solved = state != "import"
    table = {
        "import_c3d": ({"filepath": str(missing)}, cannot_read),
        "import_figure": ({"filepath": str(tmp_path / "missing.atm")},
                          f"Error: {tmp_path / 'missing.atm'}: cannot read: No such file or directory\n"),
        "export_figure": ({"filepath": str(below)}, cannot_write),
        "solve": ({"correlation": str(missing)}, cannot_read),
        "save_correlation": ({"filepath": str(below)}, cannot_write),
        "load_correlation": ({"filepath": str(missing)}, cannot_read),
        "bake": ({"take": 7}, "Error: take 7 does not exist; the solve has 1\n" if solved else no_solve),
        "map_bones": ({"armature": "Nobody"}, "Error: no armature named 'Nobody' (give armature=<an armature "
                                              "object's name>)\n"),
        "save_bone_map": ({"filepath": str(below), "armature": "human16"}, cannot_write),
        "fit_taylor": ({"joint": "Nope"}, "Error: no joint 'Nope' in the solution\n" if solved else no_solve),
        "show_motion": ({"source": 'TAYLOR'}, "Error: no expansions fitted over 'walk|human16': Fit Taylor first\n")
        if state == "bake" else ({"source": 'BAKE'}, "Error: the figure 'human16' shows no motion: bake or fit first\n")
        if state in ("import", "solve") else None,
        "save_motion": ({"filepath": str(below)}, cannot_write if state == "fit" else
                        "Error: no Taylor expansions to save: fit some first\n"),
        "load_motion": ({"filepath": str(missing)}, cannot_read),
        "save_data": ({"filepath": str(below)}, cannot_write if solved else no_solve),
        "export_bvh": ({"filepath": str(below)}, cannot_write),
        "export_fbx": ({"filepath": str(below)}, cannot_write),
        "export_c3d": ({"filepath": str(below)}, cannot_write if solved else no_solve),
    }
    return table[name]


# (operator, state) with no failing call: after a fit, Show Motion switches either way.
NO_FAILURE = {("show_motion", "fit")}


@pytest.mark.parametrize("state,name", [(s, c[0]) for c in CALLS for s in STATES if (c[0], s) not in NO_FAILURE])
def test_failures_in_a_worked_in_scene(ext, tmp_path, state, name):
    """After an import, a solve, a bake and a fit, every operator's failing call says exactly why
    and leaves the scene, its settings, the figure's animation and the selection as they were."""
    _worked_in(ext, tmp_path, state)
    (tmp_path / "plain").write_text("a file")
    kwargs, expected = _matrix_call(name, state, tmp_path)
    arm = bpy.data.objects["human16"]
    action = arm.animation_data.action if arm.animation_data else None
    selected = sorted(o.name for o in bpy.context.view_layer.objects if o.select_get())
    active = bpy.context.view_layer.objects.active
    before, settings = _full_snapshot(), _settings(ext)
    with pytest.raises(RuntimeError) as info:
        getattr(bpy.ops.rotation_points, name)(**kwargs)
    assert str(info.value) == expected
    assert _full_snapshot() == before and _settings(ext) == settings
    assert (arm.animation_data.action if arm.animation_data else None) == action
    assert sorted(o.name for o in bpy.context.view_layer.objects if o.select_get()) == selected
    assert bpy.context.view_layer.objects.active == active
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plain", "walk.c3d"]


def test_every_operator_is_in_the_worked_in_matrix(tmp_path):
    assert sorted(c[0] for c in CALLS) == sorted(dir(bpy.ops.rotation_points))
    for name in dir(bpy.ops.rotation_points):
        for state in STATES:
            assert (_matrix_call(name, state, tmp_path) is None) == ((name, state) in NO_FAILURE)


def test_a_successful_export_keeps_the_selection(ext, tmp_path):
    _worked_in(ext, tmp_path, "bake")
    marker = next(o for o in bpy.context.view_layer.objects if "c3d_label" in o)
    for ob in bpy.context.view_layer.objects:
        ob.select_set(ob == marker)
    arm = bpy.data.objects["human16"]
    bpy.context.view_layer.objects.active = arm
    bpy.ops.rotation_points.export_bvh(filepath=str(tmp_path / "a.bvh"))
    bpy.ops.rotation_points.export_fbx(filepath=str(tmp_path / "a.fbx"))
    assert [o for o in bpy.context.view_layer.objects if o.select_get()] == [marker]
    assert bpy.context.view_layer.objects.active == arm
    assert (tmp_path / "a.bvh").is_file() and (tmp_path / "a.fbx").is_file()
