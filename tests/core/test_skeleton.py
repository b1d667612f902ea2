"""The hierarchy solver on synthetic captures with known joint centres, and on real CMU takes."""

import json
from dataclasses import replace

import numpy as np
import pytest
from conftest import shared_or_skip

from core import cli
from core import tolerances as tol
from core.errors import CoreError
from core.files import ASSETS
from core.formats import c3d, correlation, markerset
from core.maths import anatomy, angles, estimates, rotations, skeleton
from core.synthetic import scoring, subjects, synth


@pytest.fixture(scope="module")
def solved(figure, marker_set):
    cap, truth = synth.figure_capture(figure, marker_set, frames=2400, noise=0.001, seed=1)
    return cap, truth, skeleton.solve(cap, figure, marker_set)


def test_every_joint_solved_and_hinges_found_with_accurate_axes(figure, marker_set):
    """A subject unlike the figure (8% proportions, markers placed by hand) moving over a wide
    range: every joint solved, the hinges found with their true axes (world, against the subject's
    own) within 2 degrees, twice the 1 degree RMS of Ehrig et al. 2007 at 90 degrees of motion; the
    other joints ball joints. Their centres are held to truth in test_truth.py."""
    subject = subjects.make_subject(figure, marker_set, seed=21, proportions=0.08)
    cap, truth = subjects.subject_capture(subject, frames=2400, seed=21)
    solution = skeleton.solve(cap, figure, marker_set)
    assert all(j.solved for j in solution.joints)
    take = solution.takes[0]
    for name in ("LeftElbow", "RightElbow", "LeftKnee", "RightKnee"):
        j = solution.joint(name)
        assert j.kind == "hinge", name
        seg = subject.figure.segment(j.segment)
        got = np.einsum("fij,j->fi", take.axes[:, seg.parent], j.axis_in_parent)
        want = np.einsum("fij,j->fi", truth["rotations"][:, seg.parent], seg.joint.dofs[0].axis)
        angle = np.degrees(np.arccos(np.clip(np.abs(np.sum(got * want, axis=1)), 0, 1)))
        assert np.sqrt(np.nanmean(angle ** 2)) < 2.0, name
    for name in ("LeftHip", "LeftShoulder", "Waist"):
        assert solution.joint(name).kind == "ball"


def test_joint_angles_match_the_truth(solved, figure):
    cap, truth, solution = solved
    got = angles.joint_angles(solution, figure)
    for name in ("LeftKnee", "RightElbow"):
        seg = figure.segment(figure.segment(solution.joint(name).segment).index)
        diff = got[seg.name][:, 0] - truth["angles"][seg.index][:, 0]
        assert np.sqrt(np.nanmean(diff ** 2)) < 2.0, name          # degrees
    thigh = figure.segment("LeftThigh")
    diff = got["LeftThigh"] - truth["angles"][thigh.index]
    assert np.sqrt(np.nanmean(diff ** 2)) < 3.0


def test_decompose_inverts_the_forward_convention():
    rng = np.random.default_rng(0)
    axes = np.eye(3)[[0, 2, 1]] * np.array([[1], [-1], [1]])
    values = rng.uniform(-1.2, 1.2, (50, 3))
    R = np.eye(3)
    R = np.stack([rotations.axis_rotation(axes[0], values[:, 0])[i] @ rotations.axis_rotation(
        axes[1], values[:, 1])[i] @ rotations.axis_rotation(axes[2], values[:, 2])[i] for i in range(50)])
    assert np.allclose(rotations.decompose(R, axes), values)
    hinge = rotations.axis_rotation(axes[1], values[:, 0])
    assert np.allclose(rotations.decompose(hinge, axes[1:2])[:, 0], values[:, 0])
    del R


