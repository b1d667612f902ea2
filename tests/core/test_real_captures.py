"""The solver on real lab captures, with labels as stored, against the joint centres the labs'
pipelines (Vicon Nexus Plug-in Gait, pyCGM2) stored in the same files, and on two CMU takes of
one subject. Bounds are the measured figures (benchmarks/real_captures.py) with a margin."""

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT, shared_or_skip

from core.formats import atm, c3d, markerset
from core.maths import skeleton
from core.model import points

PLUG_IN_GAIT = ["ioanim_sample00_Vicon_pyCGM2_CGM24_Walking01", "c3dio_Sample03_gait-pig-nz",
                "c3dio_Sample23_Vicon_analysis", "tsal_FMC_MH0222_BP06", "tsal_MH_MH_Dynamic_BF08"]
LAB = points.LAB_CENTRES


@pytest.fixture(scope="module")
def figure():
    return atm.read(ROOT / "assets" / "human16.atm")


def _lab(cap, side, joint):
    centre = points.lab_centre(cap, side, joint)
    assert centre is not None, f"no lab centre for {side}{joint}"
    return centre


def _distance(a, b):
    return float(np.nanmedian(np.linalg.norm(a - b, axis=1)))


@pytest.fixture(scope="module")
def solved(figure):
    out = {}
    for name in PLUG_IN_GAIT:
        cap = c3d.read(shared_or_skip("c3d", f"{name}.c3d"))
        out[name] = cap, skeleton.solve(cap, figure)
    return out


def test_plug_in_gait_labels_solve_hips_knees_ankles(solved):
    for name, (cap, solution) in solved.items():
        assert solution.markerset in ("pig_lowerbody", "pig_fullbody"), name
        for side in ("Left", "Right"):
            for joint in LAB:
                assert solution.joint(side + joint).solved, (name, side + joint)
        used = {lbl for labels in solution.segment_markers.values() for lbl in labels}
        kinds = dict(zip(cap.labels, cap.point_kinds))
        assert all(kinds.get(lbl, "marker") == "marker" for lbl in used), name
        assert solution.matched.startswith(f"marker set {solution.markerset!r}: "), name


def test_centres_near_the_lab_pipelines(solved):
    hips, others = [], []
    for name, (cap, solution) in solved.items():
        for s, side in (("L", "Left"), ("R", "Right")):
            for joint in LAB:
                k = solution.joint_names.index(side + joint)
                d = _distance(solution.takes[0].centres[:, k], _lab(cap, s, joint))
                (hips if joint == "Hip" else others).append(d)
                assert d < 0.045, (name, side + joint, d)
    assert np.median(hips) < 0.015 and max(hips) < 0.03
    assert np.median(others) < 0.02


def test_knee_and_ankle_centres_sit_inside_the_joint(solved):
    """Half a knee (ankle) width from the lateral marker, as anatomy has it; never at the skin."""
    for name, (cap, solution) in solved.items():
        found = markerset.detect(cap.labels, cap.point_kinds)
        marker = {m.label: cap.positions[:, i] for i, m in found.mapping.items()}
        for s, side in (("L", "Left"), ("R", "Right")):
            knee = solution.takes[0].centres[:, solution.joint_names.index(side + "Knee")]
            ankle = solution.takes[0].centres[:, solution.joint_names.index(side + "Ankle")]
            assert 0.035 < _distance(knee, marker[s + "KNE"]) < 0.075, (name, side)
            assert 0.02 < _distance(ankle, marker[s + "ANK"]) < 0.065, (name, side)


def test_left_and_right_legs_agree(solved):
    for name, (_, solution) in solved.items():
        T = solution.takes[0].centres
        idx = solution.joint_names.index
        for a, b in (("Hip", "Knee"), ("Knee", "Ankle")):
            left = _distance(T[:, idx("Left" + a)], T[:, idx("Left" + b)])
            right = _distance(T[:, idx("Right" + a)], T[:, idx("Right" + b)])
            assert abs(left - right) < 0.02, (name, a, b, left, right)


