"""Truth benchmark (printed, never asserted): synthetic subjects unlike the bundled figure, with soft
tissue as bone-pin studies measured it, solved with the bundled figure and marker set; the fused
solve beside the data alone and the prior alone on the same subjects.

Grid: thigh soft tissue 0 / 8 / 15 mm RMS, proportions 0 / 5 / 10 %, seeds and motions (random
wide-range paths, walking). Per cell: mean and worst joint error for each of the three, the hips,
hinge centres along their axes, the error / std_error RMS, and the joints where the fused centre
is worse than the better of the other two. Then per joint over the whole grid.

    python benchmarks/truth.py [--seeds 2] [--frames 3000] [--motion random|gait] [--quick] [--priors N]
                               [--axes N] [--wands MM]

--wands MM displaces the markers placed by eye (WANDS) MM further: real placements differ from the
set's by centimetres, which moves the figure's hinge axis in a frame those markers build.
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from core import tolerances as tol  # noqa: E402
from core.files import ASSETS  # noqa: E402
from core.formats import atm, markerset  # noqa: E402
from core.maths import fusion as fusionmod  # noqa: E402
from core.maths import skeleton  # noqa: E402
from core.synthetic import scoring, subjects  # noqa: E402

FUSIONS = fusionmod.MODES
# the fused centre counts as worse than the better of data alone / prior alone past this margin
# (metres): a millimetre is the marker noise of the benchmark
WORSE_MARGIN = 0.001


# cmu41's markers placed by eye, not on a bony landmark: real placements differ from the set's by
# centimetres (CMU 85_12: thigh marker to knee marker 214 mm on the left, 338 mm on the right, the
# set's 242 mm)
WANDS = ("LTHI", "RTHI", "LSHN", "RSHN", "LUPA", "RUPA", "LFRM", "RFRM")


def take(figure, ms, sta, proportions, seed, motion, frames, wands=0.0):
    """(subject, capture, truth) of one cell: markers a centimetre off the set where the subject's
    proportions differ, the markers placed by eye (WANDS) ``wands`` metres further."""
    subject = subjects.make_subject(figure, ms, seed=seed, proportions=proportions,
                                    placement=0.01 if proportions > 0 else 0.0,
                                    wands=WANDS if proportions > 0 and wands > 0 else (), wand_placement=wands)
    capture, truth = subjects.subject_capture(subject, frames=frames, seed=seed, thigh_sta=sta, motion=motion,
                                              gaps=0.02)
    return subject, capture, truth


def run_case(figure, ms, sta, proportions, seed, motion, frames, wands=0.0):
    subject, capture, truth = take(figure, ms, sta, proportions, seed, motion, frames, wands)
    out, seconds = {}, 0.0
    for fusion in FUSIONS:
        t0 = time.perf_counter()
        solution = skeleton.solve(capture, figure, ms, fusion=fusion)
        if fusion == "fused":
            seconds = time.perf_counter() - t0
        out[fusion] = scoring.score(solution, truth, subject.figure)
    return out, seconds


def prior_table(figure, ms, seeds, frames, wands=0.0):
    """Each prior rule's error over subjects unlike the figure: its mean offset (a bias) and its
    spread per axis, in the parent's frame (what core/tolerances.py PRIOR_SD says it comes from)."""
    offsets, anchors, on_axis = {}, {}, {}
    for sta in (0.0, 0.008, 0.015):
        for prop in (0.05, 0.10):
            for seed in seeds:
                for motion in ("random", "gait"):
                    subject, capture, truth = take(figure, ms, sta, prop, seed, motion, frames, wands)
                    solution = skeleton.solve(capture, figure, ms)
                    soft = scoring.parent_soft_tissue(solution, capture)
                    covariances = {j.name: j.prior_covariance for j in solution.joints}
                    for name, (source, d) in scoring.prior_offsets(solution, truth, subject.figure).items():
                        offsets.setdefault(source, {}).setdefault(name, []).append(d)
                        if source != "anchor":
                            continue
                        w, v = np.linalg.eigh(covariances[name])
                        if w[-1] > w[0] * 1.01:     # tighter along the hinge axis it was hung on
                            along = float(d @ v[:, 0])
                            on_axis.setdefault(sta, []).append((along, np.linalg.norm(d - along * v[:, 0]), soft[name]))
                        else:
                            anchors.setdefault(sta, []).append((d, soft[name]))
    print(f"\nPrior rules against the truth, {len(seeds)} seeds x 2 motions x 3 soft tissues x 2 proportions "
          "(mm, parent frame): bias |mean|, spread per axis (RMS about the mean), RMS per axis")
    for source, joints in sorted(offsets.items()):
        every = np.concatenate([np.array(v) for v in joints.values()])
        per_axis = np.sqrt(np.mean(np.square(every)) )
        print(f"  {source:22s} n={len(every):4d}  RMS per axis {per_axis * 1000:5.1f}")
        for name, v in joints.items():
            v = np.array(v)
            bias = v.mean(axis=0)
            spread = np.sqrt(np.mean(np.square(v - bias)))
            print(f"    {name:14s} n={len(v):3d} bias {np.linalg.norm(bias) * 1000:5.1f}  spread {spread * 1000:5.1f}  "
                  f"RMS {np.sqrt(np.mean(np.square(v))) * 1000:5.1f}")
    print("  the anchor rule by thigh soft tissue: RMS per axis, its parent's soft tissue seen (RMS), the "
          "spread it claims (RMS of sqrt(PRIOR_SD^2 + seen^2))")
    for sta, rows in sorted(anchors.items()):
        d = np.array([r[0] for r in rows])
        seen = np.array([r[1] for r in rows])
        claimed = np.sqrt(tol.PRIOR_SD["anchor"] ** 2 + np.mean(seen))
        print(f"    {sta * 1000:4.0f} mm n={len(d):3d}  RMS per axis {np.sqrt(np.mean(d ** 2)) * 1000:5.1f}  seen "
              f"{np.sqrt(np.mean(seen)) * 1000:5.1f}  claimed {claimed * 1000:5.1f}")
    print("  ...on the flexion axis (a trusted fitted axis or the figure's): RMS along it and per axis across it, "
          "the soft tissue seen, the spreads claimed (sqrt(PRIOR_AXIS_SD^2 + seen^2))")
    for sta, rows in sorted(on_axis.items()):
        along, across, seen = np.array(rows).T
        claimed = np.sqrt(np.square(tol.PRIOR_AXIS_SD) + np.mean(seen))
        print(f"    {sta * 1000:4.0f} mm n={len(rows):3d}  along {np.sqrt(np.mean(along ** 2)) * 1000:5.1f}  across "
              f"{np.sqrt(np.mean(across ** 2) / 2) * 1000:5.1f}  seen {np.sqrt(np.mean(seen)) * 1000:5.1f}  "
              f"claimed {claimed[0] * 1000:5.1f} / {claimed[1] * 1000:5.1f}")


