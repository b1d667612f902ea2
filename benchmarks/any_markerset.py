"""Any marker set benchmark (printed, never asserted): segments found from the motion.

1. Synthetic subjects unlike the figure (CMU 41 labels, 5000 frames at 120 Hz, 1 mm noise, 2% gaps),
   thigh soft tissue 0 / 8 / 15 mm, wide-range and walking motions: the same take with its labels
   replaced by M01..M41 in random order. Per cell: the markers laid on their true segment, the
   joints within 1.2x (+0.5 mm) of the labelled solve's error from the truth, the worst joint
   solved, and the wall time of the labels-free and the labelled solves; '(lower body alone)' where
   the whole layout was refused and the pelvis and legs were solved alone.
2. The real captures in ../shared: what decided the segments (a bundled set's labels or the motion),
   and whether the skeleton is plausible (every bone 0.6-1.6x the figure's, left and right thighs and
   shanks within 15 mm, nothing flagged), or why it was refused.
3. Labelled real captures with their labels removed: the markers laid on the segment their labels
   name, and the centres' distance from the labelled solve's.
4. Technical clusters calibrated by a static trial: synthetic subjects whose walk carries clusters
   only (labels no set names; on rigid plates, so that soft tissue moves each plate as a whole)
   and whose static trial also carries landmarks_lowerbody's landmarks; per cell the worst leg
   joint and the worst knee along its axis, the walk alone and with the static trial.
5. Upper-body studies: part 1's takes without the pelvis's and legs' markers (a seated subject's
   chest, head and arms), '(upper body alone)' where the trunk, head and arms were laid alone.
6. One-arm studies: part 5's takes without one arm's markers too (the chest, head and the other
   arm), each side in turn.

    python benchmarks/any_markerset.py [--seeds 2] [--frames 5000]
"""

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from core.errors import CoreError  # noqa: E402
from core.files import ASSETS  # noqa: E402
from core.formats import atm, c3d, markerset  # noqa: E402
from core.maths import discovery, skeleton  # noqa: E402
from core.synthetic import clusters, scoring, subjects  # noqa: E402

SHARED = ROOT.parent / "shared" / "data" / "c3d"
# the goals: a joint counts as kept when within this factor (+ margin, metres) of the labelled
KEEP_FACTOR, KEEP_MARGIN = 1.2, 0.0005
LEFT_RIGHT = 0.015
MOTIONS = ("random", "gait")


def numbered(cap, seed):
    order = np.random.default_rng(seed).permutation(len(cap.labels))
    return replace(cap, labels=tuple(f"M{order[i] + 1:02d}" for i in range(len(cap.labels))), source="numbered.c3d")


def _without(cap, ms, segments):
    """The take without the markers ``ms`` puts on ``segments``."""
    segment = {m.label: m.segment for m in ms.markers}
    keep = [k for k, label in enumerate(cap.labels) if segment[label] not in segments]
    return replace(cap, labels=tuple(cap.labels[k] for k in keep), positions=cap.positions[:, keep],
                   residuals=cap.residuals[:, keep], camera_masks=cap.camera_masks[:, keep])


def synthetic(figure, ms, seeds, frames, without=()):
    """Part 1 (and part 5: ``without`` the pelvis's and legs' markers, an upper-body study)."""
    truth_segment = {m.label: m.segment for m in ms.markers if m.segment not in without}
    if without:
        print(f"\nwithout the markers of {', '.join(sorted(without))}")
    print(f"{'motion':7s} {'sta mm':>6s} {'seed':>4s} {'on segment':>11s} {'joints kept':>12s} {'worst':>24s} "
          f"{'free s':>7s} {'labels s':>8s}")
    times = []
    for motion in MOTIONS:
        for sta in (0.0, 0.008, 0.015):
            for seed in seeds:
                subject = subjects.make_subject(figure, ms, seed=seed, proportions=0.05, placement=0.01)
                cap, truth = subjects.subject_capture(subject, frames=frames, seed=seed, thigh_sta=sta, gaps=0.02,
                                                      motion=motion)
                cap = _without(cap, ms, without) if without else cap
                anon = numbered(cap, seed)
                t0 = time.perf_counter()
                labelled = skeleton.solve(cap, figure)
                t1 = time.perf_counter()
                try:
                    free = skeleton.solve(anon, figure)
                except CoreError as exc:
                    print(f"{motion:7s} {sta * 1000:6.0f} {seed:4d} refused: {str(exc)[:90]}")
                    continue
                t2 = time.perf_counter()
                times.append(t2 - t1)
                back = dict(zip(anon.labels, cap.labels))
                placed = {back[lbl]: seg for seg, lbls in (free.found or {"segments": {}})["segments"].items()
                          for lbl in lbls}
                right = sum(placed.get(lbl) == seg for lbl, seg in truth_segment.items())
                # fixed joints are the figure's, placed by their parent's frame: not the motion's to find
                a, b = ({n: j for n, j in scoring.score(sol, truth, subject.figure).items() if j.kind != "fixed"}
                        for sol in (labelled, free))
                kept = [n for n in a if n in b and b[n].error <= KEEP_FACTOR * a[n].error + KEEP_MARGIN]
                common = [n for n in a if n in b]
                worst = max(common, key=lambda n: b[n].error - a[n].error) if common else None
                errors = (f"{b[worst].error * 1000:5.1f}/{a[worst].error * 1000:5.1f} mm" if common
                          else "   no joint in common")
                part = f"  ({free.found['part']} alone)" if free.found and free.found["part"] else ""
                print(f"{motion:7s} {sta * 1000:6.0f} {seed:4d} {right:5d}/{len(truth_segment):<5d} "
                      f"{len(kept):6d}/{len(a):<5d} {worst or '-':>12s} {errors} {t2 - t1:7.2f} {t1 - t0:8.2f}{part}")
    if times:
        print(f"labels-free solve, {frames} frames x {len(truth_segment)} markers: median {np.median(times):.2f} s, "
              f"worst {max(times):.2f} s")