def test_takes_pool_and_gaps(figure, marker_set):
    a, ta = synth.figure_capture(figure, marker_set, frames=900, seed=2, gaps=0.1, subject="Ann")
    b, tb = synth.figure_capture(figure, marker_set, frames=900, seed=3, gaps=0.1, subject="Ann")
    solution = skeleton.solve([a, b], figure, marker_set)
    assert len(solution.takes) == 2
    knee = solution.joint("LeftKnee")
    assert len(knee.frames_used) == 2 and all(300 < f < 900 for f in knee.frames_used)
    errors = [synth.centre_errors(solution, truth, figure, take=k) for k, truth in enumerate((ta, tb))]
    for e in errors:
        assert max(e.values()) < 0.008, e


def test_degenerate_data_warns_per_joint(figure, marker_set):
    cap, truth = synth.figure_capture(figure, marker_set, frames=300, seed=4)
    pos = cap.positions.copy()
    shin = truth["rotations"][:, figure.segment("RightShin").index]
    hand = cap.labels.index("LFIN")
    pos[:, hand] = np.nan                       # a NaN-only track
    ank = cap.labels.index("RANK")
    for n, label in enumerate(("RHEE", "RTOE", "RMT5")):   # glued to the shin: no ankle motion
        offset = np.array([0.01 * n, -0.02 * n, 0.005])
        pos[:, cap.labels.index(label)] = pos[:, ank] + np.einsum("fij,j->fi", shin, offset)
    solution = skeleton.solve(c3d.Capture(cap.labels, pos, rate=cap.rate), figure, marker_set)
    assert not solution.joint("LeftWrist").solved
    assert "marker 'LFIN' is seen in under 20% of the frames of a take; left out of the solve" in solution.warnings
    assert solution.joint("LeftWrist").warnings == ("no markers on the segment; the joint cannot be solved",)
    ankle = solution.joint("RightAnkle")
    assert not ankle.solved and any(w.startswith("not solved:") for w in ankle.warnings)
    assert solution.joint("LeftKnee").solved and solution.joint("RightKnee").solved


def test_root_with_two_markers_solves_what_it_can(figure, marker_set):
    cap, truth = synth.figure_capture(figure, marker_set, frames=600, seed=5)
    keep = [i for i, lb in enumerate(cap.labels) if lb not in ("LFWT", "RFWT")]
    small = c3d.Capture([cap.labels[i] for i in keep], cap.positions[:, keep], rate=cap.rate)
    solution = skeleton.solve(small, figure, marker_set)
    assert any("root segment 'Hips' has 2 of the 3 markers" in w for w in solution.warnings)
    assert not solution.joint("LeftHip").solved and not solution.joint("Waist").solved
    assert any("never available" in w for w in solution.joint("Waist").warnings)
    for name in ("UpperNeck", "LeftWrist", "LeftShoulder"):      # below segments with 3+ markers
        assert solution.joint(name).solved, name
    errors = synth.centre_errors(solution, truth, figure)
    assert errors["UpperNeck"] < 0.005


def test_correlation_round_trip_and_resolution(tmp_path, marker_set):
    labels = ["Jim:LFWT", "Jim:RFWT", "Jim:Root", "Jim:LKNE"]
    corr = correlation.template(labels, marker_set)
    correlation.write(tmp_path / "c.txt", corr)
    back = correlation.read(tmp_path / "c.txt")
    assert back.count == 4 and back.markerset == "cmu41.txt"
    assert back.mapping() == {"Jim:LFWT": "LFWT", "Jim:RFWT": "RFWT", "Jim:LKNE": "LKNE"}
    mapping, warnings = correlation.resolve(back, labels, marker_set)
    assert sorted(m.label for m in mapping.values()) == ["LFWT", "LKNE", "RFWT"]
    bad = correlation.Correlation(2, "cmu41.txt", (("a", "LFWT", ""), ("b", "LFWT", "")))
    with pytest.raises(CoreError, match="both map to 'LFWT'"):
        correlation.resolve(bad, ["a", "b"], marker_set)
    unknown = correlation.Correlation(1, "cmu41.txt", (("a", "NOPE", ""),))
    assert "does not know" in correlation.resolve(unknown, ["a"], marker_set)[1][0]
    with pytest.raises(CoreError, match="outside"):
        correlation.markerset_path(correlation.Correlation(0, "../../etc/passwd", ()), tmp_path)
    (tmp_path / "x.txt").write_text("46 WANDS\nMARKERSET m.txt\nJim:A = A\nJim:A = B\n")
    with pytest.raises(CoreError, match="line 4: each capture label once"):
        correlation.read(tmp_path / "x.txt")
    (tmp_path / "x.txt").write_text("WANDS\n")
    with pytest.raises(CoreError, match="N WANDS"):
        correlation.read(tmp_path / "x.txt")


