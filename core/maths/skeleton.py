"""The hierarchy: each joint's rotation point in its parent's frame, a tree depth at a time from
the root, takes of one actor pooled (docs/METHOD.md, sections 7 and 10-14).

The solve is a loop over named stages, each a module of its own: the labels matched once per take
and each segment's tracks (:mod:`core.maths.tracks`); segment frames
(:class:`core.maths.frames.SegmentFrames`, from three or more markers, else from the joint centre;
smoothed for the fits, :mod:`core.maths.smoothing`);
the motion's estimates with covariances that cover soft tissue, one-sided and SCoRE/SARA
(:mod:`core.maths.estimates`); an anatomical prior from an ordered tuple of rules
(:mod:`core.maths.priors`); their fusion (:mod:`core.maths.fusion`); and the left/right agreement
of the subject's bones (:mod:`core.maths.symmetry`).

Frames: origin (3,) and axes A (3, 3) whose columns are the frame's unit axes in world
coordinates; world -> local is ``A.T @ (p - o)``.
"""

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace

import numpy as np

from .. import tolerances as tol
from ..errors import CoreError, FitError
from ..model.solution import BALL, FIXED, HINGE, UNSOLVED, JointSolution, Solution, Take
from . import anatomy, estimates, fusion, priors, symmetry
from . import tracks as tracksmod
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
    white_noise,
)
from .rotations import rotvec_to_matrix
from .smoothing import noise_pass, smooth_frames

__all__ = ["BALL", "FIXED", "HINGE", "UNSOLVED", "JointSolution", "Solution", "Take", "frame_axes", "solve"]

_NAN3 = np.full(3, np.nan)


@dataclass(frozen=True, eq=False)
class _Fused:
    """A joint's estimate merged with its prior, before its segment is framed from it.

    center (3,) m and covariance (3, 3) m^2 in the parent's frame; best the DataEstimate it came
    from; prior the JointPrior (or None); motion degrees; soft_tissue m; own (3, 3) m^2 the
    covariance of the data's part of the error (:attr:`core.maths.fusion.Fusion.own`); shared the
    source of a prior its mirror joint shares (:data:`core.maths.priors.SHARED_SOURCES`), or ''."""

    center: np.ndarray
    covariance: np.ndarray
    share: float
    kind: str
    best: object
    prior: object
    warnings: tuple
    frames_used: tuple
    motion: float
    soft_tissue: float
    own: np.ndarray
    shared: str


@dataclass(frozen=True, eq=False)
class _ParentTracks:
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


