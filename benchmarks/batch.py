"""Batch solving on Dask: wall time over a library of the shared captures at 1, 2 and all cores,
the speed-up over one worker, a resume that redoes nothing, and the largest process's peak memory.

    .venv/core/bin/python benchmarks/batch.py [--copies N]

The library is the shared captures (../shared/data/c3d), linked COPIES times into folders of
their own so the batch has enough takes to spread.
"""

import argparse
import csv
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data" / "c3d"
sys.path.insert(0, str(ROOT))
from core.batch.engine import cores  # noqa: E402


def library(folder, copies):
    captures = sorted(SHARED.glob("*.c3d"))
    for k in range(copies):
        (folder / f"copy{k}").mkdir()
        for capture in captures:
            (folder / f"copy{k}" / capture.name).symlink_to(capture)
    return len(captures) * copies


def run(lib, out, *options):
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "core", "batch", str(lib), "--out", str(out), *options],
                          cwd=ROOT, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    if done.returncode not in (0, 2):
        sys.exit(f"batch failed ({done.returncode}): {done.stderr[-2000:]}")
    with open(out / "summary.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    return seconds, rows


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--copies", type=int, default=3)
    args = p.parse_args()
    if not SHARED.is_dir():
        print(f"batch benchmark skipped: {SHARED} not found")
        return
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        lib = tmp / "library"
        lib.mkdir()
        takes = library(lib, args.copies)
        print(f"\n## Batch on Dask: {takes} takes ({args.copies} x the shared captures), {cores()} cores\n")
        print(f"{'workers':>8s} {'wall s':>8s} {'takes/s':>8s} {'vs 1':>6s} {'ok':>4s} {'failed':>6s} "
              f"{'sum of take s':>14s}")
        base = None
        for workers in sorted({1, 2, cores()}):
            seconds, rows = run(lib, tmp / f"out{workers}", "--workers", str(workers))
            base = base or seconds
            ok = sum(r["status"] == "ok" for r in rows)
            busy = sum(float(r["seconds"] or 0) for r in rows)
            print(f"{workers:8d} {seconds:8.2f} {takes / seconds:8.2f} {base / seconds:6.2f} {ok:4d} "
                  f"{len(rows) - ok:6d} {busy:14.2f}")
        last = tmp / f"out{max(1, 2, cores())}"
        stamps = {p: os.stat(p).st_mtime_ns for p in last.rglob("*.json")}
        seconds, rows = run(lib, last, "--resume")
        redone = sum(os.stat(p).st_mtime_ns != t for p, t in stamps.items() if p.name != "batch.json")
        print(f"\n--resume after a complete run: {seconds:.2f} s, {redone} results rewritten, {len(rows)} rows kept")
        peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        print(f"largest process's peak memory (a worker or the client): {peak:.0f} MB")


if __name__ == "__main__":
    main()