def test_cli_solve_json_npz(tmp_path, figure, marker_set, capsys):
    cap, truth = synth.figure_capture(figure, marker_set, frames=600, seed=6)
    c3d.write(tmp_path / "take.c3d", cap)
    code = cli.main(["solve", str(tmp_path / "take.c3d"), "--json", str(tmp_path / "s.json"),
                     "--npz", str(tmp_path / "s.npz"), "--frames", "0:500"])
    assert code == 0
    data = json.loads((tmp_path / "s.json").read_text())
    assert {j["name"] for j in data["joints"]} >= {"LeftKnee", "RightHip"}
    npz = np.load(tmp_path / "s.npz")
    assert npz["centres"].shape == (500, 15, 3) and npz["axes"].shape == (500, 16, 3, 3)
    k = list(npz["joint_names"]).index("LeftKnee")
    s = figure.segment("LeftShin").index
    assert np.nanmean(np.linalg.norm(npz["centres"][:, k] - truth["centres"][:500, s], axis=1)) < 0.006
    assert cli.main(["solve", str(tmp_path / "missing.c3d")]) == 2
    assert "cannot read" in capsys.readouterr().err
    assert cli.main(["solve", str(tmp_path / "take.c3d"), "--frames", "x"]) == 2
    # a slice from the end, written as a user would: the last 100 frames, as the solve of frames 500:
    assert cli.main(["solve", str(tmp_path / "take.c3d"), "--frames", "-100:", "--npz", str(tmp_path / "t.npz")]) == 0
    tail = np.load(tmp_path / "t.npz")
    assert tail["centres"].shape == (100, 15, 3)
    again = skeleton.solve(c3d.read(tmp_path / "take.c3d"), figure, frames=(500, None))
    np.testing.assert_array_equal(tail["centres"], again.takes[0].centres)


def test_cli_correlate_and_demo(tmp_path, figure, marker_set):
    cap, _ = synth.figure_capture(figure, marker_set, frames=50, seed=7, subject="Sam")
    c3d.write(tmp_path / "take.c3d", cap)
    assert cli.main(["correlate", str(tmp_path / "take.c3d"), "-o", str(tmp_path / "c.txt")]) == 0
    corr = correlation.read(tmp_path / "c.txt")
    assert corr.count == 41 and all(right for _, right, _ in corr.pairs)
    assert cli.main(["demo", "--frames", "600", "--out", str(tmp_path / "demo")]) == 0
    assert (tmp_path / "demo" / "solution.json").is_file()
    truth = np.load(tmp_path / "demo" / "demo_truth.npz")
    assert truth["centres"].shape == (600, 16, 3)


# joints whose centres the left/right agreement may move after the merge
_SYMMETRIC = {"LeftShin", "RightShin", "LeftFoot", "RightFoot", "LeftForearm", "RightForearm", "LeftHand",
              "RightHand"}


