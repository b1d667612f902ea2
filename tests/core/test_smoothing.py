"""The parent's frames smoothed for the joint fits: quadratic Savitzky-Golay fits of rotation and
origin trajectories, left alone wherever a neighbour is unmeasured."""

import numpy as np
import pytest

from core.errors import CoreError
from core.maths import smoothing
from core.maths.rotations import rotvec_to_matrix

RATE = 120.0


def _turning(frames=600, seed=0):
    """A frame turning at 2 rad/s about a slowly swinging axis, its origin on a curve."""
    rng = np.random.default_rng(seed)
    t = np.arange(frames) / RATE
    axis = np.stack([np.cos(0.5 * t), np.sin(0.5 * t), np.full_like(t, 0.3)], axis=1)
    rotvec = 2.0 * t[:, None] * axis / np.linalg.norm(axis, axis=1, keepdims=True)
    origins = np.stack([0.5 * t, 0.1 * np.sin(3 * t), 1.0 + 0.05 * t * t], axis=1)
    return origins, rotvec_to_matrix(rotvec), rng


def _angles(A, B):
    """(F,) radians between two frame sequences."""
    trace = np.einsum("fji,fji->f", A, B)
    return np.arccos(np.clip((trace - 1) / 2, -1.0, 1.0))


def test_savitzky_golay_reproduces_any_quadratic():
    rng = np.random.default_rng(3)
    for h in (1, 2, 5, 8):
        w = smoothing.savitzky_golay(h)
        k = np.arange(-h, h + 1)
        a, b, c = rng.normal(size=3)
        assert w @ (a + b * k + c * k * k) == pytest.approx(a, abs=1e-12)
        assert w.sum() == pytest.approx(1.0, abs=1e-12)
    with pytest.raises(CoreError) as info:
        smoothing.savitzky_golay(0)
    assert str(info.value) == "half_width must be 1 or more, got 0"


def test_smoothed_frames_follow_a_turn_and_halve_its_noise():
    origins, axes, rng = _turning()
    measured = np.ones(len(origins), bool)
    o, A = smoothing.smooth_frames(origins, axes, measured, 5)
    inner = slice(5, -5)
    assert _angles(A, axes)[inner].max() < 2e-4                       # 0.2 mrad lag-free on a 2 rad/s turn
    assert np.abs(o - origins)[inner].max() < 1e-5
    np.testing.assert_allclose(np.einsum("fji,fjk->fik", A, A), np.broadcast_to(np.eye(3), A.shape), atol=1e-6)
    noisy_axes = np.einsum("fij,fjk->fik", axes, rotvec_to_matrix(rng.normal(scale=0.01, size=(len(axes), 3))))
    noisy_origins = origins + rng.normal(scale=0.001, size=origins.shape)
    o, A = smoothing.smooth_frames(noisy_origins, noisy_axes, measured, 5)
    before = np.sqrt(np.mean(_angles(noisy_axes, axes)[inner] ** 2))
    after = np.sqrt(np.mean(_angles(A, axes)[inner] ** 2))
    # white noise through 11 quadratic weights: its deviation times sqrt(w . w) = 0.46
    assert after < 0.55 * before
    assert np.sqrt(np.mean(np.sum((o - origins)[inner] ** 2, axis=1))) < 0.55 * np.sqrt(
        np.mean(np.sum((noisy_origins - origins)[inner] ** 2, axis=1)))


def test_frames_near_an_unmeasured_one_or_the_ends_are_left_as_built():
    origins, axes, _ = _turning(200)
    measured = np.ones(200, bool)
    measured[100] = False
    axes[150] = np.nan
    o, A = smoothing.smooth_frames(origins, axes, measured, 5)
    kept = np.r_[0:5, 95:106, 145:156, 195:200]
    np.testing.assert_array_equal(A[kept], axes[kept])
    np.testing.assert_array_equal(o[kept], origins[kept])
    changed = np.setdiff1d(np.arange(200), kept)
    assert (np.abs(A[changed] - axes[changed]).max(axis=(1, 2)) > 0).all()
    o, A = smoothing.smooth_frames(origins, axes, measured, 0)
    np.testing.assert_array_equal(A, axes)
    assert A is not axes
