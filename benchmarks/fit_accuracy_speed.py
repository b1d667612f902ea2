"""Closed-form fits against scipy's geometric MLE and numpy's Kasa lstsq, on the same points.

Prints: accuracy (RMS centre error, ratio to the MLE started from the true centre, sigma known
and estimated; std_error vs actual; caps from 20 degrees, where the noise is as deep as the
cap), speed at N = 100,000 on a 60 degree cap, multiple radii against a joint MLE, hinge axes,
the whole-skeleton solve's scaling in frames, a 5000-frame take and the CMU solve.
"""

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from core.formats import atm, c3d, markerset  # noqa: E402
from core.maths import fit, skeleton  # noqa: E402
from core.synthetic import synth  # noqa: E402

cap_points = synth.sphere_cap


def mle(points, start):
    r0 = np.linalg.norm(points - start, axis=1).mean()
    res = least_squares(lambda x: np.linalg.norm(points - x[:3], axis=1) - x[3], np.r_[start, r0], method="lm")
    return res.x[:3]


def kasa(points):
    A = np.column_stack([2 * points, np.ones(len(points))])
    b = (points ** 2).sum(axis=1)
    return np.linalg.lstsq(A, b, rcond=None)[0][:3]


def rms(a):
    return float(np.sqrt(np.mean(np.square(a))))


def accuracy(trials=200, n=300):
    print("accuracy: RMS centre error (mm), N = 300 per trial, 200 trials")
    print(f"{'cap':>4s} {'noise':>5s} {'r':>4s} {'UGDK':>7s} {'est.':>7s} {'MLE':>7s} {'Kasa':>7s} "
          f"{'UGDK/MLE':>9s} {'est/MLE':>8s} {'se/actual':>9s}")
    rng = np.random.default_rng(0)
    for degrees in (20, 30, 45, 60, 90):
        for sigma in (0.001, 0.003):
            for radius in (0.1, 0.3):
                ours, est, ref, lin, se = [], [], [], [], []
                for _ in range(trials):
                    p, c = cap_points(rng, n, radius, degrees, sigma)
                    f = fit.fit_sphere(p, sigma)
                    ours.append(np.linalg.norm(f.center - c))
                    est.append(np.linalg.norm(fit.fit_sphere(p).center - c))
                    ref.append(np.linalg.norm(mle(p, c) - c))      # the MLE at its best: from the truth
                    lin.append(np.linalg.norm(kasa(p) - c))
                    se.append(f.std_error)
                print(f"{degrees:4d} {sigma * 1000:5.0f} {radius:4.1f} {rms(ours) * 1e3:7.3f} {rms(est) * 1e3:7.3f} "
                      f"{rms(ref) * 1e3:7.3f} {rms(lin) * 1e3:7.3f} {rms(ours) / rms(ref):9.3f} "
                      f"{rms(est) / rms(ref):8.3f} {rms(se) / rms(ours):9.3f}")
    errs = []
    for _ in range(300):
        p, c = cap_points(rng, 400, 0.3, 180, 0.002)
        errs.append(np.linalg.norm(fit.fit_sphere(p, 0.002).center - c))
    print(f"full sphere N=400 sigma=2 mm: RMS {rms(errs) * 1e3:.3f} mm vs 3 sigma/sqrt(N) = "
          f"{3 * 0.002 / np.sqrt(400) * 1e3:.3f} mm")


def best_of(fn, runs):
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times), statistics.median(times)


def speed():
    rng = np.random.default_rng(1)
    p, c = cap_points(rng, 100_000, 0.2, 60, 0.001)
    start = fit.fit_sphere(p, 0.001).center
    ours = best_of(lambda: fit.fit_sphere(p, 0.001), 20)
    moments = best_of(lambda: fit.fit_moments(fit.Moments.of(p), 0.001), 20)
    lin = best_of(lambda: kasa(p), 20)
    ml = best_of(lambda: mle(p, start + 0.01), 3)
    print("speed at N = 100,000, 60 degree cap (best / median of runs, ms)")
    print(f"  fit_sphere (UGDK + Cramer-Rao error) {ours[0] * 1e3:8.2f} / {ours[1] * 1e3:8.2f}")
    print(f"  centre only (Moments + solve)        {moments[0] * 1e3:8.2f} / {moments[1] * 1e3:8.2f}")
    print(f"  Kasa lstsq                           {lin[0] * 1e3:8.2f} / {lin[1] * 1e3:8.2f}"
          f"   -> fit_sphere {lin[0] / ours[0]:.1f}x, centre only {lin[0] / moments[0]:.1f}x faster")
    print(f"  scipy LM MLE                         {ml[0] * 1e3:8.2f} / {ml[1] * 1e3:8.2f}"
          f"   -> fit_sphere {ml[0] / ours[0]:.0f}x, centre only {ml[0] / moments[0]:.0f}x faster")