def test_cmu_takes(figure, marker_set):
    caps = [c3d.read(shared_or_skip("c3d", f"cmu_85_{t}.c3d")) for t in ("02", "12")]
    solution = skeleton.solve(caps, figure, marker_set)
    assert all(j.solved for j in solution.joints if j.kind != "fixed")
    merged = anchored = 0
    for j in solution.joints:
        if j.solved and j.kind != "fixed":
            # soft tissue: centimetres at worst, and a fit that misses by more (a pronating forearm
            # forced to a hinge) gets little weight; the error is bounded by the anatomical prior
            assert j.rms < 0.05 or j.data_share < 0.3, j.name
            assert j.std_error > 0.002, j.name       # skin markers: never claimed to the millimetre
            if j.prior_source and not any("bones to this joint" in w or "the motion decides" in w
                                          for w in j.warnings) and j.segment not in _SYMMETRIC:
                # a second method: the stored centre and covariance are the closed-form merge of
                # the stored data estimate and prior
                H = np.linalg.pinv(j.data_covariance + tol.COVARIANCE_FLOOR ** 2
                                   * anatomy.support(j.data_covariance), hermitian=True)
                expected = tol.PRIOR_SD[j.prior_source]
                if j.prior_source == "anchor":      # its marker's soft tissue, from the parent's markers
                    group = [[c.positions[:, [lb.split(":")[-1] for lb in c.labels].index(m)] for c in caps]
                             for m in solution.segment_markers[j.parent]]
                    expected = np.sqrt(expected ** 2 + estimates.soft_tissue([group]))
                    anchored += expected > tol.PRIOR_SD["anchor"] * 1.05
                assert j.prior_sd == pytest.approx(expected, rel=1e-9), j.name
                np.testing.assert_allclose(j.prior_covariance, expected ** 2 * np.eye(3), rtol=1e-9)
                Pi = np.linalg.inv(j.prior_covariance)
                np.testing.assert_allclose(np.linalg.inv(H + Pi), j.covariance, rtol=1e-6, atol=1e-12)
                np.testing.assert_allclose(np.linalg.solve(H + Pi, H @ j.data_in_parent + Pi @ j.prior_in_parent),
                                           j.center_in_parent, atol=1e-9)
                merged += 1
    assert merged >= 5          # waist, neck, shoulders and hips at least
    assert anchored >= 1        # skin markers' soft tissue widens an anchored prior
    knee = solution.joint("LeftKnee").center_in_parent
    hip_to_knee = np.linalg.norm(knee)
    assert 0.3 < hip_to_knee < 0.6   # the thigh frame's origin is the hip centre


def test_nothing_solvable_exits_2_and_few_frames_warn(tmp_path, figure, marker_set):
    cap, _ = synth.figure_capture(figure, marker_set, frames=200, seed=8)
    hips = [i for i, lb in enumerate(cap.labels) if lb in ("LFWT", "RFWT", "LBWT", "RBWT")]
    only_root = c3d.Capture([cap.labels[i] for i in hips], cap.positions[:, hips], rate=cap.rate)
    c3d.write(tmp_path / "root.c3d", only_root)
    assert cli.main(["solve", str(tmp_path / "root.c3d")]) == 2
    short = c3d.Capture(cap.labels, cap.positions[:3], rate=cap.rate)
    solution = skeleton.solve(short, figure, marker_set)
    assert not any(j.solved for j in solution.joints if j.kind != "fixed")
    assert all(any("not solved" in w for w in j.warnings) for j in solution.joints if j.kind != "fixed")
    c3d.write(tmp_path / "ok.c3d", cap)
    assert cli.main(["solve", str(tmp_path / "ok.c3d")]) == 0