def _plausible(solution, figure):
    take = solution.takes[0]
    index = {j.name: k for k, j in enumerate(solution.joints)}
    lengths, problems = {}, [f"{j.name} flagged" for j in solution.joints if j.implausible]
    for k, j in enumerate(solution.joints):
        seg = figure.segment(j.segment)
        parent = figure.segments[seg.parent]
        if parent.joint.name not in index or not j.solved:
            continue
        d = np.linalg.norm(take.centres[:, k] - take.centres[:, index[parent.joint.name]], axis=1)
        d = d[np.isfinite(d)]
        if d.size:
            lengths[j.name] = float(np.median(d)) / float(np.linalg.norm(seg.joint.center - parent.joint.center))
            if not 0.6 <= lengths[j.name] <= 1.6:
                problems.append(f"{j.name} bone {lengths[j.name]:.2f}x")
    for joint in ("Knee", "Ankle", "Elbow", "Wrist"):
        a, b = lengths.get("Left" + joint), lengths.get("Right" + joint)
        if a is not None and b is not None:
            seg = figure.segment(solution.joint("Left" + joint).segment)
            bone = float(np.linalg.norm(seg.joint.center - figure.segments[seg.parent].joint.center))
            if abs(a - b) * bone > LEFT_RIGHT:
                problems.append(f"{joint}s {abs(a - b) * bone * 1000:.0f} mm apart")
    return problems


def real(figure):
    if not SHARED.is_dir():
        print(f"(real captures skipped: {SHARED} not found)")
        return
    print(f"\n{'capture':46s} {'decided by':24s} {'joints':>6s}  result")
    counts = {"plausible": 0, "refused": 0, "implausible": 0}
    for path in sorted(SHARED.glob("*.c3d")):
        try:
            cap = c3d.read(path)
            solution = skeleton.solve(cap, figure)
        except CoreError as exc:
            counts["refused"] += 1
            print(f"{path.name:46s} {'-':24s} {'-':>6s}  refused: {str(exc)[:110]}")
            continue
        by = "motion" if solution.found is not None else solution.markerset
        solved = sum(j.solved for j in solution.joints if j.kind != "fixed")
        problems = _plausible(solution, figure)
        counts["implausible" if problems else "plausible"] += 1
        extra = f"; objects {len(solution.found['objects'])}" if solution.found and solution.found["objects"] else ""
        print(f"{path.name:46s} {by:24s} {solved:6d}  {'; '.join(problems) or 'plausible'}{extra}")
    print(f"{counts['plausible']} plausible, {counts['implausible']} implausible, {counts['refused']} refused")