def multiple_radii(trials=100):
    rng = np.random.default_rng(2)
    ours, ref = [], []
    for _ in range(trials):
        tracks = []
        for r in (0.1, 0.2, 0.3):
            p, c = cap_points(rng, 200, r, 50, 0.002)
            tracks.append(p)
        j = fit.fit_joint(tracks, 0.002)
        ours.append(np.linalg.norm(j.center - c))

        def resid(x, tracks=tracks):
            return np.concatenate([np.linalg.norm(t - x[:3], axis=1) - x[3 + k] for k, t in enumerate(tracks)])
        x0 = np.r_[j.center + 0.01, j.radii]
        ref.append(np.linalg.norm(least_squares(resid, x0, method="lm").x[:3] - c))
    print(f"multiple radii (0.1/0.2/0.3 m, 50 deg, 2 mm): RMS {rms(ours) * 1e3:.3f} mm, joint MLE "
          f"{rms(ref) * 1e3:.3f} mm, ratio {rms(ours) / rms(ref):.3f}")


def hinges(trials=100):
    rng = np.random.default_rng(3)
    angle_err, dist = [], []
    for _ in range(trials):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        u = np.cross(axis, [1, 0, 0])
        u /= np.linalg.norm(u)
        w = np.cross(axis, u)
        c = rng.normal(scale=0.2, size=3)
        theta = np.radians(rng.uniform(0, 60, 300))
        tracks = [c + r * (np.cos(theta + ph)[:, None] * u + np.sin(theta + ph)[:, None] * w) + off * axis
                  + rng.normal(scale=0.001, size=(300, 3)) for r, ph, off in ((0.2, 0.3, 0.04), (0.3, 1.2, -0.02))]
        j = fit.fit_joint(tracks)
        angle_err.append(np.degrees(np.arccos(min(1.0, abs(j.axis @ axis)))))
        dist.append(np.linalg.norm(np.cross(j.center - c, axis)))
    print(f"hinges (60 deg of motion, 1 mm noise, 2 markers x 300): axis RMS {rms(angle_err):.3f} deg, "
          f"centre-to-axis RMS {rms(dist) * 1e3:.3f} mm")


def skeleton_scaling():
    fig = atm.read(ROOT / "assets" / "human16.atm")
    ms = markerset.read(ROOT / "assets" / "cmu41.txt")
    print("whole-skeleton solve (human16, 41 markers) by frames:")
    for frames in (1000, 5000, 16000):
        cap, _ = synth.figure_capture(fig, ms, frames=frames, seed=0)
        t = best_of(lambda cap=cap: skeleton.solve(cap, fig, ms), 3)[0]
        print(f"  {frames:6d} frames: {t * 1e3:8.1f} ms  ({t / frames * 1e6:.1f} us per frame)")
    cap, _ = synth.figure_capture(fig, ms, frames=5000, seed=1)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "take5000.c3d"
        c3d.write(path, cap)
        cli_wall("5000-frame full-body take", path)
    cmu = ROOT.parent / "shared" / "data" / "c3d" / "cmu_85_12.c3d"
    if cmu.exists():
        cli_wall("cmu_85_12.c3d", cmu)


def cli_wall(name, path, runs=7):
    """``python -m core solve`` wall time, interpreter start included: best and median of ``runs``
    (a shared machine's timings scatter by a third from run to run), as the environment runs it and
    with compiled bytecode cached (a Python installation's usual start: PYTHONDONTWRITEBYTECODE, set
    on some machines, compiles every module on every run)."""
    import os
    with tempfile.TemporaryDirectory() as cache:
        warm = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        warm["PYTHONPYCACHEPREFIX"] = cache
        for label, env in (("as run here", dict(os.environ)), ("bytecode cached", warm)):
            command = [sys.executable, "-m", "core", "solve", str(path)]
            subprocess.run(command, cwd=ROOT, check=True, capture_output=True, env=env)
            best, median = best_of(lambda command=command, env=env: subprocess.run(
                command, cwd=ROOT, check=True, capture_output=True, env=env), runs)
            print(f"python -m core solve ({name}, {label}): best {best:.3f} s, median {median:.3f} s of {runs} "
                  "runs wall, interpreter start included")


if __name__ == "__main__":
    accuracy()
    speed()
    multiple_radii()
    hinges()
    skeleton_scaling()
