"""The framing stage on its own: segment frames built down the tree from markers, from the parent,
and from a solved joint centre, against motions with known rigid bodies."""

import numpy as np
import pytest

from core import tolerances as tol
from core.maths.framing import Framing, rest_marker
from core.maths.rotations import rotvec_to_matrix
from core.maths.tracks import Track


class _Take:
    def __init__(self, n_frames, rate=120.0):
        self.n_frames, self.rate = n_frames, rate


def _track(label, world, rest=None):
    return Track(label, rest, [world], [world], [world], [world])


def _motion(frames, seed):
    """(F, 3, 3) smooth rotations and (F, 3) translations of a body."""
    t = np.linspace(0, 2 * np.pi, frames)[:, None]
    rng = np.random.default_rng(seed)
    w = rng.normal(size=(3, 3))
    rotvec = 0.6 * (np.sin(t * w[0]) + np.cos(t * w[1]) * 0.5)
    return rotvec_to_matrix(rotvec), 0.2 * np.sin(t * w[2]) + np.array([0.0, 0.0, 1.0])


def _hips_and_thigh(figure, frames=300):
    """Hips framed by three markers; the left thigh turning about the hip centre, two markers."""
    hips, thigh = figure.root, figure.segment("LeftThigh")
    Rh, th = _motion(frames, 1)
    local_hips = np.array([[0.12, -0.09, 0.05], [-0.12, -0.09, 0.05], [0.0, 0.1, 0.08]])
    hip_centre = thigh.joint.center - hips.joint.center            # in the hips' rest frame
    Rt, _ = _motion(frames, 2)
    Rt = np.einsum("fij,fjk->fik", Rh, Rt)
    local_thigh = np.array([[0.07, -0.01, -0.22], [0.057, 0.0, -0.42]])
    centre = th + np.einsum("fij,j->fi", Rh, hip_centre)
    hips_tracks = [_track(f"H{k}", th + np.einsum("fij,j->fi", Rh, p), rest=p) for k, p in enumerate(local_hips)]
    thigh_tracks = [_track(f"T{k}", centre + np.einsum("fij,j->fi", Rt, p), rest=p) for k, p in enumerate(local_thigh)]
    return hips, thigh, hips_tracks, thigh_tracks, centre


def test_a_frame_from_three_markers_carries_them_rigidly(figure):
    hips, _, tracks, _, _ = _hips_and_thigh(figure)
    framing = Framing([_Take(300)], figure)
    framing.from_markers(hips, tracks)
    f = framing.takes[0]
    for e in tracks:
        local = f.to_local(hips.index, e.raw[0])
        assert np.abs(local - local.mean(axis=0)).max() < 1e-9
        assert np.abs(e.rigid[0] - e.raw[0]).max() < 1e-9
    assert f.measured[:, hips.index].all()
    assert hips.index in framing.independent and framing.framed(hips.index)
    assert np.allclose(framing.rest_origins[hips.index], rest_marker(hips, tracks[0]))
    assert framing.chained(hips.index, np.zeros(3)) is None


def test_a_segment_hung_on_its_joint_centre_keeps_the_centre_and_hands_its_error_down(figure):
    hips, thigh, hips_tracks, thigh_tracks, centre = _hips_and_thigh(figure)
    framing = Framing([_Take(300)], figure)
    framing.from_markers(hips, hips_tracks)
    in_hips = framing.takes[0].to_local(hips.index, centre).mean(axis=0)
    cov = np.diag([1e-5, 2e-5, 3e-5])
    own = framing.hang(thigh, thigh_tracks, in_hips, None, cov, cov / 2, "")
    f = framing.takes[0]
    assert np.abs(f.to_world(thigh.index, own) - centre).max() < 1e-9
    assert np.abs(framing.own_centre[thigh.index] - own).max() == 0
    assert thigh.index not in framing.independent
    # a covariance re-expressed in the thigh's frame keeps its eigenvalues
    assert np.allclose(np.linalg.eigvalsh(framing.origin_cov[thigh.index]), np.diag(cov))
    knee = np.array([0.0, 0.0, -0.42])
    chained = framing.chained(thigh.index, knee)
    assert chained.shape == (3, 3) and np.all(np.linalg.eigvalsh(chained) > -1e-18)
    assert np.trace(chained) > 0


def test_a_segment_without_markers_moves_with_its_parent(figure):
    hips, thigh, tracks, _, _ = _hips_and_thigh(figure)
    framing = Framing([_Take(300)], figure)
    framing.from_markers(hips, tracks)
    framing.from_parent(thigh)
    f = framing.takes[0]
    assert np.array_equal(f.axes[:, thigh.index], f.axes[:, hips.index], equal_nan=True)
    assert framing.framed_by[thigh.index] is framing.framed_by[hips.index]


def test_an_unsolved_joint_leaves_its_segment_unframed(figure):
    _, thigh, _, thigh_tracks, _ = _hips_and_thigh(figure)
    framing = Framing([_Take(300)], figure)
    framing.leave_unframed(thigh, thigh_tracks)
    assert not framing.framed(thigh.index) and framing.framed_by[thigh.index] == thigh_tracks


@pytest.mark.parametrize("lengths", [(300,), (100, 250)])
def test_jackknife_blocks_run_over_the_pooled_takes(figure, lengths):
    framing = Framing([_Take(n) for n in lengths], figure)
    blocks = np.concatenate([framing.block(c, np.arange(n)) for c, n in enumerate(lengths)])
    assert blocks.min() == 0 and blocks.max() == tol.JACKKNIFE_BLOCKS - 1
    assert np.all(np.diff(blocks) >= 0)
    assert np.bincount(blocks).min() >= sum(lengths) // tol.JACKKNIFE_BLOCKS


def test_a_childs_samples_in_its_parents_frame_keep_their_distance_to_the_joint(figure):
    hips, thigh, hips_tracks, thigh_tracks, centre = _hips_and_thigh(figure)
    framing = Framing([_Take(300)], figure)
    framing.from_markers(hips, hips_tracks)
    in_hips = framing.takes[0].to_local(hips.index, centre).mean(axis=0)
    samples = framing.samples(hips.index, thigh_tracks)
    assert samples.frames_used == [300]
    for raw, track, blocks in zip(samples.raw, samples.tracks, samples.blocks):
        r = np.linalg.norm(raw - in_hips, axis=1)
        assert len(raw) == 300 and np.ptp(r) < 1e-9
        assert track.shape == raw.shape and blocks.shape == (300,)
    Rp, tp, Rc, tc, blocks = framing.both(hips.index, hips.index)
    assert Rp.shape == (300, 3, 3) and np.array_equal(Rp, Rc) and np.array_equal(tp, tc) and blocks.shape == (300,)
