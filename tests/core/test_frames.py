"""Segment frames: rigid cluster fits, rigid and temporal gap filling, rigidity residuals."""

import numpy as np
import pytest

from core.errors import CoreError
from core.maths import frames
from core.maths.rotations import rotvec_to_matrix
from core.synthetic import synth


def _rigid(frames_=200, seed=0):
    """(K, F, 3) four markers of one rigid body moving smoothly, with its rotations and origins."""
    rng = np.random.default_rng(seed)
    shape = rng.normal(scale=0.1, size=(4, 3))
    R = rotvec_to_matrix(synth.smooth_path(rng, frames_, 100.0, 3, 1.0))
    t = synth.smooth_path(rng, frames_, 100.0, 3, 0.5) + [0, 0, 1]
    return np.einsum("fij,kj->kfi", R, shape) + t[None], R, t, shape


def test_cluster_frames_follow_the_body_and_fill_its_gaps():
    tracks, R, t, shape = _rigid()
    gappy = tracks.copy()
    gappy[0, 50:80] = np.nan                      # one marker missing: three still frame it
    gappy[1, 120:130] = np.nan
    o, A, local = frames.cluster_frames(gappy, (0, 1, 2))
    assert np.isfinite(A).all()
    # the frame turns with the body: A_t A_0^T is the body's rotation from frame 0
    assert np.allclose(np.einsum("fij,kj->fik", A, A[0]), np.einsum("fij,kj->fik", R, R[0]), atol=1e-9)
    filled = frames.rigid_fill(gappy, o, A, local)
    assert np.allclose(filled, tracks, atol=1e-9)


def test_cluster_frames_refuse_collinear_markers():
    line = np.zeros((3, 5, 3))
    line[:, :, 0] = np.array([0.0, 0.1, 0.2])[:, None]
    _, A, _ = frames.cluster_frames(line, (0, 1, 2))
    assert np.isnan(A).all()


def test_fill_gaps_bridges_short_gaps_only():
    f = np.arange(100, dtype=float)
    line = np.stack([0.01 * f, 0.002 * f, np.ones(100)], axis=1)
    gappy = line.copy()
    gappy[40:55] = np.nan                         # 0.15 s at 100 Hz
    gappy[0:3] = np.nan                           # the start: nothing before it
    gappy[70:100] = np.nan                        # the end
    out = frames.fill_gaps(gappy, 100.0, max_seconds=0.25)
    assert np.allclose(out[40:55], line[40:55], atol=1e-12)
    assert np.isnan(out[0:3]).all() and np.isnan(out[70:]).all()
    long = line.copy()
    long[20:60] = np.nan                          # 0.4 s: longer than the limit
    assert np.isnan(frames.fill_gaps(long, 100.0, max_seconds=0.25)[20:60]).all()


def test_fill_gaps_follows_a_smooth_path():
    t = np.arange(300) / 100.0
    path = np.stack([0.1 * np.sin(2 * np.pi * t), 0.05 * np.cos(2 * np.pi * 0.7 * t), t * 0], axis=1)
    gappy = path.copy()
    gappy[100:120] = np.nan                       # 0.2 s of a 1 Hz, 0.1 m motion
    error = np.linalg.norm(frames.fill_gaps(gappy, 100.0)[100:120] - path[100:120], axis=1)
    assert error.max() < 0.002


def test_rigidity_residual():
    tracks, _, _, _ = _rigid()
    assert np.allclose(frames.rigidity_residual(tracks), 0, atol=1e-12)
    moved = tracks.copy()
    moved[3, 10] += (moved[3, 10] - moved[0, 10]) / np.linalg.norm(moved[3, 10] - moved[0, 10]) * 0.02
    res = frames.rigidity_residual(moved)
    assert res[10] > 0.005 and np.allclose(np.delete(res, 10), 0, atol=1e-12)


def test_segment_frames_carry_points_to_the_world_and_back():
    rng = np.random.default_rng(3)
    segs = frames.SegmentFrames.empty(50, 2)
    segs.origins[:, 1] = rng.normal(size=(50, 3))
    segs.axes[:, 1] = rotvec_to_matrix(rng.normal(size=(50, 3)))
    local = np.array([0.1, -0.2, 0.3])
    world = segs.to_world(1, local)
    np.testing.assert_allclose(world, segs.origins[:, 1] + segs.axes[:, 1] @ local, atol=1e-12)
    np.testing.assert_allclose(segs.to_local(1, world), np.broadcast_to(local, (50, 3)), atol=1e-12)
    np.testing.assert_allclose(segs.direction(1, local) + segs.origins[:, 1], world, atol=1e-12)
    assert np.isnan(segs.to_world(0, local)).all()       # segment 0 not framed yet
    segs.copy_from(0, 1)
    np.testing.assert_array_equal(segs.to_world(0, local), world)


