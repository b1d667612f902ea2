"""Blender timings on bpy 4.5: import_c3d (and how it scales, and against io_anim_c3d where a copy
is given), solve, bake of 16 bones.

io_anim_c3d (github.com/MattiasFredriksson/io_anim_c3d) is on no package registry: set IO_ANIM_C3D
to a folder holding its ``io_anim_c3d`` package (with its ``c3d`` reader inside) to time its
``c3d_importer.load`` beside ours on the same files, with the settings its Import C3D menu entry
starts with (IO_ANIM_C3D_MENU). It keys one action through ``Action.fcurves``, which Blender 5.0
removed: on 5.0 and later the copy must make its F-curves in the action's channelbag.
"""

import contextlib
import io
import os
import resource
import statistics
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


def timed_import(path, runs=5):
    times = []
    for _ in range(runs):
        bpy.ops.wm.read_homefile(use_empty=True)
        t = time.perf_counter()
        bpy.ops.rotation_points.import_c3d(filepath=str(path))
        times.append(time.perf_counter() - t)
    return statistics.median(times)


class _Reporter:
    def report(self, kind, message):
        print(f"  io_anim_c3d {kind}: {message}")


# io_anim_c3d's ImportC3D operator defaults where they differ from c3d_importer.load's own (its
# menu entry passes them through as_keywords; load's print_file=True would time a parameter dump)
IO_ANIM_C3D_MENU = {"print_file": False, "fake_user": False, "include_event_markers": True}


def against_io_anim_c3d(paths, runs=5):
    """Median import times of ours and io_anim_c3d's loader, as its menu entry runs it."""
    folder = os.environ.get("IO_ANIM_C3D")
    if not folder:
        print("io_anim_c3d not compared: set IO_ANIM_C3D to a folder holding its io_anim_c3d package")
        return
    sys.path.insert(0, folder)
    from io_anim_c3d import c3d_importer

    def theirs(path):
        bpy.ops.wm.read_homefile(use_empty=True)
        t = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):         # its performance monitor prints
            c3d_importer.load(_Reporter(), bpy.context, filepath=str(path), **IO_ANIM_C3D_MENU)
        return time.perf_counter() - t

    for path in paths:
        theirs(path)
        pairs = [(theirs(path), timed_import(path, 1)) for _ in range(runs)]    # interleaved: the
        other, ours = (statistics.median(t) for t in zip(*pairs))                # machine's drift hits both
        print(f"{path.name}: import {ours * 1e3:.1f} ms, io_anim_c3d {other * 1e3:.1f} ms "
              f"({other / ours:.2f}x ours; goal 2x)")


def main():
    print(f"bpy {bpy.app.version_string}")
    cmu = ROOT.parent / "shared" / "data" / "c3d" / "cmu_85_12.c3d"
    timed_import(cmu if cmu.exists() else None, runs=1) if cmu.exists() else None
    if cmu.exists():
        rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        t = timed_import(cmu)
        rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        print(f"cmu_85_12.c3d (41 x 4499): import {t * 1e3:.1f} ms (goal 150 ms); "
              f"max RSS grew {(rss1 - rss0) / 1e3:.1f} MB")
    c3d = ext.core.formats.c3d
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as tmp:
        take = Path(tmp) / "walk_41x5202.c3d"
        _held_out_take(take)
        against_io_anim_c3d([p for p in (cmu, take) if p.exists()])
        print("frames x markers   import ms   us per sample")
        for markers, frames in ((41, 1000), (41, 4000), (41, 16000), (164, 4000), (41, 64000)):
            pos = rng.normal(size=(frames, markers, 3))
            path = Path(tmp) / f"s{markers}_{frames}.c3d"
            c3d.write(path, c3d.Capture(labels=[f"M{i}" for i in range(markers)], positions=pos))
            t = timed_import(path, runs=3)
            print(f"{frames:6d} x {markers:4d}   {t * 1e3:9.1f}   {t / (frames * markers) * 1e6:8.3f}")
    print(f"peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3:.0f} MB")
    bake_timings(tmp_dir=None)
    rig.disable_extension()


