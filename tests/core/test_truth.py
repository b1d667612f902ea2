"""The solve against truth: synthetic subjects unlike the bundled figure (height, proportions,
left/right differences and marker placement of their own), with soft tissue as bone-pin studies
measured it, solved with the bundled figure and marker set and scored against the subject's own
joint centres and hinge axes. Bounds come from the literature or the issue's goals, each named.

No file of ../shared is needed: the truth is made here.
"""

from dataclasses import dataclass

import numpy as np
import pytest

from core import tolerances as tol
from core.errors import CoreError
from core.maths import fusion, skeleton, symmetry
from core.maths.anatomy import JointPrior
from core.synthetic import scoring, subjects

# Ehrig et al. 2006 (J Biomech 39:2798): functional methods within 3 mm at a range of motion of
# 45 degrees or more with 1 mm noise.
FUNCTIONAL_CLEAN = 0.003
# Fiorentino et al. 2016 (Ann Biomed Eng): functional hip centres on skin markers 11.0 +- 3.3 mm
# from dual fluoroscopy; two standard deviations above the mean.
FUNCTIONAL_SKIN_HIP = 0.011 + 2 * 0.0033
# The goals: on a clean subject unlike the figure every centre within 4 mm (here the hinge
# centres across their axes, which the motion measures; along them, 15 mm); error over the
# reported standard error with an RMS between 0.5 and 2 per capture.
# Walking sweeps the hip too little for a functional centre (about 40 degrees of flexion and a
# few of abduction, where functional methods need 20-30 degrees in every plane): its hip is the
# prior's, bounded as the regressions are: Davis 25.0 +- 6.7 mm from CT (Mantovani et al. 2016),
# at two standard deviations (docs/METHOD.md section 16).
REGRESSION_HIP = 0.025 + 2 * 0.0067
CLEAN_WORST = 0.004
HINGE_ALONG = 0.015
RATIO = (0.5, 2.0)
# A fused centre counts as worse than the better of the data alone and the prior alone past the
# marker noise of these takes.
NOISE = 0.001
BALLS = ("Waist", "LeftShoulder", "RightShoulder", "LeftHip", "RightHip")


def _scores(figure, marker_set, seed, sta, motion):
    subject = subjects.make_subject(figure, marker_set, seed=seed, proportions=0.08)
    capture, truth = subjects.subject_capture(subject, frames=2000, seed=seed, thigh_sta=sta, motion=motion,
                                              gaps=0.02)
    return {mode: scoring.score(skeleton.solve(capture, figure, marker_set, fusion=mode), truth, subject.figure)
            for mode in fusion.MODES}


def _mean(scores):
    return float(np.mean([s.error for s in scores.values() if s.kind != "fixed"]))


def _ratio_rms(scores):
    return float(np.sqrt(np.nanmean([s.ratio ** 2 for s in scores.values() if s.kind != "fixed"])))


def test_the_subject_differs_from_the_figure(figure, marker_set):
    """The truth is not the figure: segments a few per cent apart, markers a centimetre off."""
    subject = subjects.make_subject(figure, marker_set, seed=11, proportions=0.08)
    lengths = [subject.scale[s.name] for s in figure.segments]
    assert np.std(lengths) > 0.02
    moved = [np.linalg.norm(a.position / subject.scale[a.segment] - b.position)
             for a, b in zip(subject.markerset.markers, marker_set.markers)]
    assert 0.004 < np.median(moved) < 0.02
    knee = figure.segment("LeftShin").joint.center
    assert np.linalg.norm(subject.figure.segment("LeftShin").joint.center - knee) > 0.005


def test_markers_placed_by_eye_land_farther_from_the_set_than_landmarks(figure, marker_set):
    """Wand markers displaced a further 30 mm per skin axis land about sqrt(10^2 + 30^2) mm per
    axis from the set (RMS over 40 subjects, in the skin's two axes and a third in depth), the
    others 10 mm; with no wands named, the subject is the one made without the option."""
    wands = ("LTHI", "RTHI", "LSHN", "RSHN", "LUPA", "RUPA", "LFRM", "RFRM")
    moved = {True: [], False: []}
    for seed in range(40):
        subject = subjects.make_subject(figure, marker_set, seed=seed, wands=wands, wand_placement=0.03)
        for a, b in zip(subject.markerset.markers, marker_set.markers):
            if b.position is not None:
                moved[b.label in wands].append(np.linalg.norm(a.position - subject.scale[a.segment] * b.position))
    per_axis = {k: np.sqrt(np.mean(np.square(v)) / (2 + 1 / 9)) for k, v in moved.items()}
    assert 0.008 < per_axis[False] < 0.012
    assert 0.025 < per_axis[True] < 0.036
    plain = subjects.make_subject(figure, marker_set, seed=3)
    named_none = subjects.make_subject(figure, marker_set, seed=3, wands=(), wand_placement=0.03)
    pairs = zip(plain.markerset.markers, named_none.markerset.markers)
    assert all(np.array_equal(a.position, b.position) for a, b in pairs if a.position is not None)