def axis_table(figure, ms, seeds, frames, wands=0.0):
    """The fitted hinge axes against the truth: their error, the spread their samples show off
    their planes (core.synthetic.scoring.off_plane) and the figure's axis error, in degrees, per
    soft tissue: where the anchor rule's offset (along a fitted axis within
    core/tolerances.py AXIS_TRUST_DEGREES of the figure's) stands."""
    rows = []
    for sta in (0.0, 0.008, 0.015):
        for prop in (0.05, 0.10):
            for seed in seeds:
                for motion in ("random", "gait"):
                    subject, capture, truth = take(figure, ms, sta, prop, seed, motion, frames, wands)
                    solution = skeleton.solve(capture, figure, ms)
                    for name, (fitted, spread, figure_axis) in scoring.hinge_axes(
                            solution, truth, subject.figure, figure, capture).items():
                        rows.append((sta, name, fitted, spread, figure_axis))
    print(f"\nHinge axes against the truth, {len(seeds)} seeds x 2 motions x 2 proportions (degrees): the fitted "
          "axis's error RMS / worst, the spread its samples show, error over spread RMS, the figure's error")
    for sta in (0.0, 0.008, 0.015):
        for kind in ("Shin", "Forearm"):
            r = np.array([x[2:] for x in rows if x[0] == sta and kind in x[1]])
            if not len(r):
                continue
            e, spread, f = np.degrees(r.T)
            seen = spread > 0
            ratio = np.sqrt(np.mean(np.square(e[seen] / spread[seen]))) if seen.any() else np.nan
            print(f"  {sta * 1000:4.0f} mm {kind:8s} n={len(r):3d}  "
                  f"fitted {np.sqrt(np.mean(e ** 2)):5.1f} {e.max():5.1f}  "
                  f"spread {np.sqrt(np.mean(spread ** 2)):5.1f}  error/spread {ratio:5.2f}  "
                  f"figure {np.sqrt(np.mean(f ** 2)):5.1f} {f.max():5.1f}")


def mm(x):
    return f"{x * 1000:6.1f}" if np.isfinite(x) else f"{'-':>6s}"