def unlabelled(figure):
    """The labelled real captures with their labels replaced by M01..Mnn: the markers the motion
    lays on the segment their labels name, and how far its centres lie from the labelled solve's."""
    if not SHARED.is_dir():
        return
    from core.model import points
    print(f"\n{'labels removed':46s} {'on segment':>11s}  centres from the labelled solve (median mm)")
    for name in ("cmu_85_02", "cmu_85_12", "tsal_MH_MH_Dynamic_BF08", "c3dio_Sample03_gait-pig-nz",
                 "ioanim_sample00_Vicon_pyCGM2_CGM24_Walking01", "ioanim_sample00_IST_Gait_with_EMG"):
        path = SHARED / f"{name}.c3d"
        if not path.is_file():
            continue
        cap = c3d.read(path)
        labelled = skeleton.solve(cap, figure)
        markers = [i for i, k in enumerate(cap.point_kinds) if k == points.MARKER]
        order = np.random.default_rng(0).permutation(len(cap.labels))
        labels = tuple(f"M{order[i] + 1:02d}" if i in markers else cap.labels[i] for i in range(len(cap.labels)))
        try:
            free = skeleton.solve(replace(cap, labels=labels), figure)
        except CoreError as exc:
            print(f"{path.name:46s} {'-':>11s}  refused: {str(exc)[:90]}")
            continue
        back = dict(zip(labels, cap.labels))
        truth = {lbl: seg for seg, lbls in labelled.segment_markers.items() for lbl in lbls}
        found = {back[lbl]: seg for seg, lbls in (free.found or {"segments": {}})["segments"].items() for lbl in lbls}
        right = sum(found.get(lbl) == seg for lbl, seg in truth.items())
        index = {j.name: k for k, j in enumerate(free.joints)}
        far = []
        for k, j in enumerate(labelled.joints):
            if j.solved and j.kind != "fixed" and free.joints[index[j.name]].solved:
                d = np.linalg.norm(labelled.takes[0].centres[:, k] - free.takes[0].centres[:, index[j.name]], axis=1)
                far.append(f"{j.name} {np.nanmedian(d) * 1000:.0f}")
        print(f"{path.name:46s} {right:5d}/{len(truth):<5d}  {', '.join(far) or 'no joint in common'}")


def calibrated(figure, seeds, frames):
    ms, walk_labels = clusters.with_clusters(markerset.read(ASSETS / "landmarks_lowerbody.txt"))
    legs = [f"{side}{j}" for side in ("Left", "Right") for j in ("Hip", "Knee", "Ankle")]
    print(f"\n{'clusters + static':17s} {'sta mm':>6s} {'seed':>4s} {'walk alone: worst, knee along':>30s} "
          f"{'with the static trial':>24s}  landmarks")
    for sta in (0.0, 0.008, 0.015):
        for seed in seeds:
            subject = subjects.make_subject(figure, ms, seed=seed, proportions=0.05, placement=0.01)
            cap, truth = subjects.subject_capture(subject, frames=frames, seed=seed, thigh_sta=sta, gaps=0.02,
                                                  motion="gait", cluster_share=1.0)
            static, _ = subjects.subject_capture(subject, frames=240, seed=seed + 1, motion="static")
            walk = clusters.walk_take(cap, walk_labels)
            cells = []
            for takes in ([walk], [walk, replace(static, source="static.c3d")]):
                try:
                    sol = skeleton.solve(takes, figure, segments="motion")
                except CoreError as exc:
                    cells.append((f"refused: {str(exc)[:40]}", None))
                    continue
                sc = scoring.score(sol, truth, subject.figure)
                worst = max(legs, key=lambda n: sc[n].error if n in sc else np.inf)
                along = max(sc[n].along if n in sc else np.inf for n in ("LeftKnee", "RightKnee"))
                w = sc[worst].error * 1000 if worst in sc else np.inf
                cells.append((f"{worst} {w:5.1f}, {along * 1000:5.1f} mm", sol))
            n = sum(len(v) for v in cells[1][1].found["landmarks"].values()) if cells[1][1] is not None else 0
            print(f"{'':17s} {sta * 1000:6.0f} {seed:4d} {cells[0][0]:>30s} {cells[1][0]:>24s}  {n}")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=2)
    p.add_argument("--frames", type=int, default=5000)
    args = p.parse_args(argv)
    figure = atm.read(ASSETS / "human16.atm")
    ms = markerset.read(ASSETS / "cmu41.txt")
    synthetic(figure, ms, list(range(3, 3 + args.seeds)), args.frames)
    real(figure)
    unlabelled(figure)
    calibrated(figure, list(range(1, 1 + 2 * args.seeds)), 3000)
    lower = {figure.segments[k].name for k in discovery.part_segments(figure, "lower body")}
    synthetic(figure, ms, list(range(3, 3 + args.seeds)), args.frames, without=lower)
    for side in ("Left", "Right"):
        synthetic(figure, ms, list(range(3, 3 + args.seeds)), args.frames,
                  without=lower | {side + segment for segment in ("UpperArm", "Forearm", "Hand")})


if __name__ == "__main__":
    main()