class _Solver:
    def __init__(self, captures, figure, markerset, correlation, frames, sigma, refine,
                 min_samples, stable, progress, mode="fused", segments="auto"):
        if mode not in fusion.MODES:
            raise CoreError(f"fusion must be one of {', '.join(fusion.MODES)}, not {mode!r}")
        self.fusion = mode
        self.figure = figure
        self.sigma, self.refine, self.min_samples, self.stable = sigma, refine, min_samples, stable
        self.progress = progress or (lambda message: None)
        self.warnings = []
        self.captures = [self._window(c, frames) for c in captures]
        self.parameters = _subject_parameters(self.captures)
        match = tracksmod.match_takes(self.captures, markerset, correlation, figure, segments)
        built = tracksmod.build(self.captures, figure, match, stable, join_unnamed=correlation is None)
        self.markerset, self.matched, self.discovery = match.markerset, match.summary, match.discovery
        self.tracks, self.named, self.ignored = built.tracks, built.named, built.ignored
        self.warnings += list(built.warnings)
        self.offsets = np.cumsum([0] + [c.n_frames for c in self.captures])
        S = len(figure.segments)
        self.frames = [SegmentFrames.empty(c.n_frames, S) for c in self.captures]
        self.rest_axes = np.full((S, 3, 3), np.nan)
        self.rest_origins = np.full((S, 3), np.nan)
        self.framed_by = {}          # segment index -> the tracks its frame is built from
        self.own_centre = {}         # segment index -> its joint centre (3,) in its own frame
        self.origin_cov = {}         # segment index -> (3, 3) m^2 of its joint centre, in its frame
        self.origin_own = {}         # segment index -> (that covariance's data part, the shared prior's source)
        self.frame_geometry = {}     # segment index -> its joint centre, markers (n, 3) and axis, in its frame
        self.independent = set()     # segments whose frame does not depend on their joint
        self._pairs = {}             # marker pairs' slow distance variances, shared by the joints
        self._smoothed = {}          # segment index -> its smoothed frames per take, shared by its children

    @staticmethod
    def _window(capture, frames):
        """The take's frames ``frames`` (a Python slice's (start, stop), negative from the end).

        Raises
        ------
        CoreError
            The slice selects no frame of the take.
        """
        if frames is None:
            return capture
        start, stop, _ = slice(*frames).indices(capture.n_frames)
        if stop <= start:
            text = ":".join("" if x is None else str(x) for x in frames)
            raise CoreError(f"{capture.file_name or 'the take'}: frames {text} select none of its "
                            f"{capture.n_frames} frames")
        sl = slice(start, stop)
        analog = capture.analog
        return replace(capture, positions=capture.positions[sl], residuals=capture.residuals[sl],
                       camera_masks=capture.camera_masks[sl], first_frame=capture.first_frame + start,
                       analog=np.zeros((0, 0)) if analog.size else analog)

    def _block(self, c, frames):
        """Jackknife block (int array) of frame indices ``frames`` of take ``c``."""
        K = tol.JACKKNIFE_BLOCKS
        return ((self.offsets[c] + np.asarray(frames)) * K) // max(int(self.offsets[-1]), 1)

    # ------------------------------------------------------------------------------- frames

    def _rest_marker(self, seg, entry):
        if entry.rest is None or seg.joint is None:
            return None
        return seg.joint.center + entry.rest

    def _frame_from_markers(self, seg, entries):
        """A segment's own frame from three or more markers (rigid least squares, gaps bridged)."""
        raw = np.stack([e.pooled("framing") for e in entries])
        stacked = np.stack([np.concatenate(e.filled) for e in entries])
        triple = best_triple(raw, prefer=[self._rest_marker(seg, e) is not None for e in entries])
        origins, axes, shape = cluster_frames(raw, triple)
        measured = np.isfinite(axes).all(axis=(1, 2))
        if not measured.all():
            rows = np.flatnonzero(~measured)
            origins[rows], axes[rows], _ = cluster_frames(stacked[:, rows], triple, shape)
        takes = [slice(self.offsets[c], self.offsets[c + 1]) for c in range(len(self.captures))]
        for c, sl in enumerate(takes):
            # a frame turned faster than a body turns is a swap's or a ghost's: it is left out
            # (a bake turns through it as through a gap)
            fast = np.flatnonzero(too_fast(axes[sl], self.captures[c].rate)) + sl.start
            origins[fast], axes[fast], measured[fast] = np.nan, np.nan, False
        filled = rigid_fill(stacked, origins, axes, shape)
        for c, sl in enumerate(takes):
            self.frames[c].origins[:, seg.index] = origins[sl]
            self.frames[c].axes[:, seg.index] = axes[sl]
            self.frames[c].measured[:, seg.index] = measured[sl]
        for e, f in zip(entries, filled):
            e.rigid = [f[sl] for sl in takes]
        rest = [self._rest_marker(seg, entries[x]) for x in triple]
        if all(r is not None for r in rest):
            self.rest_origins[seg.index] = rest[0]
            self.rest_axes[seg.index] = frame_axes(*(r[None] for r in rest))[0]
        self.framed_by[seg.index] = entries
        self.independent.add(seg.index)

    def _parent_frame(self, seg):
        """A segment without markers of its own moves in its parent's frame."""
        P = seg.parent
        for f in self.frames:
            f.copy_from(seg.index, P)
        self.rest_axes[seg.index] = self.rest_axes[P]
        self.rest_origins[seg.index] = self.rest_origins[P]
        self.framed_by[seg.index] = self.framed_by.get(P, [])

    def _child_frame(self, seg, entries, center, axis, swung=False):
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
            f = self.frames[c]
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
        rest = [self._rest_marker(seg, e) for e in entries]
        B = self.rest_axes[P]
        if seg.joint is not None and all(r is not None for r in rest) and np.isfinite(B).all():
            o = seg.joint.center[None]
            if swung:
                origin, axes = swing_frame(o, rest[0][None], (B @ usual)[None], B[None])
            else:
                origin, axes = joint_frame(o, [r[None] for r in rest], (B @ axis)[None] if n == 1 else None)
            self.rest_origins[seg.index], self.rest_axes[seg.index] = (o if chain_start else origin)[0], axes[0]
        self.framed_by[seg.index] = entries
        own = self._centre_in_child(seg, center)
        markers = np.array([self._median_local(seg, e) for e in entries])
        shape = "swing" if swung else np.array([1.0, 0.0, 0.0]) if n == 1 else None
        self.frame_geometry[seg.index] = (own, markers, shape)
        return own

    def _usual_direction(self, P, entry, center):
        """(3,) unit, in parent P's frame: the median direction from the joint centre to the marker."""
        local = np.concatenate([f.to_local(P, entry.positions(c)) for c, f in enumerate(self.frames)]) - center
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
        local = np.concatenate([f.to_local(seg.index, w) for f, w in zip(self.frames, worlds)])
        return local[np.isfinite(local).all(axis=1)]

    def _chained(self, P, point):
        """(3, 3) m^2 the error of segment P's own joint centre gives a point fixed in P's frame
        (P framed from that centre), or None where P has its own markers' frame."""
        cov, geometry = self.origin_cov.get(P), self.frame_geometry.get(P)
        if cov is None or geometry is None or not np.isfinite(point).all():
            return None
        own, markers, axis = geometry
        if not (np.isfinite(own).all() and np.isfinite(markers).all()):
            return cov
        J = centre_sensitivity(own, markers, point, axis)
        return J @ cov @ J.T

    def _pooled_frame(self, P):
        """Segment P's frame over all captures: origins (F, 3) m and axes (F, 3, 3), F the
        captures' frames end to end."""
        return (np.concatenate([f.origins[:, P] for f in self.frames]),
                np.concatenate([f.axes[:, P] for f in self.frames]))

    def _to_own_frame(self, seg, *covs):
        """(3, 3) covariances in the parent's frame re-expressed in the segment's own frame (a
        tuple, one per argument)."""
        P = seg.parent
        R = np.concatenate([np.einsum("fji,fjk->fik", f.axes[:, seg.index], f.axes[:, P]) for f in self.frames])
        R = R[np.isfinite(R).all(axis=(1, 2))]
        if not len(R):
            return covs
        U, _, Vt = np.linalg.svd(R.mean(axis=0))
        M = U @ Vt                                  # the mean rotation, parent -> own
        return tuple(M @ cov @ M.T for cov in covs)

    def _centre_in_child(self, seg, center):
        """Mean position of the parent-frame ``center`` in the segment's own frame."""
        local = self._in_own_frame(seg, [f.to_world(seg.parent, center) for f in self.frames])
        return local.mean(axis=0) if len(local) else _NAN3.copy()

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

    # ------------------------------------------------------------------------------- solve

    def solve(self):
        fig = self.figure
        root = fig.root
        entries = self.tracks[root.index]
        if len(entries) < 3:
            self.warnings.append(f"the root segment {root.name!r} has {len(entries)} of the 3 markers "
                                 "its frame needs; only joints below segments with 3 markers solve")
        else:
            self._frame_from_markers(root, entries)
        solved = {}
        level = [fig.segments[c] for c in root.children]
        while level:
            for seg in level:
                self.progress(f"segment {seg.name}")
            with ThreadPoolExecutor(max_workers=2) as pool:
                measured = dict(zip([s.index for s in level],
                                    pool.map(lambda seg: self._measure(seg, self.tracks[seg.index]), level)))
            fused = {s: m for s, m in measured.items() if isinstance(m, _Fused)}
            if self.fusion == "fused":       # data alone and prior alone stay as they are
                fused.update(symmetry.agree(fig, fused, self.own_centre, self.origin_cov, own=self.origin_own))
            for seg in level:
                m = measured[seg.index]
                solved[seg.index] = self._finish(seg, self.tracks[seg.index], fused[seg.index]) \
                    if seg.index in fused else m
            level = [fig.segments[c] for seg in level for c in seg.children]
        joints = [solved[seg.index] for seg in fig.preorder() if seg.parent is not None]
        takes = self._takes(joints)
        joints = _with_jitter(joints, takes)
        joints = self._check_plausible(joints, takes)
        seg_markers = {fig.segments[s].name: [e.label for e in entries] for s, entries in self.tracks.items()}
        solvable = [j for j in joints if j.kind != FIXED]
        if solvable and not any(j.solved for j in solvable):
            self.warnings.append(f"no joint could be solved ({self.matched})")
        return Solution(joints=tuple(joints), segment_names=tuple(s.name for s in fig.segments),
                        takes=tuple(takes), reference_frame=self._reference_frame(), rest_axes=self.rest_axes,
                        segment_markers=seg_markers, rest_origins=self.rest_origins,
                        warnings=tuple(self.warnings + [w for j in joints for w in
                                                        (f"{j.name}: {x}" for x in j.warnings)]),
                        markerset=self.markerset.name, ignored_labels=tuple(self.ignored), matched=self.matched,
                        found=self.discovery.as_dict() if self.discovery is not None else None,
                        used_markerset=self.markerset)

    def _takes(self, joints):
        takes = []
        index = {j.segment: k for k, j in enumerate(joints)}
        for c, cap in enumerate(self.captures):
            centres = np.full((cap.n_frames, len(joints), 3), np.nan)
            for seg in self.figure.segments:
                if seg.parent is None or seg.name not in index:
                    continue
                j = joints[index[seg.name]]
                if not j.solved or not np.isfinite(j.center_in_parent).all():
                    continue
                f = self.frames[c]
                world = f.to_world(seg.parent, j.center_in_parent)
                if seg.index in self.independent and np.isfinite(j.center_in_child).all():
                    # the centre is fixed in both segments: average the two estimates, or take
                    # the one that exists
                    other = f.to_world(seg.index, j.center_in_child)
                    both = np.isfinite(other).all(axis=1) & np.isfinite(world).all(axis=1)
                    world = np.where(both[:, None], (world + other) / 2,
                                     np.where(np.isfinite(world), world, other))
                centres[:, index[seg.name]] = world
            takes.append(Take(self.frames[c].origins, self.frames[c].axes, centres, cap.rate, cap.first_frame))
        return takes

    def _measure(self, seg, entries):
        """The joint's fused estimate (a :class:`_Fused`), or its final JointSolution where it is
        fixed or cannot be solved. Frames the segment where it has three or more markers."""
        fig = self.figure
        parent = fig.segments[seg.parent]
        joint = seg.joint
        name = joint.name if joint is not None else seg.name
        P = seg.parent
        if joint is not None and not joint.dofs:
            return self._fixed(seg, parent, name)
        if not any(np.isfinite(f.axes[:, P]).any() for f in self.frames):
            if len(entries) >= 3:
                self._frame_from_markers(seg, entries)
            return JointSolution.unsolved(name, seg.name, parent.name,
                                          f"not solved: the frame of {parent.name!r} is never available")
        if not entries:
            self._parent_frame(seg)
            return JointSolution.unsolved(name, seg.name, parent.name,
                                          "no markers on the segment; the joint cannot be solved")
        if len(entries) >= 3:
            self._frame_from_markers(seg, entries)
        samples = self._parent_tracks(P, entries)
        frames_used = samples.frames_used
        if sum(frames_used) < tol.MIN_JOINT_FRAMES:
            return self._unsolved(seg, entries, name, parent, frames_used,
                                  f"not solved: {sum(frames_used)} frames see the joint's markers "
                                  f"and its parent's frame; at least {tol.MIN_JOINT_FRAMES} needed")
        moving = max(estimates.motion_over_jitter(t) for t in samples.raw)
        if moving < tol.MOTION_OVER_JITTER:
            return self._unsolved(seg, entries, name, parent, frames_used,
                                  f"not solved: the markers do not move about the joint (their spread is "
                                  f"{moving:.1f} times their frame-to-frame jitter)")
        candidates, motion, sta2, reason = self._estimates(seg, entries, samples)
        if reason is not None:
            return self._unsolved(seg, entries, name, parent, frames_used, reason)
        best = min(candidates, key=lambda e: np.trace(e.covariance))
        warnings = list(best.warnings)
        if best.n < self.min_samples:
            warnings.append(f"few samples ({best.n})")
        if motion is not None and motion < tol.LOW_MOTION_DEGREES:
            warnings.append(f"low range of motion ({motion:.0f} degrees)")
        kind = best.kind
        if best.kind == HINGE and joint is not None and len(joint.rotations) > 1:
            kind = BALL
            warnings.append("nearly planar motion: the centre's position along its least-moved axis "
                            "comes from anatomy")
        found = self._prior(seg, P, self._trusted_axis(seg, P, best))
        merged = fusion.fuse(best.center, best.covariance, found, self.fusion)
        center, cov, share = merged.center, merged.covariance, merged.share
        if merged.note:
            warnings.append(merged.note)
        if best.kind == HINGE and (found is None or self.fusion == "data"):
            center = self._mechanical_axis(P, entries, center, best.axis)
            warnings.append("hinge centre placed on the mechanical axis (no anatomical prior)")
        elif best.kind == HINGE and not merged.used_prior:
            # the motion set the prior aside across the axis; along it only anatomy can say
            center = center + np.outer(best.axis, best.axis) @ (found.point - center)
        shared = found.source if merged.used_prior and found.source in priors.SHARED_SOURCES else ""
        return _Fused(center, cov, share, kind, best, found, tuple(warnings), tuple(frames_used),
                      float(motion) if motion is not None else float("nan"), float(np.sqrt(sta2)),
                      merged.own_covariance, shared)

    def _finish(self, seg, entries, fused):
        """The solved joint, its segment framed (from the centre where it has fewer than three
        markers)."""
        center, cov, best, found = fused.center, fused.covariance, fused.best, fused.prior
        if len(entries) >= 3:
            center_child = self._centre_in_child(seg, center)
        else:
            center_child = self._child_frame(seg, entries, center, best.axis, swung=fused.kind != HINGE)
        self.own_centre[seg.index] = center_child
        if len(entries) < 3:
            self.origin_cov[seg.index], own = self._to_own_frame(seg, cov, fused.own)
            self.origin_own[seg.index] = (own, fused.shared)
        parent = self.figure.segments[seg.parent]
        name = seg.joint.name if seg.joint is not None else seg.name
        return JointSolution(name, seg.name, parent.name, fused.kind, True, center, center_child, best.axis,
                             best.rms, float(np.sqrt(max(np.trace(cov), 0.0))), best.n, fused.frames_used,
                             best.radii, fused.warnings, covariance=cov, method=best.method,
                             data_share=fused.share,
                             prior_in_parent=found.point if found is not None else _NAN3.copy(),
                             prior_source=found.source if found is not None else "",
                             prior_covariance=found.covariance if found is not None else np.full((3, 3), np.nan),
                             data_in_parent=best.center, data_covariance=best.covariance,
                             motion_degrees=fused.motion, soft_tissue=fused.soft_tissue)

    def _estimates(self, seg, entries, samples):
        """The joint's estimates in the parent's frame: the one-sided closed form and, where the
        segment has a frame of its own, SCoRE; with the markers' range of motion (degrees, or
        None) and the reason nothing could be estimated (or None)."""
        P, joint = seg.parent, seg.joint
        candidates, reasons = [], []
        figure_hinge = joint is not None and len(joint.rotations) == 1
        sta2 = self._soft_tissue(P, entries)
        try:
            one_sided, motion = self._one_sided(samples, HINGE if figure_hinge else None, sta2)
            candidates.append(one_sided)
        except FitError as exc:
            one_sided, motion = None, None
            reasons.append(str(exc))
        if motion is not None and motion < tol.MIN_MOTION_DEGREES:
            return [], motion, sta2, f"not solved: the markers do not move about the joint ({motion:.1f} degrees)"
        if seg.index in self.independent:
            hinge = (one_sided is not None and one_sided.kind == HINGE) or figure_hinge
            try:
                candidates.append(self._score(seg, hinge, sta2))
            except FitError as exc:
                reasons.append(str(exc))
        if not candidates:
            return [], motion, sta2, f"not solved: {'; '.join(reasons)}"
        # the parent's frame hangs on its own joint centre: that centre's error moves this one
        candidates = [e if (chained := self._chained(P, e.center)) is None else
                      replace(e, covariance=estimates.in_plane(e, e.covariance + chained)) for e in candidates]
        return candidates, motion, sta2, None

    def _unsolved(self, seg, entries, name, parent, frames_used, reason):
        """An unsolved joint; a segment framed by its joint centre is left without a frame."""
        if len(entries) < 3:
            self.framed_by[seg.index] = entries
        return JointSolution.unsolved(name, seg.name, parent.name, reason, frames_used)

    def _parent_tracks(self, P, entries):
        """The child's fit samples in the parent's frame (:class:`_ParentTracks`): fitted in the
        parent's smoothed frame (:func:`core.maths.smoothing.smooth_frames`), its raw frame kept
        for what measures the samples' own jitter."""
        smoothed = self._smoothed.get(P)
        if smoothed is None:
            smoothed = self._smoothed[P] = [
                smooth_frames(f.origins[:, P], f.axes[:, P], f.measured[:, P],
                              round(tol.FRAME_SMOOTHING_SECONDS * cap.rate))
                for f, cap in zip(self.frames, self.captures)]
        tracks, raw, blocks, used = [], [], [], []
        for e in entries:
            pieces, unsmoothed, bl, count = [], [], [], []
            for c, (origins, axes) in enumerate(smoothed):
                q = np.einsum("fji,fj->fi", axes, e.fit[c] - origins)
                ok = np.isfinite(q).all(axis=1) & self.frames[c].measured[:, P]
                pieces.append(q[ok])
                unsmoothed.append(self.frames[c].to_local(P, e.fit[c])[ok])
                bl.append(self._block(c, np.flatnonzero(ok)))
                count.append(int(ok.sum()))
            tracks.append(np.concatenate(pieces))
            raw.append(np.concatenate(unsmoothed))
            blocks.append(np.concatenate(bl))
            used.append(count)
        frames_used = [int(max(u[c] for u in used)) for c in range(len(self.captures))]
        return _ParentTracks(tracks, raw, blocks, frames_used)

    def _soft_tissue(self, P, entries):
        """Mean square (m^2) of the slow soft-tissue motion of the joint's markers
        (:func:`core.maths.estimates.soft_tissue` over the parent's frame markers and the child's)."""
        return estimates.soft_tissue([[e.raw for e in group] for group in (self.framed_by.get(P, []), entries)],
                                     self._pairs)

    def _one_sided(self, samples, kind, sta2):
        return estimates.one_sided(samples.tracks, samples.blocks, sta2, self.sigma, self.refine, kind,
                                   raw=samples.raw, noise_pass=self._noise_pass())

    def _noise_pass(self):
        """The frame smoothing's share of white noise's variance, over the takes' frames."""
        passes = [noise_pass(round(tol.FRAME_SMOOTHING_SECONDS * cap.rate)) for cap in self.captures]
        return float(np.average(passes, weights=[max(cap.n_frames, 1) for cap in self.captures]))

    def _score(self, seg, hinge, sta2):
        P, S = seg.parent, seg.index
        both = np.concatenate([f.measured[:, P] & f.measured[:, S] for f in self.frames])
        cat = lambda arrays: np.where(both.reshape((-1,) + (1,) * (arrays[0].ndim - 1)),  # noqa: E731
                                      np.concatenate(arrays), np.nan)
        Rp = cat([f.axes[:, P] for f in self.frames])
        tp = cat([f.origins[:, P] for f in self.frames])
        Rc = cat([f.axes[:, S] for f in self.frames])
        tc = cat([f.origins[:, S] for f in self.frames])
        blocks = np.concatenate([self._block(c, np.arange(cap.n_frames)) for c, cap in enumerate(self.captures)])
        return estimates.symmetric(Rp, tp, Rc, tc, blocks, sta2, hinge)

    def _prior(self, seg, P, axis=None):
        """The joint's anatomical prior in the parent's frame (:func:`core.maths.priors.joint_prior`),
        or None.

        axis: (3,) the hinge axis in the parent's frame, where the data found one and it is
        trusted: a single anchor marker's offset is then taken along it."""
        return priors.joint_prior(self._context(seg, P, axis))

    def _context(self, seg, P, axis=None):
        """What the priors know of the joint of ``seg`` below segment P (a PriorContext)."""
        owner = {id(e): s for s, es in self.tracks.items() for e in es}
        frame_rest = {}
        for e in self.framed_by.get(P, []):
            r = self._rest_marker(self.figure.segments[owner.get(id(e), P)], e)
            if r is not None:
                frame_rest[e.label] = r
        origins, axes = self._pooled_frame(P)
        return priors.PriorContext(
            figure=self.figure, markerset=self.markerset, parameters=self.parameters, segment=seg,
            origins=origins, axes=axes, measured=np.concatenate([f.measured[:, P] for f in self.frames]),
            rest_axes=self.rest_axes[P], rest_origin=self.rest_origins[P],
            world={e.label: e.pooled() for es in self.tracks.values() for e in es},
            raw={label: e.pooled("raw") for label, e in self.named.items()},
            frame_rest=frame_rest, proximal=self.own_centre.get(P), axis=axis,
            soft_tissue=estimates.soft_tissue([[e.raw for e in self.framed_by.get(P, [])]], self._pairs))

    def _trusted_axis(self, seg, P, estimate):
        """The estimate's hinge axis (3,) for the anchor rule, where the figure's joint is a hinge
        and the measured axis lies within AXIS_TRUST_DEGREES of the figure's (pronation or a
        marker glued elsewhere can send a fitted axis anywhere); else None."""
        joint = seg.joint
        if estimate.kind != HINGE or joint is None or len(joint.rotations) != 1:
            return None
        return estimate.axis if anatomy.near_flexion_axis(estimate.axis, joint, self.rest_axes[P]) else None

    def _mechanical_axis(self, P, entries, center, axis):
        """The point of the hinge axis nearest the line from the parent's proximal joint (its
        frame origin) to the child's farthest marker."""
        origins, axes = self._pooled_frame(P)
        far = [v for v in (anatomy.in_frame(e.pooled("raw"), origins, axes) for e in entries)
               if np.isfinite(v).all()]
        if not far:
            return center
        b = max(far, key=lambda v: np.linalg.norm(v - center))
        a = np.zeros(3) if P in self.independent else self.own_centre.get(P, np.zeros(3))
        u = (b - a) / max(np.linalg.norm(b - a), 1e-12)
        w0 = center - a
        ab, ad, bd = axis @ u, axis @ w0, u @ w0
        denom = 1 - ab * ab
        if denom < 1e-9:
            return center
        t = (ab * bd - ad) / denom
        return center + t * axis

    def _fixed(self, seg, parent, name):
        """A joint without freedoms: the segment moves with its parent; its centre is the figure's,
        scaled to the subject (the centroid prior), with that rule's spread."""
        self._parent_frame(seg)
        found = priors.centroid(self._context(seg, seg.parent)) if seg.joint is not None else None
        if found is None:
            return JointSolution(name, seg.name, parent.name, FIXED, False, _NAN3.copy(), np.zeros(3), _NAN3.copy(),
                                 warnings=("fixed joint: the figure's rest frames are unknown",))
        return JointSolution(name, seg.name, parent.name, FIXED, True, found.point, np.zeros(3), _NAN3.copy(),
                             std_error=float(np.sqrt(np.trace(found.covariance))), covariance=found.covariance,
                             method="figure", data_share=0.0, prior_in_parent=found.point, prior_source=found.source,
                             prior_covariance=found.covariance)

    def _check_plausible(self, joints, takes):
        """Flag bones far from their figure length, left and right bones far apart (both, unless
        one is flagged already) and centres far outside their limb.

        takes: the joints' Takes (from ``_takes``); flagging changes no centre."""
        fig = self.figure
        index = {j.segment: k for k, j in enumerate(joints)}
        out, lengths = [], {}
        for k, j in enumerate(joints):
            if not j.solved or j.kind == FIXED:
                out.append(j)
                continue
            seg = fig.segment(j.segment)
            reasons = []
            parent = fig.segments[seg.parent]
            pk = index.get(parent.name)
            if pk is not None and joints[pk].solved and parent.joint is not None:
                length = np.linalg.norm(takes[0].centres[:, k] - takes[0].centres[:, pk], axis=1)
                length = length[np.isfinite(length)]
                figure_length = float(np.linalg.norm(seg.joint.center - parent.joint.center))
                if len(length) and figure_length > 0:
                    got = lengths[seg.index] = float(np.median(length))
                    if not tol.IMPLAUSIBLE_SHORT <= got / figure_length <= tol.IMPLAUSIBLE_LONG:
                        reasons.append(f"implausible: the bone from {parent.joint.name} is {got * 1000:.0f} mm, "
                                       f"the figure's {figure_length * 1000:.0f} mm")
            depth, figure_depth = self._depth(seg, takes[0].centres[:, k])
            if depth is not None and depth > tol.IMPLAUSIBLE_DEPTH + 2 * figure_depth:
                reasons.append(f"implausible: the centre is {depth * 1000:.0f} mm from its nearest marker "
                               f"(the figure's {figure_depth * 1000:.0f} mm)")
            out.append(replace(j, implausible=tuple(reasons), warnings=j.warnings + tuple(reasons)))
        for pair in symmetry.pairs(fig):
            if not all(s in lengths for s in pair):
                continue
            gap = abs(lengths[pair[0]] - lengths[pair[1]])
            if gap <= tol.IMPLAUSIBLE_LEFT_RIGHT or any(out[index[fig.segments[s].name]].implausible for s in pair):
                continue        # a bone flagged for its own length already says which side
            for s, other in (pair, pair[::-1]):
                k = index[fig.segments[s].name]
                why = (f"implausible: the bone from {fig.segments[fig.segments[s].parent].joint.name} is "
                       f"{gap * 1000:.0f} mm {'longer' if lengths[s] > lengths[other] else 'shorter'} than its "
                       "other side's")
                out[k] = replace(out[k], implausible=out[k].implausible + (why,), warnings=out[k].warnings + (why,))
        return out

    def _depth(self, seg, centre):
        """Median distance (m) from the centre to the nearest marker of the joint's two segments,
        and the figure's at rest; (None, None) without markers."""
        best, figure_best = None, np.inf
        for s in (seg, self.figure.segments[seg.parent]):
            for e in self.tracks[s.index]:
                d = np.linalg.norm(centre - e.raw[0], axis=1)
                d = d[np.isfinite(d)]
                if len(d):
                    best = min(best, float(np.median(d))) if best is not None else float(np.median(d))
                r = self._rest_marker(s, e)
                if r is not None:
                    figure_best = min(figure_best, float(np.linalg.norm(r - seg.joint.center)))
        if not np.isfinite(figure_best) and best is not None:
            # markers with no place on the figure (found from the motion) may sit anywhere along
            # either segment: half the longer bone
            fig = self.figure
            bones = [np.linalg.norm(fig.segments[s.children[0]].joint.center - s.joint.center)
                     for s in (seg, fig.segments[seg.parent]) if s.children]
            figure_best = float(max(bones, default=0.0)) / 2
        return best, (figure_best if np.isfinite(figure_best) else 0.0)

    def _reference_frame(self):
        ok = np.isfinite(self.frames[0].axes).all(axis=(2, 3)).sum(axis=1)
        return int(np.argmax(ok)) if len(ok) else 0


