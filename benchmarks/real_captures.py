"""Real-captures benchmark (printed, never asserted): every real capture in ../shared/data/c3d
whose labels a bundled marker set names, solved with labels as stored (no correlation file).

Per capture: the distance of each hip, knee and ankle centre to the lab pipeline's centre stored
in the file (``?HJC``/``?KJC``/``?AJC``, pyCGM2's ``*_CGM_2.4``, else Plug-in Gait's bone points
``?FEP``/``?FEO``/``?TIO``), the knee and ankle centres' distance to the lateral knee and ankle
markers, left/right segment lengths, the share of frames with joint centres; then the two CMU
subject-85 takes: the change of each joint's invariants (distance from the centre to each marker of
its two segments) and that change over the combined standard errors, over every marker and again
over the markers that kept their place on their segment between the takes (a marker re-placed
between sessions moves its invariants by its own displacement, which no solve can undo).

    python benchmarks/real_captures.py [--data DIR]
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from core.files import ASSETS  # noqa: E402
from core.formats import atm, c3d, markerset  # noqa: E402
from core.maths import skeleton  # noqa: E402
from core.model import points  # noqa: E402

JOINTS = ("Hip", "Knee", "Ankle")
LATERAL = {"Knee": "KNE", "Ankle": "ANK"}
LENGTHS = {"thigh": ("Hip", "Knee"), "shank": ("Knee", "Ankle"), "upper arm": ("Shoulder", "Elbow"),
           "forearm": ("Elbow", "Wrist")}
SIDES = {"L": "Left", "R": "Right"}
# a marker whose median distance to another marker of its segment changes by more than this (m)
# between the two CMU takes was re-placed (or slid) on its segment: the invariants goal's own bound
REPLACED = 0.010


def marker(cap, match, label):
    for i, m in match.mapping.items():
        if m.label == label:
            return cap.positions[:, i]
    return None


def median_distance(a, b):
    d = np.linalg.norm(a - b, axis=1)
    return float(np.nanmedian(d)) if np.isfinite(d).any() else float("nan")


def centres(solution, take=0):
    return {j.name: solution.takes[take].centres[:, k] for k, j in enumerate(solution.joints) if j.solved}


def fmt(x, width=6):
    return f"{x * 1000:{width}.0f}" if np.isfinite(x) else f"{'-':>{width}s}"


# dynamic trial -> the same subject's static trial, pooled as a second take (it lends the
# subject's PROCESSING measurements: knee and ankle widths, thigh and shank rotation offsets)
STATIC = {"tsal_MH_MH_Dynamic_BF08.c3d": "tsal_MH_MH_Cal_01.c3d",
          "tsal_FMC_MH0222_BP06.c3d": "tsal_FMC_MH0222_BP01.c3d",
          "ioanim_sample00_IST_Gait_with_EMG.c3d": "ioanim_sample00_IST_Static_Pose.c3d"}


def capture_row(path, figure, static=None):
    cap = c3d.read(path)
    try:
        match = markerset.detect(cap.labels, cap.point_kinds, source=path.name, descriptions=cap.point_descriptions)
    except markerset.NoMarkerSet:
        return None
    legs = {m.label for m in match.mapping.values()} & {"LKNE", "RKNE", "LANK", "RANK"}
    if not legs:
        return None
    t0 = time.perf_counter()
    takes = [cap] + ([c3d.read(static)] if static is not None else [])
    solution = skeleton.solve(takes, figure, match.markerset)
    seconds = time.perf_counter() - t0
    got = centres(solution)
    name = path.name if static is None else f"{path.stem} + static"
    row = {"file": name, "set": match.markerset.name, "frames": cap.n_frames, "seconds": seconds}
    for side, name in SIDES.items():
        for joint in JOINTS:
            c = got.get(name + joint)
            lab = points.lab_centre(cap, side, joint)
            row[f"{side}{joint} lab"] = median_distance(c, lab) if c is not None and lab is not None else np.nan
            if joint in LATERAL:
                m = marker(cap, match, side + LATERAL[joint])
                row[f"{side}{joint} lat"] = median_distance(c, m) if c is not None and m is not None else np.nan
            row[f"{side}{joint} seen"] = float(np.isfinite(c).all(axis=1).mean()) if c is not None else 0.0
        for seg, (a, b) in LENGTHS.items():
            ca, cb = got.get(name + a), got.get(name + b)
            row[f"{side} {seg}"] = median_distance(ca, cb) if ca is not None and cb is not None else np.nan
    return row


def print_captures(rows):
    print("\nReal captures: joint centre to the lab's centre and to the lateral marker (median, mm)")
    head = f"{'capture':44s} {'set':13s}" + "".join(f"{s + j[:2]:>6s}" for s in "LR" for j in JOINTS)
    head += "".join(f"{s + j[:2] + '-m':>7s}" for s in "LR" for j in LATERAL) + f"{'seen%':>6s}{'s':>6s}"
    print(head)
    for r in rows:
        line = f"{r['file'][:44]:44s} {r['set']:13s}"
        line += "".join(fmt(r[f"{s}{j} lab"]) for s in "LR" for j in JOINTS)
        line += "".join(fmt(r[f"{s}{j} lat"], 7) for s in "LR" for j in LATERAL)
        seen = min(r[f"{s}{j} seen"] for s in "LR" for j in JOINTS)
        line += f"{seen * 100:6.0f}{r['seconds']:6.2f}"
        print(line)
    single = [r for r in rows if not r["file"].endswith(" + static")]
    pooled = {r["file"].replace(" + static", ".c3d"): r for r in rows if r["file"].endswith(" + static")}
    paired = [pooled.get(r["file"], r) for r in single]
    for title, group in (("each capture alone", single), ("walks with their static trials", paired)):
        for kind, joints in (("hip", ("Hip",)), ("knee+ankle", ("Knee", "Ankle"))):
            vals = np.array([r[f"{s}{j} lab"] for r in group for s in "LR" for j in joints])
            ok = vals[np.isfinite(vals)]
            if ok.size:
                print(f"  {title}: {kind} to the lab's centre: median {np.median(ok) * 1000:.1f} mm, worst "
                      f"{ok.max() * 1000:.1f} mm over {ok.size} centres")
    for joint in LATERAL:
        vals = np.array([r[f"{s}{joint} lat"] for r in rows for s in "LR"])
        ok = vals[np.isfinite(vals)]
        if ok.size:
            print(f"  {joint.lower()} centre to the lateral marker: {ok.min() * 1000:.0f}-{ok.max() * 1000:.0f} mm")
    print("\nLeft/right segment lengths (median, mm): left right |difference|")
    print(f"{'capture':44s}" + "".join(f"{seg:>20s}" for seg in LENGTHS))
    worst = 0.0
    for r in rows:
        line = f"{r['file'][:44]:44s}"
        for seg in LENGTHS:
            a, b = r[f"L {seg}"], r[f"R {seg}"]
            diff = abs(a - b)
            worst = max(worst, diff) if np.isfinite(diff) else worst
            line += f"{fmt(a, 6)}{fmt(b, 6)}{fmt(diff, 8)}"
        print(line)
    print(f"  worst left/right difference: {worst * 1000:.0f} mm")


def invariants(solution, cap, figure, match):
    """{joint: {marker label: median distance (m)}} and {joint: 1-D standard error (m)}."""
    labels = {m.label: i for i, m in match.mapping.items()}
    out, se = {}, {}
    for k, j in enumerate(solution.joints):
        if not j.solved or j.kind == "fixed":
            continue
        c = solution.takes[0].centres[:, k]
        dists = {}
        for seg in (j.segment, j.parent):
            for lbl in solution.segment_markers.get(seg, ()):
                if lbl in labels:
                    dists[lbl] = median_distance(c, cap.positions[:, labels[lbl]])
        out[j.name] = dists
        se[j.name] = j.std_error / np.sqrt(3)
    return out, se


def replaced(solution, caps, matches):
    """Markers whose median distance to another marker of their segment differs between the takes by
    more than REPLACED: {label: (other label, change m)}."""
    out = {}
    for labels in solution.segment_markers.values():
        for i, a in enumerate(labels):
            for b in labels[i + 1:]:
                d = [median_distance(marker(c, m, a), marker(c, m, b)) if marker(c, m, a) is not None
                     and marker(c, m, b) is not None else np.nan for c, m in zip(caps, matches)]
                change = d[0] - d[1]
                if np.isfinite(change) and abs(change) > REPLACED:
                    for lbl, other in ((a, b), (b, a)):
                        if abs(change) > abs(out.get(lbl, ("", 0.0))[1]):
                            out[lbl] = (other, change)
    return out


def print_cmu(data, figure):
    paths = [data / "cmu_85_02.c3d", data / "cmu_85_12.c3d"]
    if not all(p.exists() for p in paths):
        print("\nCMU 85: the takes are absent")
        return
    res, caps, matches, sol = [], [], [], None
    for p in paths:
        cap = c3d.read(p)
        match = markerset.detect(cap.labels, cap.point_kinds, descriptions=cap.point_descriptions)
        sol = skeleton.solve(cap, figure, match.markerset)
        res.append(invariants(sol, cap, figure, match))
        caps.append(cap)
        matches.append(match)
    moved = replaced(sol, caps, matches)
    (inv_a, se_a), (inv_b, se_b) = res
    print("\nCMU 85_02 vs 85_12: change of the joint-to-marker distances (mm) and change / combined std error; "
          "'kept': over the markers that kept their place")
    print(f"{'joint':16s}{'rms change':>11s}{'max change':>11s}{'se 02':>7s}{'se 12':>7s}{'ratio':>7s}"
          f"{'kept rms':>9s}{'kept max':>9s}{'ratio':>7s}")
    ratios, kept_ratios, worst, kept_worst = [], [], 0.0, 0.0
    for name in inv_a:
        if name not in inv_b:
            continue
        shared = [m for m in inv_a[name] if m in inv_b[name]]
        d = np.array([inv_a[name][m] - inv_b[name][m] for m in shared])
        k = np.array([inv_a[name][m] - inv_b[name][m] for m in shared if m not in moved])
        if not d.size:
            continue
        combined = float(np.hypot(se_a[name], se_b[name]))
        line = f"{name:16s}"
        for values, into in ((d, ratios), (k, kept_ratios)):
            if not values.size:
                line += f"{'-':>9s}{'-':>9s}{'-':>7s}"
                continue
            rms = float(np.sqrt(np.mean(values ** 2)))
            ratio = rms / combined if combined > 0 else np.inf
            into.append(ratio)
            width = 11 if into is ratios else 9
            line += f"{rms * 1000:{width}.1f}{np.abs(values).max() * 1000:{width}.1f}"
            line += f"{se_a[name] * 1000:7.1f}{se_b[name] * 1000:7.1f}" if into is ratios else ""
            line += f"{ratio:7.2f}"
        worst = max(worst, float(np.abs(d).max()))
        kept_worst = max(kept_worst, float(np.abs(k).max()) if k.size else 0.0)
        print(line)
    print("  re-placed between the takes: " + ", ".join(
        f"{lbl} ({other} {change * 1000:+.0f} mm)" for lbl, (other, change) in sorted(moved.items())))
    ratio = float(np.sqrt(np.mean(np.square(ratios))))
    kept = float(np.sqrt(np.mean(np.square(kept_ratios)))) if kept_ratios else float("nan")
    print(f"  worst invariant change {worst * 1000:.1f} mm; RMS of the ratios {ratio:.2f} (goal 0.5-2)")
    print(f"  markers that kept their place: worst invariant change {kept_worst * 1000:.1f} mm; "
          f"RMS of the ratios {kept:.2f}")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", default=str(ROOT.parent / "shared" / "data" / "c3d"))
    args = p.parse_args(argv)
    data = Path(args.data)
    if not data.is_dir():
        print(f"real-captures benchmark: {data} is absent (the ../shared data folder); nothing to measure")
        return 0
    figure = atm.read(ASSETS / "human16.atm")
    rows = [r for r in (capture_row(path, figure) for path in sorted(data.glob("*.c3d"))) if r is not None]
    rows += [capture_row(data / dyn, figure, data / static) for dyn, static in sorted(STATIC.items())
             if (data / dyn).exists() and (data / static).exists()]
    print_captures(rows)
    print_cmu(data, figure)
    return 0


if __name__ == "__main__":
    sys.exit(main())
