"""Progress: every long operator moves Blender's progress cursor and the status-bar text, and in
background runs says each stage on stderr."""

import importlib
import types

import bpy
from rig import ASSETS


class Recorder:
    """A window manager and workspace that record what Progress asks of them."""

    def __init__(self):
        self.calls = []

    def __getattr__(self, name):
        return lambda *args: self.calls.append((name,) + args)


def test_progress_updates_throttled_and_clears_the_status_text(ext, monkeypatch):
    oprun = importlib.import_module(f"{ext.__name__}.blender.oprun")
    clock = [0.0]
    monkeypatch.setattr(oprun.time, "monotonic", lambda: clock[0])
    monkeypatch.setattr(oprun, "say", lambda message: None)
    wm, ws = Recorder(), Recorder()
    context = types.SimpleNamespace(window_manager=wm, workspace=ws)
    with oprun.progress(context, steps=4, label="Bake") as p:
        p.stage("posing")
        clock[0] = 0.05
        p.step()                      # within 0.1 s of the last update: not redrawn
        clock[0] = 0.2
        p.step("writing keys")
        clock[0] = 0.4
        p.step(count=5)               # past the end: clamped at 100%
    assert wm.calls == [("progress_begin", 0, 100), ("progress_update", 0), ("progress_update", 50),
                        ("progress_update", 100), ("progress_end",)]
    assert ws.calls == [("status_text_set", "Bake: posing (0%)"), ("status_text_set", "Bake: writing keys (50%)"),
                        ("status_text_set", "Bake: writing keys (100%)"), ("status_text_set", None)]


def test_every_stage_of_a_workflow_is_said_on_stderr(ext, tmp_path, capfd):
    synth, atm, markerset, c3d = (importlib.import_module(f"{ext.__name__}.core.{m}")
                                  for m in ("synthetic.synth", "formats.atm", "formats.markerset", "formats.c3d"))
    fig = atm.read(ASSETS / "human16.atm")
    cap, _ = synth.figure_capture(fig, markerset.read(ASSETS / "cmu41.txt"), frames=200, seed=2)
    c3d.write(tmp_path / "walk.c3d", cap)
    bpy.ops.rotation_points.import_figure(filepath=str(ASSETS / "human16.atm"))
    capfd.readouterr()
    bpy.ops.rotation_points.import_c3d(filepath=str(tmp_path / "walk.c3d"))
    bpy.ops.rotation_points.solve()
    bpy.ops.rotation_points.bake(target='FIGURE')
    bpy.ops.rotation_points.fit_taylor(joint="LeftKnee", freedoms='JOINT', whole_take=True)
    bpy.context.view_layer.objects.active = bpy.data.objects["human16"]
    bpy.ops.rotation_points.export_bvh(filepath=str(tmp_path / "walk.bvh"))
    err = capfd.readouterr().err
    for line in ("rotation_points: Import C3D: reading walk.c3d",
                 "rotation_points: Import C3D: walk: 41 markers x 200 frames",
                 "rotation_points: Bake to Bones: posing 16 bones x 200 frames",
                 "rotation_points: Bake to Bones: writing keys",
                 "rotation_points: segment LeftShin",
                 "rotation_points: Fit Taylor: fitting 1 freedom(s)",
                 "rotation_points: fitting LeftShin freedom 0",
                 "rotation_points: Fit Taylor: drawing the expansions",
                 f"rotation_points: Export BVH: writing {tmp_path / 'walk.bvh'}"):
        assert line in err.splitlines(), line


class Steps:
    """A Progress that records its steps."""

    def __init__(self):
        self.steps, self.calls = 1, []

    def stage(self, text):
        self.calls.append(("stage", text))

    def step(self, message=None, count=1, quiet=False):
        self.calls.append(("step", message, quiet))


def test_blender_s_own_exporters_say_each_frame_they_bake(ext, tmp_path):
    """Blender's FBX and BVH exporters set the scene's frames one by one while they bake the
    animation: a frame-change handler turns each into a quiet progress step (no stderr line), and
    is gone afterwards."""
    synth, atm, markerset, c3d = (importlib.import_module(f"{ext.__name__}.core.{m}")
                                  for m in ("synthetic.synth", "formats.atm", "formats.markerset", "formats.c3d"))
    exports = importlib.import_module(f"{ext.__name__}.blender.exports")
    fig = atm.read(ASSETS / "human16.atm")
    cap, _ = synth.figure_capture(fig, markerset.read(ASSETS / "cmu41.txt"), frames=120, seed=2)
    c3d.write(tmp_path / "walk.c3d", cap)
    bpy.ops.rotation_points.import_figure(filepath=str(ASSETS / "human16.atm"))
    bpy.ops.rotation_points.import_c3d(filepath=str(tmp_path / "walk.c3d"))
    bpy.ops.rotation_points.solve()
    bpy.ops.rotation_points.bake(target='FIGURE')
    arm = bpy.data.objects["human16"]
    handlers = list(bpy.app.handlers.frame_change_post)
    for writer, name in ((exports.export_fbx, "walk.fbx"), (exports.export_bvh, "walk.bvh")):
        progress = Steps()
        writer(bpy.context, arm, tmp_path / name, progress)
        frames = [c for c in progress.calls if c[0] == "step"]
        assert len(frames) >= 120
        assert all(quiet and message.startswith("writing frame ") for _, message, quiet in frames)
        assert progress.steps == 120 and (tmp_path / name).stat().st_size > 0
        assert list(bpy.app.handlers.frame_change_post) == handlers