def test_joint_frame_hangs_on_the_markers_and_turns_about_the_centre():
    rng = np.random.default_rng(4)
    centre, a, b = rng.normal(size=(3, 50, 3))
    origins, axes = frames.joint_frame(centre, [a, b])
    np.testing.assert_allclose(origins, (a + b) / 2)
    np.testing.assert_allclose(axes, frames.frame_axes(centre, a, b))
    axis = rng.normal(size=(50, 3))
    origins, axes = frames.joint_frame(centre, [a], axis)
    np.testing.assert_allclose(origins, a)
    np.testing.assert_allclose(axes, frames.frame_axes(centre, centre + axis, a))


def test_joint_frame_refuses_one_marker_without_an_axis():
    with pytest.raises(CoreError) as info:
        frames.joint_frame(np.zeros((1, 3)), [np.ones((1, 3))])
    assert str(info.value) == ("a joint frame takes one marker and an axis or two markers, "
                               "not 1 marker(s) without an axis")
    with pytest.raises(CoreError) as info:
        frames.joint_frame(np.zeros((1, 3)), [np.ones((1, 3))] * 3)
    assert str(info.value) == "a joint frame takes one marker and an axis or two markers, not 3 marker(s)"


def test_centre_sensitivity_matches_the_rotation_it_causes():
    # one marker at d across the hinge axis (x): moving the centre along x or towards the marker
    # leaves the frame as it is; moving it by h along z turns the frame about x by h / d, so a
    # point (x, y, z) from the marker moves by (0, -z, y) h / d
    d = 0.12
    centre, marker, point = np.array([0.0, -d, 0.0]), np.zeros((1, 3)), np.array([0.05, 0.3, -0.2])
    J = frames.centre_sensitivity(centre, marker, point, axis=[1.0, 0.0, 0.0])
    expected = np.zeros((3, 3))
    expected[:, 2] = [0.0, -point[2] / d, point[1] / d]
    np.testing.assert_allclose(J, expected, atol=1e-6)