def test_a_static_trial_lends_the_subjects_measurements(figure):
    """The walk BF08 has no PROCESSING; its static trial does (knee widths, rotation offsets)."""
    walk = c3d.read(shared_or_skip("c3d", "tsal_MH_MH_Dynamic_BF08.c3d"))
    static = c3d.read(shared_or_skip("c3d", "tsal_MH_MH_Cal_01.c3d"))
    alone, pooled = skeleton.solve(walk, figure), skeleton.solve([walk, static], figure)
    errors = []
    for solution in (alone, pooled):
        k = solution.joint_names.index("LeftKnee")
        errors.append(_distance(solution.takes[0].centres[:, k], _lab(walk, "L", "Knee")))
    assert errors[1] < errors[0] and errors[1] < 0.012
    # the static frames add a still cloud to a walk's flat one: the ankle still lands inside the
    # sanity bound of the lab's centre, never metres away
    ankle = pooled.joint("RightAnkle")
    assert ankle.solved and not ankle.implausible
    k = pooled.joint_names.index("RightAnkle")
    assert _distance(pooled.takes[0].centres[:, k], _lab(walk, "R", "Ankle")) < 0.015
    assert ("marker 'LKAX' is seen in under 20% of the frames of tsal_MH_MH_Dynamic_BF08.c3d; left out of the "
            "solve") in pooled.warnings


def test_two_takes_of_one_subject_agree_within_their_errors(figure):
    """The distance from a joint centre to each marker of its two segments does not depend on
    frames; its change between the CMU takes 85_02 and 85_12, over the combined standard errors
    (one axis of each), has an RMS near 1."""
    takes = [c3d.read(shared_or_skip("c3d", f"cmu_85_{t}.c3d")) for t in ("02", "12")]
    sols = [skeleton.solve(cap, figure) for cap in takes]
    ratios, changes = [], []
    for j0 in sols[0].joints:
        if not j0.solved or j0.kind == "fixed":
            continue
        j1 = sols[1].joint(j0.name)
        d = []
        for seg in (j0.segment, j0.parent):
            for label in sols[0].segment_markers[seg]:
                dist = [_distance(s.takes[0].centres[:, s.joint_names.index(j0.name)],
                                  cap.positions[:, [markerset.normalise(lb) for lb in cap.labels].index(label)])
                        for s, cap in zip(sols, takes)]
                d.append(dist[0] - dist[1])
        rms = float(np.sqrt(np.mean(np.square(d))))
        changes.append(np.abs(d).max())
        ratios.append(rms / np.hypot(j0.std_error, j1.std_error) * np.sqrt(3))
    # the issue's honest-uncertainty band; the priors' spreads are measured on synthetic subjects,
    # not on these takes, so this is an independent check
    assert 0.5 < np.sqrt(np.mean(np.square(ratios))) < 2.0
    assert max(changes) < 0.035


def test_helen_hayes_labels_solve_by_their_descriptions(figure):
    """Motion Analysis stores R.Knee and R.Knee.Medial both as RKNE, the full names in the
    descriptions: matched by them, the centres lie near its lab's dynamic ones (measured 8-22 mm;
    with the Plug-in Gait set that names only 14 of its markers they were 46-218 mm off) and the
    thighs agree left and right (1 mm; 74 mm before)."""
    cap = c3d.read(shared_or_skip("c3d", "ioanim_sample00_MAC_Sample_Jump2.c3d"))
    solution = skeleton.solve(cap, figure)
    assert solution.markerset == "helen_hayes"
    centres = solution.takes[0].centres
    at = {name: centres[:, solution.joint_names.index(name)] for name in solution.joint_names}
    for side, name in (("L", "Left"), ("R", "Right")):
        for joint, bound in (("Hip", 0.03), ("Knee", 0.025), ("Ankle", 0.025)):
            assert _distance(at[name + joint], _lab(cap, side, joint)) < bound, name + joint
        lateral = cap.positions[:, cap.labels.index(f"{side}KNE")]
        assert 0.045 < _distance(at[name + "Knee"], lateral) < 0.07, name
    thighs = [_distance(at[f"{name}Hip"], at[f"{name}Knee"]) for name in ("Left", "Right")]
    assert abs(thighs[0] - thighs[1]) < 0.01


