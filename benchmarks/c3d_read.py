"""C3D read time and memory: this reader, ezc3d and the c3d package, on the same files, their runs\ninterleaved."""

import statistics
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from core.formats import c3d  # noqa: E402


def median_times(fns, runs):
    """Median seconds of each reader in ``fns`` {name: callable}, a run of each in turn, so that the
    machine's state (caches, other load) is the same for all of them."""
    for fn in fns.values():
        fn()                # warm: imports, caches and the allocator's first growth are not the read
    times = {name: [] for name in fns}
    for k in range(max(runs.values())):
        for name, fn in fns.items():
            if k < runs[name]:
                t = time.perf_counter()
                fn()
                times[name].append(time.perf_counter() - t)
    return {name: statistics.median(t) for name, t in times.items()}


def read_ezc3d(path):
    import ezc3d
    return ezc3d.c3d(str(path))


def read_pyc3d(path):
    import c3d as pyc3d
    with open(path, "rb") as fh:
        frames = [p for _, p, _ in pyc3d.Reader(fh).read_frames()]
    return np.stack(frames)


def peak_memory(fn):
    tracemalloc.start()
    fn()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak


def bench(path, runs, pyc3d_runs):
    size = path.stat().st_size
    times = median_times({"ours": lambda: c3d.read(path), "ezc3d": lambda: read_ezc3d(path),
                          "c3d": lambda: read_pyc3d(path)}, {"ours": runs, "ezc3d": runs, "c3d": pyc3d_runs})
    ours, ez, py = times["ours"], times["ezc3d"], times["c3d"]
    peak = peak_memory(lambda: c3d.read(path))
    cap = c3d.read(path)
    ref = read_ezc3d(path)["data"]["points"][:3].transpose(2, 1, 0) / 1000.0
    agree = np.nanmax(np.abs(ref - cap.positions)) if cap.n_markers else 0.0
    print(f"{path.name}: {cap.n_markers} markers x {cap.n_frames} frames, {size / 1e6:.1f} MB")
    print(f"  rotation_points {ours * 1e3:9.1f} ms   ezc3d {ez * 1e3:9.1f} ms ({ez / ours:5.1f}x ours)"
          f"   c3d {py * 1e3:9.1f} ms ({py / ours:6.1f}x ours)")
    print(f"  peak traced memory {peak / 1e6:.1f} MB = {peak / size:.2f} x file size;"
          f" max |ours - ezc3d| = {agree:.2e} m")


def main():
    cmu = ROOT.parent / "shared" / "data" / "c3d" / "cmu_85_12.c3d"
    if cmu.exists():
        bench(cmu, runs=7, pyc3d_runs=3)
    else:
        print(f"{cmu} absent: CMU figure skipped")
    with tempfile.TemporaryDirectory() as tmp:
        rng = np.random.default_rng(0)
        frames, markers = 100_000, 200
        pos = np.cumsum(rng.normal(scale=1e-3, size=(frames, markers, 3)), axis=0) + 1.0
        pos[rng.random((frames, markers)) < 0.01] = np.nan
        path = Path(tmp) / "synthetic_200x100000.c3d"
        c3d.write(path, c3d.Capture(labels=[f"M{i}" for i in range(markers)], positions=pos))
        del pos
        bench(path, runs=3, pyc3d_runs=1)


if __name__ == "__main__":
    main()