def test_a_solve_of_nothing_says_why_and_writes_nothing(tmp_path, figure, marker_set, capsys):
    """The lower-body Plug-in Gait set on a CMU take names its legs' markers but none of its pelvis:
    the error names that first cause, once for the joints it stops; no --json is written and an
    older file at the path is kept."""
    cap, _ = synth.figure_capture(figure, marker_set, frames=300, seed=8)
    c3d.write(tmp_path / "take.c3d", cap)
    (tmp_path / "old.json").write_text("kept")
    code = cli.main(["solve", str(tmp_path / "take.c3d"), "--markerset", "pig_lowerbody", "--json",
                     str(tmp_path / "old.json"), "--npz", str(tmp_path / "new.npz")])
    err = capsys.readouterr().err.splitlines()
    assert code == 2
    assert err[-1] == ("rotation_points: error: no joint could be solved: the root segment 'Hips' has 0 of the 3 "
                       "markers its frame needs; only joints below segments with 3 markers solve; Waist and 2 other "
                       "joints: not solved: the frame of 'Hips' is never available; LowerNeck: fixed joint: the "
                       "figure's rest frames are unknown")
    assert f"rotation_points: not written: {tmp_path / 'old.json'}" in err
    assert (tmp_path / "old.json").read_text() == "kept" and not (tmp_path / "new.npz").exists()


def test_frames_are_a_python_slice_of_each_take_and_an_empty_one_is_refused(figure, marker_set):
    cap, truth = synth.figure_capture(figure, marker_set, frames=300, seed=8)
    cap = replace(cap, first_frame=101, source="/data/walk.c3d")
    last = skeleton.solve(cap, figure, marker_set, frames=(-120, None))
    assert last.takes[0].first_frame == 101 + 180 and last.takes[0].centres.shape[0] == 120
    k, s = last.joint_names.index("LeftHip"), figure.segment("LeftThigh").index
    assert np.nanmax(np.linalg.norm(last.takes[0].centres[:, k] - truth["centres"][180:, s], axis=1)) < 0.01
    for frames, text in (((10, 5), "10:5"), ((400, None), "400:"), ((None, -300), ":-300")):
        with pytest.raises(CoreError) as info:
            skeleton.solve(cap, figure, marker_set, frames=frames)
        assert str(info.value) == f"walk.c3d: frames {text} select none of its 300 frames"


def test_takes_of_another_marker_set_are_refused_naming_the_take(figure, marker_set):
    cap, _ = synth.figure_capture(figure, marker_set, frames=200, seed=8)
    other = replace(cap, labels=tuple(f"M{i:02d}" for i in range(len(cap.labels))), source="/data/other.c3d")
    with pytest.raises(CoreError) as info:
        skeleton.solve([replace(cap, source="/data/walk.c3d"), other], figure)
    assert str(info.value) == ("other.c3d: none of its 41 labels is named as in walk.c3d (by marker set 'cmu41'): "
                               "takes solved together are one actor's, in one marker set")
    # nor by the segments the motion finds in a numbered take
    numbered = replace(cap, labels=tuple(f"N{i:02d}" for i in range(len(cap.labels))), source="/data/walk.c3d")
    with pytest.raises(CoreError) as info:
        skeleton.solve([numbered, other], figure, segments="motion")
    assert str(info.value) == ("other.c3d: none of its 41 labels is named as in walk.c3d (by the segments found from "
                               "the motion): takes solved together are one actor's, in one marker set")
    # a marker missing from one take is left out of all, naming the take
    gone = replace(cap, positions=cap.positions.copy(), source="/data/short.c3d")
    gone.positions[:, cap.labels.index("LFIN")] = np.nan
    solution = skeleton.solve([cap, gone], figure, marker_set)
    assert "marker 'LFIN' is seen in under 20% of the frames of short.c3d; left out of the solve" in solution.warnings


def test_coplanar_and_collinear_clouds_do_not_crash(figure, marker_set):
    cap, _ = synth.figure_capture(figure, marker_set, frames=200, seed=9)
    pos = cap.positions.copy()
    ank = pos[:, cap.labels.index("LANK")]
    for n, label in enumerate(("LHEE", "LTOE", "LMT5")):       # the foot's markers all on one line
        pos[:, cap.labels.index(label)] = ank + np.array([0, 0, 0.01]) * (1 + n)
    solution = skeleton.solve(c3d.Capture(cap.labels, pos, rate=cap.rate), figure, marker_set)
    assert solution.joint("LeftKnee").solved
    assert solution.joint("RightAnkle").solved