def _with_jitter(joints, takes):
    """The joints, each solved one's std_error the standard error of its world centre in any one
    frame: its place in the parent's frame (sqrt(trace(covariance))) and the parent frame's own
    noise at it, which moves the centre frame by frame (:func:`core.maths.frames.white_noise` of
    its world track over the takes)."""
    out = []
    for k, j in enumerate(joints):
        if not j.solved:
            out.append(j)
            continue
        noise = [white_noise(t.centres[:, k]) for t in takes]
        weights = [np.count_nonzero(np.isfinite(t.centres[:, k]).all(axis=1)) for t in takes]
        seen = [(v, w) for v, w in zip(noise, weights) if np.isfinite(v) and w]
        if not seen:
            out.append(j)
            continue
        jitter = float(np.average([v for v, _ in seen], weights=[w for _, w in seen]))
        out.append(replace(j, std_error=float(np.sqrt(j.std_error ** 2 + jitter))))
    return out


def _subject_parameters(captures):
    """The takes' parameters with one PROCESSING group: each subject measurement from the first
    take that has it (a static trial pooled with a walk lends its knee and ankle widths)."""
    processing = {}
    for cap in captures:
        for key, value in (cap.parameters or {}).get("PROCESSING", {}).items():
            processing.setdefault(key, value)
    return {**(captures[0].parameters or {}), "PROCESSING": processing}


