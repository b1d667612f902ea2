"""Esc cancels a long operator: the solve runs on a thread (a Job) polled by a modal operator
(a ModalRun, driven here without a window by the event types Blender would send); a cancelled or
outdated run leaves the scene as it was."""

import importlib
import threading
import time
import types

import bpy
import pytest
from rig import ASSETS


@pytest.fixture
def jobs(ext):
    return importlib.import_module(f"{ext.__name__}.blender.jobs")


@pytest.fixture
def scene_with_capture(ext, tmp_path):
    """The figure and a 600-frame synthetic take imported into the scene."""
    core = ext.core
    synth = importlib.import_module(f"{ext.__name__}.core.synthetic.synth")
    figure = core.formats.atm.read(ASSETS / "human16.atm")
    cap, _ = synth.figure_capture(figure, core.formats.markerset.read(ASSETS / "cmu41.txt"), frames=600, seed=3)
    core.formats.c3d.write(tmp_path / "walk.c3d", cap)
    bpy.ops.rotation_points.import_figure(filepath=str(ASSETS / "human16.atm"))
    bpy.ops.rotation_points.import_c3d(filepath=str(tmp_path / "walk.c3d"))


class Operator:
    """What a ModalRun asks of its operator: a label and reports."""

    bl_label = "Solve"

    def __init__(self):
        self.reports = []

    def report(self, kind, text):
        self.reports.append((set(kind), text))


def _until_done(run, context, limit=60.0):
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline:
        answer = run.event(context, 'TIMER')
        if answer != {'RUNNING_MODAL'}:
            return answer
        time.sleep(0.02)
    raise AssertionError("the job did not end")


def _modal_solve(ext, op):
    workflow = ext.blender.workflow
    oprun = ext.blender.oprun
    prepared = workflow.solve_inputs(bpy.context)
    run = ext.blender.jobs.ModalRun(op, 32, workflow.compute, lambda context, solution: oprun.run(
        op, context, lambda context: workflow.store(context, prepared, solution), {}, lambda s: "stored"))
    run.start(bpy.context, prepared)
    return run


def test_a_job_reports_its_progress_and_its_result(jobs):
    seen = []

    def work(progress):
        for k in range(5):
            progress(f"step {k}")
        return 42

    job = jobs.Job(work).start()
    while True:
        finished, messages = job.poll()
        seen += messages
        if finished:
            break
        time.sleep(0.005)
    seen += job.poll()[1]
    assert job.outcome() == 42 and seen == [f"step {k}" for k in range(5)]


def test_a_cancelled_job_stops_at_its_next_report_and_an_error_reaches_the_main_thread(jobs):
    release, reached = threading.Event(), []

    def work(progress):
        for k in range(1000):
            reached.append(k)
            progress()
            release.wait(1.0)
        return "never"

    job = jobs.Job(work).start()
    job.cancel()
    release.set()
    with pytest.raises(jobs.Cancelled):
        job.outcome()
    assert job.cancelled and len(reached) <= 2

    def failing(progress):
        raise ValueError("the work's own message")

    failed = jobs.Job(failing).start()
    with pytest.raises(ValueError) as err:
        failed.outcome()
    assert str(err.value) == "the work's own message"


def test_a_modal_solve_stores_what_a_plain_solve_stores(ext, scene_with_capture):
    op = Operator()
    assert _until_done(_modal_solve(ext, op), bpy.context) == {'FINISHED'}
    modal = bpy.context.scene["rotation_points_solution"]
    assert op.reports[-1] == ({'INFO'}, "stored")
    assert bpy.ops.rotation_points.solve() == {'FINISHED'}
    assert bpy.context.scene["rotation_points_solution"] == modal
    assert ext.blender.workflow.last(bpy.context).solution.as_dict() is not None


def test_esc_cancels_the_solve_and_leaves_the_scene_as_it_was(ext, scene_with_capture):
    scene = bpy.context.scene
    objects, actions = sorted(o.name for o in bpy.data.objects), sorted(a.name for a in bpy.data.actions)
    op = Operator()
    run = _modal_solve(ext, op)
    assert run.event(bpy.context, 'MOUSEMOVE') == {'PASS_THROUGH'}
    assert run.event(bpy.context, 'ESC') == {'CANCELLED'}
    assert op.reports == [({'WARNING'}, "Solve cancelled: the scene is as it was")]
    assert "rotation_points_solution" not in scene and len(scene.rotation_points.joints) == 0
    assert sorted(o.name for o in bpy.data.objects) == objects and sorted(a.name for a in bpy.data.actions) == actions
    with pytest.raises(ext.core.errors.CoreError) as err:
        ext.blender.workflow.last(bpy.context)
    assert str(err.value).startswith("no current solve of the scene's takes")


def test_takes_changed_during_the_solve_store_nothing(ext, scene_with_capture):
    scene = bpy.context.scene
    op = Operator()
    run = _modal_solve(ext, op)
    take = ext.blender.workflow.takes(scene)[0]
    take["rp_import"] = take["rp_import"] + " "
    assert _until_done(run, bpy.context) == {'CANCELLED'}
    assert op.reports == [({'ERROR'}, "the scene's takes changed while they were being solved: nothing was "
                                      "stored; press Solve again")]
    assert "rotation_points_solution" not in scene and len(scene.rotation_points.joints) == 0


