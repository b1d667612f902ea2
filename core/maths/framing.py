"""The segments' frames as the solve builds them down the tree: from three or more markers, from
the parent's frame (a segment without markers), or from the joint centre just solved and one or
two markers; with what a frame hung on its joint centre inherits from that centre's error.

Frames: origin (3,) and axes A (3, 3) whose columns are the frame's unit axes in world
coordinates; world -> local is ``A.T @ (p - o)``. Takes pool end to end (F frames in all).
"""

from dataclasses import dataclass

import numpy as np

from .. import tolerances as tol
from . import estimates
from .frames import (
    SegmentFrames,
    best_triple,
    centre_sensitivity,
    cluster_frames,
    frame_axes,
    joint_frame,
    meeting_point,
    rigid_fill,
    swing_frame,
    too_fast,
)
from .rotations import rotvec_to_matrix
from .smoothing import smooth_frames

_NAN3 = np.full(3, np.nan)


@dataclass(frozen=True, eq=False)
class ParentTracks:
    """A child's markers in its parent's frame, pooled over the takes (K markers).

    Attributes
    ----------
    tracks : list of (N_k, 3) ndarray
        Metres, in the parent's smoothed frame: what the joint is fitted to.
    raw : list of (N_k, 3) ndarray
        The same samples in the parent's frame as built: their jitter is the markers' own.
    blocks : list of (N_k,) ndarray of int
        Jackknife blocks.
    frames_used : list of int
        Frames per take.
    """

    tracks: list
    raw: list
    blocks: list
    frames_used: list


def rest_marker(seg, entry):
    """A marker's rest position on the figure.

    Parameters
    ----------
    seg : Segment
        The segment the marker is on.
    entry : core.maths.tracks.Track
        Its track; ``entry.rest`` is its offset (3,) from the segment's joint centre, or None.

    Returns
    -------
    (3,) ndarray or None
        Figure metres; None where the marker set gives it no place or the segment has no joint.
    """
    if entry.rest is None or seg.joint is None:
        return None
    return seg.joint.center + entry.rest