def test_an_unknown_marker_set_without_motion_is_an_error_naming_the_labels_and_why(tmp_path):
    """54 numbered markers over 29 frames (about one second of standing): no set names them, and
    too few frames move for the motion to decide."""
    path = shared_or_skip("c3d", "ezc3dtf_Optotrak.c3d")
    run = subprocess.run([sys.executable, "-m", "core", "solve", str(path)], cwd=ROOT, capture_output=True,
                         text=True)
    assert run.returncode == 2
    labels = ", ".join(f"Marker_{i}" for i in range(1, 41))
    assert run.stderr.splitlines()[-1] == (
        f"error: ezc3dtf_Optotrak.c3d: no marker set names its markers (found 54: {labels} and 14 more); "
        "the bundled sets are cmu41, pig_lowerbody, pig_fullbody, helen_hayes, landmarks_lowerbody, pig_kad, "
        "qualisys_ior, optitrack_baseline, optitrack_conventional, shogun_frontwaist, bts_davis. Map the labels "
        "in a correlation file: python -m core correlate CAPTURE.c3d -o corr.txt, edit each 'label = unknown' "
        "line, then solve with --correlation corr.txt (or give --markerset). Nor does the motion decide: "
        "ezc3dtf_Optotrak.c3d: no person found: 29 frames are too few to tell segments apart from the motion "
        "(at least 40)")


