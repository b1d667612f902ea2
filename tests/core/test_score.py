"""SCoRE and SARA against two framed segments with a known joint."""

import numpy as np
import pytest

from core.errors import FitError
from core.maths import score
from core.maths.rotations import rotvec_to_matrix
from core.synthetic import synth


def _pair(frames=1500, hinge=False, noise=0.0, seed=0):
    """Parent and child frames sharing the point c_p = (0.05, -0.02, -0.4) of the parent frame,
    c_c = (0.01, 0.03, 0.1) of the child frame; a hinge turns about the parent's x axis only."""
    rng = np.random.default_rng(seed)
    Rp = rotvec_to_matrix(synth.smooth_path(rng, frames, 100.0, 3, 0.6))
    tp = synth.smooth_path(rng, frames, 100.0, 3, 0.8) + [0, 0, 1]
    if hinge:
        rel = rotvec_to_matrix(np.outer(synth.smooth_path(rng, frames, 100.0, 1, 0.7)[:, 0] + 0.7, [1.0, 0, 0]))
    else:
        rel = rotvec_to_matrix(synth.smooth_path(rng, frames, 100.0, 3, 0.6))
    Rc = Rp @ rel
    cp, cc = np.array([0.05, -0.02, -0.4]), np.array([0.01, 0.03, 0.1])
    joint = tp + np.einsum("fij,j->fi", Rp, cp)
    tc = joint - np.einsum("fij,j->fi", Rc, cc)
    tc = tc + rng.normal(scale=noise, size=tc.shape)
    return Rp, tp, Rc, tc, cp, cc


def test_score_finds_the_common_point():
    Rp, tp, Rc, tc, cp, cc = _pair()
    fit = score.fit(Rp, tp, Rc, tc)
    assert np.allclose(fit.center_parent, cp, atol=1e-9) and np.allclose(fit.center_child, cc, atol=1e-9)
    assert fit.kind == "ball" and fit.n == 1500 and fit.rms < 1e-9


def test_sara_axis_of_a_hinge():
    Rp, tp, Rc, tc, cp, _ = _pair(hinge=True)
    fit = score.fit(Rp, tp, Rc, tc, hinge=True)
    assert abs(fit.axis_parent @ [1.0, 0, 0]) > np.cos(np.radians(0.1))
    off = fit.center_parent - cp                  # any point of the axis line fits
    assert np.linalg.norm(off - (off @ fit.axis_parent) * fit.axis_parent) < 1e-9
    assert abs(fit.cramer_rao @ fit.axis_parent).max() < 1e-15      # nothing known along the axis


def test_noise_gives_an_error_that_covers_it():
    misses = []
    for seed in range(20):
        Rp, tp, Rc, tc, cp, _ = _pair(frames=800, noise=0.002, seed=seed)
        fit = score.fit(Rp, tp, Rc, tc)
        cov = np.maximum(fit.cramer_rao, 0) if np.trace(fit.cramer_rao) > np.trace(fit.jackknife) else fit.jackknife
        misses.append(np.linalg.norm(fit.center_parent - cp) / np.sqrt(np.trace(cov)))
    assert 0.4 < np.sqrt(np.mean(np.square(misses))) < 2.0


def test_failures():
    Rp, tp, Rc, tc, _, _ = _pair(frames=15)
    with pytest.raises(FitError) as info:
        score.fit(Rp, tp, Rc, tc)
    assert str(info.value) == "SCoRE: 15 frames see both segments' frames; at least 20 needed"
    Rp, tp, _, _, _, _ = _pair(frames=100)
    still = np.einsum("fij,jk->fik", Rp, rotvec_to_matrix(np.array([[0.3, 0, 0]]))[0])
    with pytest.raises(FitError) as info:
        score.fit(Rp, tp, still, tp + 0.1)
    assert str(info.value) == "SCoRE: the segments turn 0.0 degrees against each other; at least 5 needed"