def test_gaps_and_noise_keep_centres_close_and_present(figure, marker_set):
    """8% of every marker's frames missing in runs, 2 mm noise: joint centres on at least 85% of
    the frames (segment frames bridge short gaps), mean error under 5 mm, worst joint under 9 mm."""
    cap, truth = synth.figure_capture(figure, marker_set, frames=2400, noise=0.002, gaps=0.08, seed=3)
    solution = skeleton.solve(cap, figure, marker_set)
    errors = synth.centre_errors(solution, truth, figure)
    assert len(errors) == 15
    assert np.mean(list(errors.values())) < 0.005 and max(errors.values()) < 0.009, errors
    seen = np.isfinite(solution.takes[0].centres).all(axis=2).mean(axis=0)
    assert seen.min() >= 0.85, seen


def test_a_bone_twice_its_figure_length_is_flagged(figure, marker_set):
    """Markers of a figure whose left shin is 1.1 m long, solved with the bundled figure: the
    motion decides against the figure's prior (0.68 m away), so the bone comes out as long as it
    is, and is flagged; its centre sits among the foot's markers, so only the length is."""
    from dataclasses import replace
    segs = list(figure.segments)
    foot = figure.segment("LeftFoot")
    segs[foot.index] = replace(foot, joint=replace(foot.joint, center=foot.joint.center - [0, 0, 0.68]))
    tall = replace(figure, segments=tuple(segs))
    cap, _ = synth.figure_capture(tall, marker_set, frames=1200, seed=6)
    solution = skeleton.solve(cap, figure, marker_set)
    ankle = solution.joint("LeftAnkle")
    assert ankle.solved and len(ankle.implausible) == 1
    words = ankle.implausible[0].split()
    assert " ".join(words[:6]) == "implausible: the bone from LeftKnee is" and 1078 <= int(words[6]) <= 1122
    assert ankle.implausible[0].endswith(" mm, the figure's 420 mm")
    assert all(w in ankle.warnings for w in ankle.implausible)
    assert any(w.startswith("the motion puts the centre ") and w.endswith(": the motion decides")
               for w in ankle.warnings)
    assert not solution.joint("RightAnkle").implausible
    assert solution.as_dict()["joints"][solution.joint_names.index("LeftAnkle")]["implausible"] == list(
        ankle.implausible)


def test_left_and_right_bones_farther_apart_than_anatomy_allows_are_flagged(figure, marker_set):
    """A left shin 90 mm longer than the right (each within IMPLAUSIBLE_SHORT..LONG of the
    figure's): the motion measures it, and both ankles are flagged, since nothing tells which side
    is wrong; the knees' bones, equal, are not."""
    from dataclasses import replace
    segs = list(figure.segments)
    foot = figure.segment("LeftFoot")
    segs[foot.index] = replace(foot, joint=replace(foot.joint, center=foot.joint.center - [0, 0, 0.09]))
    cap, _ = synth.figure_capture(replace(figure, segments=tuple(segs)), marker_set, frames=1200, seed=6)
    solution = skeleton.solve(cap, figure, marker_set)
    left, right = solution.joint("LeftAnkle"), solution.joint("RightAnkle")
    assert len(left.implausible) == len(right.implausible) == 1
    words = left.implausible[0].split()
    gap = int(words[6])
    assert 80 <= gap <= 100 and gap > tol.IMPLAUSIBLE_LEFT_RIGHT * 1000
    assert left.implausible[0] == f"implausible: the bone from LeftKnee is {gap} mm longer than its other side's"
    assert right.implausible[0] == f"implausible: the bone from RightKnee is {gap} mm shorter than its other side's"
    assert left.implausible[0] in left.warnings and right.implausible[0] in right.warnings
    assert not solution.joint("LeftKnee").implausible and not solution.joint("RightKnee").implausible
    # a left/right difference within anatomy's is no flag
    segs[foot.index] = replace(foot, joint=replace(foot.joint, center=foot.joint.center - [0, 0, 0.01]))
    cap, _ = synth.figure_capture(replace(figure, segments=tuple(segs)), marker_set, frames=1200, seed=6)
    assert not any(j.implausible for j in skeleton.solve(cap, figure, marker_set).joints)


