"""Blender import time of rotation_points.import_c3d (bpy 4.5), and how it scales."""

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
    c3d = ext.core.c3d
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as tmp:
        print("frames x markers   import ms   us per sample")
        for markers, frames in ((41, 1000), (41, 4000), (41, 16000), (164, 4000), (41, 64000)):
            pos = rng.normal(size=(frames, markers, 3))
            path = Path(tmp) / f"s{markers}_{frames}.c3d"
            c3d.write(path, c3d.Capture(labels=[f"M{i}" for i in range(markers)], positions=pos))
            t = timed_import(path, runs=3)
            print(f"{frames:6d} x {markers:4d}   {t * 1e3:9.1f}   {t / (frames * markers) * 1e6:8.3f}")
    print(f"peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3:.0f} MB")
    rig.disable_extension()


main()