@pytest.mark.parametrize("seed", [11, 13])
def test_a_clean_subject_unlike_the_figure_is_solved_by_its_motion(figure, marker_set, seed):
    scores = _scores(figure, marker_set, seed, 0.0, "random")
    fused = scores["fused"]
    assert max(fused[n].error for n in BALLS) < FUNCTIONAL_CLEAN
    hinges = [s for s in fused.values() if np.isfinite(s.along)]
    assert len(hinges) == 4
    assert max(s.across for s in hinges) < CLEAN_WORST
    assert max(s.along for s in hinges) < HINGE_ALONG
    assert RATIO[0] < _ratio_rms(fused) < RATIO[1]
    # the motion decided: far better than the figure's priors, no worse than the data alone
    assert _mean(fused) < 0.5 * _mean(scores["prior"])
    assert _mean(fused) <= _mean(scores["data"]) + NOISE


@pytest.mark.parametrize("motion, hip_bound", [("random", FUNCTIONAL_SKIN_HIP), ("gait", REGRESSION_HIP)])
def test_soft_tissue_fused_is_never_worse_than_data_or_prior_alone(figure, marker_set, motion, hip_bound):
    """Thigh markers 8 mm RMS over the bone, moving with the hip and knee angles, mostly as a
    cluster: the hips stay within functional methods' skin-marker accuracy (walking: the
    regressions'), the fusion is no
    worse than the better of its parts over three subjects (as the benchmark's cells compare them:
    on any one subject a fusion can lose to a part that happens to be right), and the reported
    uncertainty covers the error."""
    means = {mode: [] for mode in fusion.MODES}
    for seed in (12, 13, 14):
        scores = _scores(figure, marker_set, seed, 0.008, motion)
        fused = scores["fused"]
        assert max(fused[n].error for n in ("LeftHip", "RightHip")) < hip_bound, seed
        assert RATIO[0] < _ratio_rms(fused) < RATIO[1], seed
        for mode in fusion.MODES:
            means[mode].append(_mean(scores[mode]))
    assert np.mean(means["fused"]) <= min(np.mean(means["data"]), np.mean(means["prior"])) + NOISE


def test_a_walking_hand_on_one_marker_is_not_bent_by_its_forearm_frames_noise(figure, marker_set):
    """Walking swings the hand's one marker through a 24-degree arc about the wrist. The forearm's
    frame, rebuilt from three markers 70-110 mm apart every sample, turns with their noise and
    moves the hand marker by millimetres across the forearm; read as curvature, that once put
    the data's wrist 9-17 mm off while it claimed a few. In the smoothed frame the data alone
    stay within the uncertainty goal's ratio of their reported error."""
    for seed in (101, 102, 12, 13):
        subject = subjects.make_subject(figure, marker_set, seed=seed, proportions=0.08)
        capture, truth = subjects.subject_capture(subject, frames=2000, seed=seed, motion="gait", gaps=0.02)
        data = scoring.score(skeleton.solve(capture, figure, marker_set, fusion="data"), truth, subject.figure)
        for name in ("LeftWrist", "RightWrist"):
            assert data[name].ratio < RATIO[1], (seed, name, data[name].error, data[name].std_error)