def _held_out_take(path):
    """A 41-marker, 5202-frame synthetic walk at 120 Hz with 2% gaps (a CMU-sized take not in
    ../shared), written as a C3D at ``path``."""
    from importlib import import_module
    atm = import_module(f"{ext.__name__}.core.formats.atm")
    markerset = import_module(f"{ext.__name__}.core.formats.markerset")
    subjects = import_module(f"{ext.__name__}.core.synthetic.subjects")
    c3d = import_module(f"{ext.__name__}.core.formats.c3d")
    figure = atm.read(rig.ASSETS / "human16.atm")
    subject = subjects.make_subject(figure, markerset.read(rig.ASSETS / "cmu41.txt"), seed=7)
    capture, _ = subjects.subject_capture(subject, frames=5202, seed=7, motion="gait", gaps=0.02)
    c3d.write(path, capture)


def bake_timings(tmp_dir):
    import importlib
    m = {n.rpartition(".")[2]: importlib.import_module(f"{ext.__name__}.core.{n}")
         for n in ("synthetic.synth", "formats.atm", "formats.markerset", "formats.c3d")}
    fig = m["atm"].read(rig.ASSETS / "human16.atm")
    ms = m["markerset"].read(rig.ASSETS / "cmu41.txt")
    cap, _ = m["synth"].figure_capture(fig, ms, frames=5000, seed=0)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bake5000.c3d"
        m["c3d"].write(path, cap)
        bpy.ops.wm.read_homefile(use_empty=True)
        bpy.ops.rotation_points.import_figure(filepath=str(rig.ASSETS / "human16.atm"))
        bpy.ops.rotation_points.import_c3d(filepath=str(path))
        t = time.perf_counter()
        bpy.ops.rotation_points.solve()
        print(f"solve (16 segments x 5000 frames, with data skeleton): {(time.perf_counter() - t) * 1e3:.0f} ms")
        for target in ("NEW", "FIGURE"):
            t = time.perf_counter()
            bpy.ops.rotation_points.bake(target=target)
            print(f"bake to {target.lower()} (16 bones x 5000 frames): {(time.perf_counter() - t) * 1e3:.0f} ms "
                  "(goal 1000 ms)")
        t = time.perf_counter()
        bpy.ops.rotation_points.fit_taylor(freedoms='ALL', whole_take=True, window=0.5)
        print(f"whole-take fit of every freedom (5000 frames, 0.5 s windows): {(time.perf_counter() - t) * 1e3:.0f} ms "
              "(goal 1000 ms)")
        expansion_precision(ext.blender.workflow.last(bpy.context))


def expansion_precision(solved):
    """Blender's evaluated expansion curves against the expansions, every frame and a third
    between frames."""
    from importlib import import_module
    taylor = import_module(f"{ext.__name__}.core.maths.taylor")
    expansions = ext.blender.expansions
    arm = ext.blender.figure.figure_armature(bpy.context.scene)
    curves = {(fc.data_path, fc.array_index): fc for fc in ext.blender.anim.fcurve_list(arm)}
    exps = expansions.stored_expansions(bpy.context.scene)
    worst = 0.0
    for key in sorted({(e.segment, e.dof) for e in exps}):
        mine = [e for e in exps if (e.segment, e.dof) == key]
        path, index, sign = expansions.channel(arm, solved.figure, *key)
        fc = curves[(path, index)]
        for i, frames in taylor.owned_frames(mine, 120.0, 1.0).items():
            f = np.concatenate([frames, frames[:-1] + 1 / 3])
            got = sign * np.degrees([fc.evaluate(float(x)) for x in f])
            worst = max(worst, float(np.abs(got - mine[i]((f - 1) / 120.0)).max()))
    print(f"expansions drawn: {len(exps)} windows; Blender's curves within {worst:.5f} deg of them (goal 0.01)")


main()