def test_best_rotations_agree_with_the_svd_kabsch(monkeypatch):
    """A second method: the batched SVD solution (Kabsch with the reflection fixed), on clusters
    of three coplanar markers and of four, from starts a few degrees off, with no start, and on a
    cross-covariance whose best fit is a reflection (the best proper rotation is kept)."""
    rng = np.random.default_rng(7)
    F = 400
    truth = rotvec_to_matrix(rng.normal(size=(F, 3)))
    K = truth @ np.diag([3.0, 2.0, 0.0])                     # three coplanar markers: rank 2
    K[: F // 2] = truth[: F // 2] @ np.diag([3.0, 2.0, 0.5])
    K[-5:] = truth[-5:] @ np.diag([3.0, 2.0, -0.4])          # noise past the plane: a reflection fits best
    start = truth @ rotvec_to_matrix(rng.normal(scale=0.05, size=(F, 3)))
    start[:10] = np.nan
    svd, rows = np.linalg.svd, []
    monkeypatch.setattr(np.linalg, "svd", lambda M, *a, **k: rows.append(len(M)) or svd(M, *a, **k))
    R, S = frames.best_rotations(K, start)
    monkeypatch.undo()
    assert rows == [10]                 # only the rows without a start fall back to the SVD
    U, sv, Vt = np.linalg.svd(np.swapaxes(K, 1, 2))
    V = np.swapaxes(Vt, 1, 2)
    V[:, :, 2] *= np.sign(np.linalg.det(V) * np.linalg.det(U))[:, None]
    np.testing.assert_allclose(R, V @ np.swapaxes(U, 1, 2), atol=1e-9)
    np.testing.assert_allclose(R, truth, atol=1e-9)
    np.testing.assert_allclose(S[:, :2], sv[:, :2], rtol=1e-9)


def test_best_rotations_of_a_cluster_without_spread_are_quiet():
    """A cross-covariance of zero (a cluster whose markers coincide in a frame, or none seen) makes
    the Newton step's matrix singular: that row is solved by the SVD as the others are, and no
    numpy warning is raised on the way."""
    import warnings
    rng = np.random.default_rng(3)
    truth = rotvec_to_matrix(rng.normal(size=(6, 3)))
    K = truth @ np.diag([3.0, 2.0, 0.5])
    K[[1, 4]] = 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        R, _ = frames.best_rotations(K, truth)
    U, _, Vt = np.linalg.svd(np.swapaxes(K, 1, 2))
    V = np.swapaxes(Vt, 1, 2)
    V[:, :, 2] *= np.sign(np.linalg.det(V) * np.linalg.det(U))[:, None]
    np.testing.assert_allclose(R, V @ np.swapaxes(U, 1, 2), atol=1e-9)
    np.testing.assert_allclose(R[[0, 2, 3, 5]], truth[[0, 2, 3, 5]], atol=1e-9)


def test_meeting_point_keeps_the_child_markers_at_their_distances():
    """A centre that wobbles in its parent's frame, two child markers at exact distances from the
    true centre: the wobble along the markers' directions goes; across them (where two distances
    say nothing) it stays; with one marker seen the centre lands at its distance; with none it
    keeps the wobbling centre."""
    rng = np.random.default_rng(3)
    F = 500
    truth = rng.normal(scale=0.05, size=(F, 3))
    directions = [rotvec_to_matrix(rng.normal(scale=0.3, size=(F, 3))) @ v for v in ([0, 0, -1.0], [0.3, 0, -1.0])]
    markers = [truth + r * d / np.linalg.norm(d, axis=1, keepdims=True) for r, d in zip((0.2, 0.4), directions)]
    wobble = rng.normal(scale=0.01, size=(F, 3))
    markers[1][:20] = np.nan
    markers[0][-10:] = markers[1][-10:] = np.nan
    met = frames.meeting_point(truth + wobble, markers, weight=1e-4)
    np.testing.assert_array_equal(met[-10:], (truth + wobble)[-10:])
    radius = np.nanmedian(np.linalg.norm(truth + wobble - markers[0], axis=1))
    np.testing.assert_allclose(np.linalg.norm(met[:20] - markers[0][:20], axis=1), radius, atol=1e-5)
    truth, wobble, met, markers = truth[:-10], wobble[:-10], met[:-10], [m[:-10] for m in markers]
    u = [(m - truth) / np.linalg.norm(m - truth, axis=1, keepdims=True) for m in markers]
    normal = np.cross(u[0][20:], u[1][20:])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    before, after = wobble[20:], (met - truth)[20:]
    inplane = lambda e: e - np.sum(e * normal, axis=1, keepdims=True) * normal  # noqa: E731
    # the radii are the medians of the wobbling distances: a second-order bias stays
    assert np.sqrt(np.mean(inplane(after) ** 2)) < 0.1 * np.sqrt(np.mean(inplane(before) ** 2))
    across = [np.sqrt(np.mean(np.sum(e * normal, axis=1) ** 2)) for e in (before, after)]
    assert abs(across[1] / across[0] - 1) < 0.15, across


def _turning(frames, degrees_per_second, rate=120.0, axis=(0.0, 0.6, 0.8)):
    """(F, 3, 3) frames turning steadily about one axis."""
    angles = np.radians(degrees_per_second) * np.arange(frames) / rate
    return rotvec_to_matrix(angles[:, None] * np.asarray(axis))


def test_too_fast_leaves_out_a_glitch_and_keeps_any_motion_a_body_makes():
    """A 2,500 deg/s turn (a pitcher's elbow) is motion; four frames flung 120 degrees away and back
    are a glitch, left out exactly; a lasting 120-degree flip is kept from the fifth frame, where
    3,000 deg/s reaches it (25 degrees a frame at 120 Hz)."""
    assert not frames.too_fast(_turning(240, 2500.0), 120.0).any()
    flung = rotvec_to_matrix(np.array([np.radians(120.0), 0.0, 0.0]))
    glitch = _turning(240, 600.0)
    glitch[100:104] = flung @ glitch[100:104]
    glitch[50] = np.nan
    assert np.flatnonzero(frames.too_fast(glitch, 120.0)).tolist() == [100, 101, 102, 103]
    flip = _turning(240, 600.0)
    flip[100:] = flung @ flip[100:]
    assert np.flatnonzero(frames.too_fast(flip, 120.0)).tolist() == [100, 101, 102, 103]
    assert np.flatnonzero(frames.too_fast(flip, 120.0, limit=6000.0)).tolist() == [100, 101]


def test_white_noise_is_read_from_third_differences_under_a_walking_motion():
    """A joint swinging at 1 Hz through 0.4 m with 1 mm of noise per axis at 120 Hz: the third
    differences give the noise's variance over the three axes (3 mm^2) within a few per cent, the
    motion adding almost nothing; gaps leave their differences out."""
    from core.maths.frames import white_noise
    rng = np.random.default_rng(2)
    t = np.arange(6000) / 120.0
    path = np.stack([0.2 * np.sin(2 * np.pi * t), 0.1 * np.cos(2 * np.pi * t), 0.9 + 0 * t], axis=1)
    noisy = path + rng.normal(scale=0.001, size=path.shape)
    assert white_noise(noisy) == pytest.approx(3e-6, rel=0.05)
    assert white_noise(path) < 1e-9
    noisy[100:200] = np.nan
    assert white_noise(noisy) == pytest.approx(3e-6, rel=0.05)
    assert np.isnan(white_noise(noisy[:3]))