def test_a_chain_hands_its_distal_joint_no_more_than_its_own_markers_move(figure, marker_set):
    """The shank is framed from the knee centre and two markers; the knee wobbles with the thigh's
    soft tissue. The ankle, fixed in that frame, must move in it by no more than twice what the
    shank markers' own soft tissue moves them (a frame carried by its markers moves with them; the
    knee's error enters only through the frame's turn), not by the knee's wobble."""
    subject = subjects.make_subject(figure, marker_set, seed=12, proportions=0.08)
    capture, truth = subjects.subject_capture(subject, frames=2000, seed=12, thigh_sta=0.008, gaps=0.02)
    solution = skeleton.solve(capture, figure, marker_set)
    take = solution.takes[0]
    for side in ("Left", "Right"):
        shank, foot = subject.figure.segment(side + "Shin"), subject.figure.segment(side + "Foot")
        cols = [k for k, m in enumerate(m for m in subject.markerset.markers if m.position is not None)
                if m.segment == shank.name]
        artefact = float(np.sqrt(np.mean(np.sum(truth["artefact"][:, cols] ** 2, axis=2))))
        local = np.einsum("fji,fj->fi", take.axes[:, shank.index],
                          truth["centres"][:, foot.index] - take.origins[:, shank.index])
        local = local[np.isfinite(local).all(axis=1)]
        wobble = float(np.sqrt(np.mean(np.sum((local - local.mean(axis=0)) ** 2, axis=1))))
        assert 0 < wobble < 2 * artefact, (side, wobble, artefact)


def test_an_unknown_fusion_mode_is_refused(figure, marker_set):
    subject = subjects.make_subject(figure, marker_set, seed=1)
    capture, _ = subjects.subject_capture(subject, frames=300, seed=1)
    with pytest.raises(CoreError) as info:
        skeleton.solve(capture, figure, marker_set, fusion="both")
    assert str(info.value) == "fusion must be one of fused, data, prior, not 'both'"


def test_a_lateral_marker_on_the_flexion_axis_is_a_prior_tight_along_it(figure, marker_set):
    """The knees', elbows' and ankles' anchors (lateral epicondyles and malleoli) claim little spread
    along the flexion axis (the joint's half width: along the fitted axis where it is trusted, else
    the figure's) and the palpation's across it; the shoulders' acromion markers, off that axis,
    claim the same spread every way. Against the subjects' true centres the error along is the
    smaller part, as claimed."""
    along, across, hung = [], [], set()
    for seed in (21, 23):
        subject = subjects.make_subject(figure, marker_set, seed=seed, proportions=0.08)
        capture, truth = subjects.subject_capture(subject, frames=1500, seed=seed, motion="random", gaps=0.02)
        solution = skeleton.solve(capture, figure, marker_set)
        offsets = scoring.prior_offsets(solution, truth, subject.figure)
        for j in solution.joints:
            if j.name not in offsets or offsets[j.name][0] != "anchor":
                continue
            w, v = np.linalg.eigh(j.prior_covariance)
            if "Shoulder" in j.name:
                np.testing.assert_allclose(w, w[0], rtol=1e-9)
                continue
            hung.add(j.name)
            seg = figure.segment(j.segment)
            flexion = solution.rest_axes[seg.parent].T @ seg.joint.rotations[0].axis
            tight = abs(v[:, 0] @ flexion) / np.linalg.norm(flexion)
            if j.kind == "hinge" and tight < 1 - 1e-9:       # hung on the fitted axis, trusted
                assert abs(v[:, 0] @ j.axis_in_parent) == pytest.approx(1.0, abs=1e-9), j.name
            assert tight >= np.cos(np.radians(tol.AXIS_TRUST_DEGREES)), j.name
            seen = w[1] - tol.PRIOR_AXIS_SD[1] ** 2           # the marker's soft tissue, in every direction
            np.testing.assert_allclose(w, np.square(tol.PRIOR_AXIS_SD)[[0, 1, 1]] + seen, rtol=1e-9, atol=1e-15)
            assert j.prior_sd == pytest.approx(np.sqrt(np.sum(w) / 3))
            d = offsets[j.name][1]
            along.append(d @ v[:, 0])
            across.append(np.linalg.norm(d - (d @ v[:, 0]) * v[:, 0]) / np.sqrt(2))
    assert hung == {f"{side}{joint}" for side in ("Left", "Right") for joint in ("Knee", "Elbow", "Ankle")}
    # the measured spreads are 3.1 and 9.3 mm (core/tolerances.py PRIOR_AXIS_SD): half is a margin
    assert _rms(along) < 0.5 * _rms(across)
    assert _rms(along) < 2 * tol.PRIOR_AXIS_SD[0]


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def test_fusion_is_the_closed_form_merge_and_sets_aside_a_contradicted_prior():
    """Against the information-form formula written out here, and the chi-square gate."""
    cov = np.diag([1e-6, 4e-6, 9e-6])
    prior = JointPrior.isotropic(np.array([0.002, -0.001, 0.003]), 0.005, "anchor")
    got = fusion.fuse(np.zeros(3), cov, prior)
    H = np.linalg.inv(cov + tol.COVARIANCE_FLOOR ** 2 * np.eye(3))          # with the floor combine adds
    Pi = np.eye(3) / 0.005 ** 2
    want = np.linalg.solve(H + Pi, Pi @ prior.point)
    np.testing.assert_allclose(got.center, want, rtol=1e-9)
    np.testing.assert_allclose(got.covariance, np.linalg.inv(H + Pi), rtol=1e-9)
    assert got.used_prior and got.note == ""
    # the data's part of the error: c - c_true = C (H e_d + Pi e_p), of covariance C H C
    np.testing.assert_allclose(got.own, np.linalg.inv(H + Pi) @ H @ np.linalg.inv(H + Pi), rtol=1e-9)
    assert fusion.fuse(np.zeros(3), cov, prior, "data").own_covariance is cov
    np.testing.assert_array_equal(fusion.fuse(np.zeros(3), cov, prior, "prior").own_covariance, np.zeros((3, 3)))
    far = JointPrior.isotropic(np.array([0.3, 0.0, 0.0]), 0.005, "anchor")
    d2, rank = fusion.conflict(np.zeros(3), cov, far.point, far.covariance)
    assert rank == 3 and d2 == pytest.approx(0.3 ** 2 / (1e-6 + 0.005 ** 2))
    got = fusion.fuse(np.zeros(3), cov, far)
    assert not got.used_prior and got.share == 1.0
    np.testing.assert_array_equal(got.center, np.zeros(3))
    assert got.note == ("the motion puts the centre 300 mm from the anchor prior, more than both uncertainties "
                        f"allow (chi-square {d2:.0f} on 3): the motion decides")
    np.testing.assert_array_equal(got.own_covariance, cov)         # the prior's unmeasured-axis part is not the data's
    assert fusion.fuse(np.zeros(3), cov, far, "prior").center is far.point
    assert not fusion.fuse(np.zeros(3), cov, far, "data").used_prior