def test_an_unnamed_rigid_marker_joins_its_segment(figure, marker_set):
    """A thigh wand no marker set names moves rigidly with the thigh: it joins it, with a warning;
    in a capture where nothing moves, nothing is rigid against anything else and it joins nothing."""
    cap, truth = synth.figure_capture(figure, marker_set, frames=900, seed=4)
    thigh = figure.segment("LeftThigh")
    R, o = truth["rotations"][:, thigh.index], truth["centres"][:, thigh.index]
    wand = o + np.einsum("fij,j->fi", R, [0.12, 0.02, -0.25])
    labels = cap.labels + ("WAND",)
    pos = np.concatenate([cap.positions, wand[:, None]], axis=1)
    solution = skeleton.solve(c3d.Capture(labels, pos, rate=cap.rate), figure, marker_set)
    assert "WAND" in solution.segment_markers["LeftThigh"]
    assert "marker 'WAND' moves rigidly with 'LeftThigh'; it joins that segment" in solution.warnings
    assert solution.ignored_labels == ()
    still = np.repeat(pos[:1], 50, axis=0) + np.random.default_rng(0).normal(scale=0.0005, size=(50,) + pos.shape[1:])
    static = skeleton.solve(c3d.Capture(labels, still, rate=cap.rate), figure, marker_set)
    assert static.ignored_labels == ("WAND",)
    # the lower-body Plug-in Gait set names LANK alone on this shin, and in these 300 frames the
    # left knee hardly bends: LSHN keeps its distance to the thigh's markers within JOIN_STD, but
    # better still to the ankle marker, so it joins neither
    short, _ = synth.figure_capture(figure, marker_set, frames=300, seed=8)
    pig = next(ms for ms in markerset.bundled() if ms.name == "pig_lowerbody")
    shin = short.positions[:, short.labels.index("LSHN")]
    kept = {lb: np.std(np.linalg.norm(shin - short.positions[:, short.labels.index(lb)], axis=1))
            for lb in ("LTHI", "LKNE", "LANK")}
    assert max(kept["LTHI"], kept["LKNE"]) < tol.JOIN_STD and kept["LANK"] * tol.JOIN_CONTRAST < kept["LTHI"]
    legs = skeleton.solve(short, figure, pig)
    assert "LSHN" in legs.ignored_labels and legs.segment_markers["LeftThigh"] == ["LTHI", "LKNE"]


def test_a_static_trials_medial_markers_place_a_walks_knees(figure):
    """A subject whose knees are 30 mm wider than the marker set says, walking without medial
    markers: the lateral marker plus the set's offset puts the knees' priors off; a short static
    trial with the medial condyles, pooled, puts them on the true centres (their midpoint)."""
    from dataclasses import replace
    ms = markerset.read(ASSETS / "landmarks_lowerbody.txt")
    wider = []
    for m in ms.markers:
        if m.label in ("LKNE", "RKNE", "LMKN", "RMKN"):
            m = replace(m, position=m.position + [np.sign(m.position[0]) * 0.015, 0.0, 0.0])
        wider.append(m)
    subject = replace(ms, markers=tuple(wider))
    walk, truth = synth.figure_capture(figure, subject, frames=600, seed=3, noise=0.0005)
    static, _ = synth.figure_capture(figure, subject, frames=120, seed=4, noise=0.0005, range_fraction=0.02,
                                     walk=0.0)
    medial = [walk.labels.index(label) for label in ("LMKN", "RMKN", "LMED", "RMED")]
    positions = walk.positions.copy()
    positions[:, medial] = np.nan
    walk = replace(walk, positions=positions)
    errors, priors = {}, {}
    for takes in ((walk,), (walk, static)):
        solution = skeleton.solve(list(takes), figure, ms)
        offsets = scoring.prior_offsets(solution, truth, figure)
        for name in ("LeftKnee", "RightKnee"):
            got = solution.takes[0].centres[:, solution.joint_names.index(name)]
            want = truth["centres"][:, figure.segment(name.replace("Knee", "Shin")).index]
            errors[len(takes), name] = float(np.median(np.linalg.norm(got - want, axis=1)))
            priors[len(takes), name] = (offsets[name][0], float(np.linalg.norm(offsets[name][1])))
    # measured: the priors 46 mm off from the walk alone (the anchor), 0.1 mm with the static (the
    # landmarks); the knees 1.3 / 1.4 mm from the truth with the static
    assert all(priors[1, n][0] == "anchor" and priors[1, n][1] > 0.015 for n in ("LeftKnee", "RightKnee"))
    assert all(priors[2, n][0] == "landmarks" and priors[2, n][1] < 0.002 for n in ("LeftKnee", "RightKnee"))
    assert max(errors[2, "LeftKnee"], errors[2, "RightKnee"]) < 0.004