def test_a_solve_that_fails_on_its_thread_is_an_error_report(ext, jobs):
    op = Operator()

    def failing(prepared, progress):
        progress("segment Chest")
        raise ext.core.errors.CoreError("take.c3d: the solve's own message")

    run = jobs.ModalRun(op, 4, failing, lambda context, result: {'FINISHED'})
    run.start(bpy.context, None)
    assert _until_done(run, bpy.context) == {'CANCELLED'}
    assert op.reports == [({'ERROR'}, "take.c3d: the solve's own message")]


def test_invoked_without_a_window_the_solve_runs_at_once(ext, scene_with_capture):
    assert bpy.ops.rotation_points.solve('INVOKE_DEFAULT') == {'FINISHED'}
    assert "rotation_points_solution" in bpy.context.scene


def test_the_progress_text_follows_the_job(ext, jobs, monkeypatch):
    oprun = ext.blender.oprun
    texts = []
    monkeypatch.setattr(oprun.time, "monotonic", iter(range(0, 10000, 1)).__next__)
    monkeypatch.setattr(oprun, "say", lambda message: None)
    workspace = types.SimpleNamespace(status_text_set=texts.append)
    wm = types.SimpleNamespace(progress_begin=lambda *a: None, progress_update=lambda *a: None,
                               progress_end=lambda: None)
    context = types.SimpleNamespace(window_manager=wm, workspace=workspace)
    gate = threading.Event()

    def work(prepared, progress):
        progress("segment Chest")
        progress("segment LeftThigh")
        gate.wait(5.0)
        return "done"

    run = jobs.ModalRun(Operator(), 4, work, lambda context, result: {'FINISHED'} if result == "done" else set())
    run.start(context, None)
    time.sleep(0.2)
    assert run.event(context, 'TIMER') == {'RUNNING_MODAL'}
    gate.set()
    assert _until_done(run, context) == {'FINISHED'}
    assert texts[0] == "Solve: running (Esc cancels) (0%)"
    assert "Solve: segment LeftThigh (50%)" in texts and texts[-1] is None


def _modal_fit(ext, op, **settings):
    """A ModalRun of Fit Taylor's own stages (prepare, work, draw), as its modal operator runs them."""
    ops = importlib.import_module(f"{ext.__name__}.operators.taylor")
    oprun = ext.blender.oprun
    prepared = ops._prepare(bpy.context, **settings)
    finish = lambda context, computed: oprun.run(  # noqa: E731
        op, context, lambda context: ops._drawn(context, prepared, computed), {}, lambda r: "drawn")
    run = ext.blender.jobs.ModalRun(op, len(prepared[2].targets), ops.ROTATION_POINTS_OT_fit_taylor.work, finish)
    run.start(bpy.context, prepared)
    return run


FIT = dict(joint="LeftKnee", dof=0, frame_start=1, frame_end=60, order=3, whole_take=True, window=0.5,
           freedoms='ALL', tolerance=1.0)


def test_a_modal_fit_draws_what_a_plain_fit_draws(ext, scene_with_capture):
    bpy.ops.rotation_points.solve()
    bpy.ops.rotation_points.bake(target='FIGURE')
    op = Operator()
    op.bl_label = "Fit Taylor"
    assert _until_done(_modal_fit(ext, op, **FIT), bpy.context) == {'FINISHED'}
    modal = [e.coefficients.tolist() for e in ext.blender.expansions.stored_expansions(bpy.context.scene)]
    assert op.reports[-1] == ({'INFO'}, "drawn") and len(modal) > 20
    assert bpy.ops.rotation_points.fit_taylor(**FIT) == {'FINISHED'}
    plain = [e.coefficients.tolist() for e in ext.blender.expansions.stored_expansions(bpy.context.scene)]
    assert plain == modal


def test_esc_cancels_the_fit_and_draws_nothing(ext, scene_with_capture):
    bpy.ops.rotation_points.solve()
    bpy.ops.rotation_points.bake(target='FIGURE')
    arm = bpy.data.objects["human16"]
    bake, actions = arm.animation_data.action, sorted(a.name for a in bpy.data.actions)
    op = Operator()
    op.bl_label = "Fit Taylor"
    run = _modal_fit(ext, op, **FIT)
    assert run.event(bpy.context, 'ESC') == {'CANCELLED'}
    assert op.reports == [({'WARNING'}, "Fit Taylor cancelled: the scene is as it was")]
    assert arm.animation_data.action == bake and sorted(a.name for a in bpy.data.actions) == actions
    assert ext.blender.expansions.stored_expansions(bpy.context.scene) == []


def test_a_bake_during_the_fit_draws_nothing(ext, scene_with_capture):
    bpy.ops.rotation_points.solve()
    bpy.ops.rotation_points.bake(target='FIGURE')
    op = Operator()
    op.bl_label = "Fit Taylor"
    run = _modal_fit(ext, op, **FIT)
    arm = bpy.data.objects["human16"]
    arm.animation_data.action = bpy.data.actions.new("another")
    assert _until_done(run, bpy.context) == {'CANCELLED'}
    assert op.reports == [({'ERROR'}, "the solve, the figure or its action changed while the expansions were "
                                      "being fitted: nothing was drawn; press Fit Taylor again")]
    assert ext.blender.expansions.stored_expansions(bpy.context.scene) == []
    assert arm.animation_data.action.name == "another"


def test_invoked_without_a_window_the_fit_runs_at_once(ext, scene_with_capture):
    bpy.ops.rotation_points.solve()
    bpy.ops.rotation_points.bake(target='FIGURE')
    assert bpy.ops.rotation_points.fit_taylor('INVOKE_DEFAULT', **FIT) == {'FINISHED'}
    assert ext.blender.expansions.stored_expansions(bpy.context.scene)