@dataclass(frozen=True, eq=False)
class _Estimate:
    center: np.ndarray
    covariance: np.ndarray
    warnings: tuple = ()


def test_left_and_right_bones_agree_as_a_least_squares_solution_says(figure):
    """The symmetry update against the same observation solved as weighted least squares over all
    six coordinates; a difference past the gate is left alone, with a warning."""
    left, right = [figure.segment(n).index for n in ("LeftShin", "RightShin")]
    Cl, Cr = np.diag([4e-6, 4e-6, 1e-4]), np.diag([4e-6, 4e-6, 2.5e-5])
    fused = {left: _Estimate(np.array([0.0, 0.0, -0.43]), Cl), right: _Estimate(np.array([0.0, 0.0, -0.41]), Cr)}
    proximal = {figure.segment("LeftThigh").index: np.zeros(3), figure.segment("RightThigh").index: np.zeros(3)}
    out = symmetry.agree(figure, fused, proximal, {})
    # minimise |d|^2 over C^-1 + (h d + r)^2 / sd^2: L_left - L_right = r + h d, h along the bones
    h = np.r_[0, 0, -1.0, 0, 0, 1.0]
    C = np.zeros((6, 6))
    C[:3, :3], C[3:, 3:] = Cl, Cr
    r, sd = 0.43 - 0.41, 0.0046
    d = np.linalg.solve(np.linalg.inv(C) + np.outer(h, h) / sd ** 2, -h * r / sd ** 2)
    np.testing.assert_allclose(out[left].center, fused[left].center + d[:3], atol=1e-12)
    np.testing.assert_allclose(out[right].center, fused[right].center + d[3:], atol=1e-12)
    lengths = [np.linalg.norm(out[s].center) for s in (left, right)]
    assert abs(lengths[0] - lengths[1]) < 0.2 * r
    moved = [np.linalg.norm(out[s].center - fused[s].center) for s in (left, right)]
    assert moved[1] / moved[0] == pytest.approx(0.25, rel=1e-9)       # the better-measured one moves less
    # a real difference (0.3 m) is past the gate: both as measured, both told
    fused[left] = _Estimate(np.array([0.0, 0.0, -0.71]), Cl)
    out = symmetry.agree(figure, fused, proximal, {})
    np.testing.assert_array_equal(out[left].center, fused[left].center)
    np.testing.assert_array_equal(out[right].center, fused[right].center)
    S = 1e-4 + 2.5e-5 + sd ** 2
    assert out[left].warnings == out[right].warnings == (
        f"the left and right bones to this joint differ by 300 mm, more than anatomy and the data allow "
        f"(3 x {np.sqrt(S) * 1000:.0f} mm): left as measured",)