def test_a_ghost_marker_frames_nothing_and_is_bridged_as_a_gap_is(figure, marker_set):
    """The heel marker's label taken by a reflection 3 m overhead for 20 frames (both its mates
    disown it): the foot is framed exactly as if those samples were missing (the second method: the
    same capture with a gap there), so the ghost turns no frame and moves no centre more than the
    gap would."""
    cap, _ = synth.figure_capture(figure, marker_set, frames=1200, seed=9)
    heel = cap.labels.index("LHEE")
    ghosted, gapped = cap.positions.copy(), cap.positions.copy()
    ghosted[600:620, heel] = np.array([0.0, 0.0, 3.0])
    gapped[600:620, heel] = np.nan
    ghost = skeleton.solve(replace(cap, positions=ghosted), figure, marker_set)
    gap = skeleton.solve(replace(cap, positions=gapped), figure, marker_set)
    foot = figure.segment("LeftFoot").index
    np.testing.assert_allclose(ghost.takes[0].axes[:, foot], gap.takes[0].axes[:, foot], atol=1e-12)
    # the fits differ only by the samples beside a gap, which a gap's edges lose and a ghost's keep
    np.testing.assert_allclose(ghost.takes[0].centres, gap.takes[0].centres, atol=2e-3)
    assert np.isfinite(ghost.takes[0].axes[600:620, foot]).all()


def test_a_segment_flung_faster_than_a_body_turns_is_left_out_there(figure, marker_set):
    """The three foot markers turned rigidly by 120 degrees for four frames (their distances kept,
    so no distance test sees it): the foot's frame is left out exactly there and is the clean
    capture's everywhere else."""
    cap, _ = synth.figure_capture(figure, marker_set, frames=1200, seed=9)
    clean = skeleton.solve(cap, figure, marker_set)
    cols = [cap.labels.index(lbl) for lbl in ("LHEE", "LTOE", "LMT5")]
    flung = cap.positions.copy()
    turn = rotations.rotvec_to_matrix(np.array([np.radians(120.0), 0.0, 0.0]))
    middle = flung[600:604][:, cols].mean(axis=1, keepdims=True)
    flung[600:604, cols] = (flung[600:604][:, cols] - middle) @ turn.T + middle
    solution = skeleton.solve(replace(cap, positions=flung), figure, marker_set)
    foot = figure.segment("LeftFoot").index
    axes = solution.takes[0].axes[:, foot]
    assert np.flatnonzero(~np.isfinite(axes).all(axis=(1, 2))).tolist() == [600, 601, 602, 603]
    keep = np.ones(len(axes), bool)
    keep[600:604] = False
    np.testing.assert_allclose(axes[keep], clean.takes[0].axes[keep, foot], atol=1e-9)
