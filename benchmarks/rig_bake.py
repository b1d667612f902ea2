"""The motion onto users' rigs, in bpy (printed, never asserted): a synthetic 5000-frame take at
120 Hz (proportions and marker placement of its own, soft tissue 8 mm on the thigh) baked onto a
Rigify metarig, a Mixamo-named rig 10% taller under a scaled and turned object, and an
Unreal-named rig in an A-pose. Per rig: the bake's time, each carrying bone's direction against
its solved segment as Blender evaluates it (median, p95, worst degrees, every 10th frame), the
root's travel against the leg-scaled solved travel, the largest turn of any bone between two
frames, and the BVH round trip through Blender's importer (worst bone-head distance, mm). Then
the whole-take Taylor fit's misses of the bake, fixed windows against halved ones, and the longest
wait between two progress updates of each operator. Then, where ../shared holds them, CMU's wide-range
takes 85_02 and 85_12 through Bake Figure: the largest turn of any bone between two frames and the
whole-take Taylor fit's miss of the bake at every frame.

    .venv/bpy-4.5/bin/python benchmarks/rig_bake.py [--frames N]
"""

import argparse
import importlib
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "blender"))
import rig  # noqa: E402

home = rig.scratch_home()
import bpy  # noqa: E402

ext = rig.enable_extension(home)
from test_rig_bake import _make  # noqa: E402  (the rigs the tests bake, built the same way)

core = {n.rpartition(".")[2]: importlib.import_module(f"{ext.__name__}.core.{n}")
        for n in ("synthetic.synth", "synthetic.subjects", "synthetic.rigs", "formats.atm", "formats.markerset",
                  "formats.c3d")}


RIGS = (("rigify metarig", "rigify", 1.0, 0.0, None),
        ("mixamo 10% taller", "mixamo", 1.1, 90.0, core["rigs"].mixamo_world()),
        ("unreal A-pose", "unreal", 1.0, 45.0, None))


def evaluate(ob, carries, solved, every=10):
    fig = solved.figure
    H = ext.blender.bake.heads(solved)
    frames = solved.frames[0]
    errors, turns, root = [], [], []
    previous = None
    for f in range(len(frames)):
        bpy.context.scene.frame_set(int(frames[f]))
        mats = {pb.name: np.array((ob.matrix_world @ pb.matrix).to_3x3().normalized()) for pb in ob.pose.bones}
        if previous is not None:
            for name, R in mats.items():
                c = (np.trace(previous[name].T @ R) - 1) / 2
                turns.append(np.degrees(np.arccos(np.clip(c, -1, 1))))
        previous = mats
        root.append(np.array((ob.matrix_world @ ob.pose.bones[carries["Hips"]].head)[:]))
        if f % every:
            continue
        for seg in fig.segments:
            if seg.children and seg.name in carries:
                pb = ob.pose.bones[carries[seg.name]]
                got = np.array((ob.matrix_world @ pb.tail)[:]) - np.array((ob.matrix_world @ pb.head)[:])
                want = H[f, seg.children[0]] - H[f, seg.index]
                c = got @ want / np.linalg.norm(got) / np.linalg.norm(want)
                errors.append(np.degrees(np.arccos(np.clip(c, -1, 1))))
    travel = np.linalg.norm(np.diff(root, axis=0), axis=1).sum()
    solved_travel = np.nansum(np.linalg.norm(np.diff(H[:, 0], axis=0), axis=1))
    r = ext.blender.rig.rig_of(ob)
    rig_leg, subject_leg = ext.core.maths.onto_rig.leg_lengths(
        fig, r, {s: r.index(b) for s, b in carries.items()}, H)
    return np.array(errors), float(np.max(turns)), travel / solved_travel / (rig_leg / subject_leg)