def test_hips_placed_by_one_shared_rule_leave_their_knees_to_agree(figure):
    """Both hips from the pelvis's centroid rule: the rule's error moves both alike and cancels in
    the thighs' length difference, so only their data parts count against the observation; hips
    from rules of their own (or on two different segments) count whole."""
    left, right = [figure.segment(n).index for n in ("LeftShin", "RightShin")]
    thighs = [figure.segment(n).index for n in ("LeftThigh", "RightThigh")]
    Cl, Cr = np.diag([4e-6, 4e-6, 1e-4]), np.diag([4e-6, 4e-6, 2.5e-5])
    fused = {left: _Estimate(np.array([0.0, 0.0, -0.43]), Cl), right: _Estimate(np.array([0.0, 0.0, -0.41]), Cr)}
    proximal = {t: np.zeros(3) for t in thighs}
    whole = {t: np.eye(3) * 1.44e-4 for t in thighs}                  # 12 mm hips, mostly the prior's
    data_part = np.eye(3) * 4e-6                                        # 2 mm of it the data's

    def difference(out):
        return abs(np.linalg.norm(out[left].center) - np.linalg.norm(out[right].center))

    def closed_form(v):
        S = 1e-4 + 2.5e-5 + 2 * v + tol.SYMMETRY_SD ** 2
        return 0.02 * (2 * v + tol.SYMMETRY_SD ** 2) / S

    shared = symmetry.agree(figure, fused, proximal, whole, own={t: (data_part, "centroid") for t in thighs})
    assert difference(shared) == pytest.approx(closed_form(4e-6), rel=1e-6)
    for own in (None, {t: (data_part, "") for t in thighs},
                {thighs[0]: (data_part, "centroid"), thighs[1]: (data_part, "davis")}):
        alone = symmetry.agree(figure, fused, proximal, whole, own=own)
        assert difference(alone) == pytest.approx(closed_form(1.44e-4), rel=1e-6)
    assert difference(shared) < 0.5 * difference(alone)


def test_the_soft_tissue_bias_shrinks_past_a_45_degree_sweep():
    from core.maths import estimates
    assert estimates.sweep_factor(30.0, 3) == 1.0
    assert estimates.sweep_factor(90.0, 3) == pytest.approx(0.25)
    assert estimates.sweep_factor(180.0, 2) == pytest.approx(1 / 16)
    assert estimates.sweep_factor(180.0, 1) == 1.0          # one marker's sweep is not trusted
    assert estimates.sweep_factor(float("nan"), 3) == 1.0


def test_off_plane_sees_a_slow_tilt_and_not_white_noise():
    # a marker on a circle of 0.2 m about z: white noise along z reads as nothing, a displacement
    # along z that follows the sweep (z = 0.02 sin) as its RMS over the RMS across (0.2 / sqrt 2)
    angle = np.linspace(-1.0, 1.0, 4000)
    circle = 0.2 * np.stack([np.cos(angle), np.sin(angle), np.zeros_like(angle)], axis=1)
    noisy = circle + np.random.default_rng(0).normal(scale=0.001, size=circle.shape) * [0, 0, 1]
    tilted = circle + np.stack([0 * angle, 0 * angle, 0.1 * circle[:, 1]], axis=1)
    axis = np.array([0.0, 0.0, 1.0])
    assert scoring.off_plane([noisy], axis) < 0.002
    across = np.sqrt(np.mean(np.sum((circle - circle.mean(axis=0)) ** 2, axis=1)))
    along = np.std(0.1 * circle[:, 1])
    assert scoring.off_plane([tilted], axis) == pytest.approx(along / across, rel=1e-3)
    assert np.isnan(scoring.off_plane([np.full((5, 3), np.nan)], axis))