def test_json_is_strict_and_carries_the_new_fields(tmp_path):
    path = shared_or_skip("c3d", "c3dio_Sample03_gait-pig-nz.c3d")
    out = tmp_path / "s.json"
    run = subprocess.run([sys.executable, "-m", "core", "solve", str(path), "--json", str(out)], cwd=ROOT,
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr

    def refuse(token):
        raise ValueError(f"non-standard JSON token {token}")
    data = json.loads(out.read_text(), parse_constant=refuse)
    assert data["markerset"] == "pig_lowerbody" and data["ignored_labels"] == ["*5", "*10"]   # never seen
    knee = next(j for j in data["joints"] if j["name"] == "LeftKnee")
    assert knee["method"] in ("sphere", "score") and 0 <= knee["data_share"] <= 1
    assert len(knee["covariance"]) == 3 and knee["implausible"] == []
    wrist = next(j for j in data["joints"] if j["name"] == "LeftWrist")
    assert wrist["solved"] is False and wrist["rms"] is None
    assert ("rotation_points: marker set 'pig_lowerbody': 13 markers matched; ignored 2 unknown marker(s): "
            "*5, *10; 70 model output(s) not used as markers\n") in run.stderr


def test_a_correlation_file_overrides_the_detection(tmp_path, figure):
    """correlate writes the detected set's template (model outputs 'unknown'); solving with it,
    without --markerset, reads the set the file names and gives the detected solve's joints."""
    path = shared_or_skip("c3d", "tsal_FMC_MH0222_BP06.c3d")
    corr = tmp_path / "corr.txt"
    run = subprocess.run([sys.executable, "-m", "core", "correlate", str(path), "-o", str(corr)], cwd=ROOT,
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    text = corr.read_text()
    assert text.startswith("90 WANDS\nMARKERSET pig_lowerbody.txt\n")
    assert "\nLHipMoment = unknown\n" in text and "\nLKNE = LKNE Left knee, lateral epicondyle\n" in text
    out = tmp_path / "s.json"
    run = subprocess.run([sys.executable, "-m", "core", "solve", str(path), "--correlation", str(corr), "--json",
                          str(out)], cwd=ROOT, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    data = json.loads(out.read_text())
    assert data["matched"] == f"correlation {corr}"
    detected = skeleton.solve(c3d.read(path), figure)
    for joint in data["joints"]:
        if joint["solved"] and joint["kind"] != "fixed":
            assert np.allclose(joint["center_in_parent"], detected.joint(joint["name"]).center_in_parent, atol=1e-9)


def test_a_template_for_a_capture_with_duplicate_labels_reads_back(tmp_path, figure):
    """MAC Sample_Jump2 holds RKNE twice (read as RKNE and RKNE#15, R.Knee.Medial by its
    description): its correlation template quotes the renamed label with the marker its
    description names, and solving with it gives the detected solve's joints."""
    path = shared_or_skip("c3d", "ioanim_sample00_MAC_Sample_Jump2.c3d")
    corr = tmp_path / "corr.txt"
    run = subprocess.run([sys.executable, "-m", "core", "correlate", str(path), "-o", str(corr)], cwd=ROOT,
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    text = corr.read_text()
    assert text.startswith("51 WANDS\nMARKERSET helen_hayes.txt\n")
    assert '\n"RKNE#15" = R.Knee.Medial Right knee, medial epicondyle\n' in text
    assert '\n"VRKN#37" = unknown\n' in text
    out = tmp_path / "s.json"
    run = subprocess.run([sys.executable, "-m", "core", "solve", str(path), "--correlation", str(corr), "--json",
                          str(out)], cwd=ROOT, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    detected = skeleton.solve(c3d.read(path), figure)
    solved = [j for j in json.loads(out.read_text())["joints"] if j["solved"] and j["kind"] != "fixed"]
    assert {j["name"] for j in solved} >= {"LeftHip", "LeftKnee", "LeftAnkle", "RightHip", "RightKnee", "RightAnkle"}
    for joint in solved:
        assert np.allclose(joint["center_in_parent"], detected.joint(joint["name"]).center_in_parent, atol=1e-9)


def test_helen_hayes_long_labels_solve_as_the_short_ones(figure):
    """The MAC jump relabelled with its own full names (its descriptions: R.Knee, R.Knee.Medial,
    V_R.Knee_JC ...), as files with long labels store them, solves to the same joints."""
    from dataclasses import replace
    cap = c3d.read(shared_or_skip("c3d", "ioanim_sample00_MAC_Sample_Jump2.c3d"))
    long = replace(cap, labels=cap.point_descriptions, parameters={})
    assert len(set(long.labels)) == len(long.labels) and "R.Knee.Medial" in long.labels
    short, full = skeleton.solve(cap, figure), skeleton.solve(long, figure)
    assert full.markerset == "helen_hayes"
    assert [j.name for j in full.joints if j.solved] == [j.name for j in short.joints if j.solved]
    for joint in short.joints:
        if joint.solved and joint.kind != "fixed":
            assert np.allclose(full.joint(joint.name).center_in_parent, joint.center_in_parent, atol=1e-9), joint.name


def test_a_static_trials_landmarks_place_the_walks_knees_and_ankles(figure):
    """IST's gait trial carries lateral femoral condyles and malleoli only; its static trial adds
    the medial ones. Pooled, the static's landmark midpoints (measured in the thigh and shank
    frames) place the knees and ankles: in the static they lie on those midpoints (measured
    1-5 mm; 18-73 mm when only the lateral marker anchored them) and the legs agree left and right
    (1-2 mm; 4-13 mm before)."""
    walk = c3d.read(shared_or_skip("c3d", "ioanim_sample00_IST_Gait_with_EMG.c3d"))
    static = c3d.read(shared_or_skip("c3d", "ioanim_sample00_IST_Static_Pose.c3d"))
    solution = skeleton.solve([walk, static], figure)
    assert solution.markerset == "landmarks_lowerbody"
    centres = solution.takes[1].centres
    at = {name: centres[:, solution.joint_names.index(name)] for name in solution.joint_names}
    for side, name in (("L", "Left"), ("R", "Right")):
        for joint, lateral, medial in (("Knee", "LFC", "MFC"), ("Ankle", "LMA", "MMA")):
            mid = (static.marker(side + lateral) + static.marker(side + medial)) / 2
            assert _distance(at[name + joint], mid) < 0.01, name + joint
    walked = solution.takes[0].centres
    ends = {"thigh": ("Hip", "Knee"), "shank": ("Knee", "Ankle")}
    lengths = {(name, seg): _distance(walked[:, solution.joint_names.index(name + a)],
                                      walked[:, solution.joint_names.index(name + b)])
               for name in ("Left", "Right") for seg, (a, b) in ends.items()}
    for seg in ("thigh", "shank"):
        assert abs(lengths["Left", seg] - lengths["Right", seg]) < 0.005, seg