def bvh_round_trip(ob, solved, tmp, every=25):
    """Worst bone-head distance (m, world scale) of the rig's BVH export read back by Blender."""
    bpy.context.view_layer.objects.active = ob
    path = Path(tmp) / f"{ob.name}.bvh"
    bpy.ops.rotation_points.export_bvh(filepath=str(path))
    before = set(bpy.data.objects)
    bpy.ops.import_anim.bvh(filepath=str(path), frame_start=1, use_fps_scale=False, rotate_mode='NATIVE',
                            axis_forward='Y', axis_up='Z')      # the exporter writes Z-up
    back = next(o for o in bpy.data.objects if o not in before)
    worst, scale = 0.0, float(np.linalg.norm(np.array(ob.matrix_world)[:3, 0]))
    for f in solved.frames[0][::every]:
        bpy.context.scene.frame_set(int(f))
        for pb in ob.pose.bones:
            other = back.pose.bones.get(pb.name)
            if other is not None:      # in armature units: BVH holds no object transform
                a = np.array(pb.head[:]) * scale
                b = np.array(other.head[:]) * scale
                worst = max(worst, float(np.linalg.norm(a - b)))
    bpy.data.objects.remove(back, do_unlink=True)
    return worst


class Gaps:
    """The longest wait between progress updates (begin, each stage and step, end) of one operator."""

    def __init__(self):
        self.times = []
        oprun = ext.blender.oprun
        original_init, original_stage, original_step, original_close = (
            oprun.Progress.__init__, oprun.Progress.stage, oprun.Progress.step, oprun.Progress.close)
        gaps = self

        def init(this, *a, **k):
            gaps.times = [time.perf_counter()]
            original_init(this, *a, **k)

        def stage(this, *a, **k):
            gaps.times.append(time.perf_counter())
            original_stage(this, *a, **k)

        def step(this, *a, **k):
            gaps.times.append(time.perf_counter())
            original_step(this, *a, **k)

        def close(this):
            gaps.times.append(time.perf_counter())
            original_close(this)
        oprun.Progress.__init__, oprun.Progress.stage, oprun.Progress.step, oprun.Progress.close = (
            init, stage, step, close)

    def worst(self):
        return float(np.max(np.diff(self.times))) if len(self.times) > 1 else float("nan")


def largest_turn(ob, frames):
    """(degrees, bone, frame) of the largest turn of any bone between two consecutive frames."""
    previous, best = None, (0.0, "", 0)
    for f in frames:
        bpy.context.scene.frame_set(int(f))
        mats = {pb.name: np.array((ob.matrix_world @ pb.matrix).to_3x3().normalized()) for pb in ob.pose.bones}
        if previous is not None:
            for name, R in mats.items():
                c = (np.trace(previous[name].T @ R) - 1) / 2
                best = max(best, (float(np.degrees(np.arccos(np.clip(c, -1, 1)))), name, int(f)))
        previous = mats
    return best