def summarise(cases):
    head = (f"{'sta mm':>6s} {'prop%':>5s} {'n':>3s} | {'fused mean/worst':>17s} {'data mean/worst':>17s} "
            f"{'prior mean/worst':>17s} | {'hips f/d/p':>20s} | {'hinge along':>11s} | {'err/se':>6s} | worse")
    print(head)
    for (sta, prop), group in sorted(cases.items()):
        line = f"{sta * 1000:6.0f} {prop * 100:5.0f} {len(group):3d} |"
        for fusion in FUSIONS:
            errs = [s.error for scores in group for s in scores[fusion].values() if s.kind != "fixed"]
            line += f" {mm(np.mean(errs))} {mm(np.max(errs))}     "
        hips = [max(s.error for n, s in scores[f].items() if n.endswith("Hip")) for scores in group for f in FUSIONS]
        hips = np.reshape(hips, (len(group), 3)).max(axis=0)
        line += "| " + " ".join(mm(h) for h in hips) + " |"
        along = [s.along for scores in group for s in scores["fused"].values() if np.isfinite(s.along)]
        line += f" {mm(max(along) if along else np.nan):>11s} |"
        ratios = [s.ratio for scores in group for s in scores["fused"].values() if s.kind != "fixed"]
        line += f" {np.sqrt(np.nanmean(np.square(ratios))):6.2f} |"
        worse = 0
        for scores in group:
            for name, s in scores["fused"].items():
                if s.kind == "fixed":
                    continue
                better = min(scores[f][name].error for f in ("data", "prior") if name in scores[f])
                worse += s.error > better + WORSE_MARGIN
        line += f" {worse}"
        print(line)


def per_joint(cases):
    print("\nPer joint over the grid (mm): fused, data alone, prior alone mean / worst; data share; err/se RMS; "
          "a hinge's fused centre to its true axis and along it, RMS")
    names = []
    for group in cases.values():
        for scores in group:
            names += [n for n, s in scores["fused"].items() if n not in names and s.kind != "fixed"]
    print(f"{'joint':14s}" + "".join(f"{f + ' mean/worst':>18s}" for f in FUSIONS) + f"{'share':>7s}{'err/se':>8s}"
          f"{'across':>8s}{'along':>7s}")
    for name in names:
        line = f"{name:14s}"
        for fusion in FUSIONS:
            errs = [scores[fusion][name].error for g in cases.values() for scores in g if name in scores[fusion]]
            line += f"   {mm(np.mean(errs))} {mm(np.max(errs))}   "
        fused = [scores["fused"][name] for g in cases.values() for scores in g if name in scores["fused"]]
        line += f"{np.mean([s.data_share for s in fused]):7.2f}"
        line += f"{np.sqrt(np.nanmean(np.square([s.ratio for s in fused]))):8.2f}"
        hinge = [s for s in fused if np.isfinite(s.along)]
        if hinge:
            rms = [np.sqrt(np.mean(np.square([getattr(s, k) for s in hinge]))) for k in ("across", "along")]
            line += f"  {mm(rms[0])} {mm(rms[1])}"
        print(line)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--frames", type=int, default=3000)
    parser.add_argument("--quick", action="store_true", help="one seed, walking only, 1500 frames")
    parser.add_argument("--motion", choices=("random", "gait"), help="one motion only")
    parser.add_argument("--priors", type=int, default=0, metavar="N",
                        help="instead: each prior rule's error over N seeds of subjects")
    parser.add_argument("--axes", type=int, default=0, metavar="N",
                        help="instead: the fitted hinge axes' error and spread over N seeds of subjects")
    parser.add_argument("--wands", type=float, default=0.0, metavar="MM",
                        help="the subjects' markers placed by eye (thigh, shin, upper-arm and forearm markers) "
                             "displaced MM further per axis over the skin (proportioned cells)")
    args = parser.parse_args(argv)
    figure = atm.read(ASSETS / "human16.atm")
    ms = markerset.read(ASSETS / "cmu41.txt")
    if args.priors:
        prior_table(figure, ms, range(201, 201 + args.priors), args.frames, args.wands / 1000)
        return
    if args.axes:
        axis_table(figure, ms, range(201, 201 + args.axes), args.frames, args.wands / 1000)
        return
    seeds = range(101, 102 if args.quick else 101 + args.seeds)
    motions = ("gait",) if args.quick else (args.motion,) if args.motion else ("random", "gait")
    frames = 1500 if args.quick else args.frames
    cases, by_motion, times = {}, {}, []
    for sta in (0.0, 0.008, 0.015):
        for prop in (0.0, 0.05, 0.10):
            for seed in seeds:
                for motion in motions:
                    scores, seconds = run_case(figure, ms, sta, prop, seed, motion, frames, args.wands / 1000)
                    cases.setdefault((sta, prop), []).append(scores)
                    by_motion.setdefault(motion, {}).setdefault((sta, prop), []).append(scores)
                    times.append(seconds)
    wands = f"; markers placed by eye {args.wands:g} mm further" if args.wands else ""
    print(f"\nTruth: synthetic subjects unlike the figure, cmu41 labels, {frames} frames at 120 Hz, 1 mm noise, "
          f"2% gaps{wands}; seeds {list(seeds)}, motions {list(motions)} (centre RMS error, mm)")
    summarise(cases)
    if len(by_motion) > 1:
        for motion, group in by_motion.items():
            print(f"  {motion} only:")
            summarise(group)
    per_joint(cases)
    print(f"  fused solve: median {np.median(times):.2f} s per take of {frames} frames")


if __name__ == "__main__":
    main()