def solve(captures, figure, markerset=None, correlation=None, *, frames=None, sigma=None,
          refine="auto", min_samples=30, stable=True, progress=None, fusion="fused", segments="auto"):
    """Solve every joint of ``figure`` from one or more captures of one actor.

    Parameters
    ----------
    captures : Capture or list of Capture
        Takes of one actor; their samples pool (positions (F, M, 3) metres, NaN in gaps).
    figure : core.formats.atm.Figure
    markerset : core.formats.markerset.MarkerSet or None
        None: the bundled set that names most of the first take's labels (:func:`core.
        markerset.detect`), or the segments the motion finds (``segments``). Model outputs stored
        as points are never used as markers.
    correlation : core.formats.correlation.Correlation or None
        Overrides the label matching entirely.
    frames : (start, stop) or None
        Python slice of frame indices applied to each take.
    sigma : float or None
        Marker noise (m); estimated from the residuals when None.
    fusion : {'fused', 'data', 'prior'}
        'fused': the data merged with the anatomical priors; 'data': the data alone (a hinge
        centre on its mechanical axis); 'prior': each joint's prior alone where it has one (for
        the truth benchmark's columns).
    segments : {'auto', 'labels', 'motion'}
        Without ``markerset`` or ``correlation``: 'labels' a bundled set's labels only; 'motion'
        the segments, their tree and their place in the figure found from the motion
        (:mod:`core.maths.discovery`); 'auto' the labels where a bundled set names at least
        LABELLED_SHARE of the markers and its skeleton is plausible, else the motion (a warning
        says why), and a refusal where neither gives a plausible skeleton or the motion's layout
        has low confidence.

    Returns
    -------
    Solution
        Joints that cannot be solved carry ``solved=False`` and a warning saying why.

    Raises
    ------
    CoreError
        No capture; a marker set naming a segment the figure lacks; ``markerset.NoMarkerSet``
        when no bundled set names the labels and the motion finds no person (the message lists
        them and how to map them); ``discovery.NoPerson`` ('motion'); :class:`Implausible`
        ('auto': neither the labels nor the motion give a plausible skeleton); :class:`Uncertain`
        ('auto': the motion's layout has low confidence).
    """
    if not isinstance(captures, (list, tuple)):
        captures = [captures]
    if not captures:
        raise CoreError("no capture given")
    if markerset is None and correlation is not None:
        raise CoreError("a correlation needs the marker set it names")
    args = (captures, figure, markerset, correlation, frames, sigma, refine, min_samples, stable, progress, fusion)
    solution = _Solver(*args, segments).solve()
    if segments != "auto" or markerset is not None:
        return solution
    bad = _implausible(solution)
    if solution.found is not None and not bad:
        _check_certain(solution)
    if not bad:
        return solution
    if solution.found is not None:
        raise Implausible(f"the segments found from the motion give an implausible skeleton ({bad}); "
                          f"{solution.matched}. Map the labels in a correlation file (python -m core correlate "
                          "CAPTURE.c3d --auto -o corr.txt writes what was found, to edit), or see the flagged "
                          "result with --segments motion")
    why = f"marker set {solution.markerset!r} gives an implausible skeleton ({bad})"
    (progress or (lambda message: None))(f"{why}; finding the segments from the motion")
    try:
        motion = _Solver(*args, "motion").solve()
    except CoreError as exc:
        raise Implausible(f"{why}, and the motion gives none: {exc}") from None
    worse = _implausible(motion)
    if worse:
        raise Implausible(f"{why}, and so does the motion ({worse})")
    _check_certain(motion)
    return replace(motion, warnings=(f"{why}: the segments were found from the motion",) + motion.warnings)