def cmu_takes():
    data = ROOT.parent / "shared" / "data" / "c3d"
    takes = [data / f"cmu_85_{n}.c3d" for n in ("02", "12")]
    if not all(t.exists() for t in takes):
        print("\nCMU 85_02 / 85_12: absent (../shared); nothing to measure")
        return
    print("\nCMU wide-range takes through Bake Figure (every frame): largest turn of any bone between two "
          "frames; whole-take Taylor (0.5 s windows, every freedom, tolerance 1 deg) against the bake")
    for take in takes:
        bpy.ops.wm.read_homefile(use_empty=True)
        bpy.ops.rotation_points.import_figure(filepath=str(rig.ASSETS / "human16.atm"))
        bpy.ops.rotation_points.import_c3d(filepath=str(take))
        bpy.ops.rotation_points.solve()
        bpy.ops.rotation_points.bake(target='FIGURE')
        arm = bpy.data.objects["human16"]
        solved = ext.blender.workflow.last(bpy.context)
        turn, bone, frame = largest_turn(arm, solved.frames[0])
        baked = ext.blender.expansions.baked_series(arm, solved)
        bpy.ops.rotation_points.fit_taylor(freedoms='ALL', whole_take=True, window=0.5, tolerance=1.0)
        times = (np.asarray(solved.frames[0]) - solved.frames[0][0]) / solved.captures[0].rate
        miss = []
        for e in ext.blender.expansions.stored_expansions(bpy.context.scene):
            v = baked[solved.figure.segments[e.segment].name][:, e.dof]
            inside = (times >= e.start) & (times <= e.end) & np.isfinite(v)
            miss.append(np.abs(e(times[inside]) - v[inside]))
        miss = np.concatenate(miss)
        print(f"  {take.name}: largest turn {turn:.1f} deg ({bone}, frame {frame}); Taylor miss p99 "
              f"{np.percentile(miss, 99):.2f}, max {miss.max():.2f} deg (goals: <= 30; p99 <= 5, max <= 20)")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--frames", type=int, default=5000)
    args = p.parse_args()
    fig = core["atm"].read(rig.ASSETS / "human16.atm")
    ms = core["markerset"].read(rig.ASSETS / "cmu41.txt")
    subjects = core["subjects"]
    person = subjects.make_subject(fig, ms, seed=4, proportions=0.05)
    cap, _ = subjects.subject_capture(person, frames=args.frames, seed=4, thigh_sta=0.008)
    gaps = Gaps()
    waits = {}
    print(f"\n## Onto users' rigs (bpy {bpy.app.version_string}): {args.frames} frames at 120 Hz, a synthetic "
          "subject of its own proportions, 8 mm thigh soft tissue\n")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "take.c3d"
        core["c3d"].write(path, cap)
        bpy.ops.wm.read_homefile(use_empty=True)
        bpy.ops.rotation_points.import_figure(filepath=str(rig.ASSETS / "human16.atm"))
        bpy.ops.rotation_points.import_c3d(filepath=str(path))
        waits["import C3D"] = gaps.worst()
        bpy.ops.rotation_points.solve()
        waits["solve"] = gaps.worst()
        solved = ext.blender.workflow.last(bpy.context)
        print(f"{'rig':20s} {'bake ms':>8s} {'dir median':>10s} {'p95':>6s} {'worst':>6s} {'root travel':>11s} "
              f"{'largest turn':>12s} {'BVH back mm':>11s}")
        for label, convention, height, arms, world in RIGS:
            ob, carries = _make(ext, core, fig, convention, height, arms, world)
            t = time.perf_counter()
            bpy.ops.rotation_points.bake(target='ARMATURE', armature=ob.name)
            ms_taken = (time.perf_counter() - t) * 1e3
            waits[f"bake onto {label}"] = gaps.worst()
            errors, turn, travel = evaluate(ob, carries, solved)
            back = bvh_round_trip(ob, solved, tmp)
            print(f"{label:20s} {ms_taken:8.0f} {np.median(errors):10.2f} {np.percentile(errors, 95):6.2f} "
                  f"{errors.max():6.2f} {travel:11.3f} {turn:12.1f} {back * 1000:11.2f}")
        print("(root travel: the rig's over the leg-scaled solved travel; goals: median <= 2, p95 <= 5 "
              "degrees, travel within 15%, turn <= 30 degrees, bake < 1000 ms)")
        bpy.ops.rotation_points.bake(target='FIGURE')
        waits["bake figure"] = gaps.worst()
        arm = bpy.data.objects["human16"]
        from test_workflow import _misses  # the same measures as the tests
        for tolerance in (0.0, 1.0):
            bpy.ops.rotation_points.show_motion(source='BAKE')
            t = time.perf_counter()
            bpy.ops.rotation_points.fit_taylor(freedoms='ALL', whole_take=True, window=0.5, tolerance=tolerance)
            seconds = time.perf_counter() - t
            waits[f"fit taylor (tolerance {tolerance:g})"] = gaps.worst()
            misses = np.array([m for m, _, _ in _misses(ext, arm, solved)])
            print(f"whole-take Taylor, every freedom, tolerance {tolerance:g} deg: {len(misses)} windows in "
                  f"{seconds:.1f} s, worst miss per window median {np.median(misses):.2f}, p99 "
                  f"{np.percentile(misses, 99):.2f}, max {misses.max():.2f} deg")
        bpy.context.view_layer.objects.active = arm
        bpy.ops.rotation_points.export_fbx(filepath=str(Path(tmp) / "take.fbx"))
        waits["export FBX"] = gaps.worst()
    print("longest wait between progress updates: " + ", ".join(f"{k} {v:.2f} s" for k, v in waits.items()))
    cmu_takes()
    rig.disable_extension()


if __name__ == "__main__":
    main()