class Framing:
    """Every segment's frame over the takes of one solve, filled as the solve goes down the tree.

    Attributes
    ----------
    takes : list of SegmentFrames
        One per take: (F_c, S, 3) origins, (F_c, S, 3, 3) axes, (F_c, S) measured.
    rest_axes : (S, 3, 3) ndarray
        Each segment's frame at rest on the figure (NaN where unknown).
    rest_origins : (S, 3) ndarray
        Their origins, figure metres.
    framed_by : dict
        {segment index: the tracks its frame is built from}.
    own_centre : dict
        {segment index: (3,) its joint centre in its own frame, metres}.
    origin_cov : dict
        {segment index: (3, 3) m^2 of its joint centre in its frame}, segments framed from it.
    origin_own : dict
        {segment index: (that covariance's data part, the shared prior's source)}.
    independent : set
        Segments whose frame does not depend on their joint (three or more markers).
    """

    def __init__(self, captures, figure):
        self.captures = captures
        self.offsets = np.cumsum([0] + [c.n_frames for c in captures])
        S = len(figure.segments)
        self.takes = [SegmentFrames.empty(c.n_frames, S) for c in captures]
        self.rest_axes = np.full((S, 3, 3), np.nan)
        self.rest_origins = np.full((S, 3), np.nan)
        self.framed_by = {}
        self.own_centre = {}
        self.origin_cov = {}
        self.origin_own = {}
        self.independent = set()
        self._geometry = {}          # segment index -> its joint centre, markers (n, 3) and axis, in its frame
        self._smoothed = {}          # segment index -> its smoothed frames per take, shared by its children

    def block(self, c, frames):
        """Jackknife block (int array) of frame indices ``frames`` of take ``c``."""
        K = tol.JACKKNIFE_BLOCKS
        return ((self.offsets[c] + np.asarray(frames)) * K) // max(int(self.offsets[-1]), 1)

    def framed(self, s):
        """Whether segment ``s`` has a frame in any take."""
        return any(np.isfinite(f.axes[:, s]).any() for f in self.takes)

    def pooled(self, s):
        """Segment ``s``'s frame over the takes end to end: origins (F, 3) m and axes (F, 3, 3)."""
        return (np.concatenate([f.origins[:, s] for f in self.takes]),
                np.concatenate([f.axes[:, s] for f in self.takes]))

    def measured(self, s):
        """(F,) bool: the frames of segment ``s`` built from measured samples, takes end to end."""
        return np.concatenate([f.measured[:, s] for f in self.takes])

    def smoothed(self, s):
        """Segment ``s``'s frames smoothed for the fits (:func:`core.maths.smoothing.smooth_frames`),
        per take (origins, axes); computed once and shared by its children."""
        if s not in self._smoothed:
            self._smoothed[s] = [smooth_frames(f.origins[:, s], f.axes[:, s], f.measured[:, s],
                                               round(tol.FRAME_SMOOTHING_SECONDS * cap.rate))
                                 for f, cap in zip(self.takes, self.captures)]
        return self._smoothed[s]

    def reference_frame(self):
        """The first take's frame index where most segments are framed."""
        ok = np.isfinite(self.takes[0].axes).all(axis=(2, 3)).sum(axis=1)
        return int(np.argmax(ok)) if len(ok) else 0

    # ------------------------------------------------------------------------------- building

    def from_markers(self, seg, entries):
        """A segment's own frame from three or more markers (rigid least squares, gaps bridged);
        the entries' ``rigid`` tracks are set to the markers filled by that frame."""
        raw = np.stack([e.pooled("framing") for e in entries])
        stacked = np.stack([np.concatenate(e.filled) for e in entries])
        triple = best_triple(raw, prefer=[rest_marker(seg, e) is not None for e in entries])
        origins, axes, shape = cluster_frames(raw, triple)
        measured = np.isfinite(axes).all(axis=(1, 2))
        if not measured.all():
            rows = np.flatnonzero(~measured)
            origins[rows], axes[rows], _ = cluster_frames(stacked[:, rows], triple, shape)
        spans = [slice(self.offsets[c], self.offsets[c + 1]) for c in range(len(self.captures))]
        for c, sl in enumerate(spans):
            # a frame turned faster than a body turns is a swap's or a ghost's: it is left out
            # (a bake turns through it as through a gap)
            fast = np.flatnonzero(too_fast(axes[sl], self.captures[c].rate)) + sl.start
            origins[fast], axes[fast], measured[fast] = np.nan, np.nan, False
        filled = rigid_fill(stacked, origins, axes, shape)
        for c, sl in enumerate(spans):
            self.takes[c].origins[:, seg.index] = origins[sl]
            self.takes[c].axes[:, seg.index] = axes[sl]
            self.takes[c].measured[:, seg.index] = measured[sl]
        for e, f in zip(entries, filled):
            e.rigid = [f[sl] for sl in spans]
        rest = [rest_marker(seg, entries[x]) for x in triple]
        if all(r is not None for r in rest):
            self.rest_origins[seg.index] = rest[0]
            self.rest_axes[seg.index] = frame_axes(*(r[None] for r in rest))[0]
        self.framed_by[seg.index] = entries
        self.independent.add(seg.index)

    def from_parent(self, seg):
        """A segment without markers of its own moves in its parent's frame."""
        P = seg.parent
        for f in self.takes:
            f.copy_from(seg.index, P)
        self.rest_axes[seg.index] = self.rest_axes[P]
        self.rest_origins[seg.index] = self.rest_origins[P]
        self.framed_by[seg.index] = self.framed_by.get(P, [])

    def hang(self, seg, entries, center, axis, covariance, own, shared, swung=False):
        """Record a solved joint's centre (3,) m in the parent's frame: a segment with fewer than
        three markers is framed from it (:meth:`from_joint`) and keeps its covariance (3, 3) m^2
        and that covariance's data part ``own`` for its children (:meth:`chained`, ``shared`` the
        source of a prior its mirror joint shares). Returns the centre in the segment's frame."""
        if len(entries) >= 3:
            child = self.centre_in_child(seg, center)
        else:
            child = self.from_joint(seg, entries, center, axis, swung=swung)
            self.origin_cov[seg.index], own = self._to_own_frame(seg, covariance, own)
            self.origin_own[seg.index] = (own, shared)
        self.own_centre[seg.index] = child
        return child

    def leave_unframed(self, seg, entries):
        """A joint left unsolved: a segment that would hang on its centre keeps no frame, its
        markers recorded as the ones that would have framed it."""
        if len(entries) < 3:
            self.framed_by[seg.index] = entries

    def from_joint(self, seg, entries, center, axis, swung=False):
        """The frame of a segment with fewer than 3 markers, from its joint centre (in the
        parent's frame) and its markers (:func:`core.maths.frames.joint_frame`; one marker on a
        ball joint: :func:`core.maths.frames.swing_frame`, twisting with the parent); returns the
        centre in that frame."""
        P = seg.parent
        n = len(entries)
        swung = swung and n == 1
        chain_start = P in self.independent
        weight = self._meeting_weight(P, entries)
        usual = self._usual_direction(P, entries[0], center) if swung else None
        for c in range(len(self.captures)):
            f = self.takes[c]
            o = f.to_world(P, center)
            if weight is not None:
                self._turn_towards(P, f, o, meeting_point(o, [e.framing[c] for e in entries], weight))
                o = f.to_world(P, center)
            if swung:
                origins, f.axes[:, seg.index] = swing_frame(o, entries[0].positions(c), f.direction(P, usual),
                                                            f.axes[:, P])
            else:
                origins, f.axes[:, seg.index] = joint_frame(
                    o, [e.positions(c) for e in entries], f.direction(P, axis) if n == 1 else None)
            f.origins[:, seg.index] = o if chain_start else origins
            seen = np.logical_and.reduce([np.isfinite(e.framing[c]).all(axis=1) for e in entries])
            f.measured[:, seg.index] = seen & f.measured[:, P] & np.isfinite(f.axes[:, seg.index]).all(axis=(1, 2))
        rest = [rest_marker(seg, e) for e in entries]
        B = self.rest_axes[P]
        if seg.joint is not None and all(r is not None for r in rest) and np.isfinite(B).all():
            o = seg.joint.center[None]
            if swung:
                origin, axes = swing_frame(o, rest[0][None], (B @ usual)[None], B[None])
            else:
                origin, axes = joint_frame(o, [r[None] for r in rest], (B @ axis)[None] if n == 1 else None)
            self.rest_origins[seg.index], self.rest_axes[seg.index] = (o if chain_start else origin)[0], axes[0]
        self.framed_by[seg.index] = entries
        own = self.centre_in_child(seg, center)
        markers = np.array([self._median_local(seg, e) for e in entries])
        shape = "swing" if swung else np.array([1.0, 0.0, 0.0]) if n == 1 else None
        self._geometry[seg.index] = (own, markers, shape)
        return own

    # ------------------------------------------------------------------------------- reading

    def samples(self, P, entries):
        """The child's fit samples in parent P's frame (:class:`ParentTracks`): in the parent's
        smoothed frame (:meth:`smoothed`), the frame as built kept for what measures the samples'
        own jitter."""
        tracks, raw, blocks, used = [], [], [], []
        for e in entries:
            pieces, unsmoothed, bl, count = [], [], [], []
            for c, (origins, axes) in enumerate(self.smoothed(P)):
                q = np.einsum("fji,fj->fi", axes, e.fit[c] - origins)
                ok = np.isfinite(q).all(axis=1) & self.takes[c].measured[:, P]
                pieces.append(q[ok])
                unsmoothed.append(self.takes[c].to_local(P, e.fit[c])[ok])
                bl.append(self.block(c, np.flatnonzero(ok)))
                count.append(int(ok.sum()))
            tracks.append(np.concatenate(pieces))
            raw.append(np.concatenate(unsmoothed))
            blocks.append(np.concatenate(bl))
            used.append(count)
        frames_used = [int(max(u[c] for u in used)) for c in range(len(self.captures))]
        return ParentTracks(tracks, raw, blocks, frames_used)

    def both(self, P, S):
        """Segments P and S framed together, the takes end to end, NaN where either frame is not
        measured: P's axes (F, 3, 3) and origins (F, 3), S's, and the jackknife blocks (F,)."""
        both = np.concatenate([f.measured[:, P] & f.measured[:, S] for f in self.takes])
        cat = lambda arrays: np.where(both.reshape((-1,) + (1,) * (arrays[0].ndim - 1)),  # noqa: E731
                                      np.concatenate(arrays), np.nan)
        blocks = np.concatenate([self.block(c, np.arange(cap.n_frames)) for c, cap in enumerate(self.captures)])
        return (cat([f.axes[:, P] for f in self.takes]), cat([f.origins[:, P] for f in self.takes]),
                cat([f.axes[:, S] for f in self.takes]), cat([f.origins[:, S] for f in self.takes]), blocks)

    def chained(self, P, point):
        """(3, 3) m^2 the error of segment P's own joint centre gives a point fixed in P's frame
        (P framed from that centre), or None where P has its own markers' frame."""
        cov, geometry = self.origin_cov.get(P), self._geometry.get(P)
        if cov is None or geometry is None or not np.isfinite(point).all():
            return None
        own, markers, axis = geometry
        if not (np.isfinite(own).all() and np.isfinite(markers).all()):
            return cov
        J = centre_sensitivity(own, markers, point, axis)
        return J @ cov @ J.T

    def centre_in_child(self, seg, center):
        """Mean position of the parent-frame ``center`` in the segment's own frame."""
        local = self._in_own_frame(seg, [f.to_world(seg.parent, center) for f in self.takes])
        return local.mean(axis=0) if len(local) else _NAN3.copy()

    def _usual_direction(self, P, entry, center):
        """(3,) unit, in parent P's frame: the median direction from the joint centre to the marker."""
        local = np.concatenate([f.to_local(P, entry.positions(c)) for c, f in enumerate(self.takes)]) - center
        local = local[np.isfinite(local).all(axis=1)]
        if not len(local):
            return _NAN3.copy()
        m = np.median(local / np.linalg.norm(local, axis=1, keepdims=True), axis=0)
        return m / np.linalg.norm(m)

    def _median_local(self, seg, entry):
        """(3,) a marker's median position in its segment's frame, metres."""
        local = self._in_own_frame(seg, [entry.positions(c) for c in range(len(self.captures))])
        return np.median(local, axis=0) if len(local) else _NAN3.copy()

    def _in_own_frame(self, seg, worlds):
        """(N, 3) world points, (F, 3) per take, in segment ``seg``'s frame over every frame that
        has both, the takes end to end."""
        local = np.concatenate([f.to_local(seg.index, w) for f, w in zip(self.takes, worlds)])
        return local[np.isfinite(local).all(axis=1)]

    def _to_own_frame(self, seg, *covs):
        """(3, 3) covariances in the parent's frame re-expressed in the segment's own frame (a
        tuple, one per argument)."""
        P = seg.parent
        R = np.concatenate([np.einsum("fji,fjk->fik", f.axes[:, seg.index], f.axes[:, P]) for f in self.takes])
        R = R[np.isfinite(R).all(axis=(1, 2))]
        if not len(R):
            return covs
        U, _, Vt = np.linalg.svd(R.mean(axis=0))
        M = U @ Vt                                  # the mean rotation, parent -> own
        return tuple(M @ cov @ M.T for cov in covs)

    def _turn_towards(self, P, f, fixed, met):
        """Turn segment P's frame in take frames ``f`` about its own joint centre, per frame by
        the least rotation that carries its distal joint from ``fixed`` towards ``met`` (both
        (F, 3) world): the bone then points where its two segments meet, its length kept."""
        pivot = f.to_world(P, self.own_centre.get(P, np.zeros(3)))
        a, b = fixed - pivot, met - pivot
        axis = np.cross(a, b)
        angle = np.arctan2(np.linalg.norm(axis, axis=1), np.sum(a * b, axis=1))
        with np.errstate(all="ignore"):
            rotvec = axis / np.linalg.norm(axis, axis=1, keepdims=True) * angle[:, None]
        rotvec = np.where(np.isfinite(rotvec).all(axis=1, keepdims=True), rotvec, 0.0)
        R = rotvec_to_matrix(rotvec)
        f.axes[:, P] = np.matmul(R, f.axes[:, P])
        f.origins[:, P] = pivot + np.einsum("fij,fj->fi", R, f.origins[:, P] - pivot)

    def _meeting_weight(self, P, entries):
        """The weight of a joint's fixed place in its parent's frame against its two child markers'
        distances (:func:`core.maths.frames.meeting_point`): how much the child's marker distance
        varies (soft tissue and noise) over how much the parent's does; None where the child has
        not two markers, the parent has a frame of three or more markers, or either is unmeasured."""
        frame = self.framed_by.get(P, [])
        if len(entries) != 2 or P in self.independent or len(frame) != 2:
            return None
        parent = estimates.distance_variance([e.raw for e in frame])
        child = estimates.distance_variance([e.raw for e in entries])
        ok = np.isfinite(parent) and np.isfinite(child) and parent > 0 and child > 0
        return child / parent if ok else None