class Implausible(CoreError):
    """Neither the labels nor the motion give a plausible skeleton."""


class Uncertain(CoreError):
    """The segments found from the motion are laid on the figure with low confidence."""


def _check_certain(solution):
    """Refuse a layout the motion found with low confidence (another scores almost as well, or most
    of its clusters lie far from their place in the figure's standing pose)."""
    from .mapping import mostly_misplaced

    found = solution.found
    if found["confidence"] == "low":
        why = (f"{found['misplaced']} of {found['judged']} segments between two joints lie far from their place "
               "in the figure's standing pose; " if mostly_misplaced(found["misplaced"], found["judged"]) else "")
        if found["unlaid"]:
            why += f"it leaves out a cluster of {found['unlaid']} markers, more than any it lays; "
        raise Uncertain(f"the segments found from the motion are uncertain (confidence low: {why}the next layout "
                        f"scores {found['margin']:.2f} worse; sides from {found['sides']}); {solution.matched}. "
                        "Map the labels in a correlation file (python -m core correlate CAPTURE.c3d --auto -o corr.txt "
                        "writes what was found, to edit), or see the result with --segments motion")


def _implausible(solution):
    """The implausible joints' reasons in one line, or ''."""
    return "; ".join(f"{j.name}: {', '.join(j.implausible)}" for j in solution.joints if j.implausible)
