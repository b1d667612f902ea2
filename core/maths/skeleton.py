"""The hierarchy: segment frames from markers, each joint's rotation point in its parent's frame,
pre-order from the root, takes of one actor pooled (docs/METHOD.md, sections 7 and 10-14).

Per joint the solver measures two estimates where it can and keeps the better-determined one:
the one-sided closed form (the child's markers in the parent's frame, GDK/UGDK with multiple
radii, hinges in-plane) and the symmetric SCoRE/SARA solution when the child has a frame of its
own (three or more markers). Each estimate's covariance is the larger of its Cramer-Rao and
leave-one-block-out jackknife covariances; it is merged with an anatomical prior
(:mod:`core.maths.anatomy`) so that directions the motion does not determine follow anatomy.

Frames: origin (3,) and axes A (3, 3) whose columns are the frame's unit axes in world
coordinates; world -> local is ``A.T @ (p - o)``.
"""

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .. import tolerances as tol
from ..errors import CoreError, FitError
from ..formats import correlation as corrmod
from ..formats import markerset as msmod
from ..model.solution import BALL, FIXED, HINGE, UNSOLVED, JointSolution, Solution, Take
from . import anatomy
from . import fit as fitmod
from . import score as scoremod
from .frames import best_triple, cluster_frames, fill_gaps, frame_axes, rigid_fill, rigidity_residual

__all__ = ["BALL", "FIXED", "HINGE", "UNSOLVED", "JointSolution", "Solution", "Take", "frame_axes", "solve"]

_NAN3 = np.full(3, np.nan)
FUSIONS = ("fused", "data", "prior")


@dataclass(eq=False)
class Track:
    """One marker of a segment across the takes.

    Attributes
    ----------
    label : str
    rest : (3,) ndarray or None
        Offset from the segment's joint centre at rest, metres.
    raw : list of (F, 3) ndarray
        As measured, per take.
    filled : list of (F, 3) ndarray
        Short gaps bridged (for frames only).
    fit : list of (F, 3) ndarray
        The samples the joint fits use.
    """

    label: str
    rest: object
    raw: list
    filled: list = None
    fit: list = None


@dataclass(frozen=True, eq=False)
class _Estimate:
    center: np.ndarray
    covariance: np.ndarray
    kind: str
    axis: np.ndarray
    rms: float
    n: int
    method: str
    radii: tuple = ()
    warnings: tuple = ()


def _stable(track, group):
    """(F,) usable samples of a marker: valid, away from gap edges, rigid with its segment mates.

    group: (F, K, 3) the segment's other markers (may be empty)."""
    valid = np.isfinite(track).all(axis=1)
    edge = valid.copy()
    for shift in range(1, tol.GAP_EDGE_FRAMES + 1):
        edge[shift:] &= valid[:-shift]
        edge[:-shift] &= valid[shift:]
    ok = edge
    for k in range(group.shape[1]):
        d = np.linalg.norm(track - group[:, k], axis=1)
        fin = np.isfinite(d)
        if fin.sum() < 10:
            continue
        med = np.median(d[fin])
        mad = np.median(np.abs(d[fin] - med))
        bad = fin & (np.abs(d - med) > max(tol.SWAP_DISTANCE, tol.SWAP_MADS * mad))
        ok &= ~bad
    return ok


def _rigid_frames(entries, c):
    """(F,) bool: frames of take ``c`` whose rigidity residual is not an outlier."""
    res = rigidity_residual(np.stack([e.raw[c] for e in entries]))
    fin = np.isfinite(res)
    if fin.sum() < 10:
        return np.ones(len(res), bool)
    med = np.median(res[fin])
    mad = np.median(np.abs(res[fin] - med))
    return ~(fin & (res > tol.RIGIDITY_MIN + med + tol.RIGIDITY_MADS * mad))


class _Solver:
    def __init__(self, captures, figure, markerset, correlation, frames, sigma, refine,
                 min_samples, stable, progress, fusion="fused"):
        if fusion not in FUSIONS:
            raise CoreError(f"fusion must be one of {', '.join(FUSIONS)}, not {fusion!r}")
        self.fusion = fusion
        self.figure = figure
        self.sigma, self.refine, self.min_samples, self.stable = sigma, refine, min_samples, stable
        self.progress = progress or (lambda message: None)
        self.warnings = []
        self.captures = [self._window(c, frames) for c in captures]
        self.parameters = _subject_parameters(self.captures)
        self.markerset, self.ignored, self.matched = self._choose_markerset(markerset, correlation)
        self.offsets = np.cumsum([0] + [c.n_frames for c in self.captures])
        self.tracks = self._tracks(correlation)
        S = len(figure.segments)
        self.origins = [np.full((c.n_frames, S, 3), np.nan) for c in self.captures]
        self.axes = [np.full((c.n_frames, S, 3, 3), np.nan) for c in self.captures]
        # frames built from measured samples only (no bridged gaps): the only ones fits use
        self.measured = [np.zeros((c.n_frames, S), bool) for c in self.captures]
        self.rest_axes = np.full((S, 3, 3), np.nan)
        self.rest_origins = np.full((S, 3), np.nan)
        self.framed_by = {}          # segment index -> the tracks its frame is built from
        self.own_centre = {}         # segment index -> its joint centre (3,) in its own frame
        self.origin_cov = {}         # segment index -> (3, 3) m^2 of its frame origin, in its frame
        self.independent = set()     # segments whose frame does not depend on their joint

    @staticmethod
    def _window(capture, frames):
        if frames is None:
            return capture
        a, b = frames
        sl = slice(a, b)
        analog = capture.analog
        return replace(capture, positions=capture.positions[sl], residuals=capture.residuals[sl],
                       camera_masks=capture.camera_masks[sl], first_frame=capture.first_frame + (a or 0),
                       analog=np.zeros((0, 0)) if analog.size else analog)

    def _choose_markerset(self, markerset, correlation):
        """The marker set (given, or detected from the first take's labels), the labels it leaves
        out and a one-line summary."""
        first = self.captures[0]
        if correlation is not None:
            return markerset, (), f"correlation {correlation.path or '(given)'}"
        if markerset is None:
            m = msmod.detect(first.labels, first.point_kinds, source=Path(first.source).name or "take 1",
                             descriptions=first.point_descriptions)
        else:
            m = msmod.match(first.labels, markerset, first.point_kinds, first.point_descriptions)
        return m.markerset, m.ignored, m.summary()

    def _block(self, c, frames):
        """Jackknife block (int array) of frame indices ``frames`` of take ``c``."""
        K = tol.JACKKNIFE_BLOCKS
        return ((self.offsets[c] + np.asarray(frames)) * K) // max(int(self.offsets[-1]), 1)

    def _tracks(self, correlation):
        """{segment index: [Track]} from the marker set, plus unnamed markers that move rigidly
        with a segment."""
        out = {s.index: [] for s in self.figure.segments}
        by_label = {}
        for c, cap in enumerate(self.captures):
            if correlation is not None:
                mapping, notes = corrmod.resolve(correlation, cap.labels, self.markerset)
            else:
                mapping = msmod.match(cap.labels, self.markerset, cap.point_kinds, cap.point_descriptions).mapping
                notes = []
            self.warnings += [f"take {c + 1}: {n}" for n in notes]
            for col, marker in mapping.items():
                by_label.setdefault(marker.label, {})[c] = col
        for marker in self.markerset.markers:
            if marker.label not in by_label:
                continue
            try:
                seg = self.figure.segment(marker.segment)
            except CoreError:
                raise CoreError(f"marker set {self.markerset.name!r}: marker {marker.label!r} is on "
                                f"segment {marker.segment!r}, which figure {self.figure.name!r} lacks") from None
            out[seg.index].append(Track(marker.label, marker.position, self._columns(by_label[marker.label])))
        if correlation is None:
            self._join_rigid(out)
        self.named = {e.label: e for entries in out.values() for e in entries}
        for s, entries in out.items():
            keep = [e for e in entries if all(np.isfinite(r).all(axis=1).mean() >= tol.TRACK_MIN_SHARE
                                              for r in e.raw)]
            for e in entries:
                if e not in keep:
                    self.warnings.append(f"marker {e.label!r} is seen in under {tol.TRACK_MIN_SHARE:.0%} of "
                                         "the frames of a take; left out of the solve")
            out[s] = keep
        for entries in out.values():
            for e in entries:
                e.filled = [fill_gaps(r, cap.rate) for r, cap in zip(e.raw, self.captures)]
            for c in range(len(self.captures)):
                rigid = _rigid_frames(entries, c) if len(entries) >= 2 and self.stable else None
                for e in entries:
                    if not self.stable:
                        ok = np.isfinite(e.raw[c]).all(axis=1)
                    else:
                        others = [o.raw[c] for o in entries if o is not e]
                        group = np.stack(others, axis=1) if others else np.zeros((len(e.raw[c]), 0, 3))
                        ok = _stable(e.raw[c], group) & (rigid if rigid is not None else True)
                    e.fit = (e.fit or []) + [np.where(ok[:, None], e.raw[c], np.nan)]
        return out

    def _columns(self, cols):
        return [cap.positions[:, cols[c]] if c in cols else np.full((cap.n_frames, 3), np.nan)
                for c, cap in enumerate(self.captures)]

    def _join_rigid(self, out):
        """Markers the set does not name join the segment they keep their distances to."""
        joined = []
        for label in self.ignored:
            cols = {c: cap.labels.index(label) for c, cap in enumerate(self.captures) if label in cap.labels}
            raw = self._columns(cols)
            track = np.concatenate(raw)
            if np.isfinite(track).all(axis=1).sum() < tol.MIN_JOINT_FRAMES:
                continue
            scores = {}
            for s, entries in out.items():
                if len(entries) < 2:
                    continue
                spread = []
                for e in entries:
                    d = np.linalg.norm(track - np.concatenate(e.raw), axis=1)
                    d = d[np.isfinite(d)]
                    spread.append(np.std(d) if len(d) >= tol.MIN_JOINT_FRAMES else np.inf)
                scores[s] = max(spread)
            if not scores:
                continue
            ranked = sorted(scores.items(), key=lambda kv: kv[1])
            best, value = ranked[0]
            runner = ranked[1][1] if len(ranked) > 1 else np.inf
            if value < tol.JOIN_STD and runner > tol.JOIN_CONTRAST * value:
                joined.append((best, Track(label, None, raw)))
        for s, track in joined:
            out[s].append(track)
            self.warnings.append(f"marker {track.label!r} moves rigidly with {self.figure.segments[s].name!r}; "
                                 "it joins that segment")
        self.ignored = tuple(lbl for lbl in self.ignored if lbl not in {t.label for _, t in joined})

    # ------------------------------------------------------------------------------- frames

    def _rest_marker(self, seg, entry):
        if entry.rest is None or seg.joint is None:
            return None
        return seg.joint.center + entry.rest

    def _frame_from_markers(self, seg, entries):
        """A segment's own frame from three or more markers (rigid least squares, gaps bridged)."""
        raw = np.stack([np.concatenate(e.raw) for e in entries])
        stacked = np.stack([np.concatenate(e.filled) for e in entries])
        triple = best_triple(raw, prefer=[self._rest_marker(seg, e) is not None for e in entries])
        origins, axes, shape = cluster_frames(raw, triple)
        measured = np.isfinite(axes).all(axis=(1, 2))
        if not measured.all():
            rows = np.flatnonzero(~measured)
            origins[rows], axes[rows], _ = cluster_frames(stacked[:, rows], triple, shape)
        filled = rigid_fill(stacked, origins, axes, shape)
        for c in range(len(self.captures)):
            sl = slice(self.offsets[c], self.offsets[c + 1])
            self.origins[c][:, seg.index] = origins[sl]
            self.axes[c][:, seg.index] = axes[sl]
            self.measured[c][:, seg.index] = measured[sl]
            for e, f in zip(entries, filled):
                e.filled[c] = f[sl]
        rest = [self._rest_marker(seg, entries[x]) for x in triple]
        if all(r is not None for r in rest):
            self.rest_origins[seg.index] = rest[0]
            self.rest_axes[seg.index] = frame_axes(*(r[None] for r in rest))[0]
        self.framed_by[seg.index] = entries
        self.independent.add(seg.index)

    def _parent_frame(self, seg):
        """A segment without markers of its own moves in its parent's frame."""
        P = seg.parent
        for c in range(len(self.captures)):
            self.origins[c][:, seg.index] = self.origins[c][:, P]
            self.axes[c][:, seg.index] = self.axes[c][:, P]
            self.measured[c][:, seg.index] = self.measured[c][:, P]
        self.rest_axes[seg.index] = self.rest_axes[P]
        self.rest_origins[seg.index] = self.rest_origins[P]
        self.framed_by[seg.index] = self.framed_by.get(P, [])

    def _child_frame(self, seg, entries, center, axis):
        """The frame of a segment with fewer than 3 markers, from its joint centre (in the
        parent's frame) and its markers; returns the centre in that frame."""
        P = seg.parent
        n = len(entries)
        for c in range(len(self.captures)):
            o = self.origins[c][:, P] + np.einsum("fij,j->fi", self.axes[c][:, P], center)
            self.origins[c][:, seg.index] = o
            if n == 2:
                self.axes[c][:, seg.index] = frame_axes(o, entries[0].filled[c], entries[1].filled[c])
                seen = np.isfinite(entries[0].raw[c]).all(axis=1) & np.isfinite(entries[1].raw[c]).all(axis=1)
            else:
                v = np.einsum("fij,j->fi", self.axes[c][:, P], axis)
                self.axes[c][:, seg.index] = frame_axes(o, o + v, entries[0].filled[c])
                seen = np.isfinite(entries[0].raw[c]).all(axis=1)
            self.measured[c][:, seg.index] = (seen & self.measured[c][:, P]
                                              & np.isfinite(self.axes[c][:, seg.index]).all(axis=(1, 2)))
        rest = [self._rest_marker(seg, e) for e in entries]
        B = self.rest_axes[P]
        if seg.joint is not None and all(r is not None for r in rest) and np.isfinite(B).all():
            o = seg.joint.center
            self.rest_origins[seg.index] = o
            if n == 2:
                self.rest_axes[seg.index] = frame_axes(o[None], rest[0][None], rest[1][None])[0]
            else:
                self.rest_axes[seg.index] = frame_axes(o[None], (o + B @ axis)[None], rest[0][None])[0]
        self.framed_by[seg.index] = entries
        return np.zeros(3)

    def _pooled_frame(self, P):
        """Segment P's frame over all captures: origins (F, 3) m and axes (F, 3, 3), F the
        captures' frames end to end."""
        return np.concatenate([o[:, P] for o in self.origins]), np.concatenate([a[:, P] for a in self.axes])

    def _to_own_frame(self, seg, cov):
        """(3, 3) covariance in the parent's frame re-expressed in the segment's own frame."""
        P = seg.parent
        R = np.concatenate([np.einsum("fji,fjk->fik", self.axes[c][:, seg.index], self.axes[c][:, P])
                            for c in range(len(self.captures))])
        R = R[np.isfinite(R).all(axis=(1, 2))]
        if not len(R):
            return cov
        U, _, Vt = np.linalg.svd(R.mean(axis=0))
        M = U @ Vt                                  # the mean rotation, parent -> own
        return M @ cov @ M.T

    def _centre_in_child(self, seg, center):
        """Mean position of the parent-frame ``center`` in the segment's own (marker) frame."""
        P = seg.parent
        acc = []
        for c in range(len(self.captures)):
            world = self.origins[c][:, P] + np.einsum("fij,j->fi", self.axes[c][:, P], center)
            local = np.einsum("fji,fj->fi", self.axes[c][:, seg.index], world - self.origins[c][:, seg.index])
            acc.append(local[np.isfinite(local).all(axis=1)])
        acc = np.concatenate(acc)
        return acc.mean(axis=0) if len(acc) else _NAN3.copy()

    # ------------------------------------------------------------------------------- solve

    def solve(self):
        joints = []
        fig = self.figure
        for seg in fig.preorder():
            self.progress(f"segment {seg.name}")
            entries = self.tracks[seg.index]
            if seg.parent is None:
                if len(entries) < 3:
                    self.warnings.append(f"the root segment {seg.name!r} has {len(entries)} of the 3 markers "
                                         "its frame needs; only joints below segments with 3 markers solve")
                else:
                    self._frame_from_markers(seg, entries)
                continue
            joints.append(self._joint(seg, entries))
        takes = self._takes(joints)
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
                        markerset=self.markerset.name, ignored_labels=tuple(self.ignored), matched=self.matched)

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
                o, A = self.origins[c][:, seg.parent], self.axes[c][:, seg.parent]
                world = o + np.einsum("fij,j->fi", A, j.center_in_parent)
                if seg.index in self.independent and np.isfinite(j.center_in_child).all():
                    # the centre is fixed in both segments: average the two estimates, or take
                    # the one that exists
                    oc, Ac = self.origins[c][:, seg.index], self.axes[c][:, seg.index]
                    other = oc + np.einsum("fij,j->fi", Ac, j.center_in_child)
                    both = np.isfinite(other).all(axis=1) & np.isfinite(world).all(axis=1)
                    world = np.where(both[:, None], (world + other) / 2,
                                     np.where(np.isfinite(world), world, other))
                centres[:, index[seg.name]] = world
            takes.append(Take(self.origins[c], self.axes[c], centres, cap.rate, cap.first_frame))
        return takes

    def _joint(self, seg, entries):
        fig = self.figure
        parent = fig.segments[seg.parent]
        joint = seg.joint
        name = joint.name if joint is not None else seg.name
        P = seg.parent
        if joint is not None and not joint.dofs:
            return self._fixed(seg, parent, name)
        if not any(np.isfinite(self.axes[c][:, P]).any() for c in range(len(self.captures))):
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
        tracks, blocks, frames_used = self._parent_tracks(P, entries)
        if sum(frames_used) < tol.MIN_JOINT_FRAMES:
            return self._unsolved(seg, entries, name, parent, frames_used,
                                  f"not solved: {sum(frames_used)} frames see the joint's markers "
                                  f"and its parent's frame; at least {tol.MIN_JOINT_FRAMES} needed")
        moving = max(_motion_over_jitter(t) for t in tracks)
        if moving < tol.MOTION_OVER_JITTER:
            return self._unsolved(seg, entries, name, parent, frames_used,
                                  f"not solved: the markers do not move about the joint (their spread is "
                                  f"{moving:.1f} times their frame-to-frame jitter)")
        candidates, motion, reason = self._estimates(seg, entries, tracks, blocks)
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
        prior = found.point if found is not None else None
        if self.fusion == "data":
            prior = None
        if self.fusion == "prior" and prior is not None:
            center, cov, share = prior, np.eye(3) * found.sd ** 2, 0.0
        else:
            center, cov, share = anatomy.combine(best.center, best.covariance, prior,
                                                 found.sd if found is not None else None)
        if best.kind == HINGE and prior is None:
            center = self._mechanical_axis(P, entries, center, best.axis)
            warnings.append("hinge centre placed on the mechanical axis (no anatomical prior)")
        if len(entries) >= 3:
            center_child = self._centre_in_child(seg, center)
        else:
            center_child = self._child_frame(seg, entries, center, best.axis)
        self.own_centre[seg.index] = center_child
        if len(entries) < 3:
            self.origin_cov[seg.index] = self._to_own_frame(seg, cov)
        return JointSolution(name, seg.name, parent.name, kind, True, center, center_child, best.axis,
                             best.rms, float(np.sqrt(max(np.trace(cov), 0.0))), best.n, tuple(frames_used),
                             best.radii, tuple(warnings), covariance=cov, method=best.method,
                             data_share=share, prior_in_parent=found.point if found is not None else _NAN3.copy(),
                             prior_source=found.source if found is not None else "",
                             data_in_parent=best.center, data_covariance=best.covariance,
                             motion_degrees=float(motion) if motion is not None else float("nan"),
                             soft_tissue=self._last_sta)

    def _estimates(self, seg, entries, tracks, blocks):
        """The joint's estimates in the parent's frame: the one-sided closed form and, where the
        segment has a frame of its own, SCoRE; with the markers' range of motion (degrees, or
        None) and the reason nothing could be estimated (or None)."""
        P, joint = seg.parent, seg.joint
        candidates, reasons = [], []
        figure_hinge = joint is not None and len(joint.rotations) == 1
        sta2 = self._soft_tissue(P, entries)
        try:
            one_sided, motion = self._one_sided(tracks, blocks, HINGE if figure_hinge else None, sta2)
            candidates.append(one_sided)
        except FitError as exc:
            one_sided, motion = None, None
            reasons.append(str(exc))
        if motion is not None and motion < tol.MIN_MOTION_DEGREES:
            return [], motion, f"not solved: the markers do not move about the joint ({motion:.1f} degrees)"
        if seg.index in self.independent:
            hinge = (one_sided is not None and one_sided.kind == HINGE) or figure_hinge
            try:
                candidates.append(self._score(seg, hinge, sta2))
            except FitError as exc:
                reasons.append(str(exc))
        if not candidates:
            return [], motion, f"not solved: {'; '.join(reasons)}"
        chained = self.origin_cov.get(P)
        if chained is not None:
            # the parent's frame hangs on its own joint centre: that centre's error moves this one
            candidates = [replace(e, covariance=_in_plane(e, e.covariance + chained)) for e in candidates]
        self._last_sta = float(np.sqrt(sta2))
        return candidates, motion, None

    def _unsolved(self, seg, entries, name, parent, frames_used, reason):
        """An unsolved joint; a segment framed by its joint centre is left without a frame."""
        if len(entries) < 3:
            self.framed_by[seg.index] = entries
        return JointSolution.unsolved(name, seg.name, parent.name, reason, frames_used)

    def _parent_tracks(self, P, entries):
        """The child's fit samples in the parent's frame: list of (N_k, 3) per marker, their
        jackknife blocks, and the frames used per take."""
        tracks, blocks, used = [], [], []
        for e in entries:
            pieces, bl, count = [], [], []
            for c in range(len(self.captures)):
                o, A = self.origins[c][:, P], self.axes[c][:, P]
                q = np.einsum("fji,fj->fi", A, e.fit[c] - o)
                ok = np.isfinite(q).all(axis=1) & self.measured[c][:, P]
                pieces.append(q[ok])
                bl.append(self._block(c, np.flatnonzero(ok)))
                count.append(int(ok.sum()))
            tracks.append(np.concatenate(pieces))
            blocks.append(np.concatenate(bl))
            used.append(count)
        frames_used = [int(max(u[c] for u in used)) for c in range(len(self.captures))]
        return tracks, blocks, frames_used

    def _soft_tissue(self, P, entries):
        """Mean square (m^2) of the slow soft-tissue motion of the joint's markers: over the
        parent's and the segment's marker pairs, the variance of their distance less its
        frame-to-frame part (white noise adds var(diff) / 2, soft tissue moves slowly)."""
        total = 0.0
        for group in (self.framed_by.get(P, []), entries):
            slow = []
            for a in range(len(group)):
                for b in range(a + 1, len(group)):
                    for c in range(len(self.captures)):
                        d = np.linalg.norm(group[a].raw[c] - group[b].raw[c], axis=1)
                        step = np.diff(d)
                        d, step = d[np.isfinite(d)], step[np.isfinite(step)]
                        if len(d) >= tol.MIN_JOINT_FRAMES and len(step):
                            slow.append(max(float(np.var(d) - np.var(step) / 2), 0.0))
            if slow:
                total += float(np.mean(slow))
        return total

    @staticmethod
    def _data_covariance(cr, jk, per_sample, sta2):
        """The larger of the Cramer-Rao and jackknife covariances, plus the soft-tissue artefact
        that moves with the joint and so shifts the centre systematically (sta2 times the
        covariance of a single sample), plus the floor of functional methods on skin markers
        (MODEL_SD, in proportion to the soft tissue the capture shows, up to STA_FULL)."""
        base = (jk if np.trace(jk) > np.trace(cr) else cr) + sta2 * per_sample
        floor = tol.MODEL_SD ** 2 * min(1.0, sta2 / tol.STA_FULL ** 2)
        return base + floor * anatomy.support(base)

    def _one_sided(self, tracks, blocks, kind, sta2):
        result = fitmod.fit_joint(tracks, self.sigma, refine=self.refine, kind=kind)
        motion = _range_of_motion(tracks, result)
        jk = fitmod.jackknife(tracks, blocks, result, tol.JACKKNIFE_BLOCKS)
        per_sample = result.covariance * result.n / max(result.sigma ** 2, 1e-300)
        cov = self._data_covariance(result.covariance, jk, per_sample, sta2)
        return _Estimate(result.center, cov, result.kind, result.axis, result.rms, result.n, "sphere",
                         tuple(float(r) for r in result.radii), result.warnings), motion

    def _score(self, seg, hinge, sta2):
        P, S = seg.parent, seg.index
        both = np.concatenate([m[:, P] & m[:, S] for m in self.measured])
        cat = lambda arrays: np.where(both.reshape((-1,) + (1,) * (arrays[0].ndim - 1)),  # noqa: E731
                                      np.concatenate(arrays), np.nan)
        Rp = cat([a[:, P] for a in self.axes])
        tp = cat([o[:, P] for o in self.origins])
        Rc = cat([a[:, S] for a in self.axes])
        tc = cat([o[:, S] for o in self.origins])
        blocks = np.concatenate([self._block(c, np.arange(cap.n_frames)) for c, cap in enumerate(self.captures)])
        sf = scoremod.fit(Rp, tp, Rc, tc, blocks, tol.JACKKNIFE_BLOCKS, hinge=hinge)
        # the two images of the centre differ by soft tissue and by motion the joint model
        # lacks (forearm pronation, the two axes of an ankle), correlated over time: taken as
        # fully systematic, besides the markers' own soft-tissue motion
        cov = self._data_covariance(sf.cramer_rao, sf.jackknife, sf.per_frame, sta2 + 3 * sf.sigma ** 2)
        return _Estimate(sf.center_parent, cov, sf.kind, sf.axis_parent, sf.rms, sf.n, "score")

    def _prior(self, seg, P, axis=None):
        """The joint's anatomical prior in the parent's frame, or None: the marker set's rule, else
        straddling landmarks, else an anchor marker, else the parent's markers' centroid (each
        with the spread :data:`core.tolerances.PRIOR_SD` measured for it).

        axis: (3,) the hinge axis in the parent's frame, where the data found one: a single
        anchor marker's offset is then taken along it (the lateral knee marker sits on the
        flexion axis)."""
        joint = seg.joint
        frame_tracks = self.framed_by.get(P, [])
        owner = {id(e): s for s, es in self.tracks.items() for e in es}
        world = {e.label: np.concatenate(e.filled) for es in self.tracks.values() for e in es}
        origins, axes = self._pooled_frame(P)
        rule = self.markerset.prior(joint.name) if self.markerset is not None else None
        if rule is not None:
            point, source = self._rule_point(rule, seg, P, world, origins, axes)
            c0 = anatomy.in_frame(point, origins, axes) if point is not None else _NAN3
            if np.isfinite(c0).all():
                return anatomy.JointPrior(c0, tol.PRIOR_SD[source], source)
        landmarks = self._landmark_midpoint(seg, P)
        if landmarks is not None:
            return anatomy.JointPrior(landmarks, tol.PRIOR_SD["landmarks"], "landmarks")
        B = self.rest_axes[P]
        o_rest = self.rest_origins[P]
        if not (np.isfinite(B).all() and np.isfinite(o_rest).all()):
            return None
        rest = {}
        for e in frame_tracks:
            s = self.figure.segments[owner.get(id(e), P)]
            r = self._rest_marker(s, e)
            if r is not None:
                rest[e.label] = r
        if not rest:
            return None
        labels = list(rest)
        data = np.array([anatomy.in_frame(world[lbl], origins, axes) for lbl in labels])
        ok = np.isfinite(data).all(axis=1)
        if not ok.any():
            return None
        labels = [lbl for lbl, k in zip(labels, ok) if k]
        data = data[ok]
        ref = np.array([B.T @ (rest[lbl] - o_rest) for lbl in labels])
        scale = self._subject_scale(P, data, ref)
        found = anatomy.anchor_offset(joint.center, rest, B, self.parameters, joint.name, axis, scale)
        if found is not None:
            anchors, offset = found
            point = np.mean([world[lbl] for lbl in anchors], axis=0)
            anchor = anatomy.in_frame(point, origins, axes)
            source = "anchor pair" if len(anchors) == 2 else "anchor"
            return anatomy.JointPrior(anchor + offset, tol.PRIOR_SD[source], source) \
                if np.isfinite(anchor).all() else None
        point = data.mean(axis=0) + scale * (B.T @ (joint.center - o_rest) - ref.mean(axis=0))
        return anatomy.JointPrior(point, tol.PRIOR_SD["centroid"], "centroid")

    def _subject_scale(self, P, data, ref):
        """The subject's size against the figure's on segment P: the median ratio of the distances
        between its frame markers and its proximal joint centre, measured (``data`` (K, 3) in P's
        frame) over the figure's at rest (``ref`` (K, 3) in P's rest frame); 1 when nothing
        measures it."""
        points, rest = list(data), list(ref)
        parent = self.figure.segments[P]
        if P in self.own_centre and parent.joint is not None and np.isfinite(self.own_centre[P]).all():
            points.append(self.own_centre[P])
            rest.append(self.rest_axes[P].T @ (parent.joint.center - self.rest_origins[P]))
        ratios = [np.linalg.norm(points[a] - points[b]) / np.linalg.norm(rest[a] - rest[b])
                  for a in range(len(points)) for b in range(a + 1, len(points))
                  if np.linalg.norm(rest[a] - rest[b]) > tol.MIN_FRAME_EDGE]
        return float(np.median(ratios)) if ratios else 1.0

    def _landmark_midpoint(self, seg, P):
        """The middle of two palpated landmarks of the marker set that straddle the joint (its
        midpoint within ANCHOR_PAIR of the joint at rest: lateral and medial femoral condyles or
        malleoli) in the parent's frame, plus the figure's offset from it: the median over every
        frame of any take where both were seen with the parent framed. A static trial's medial
        markers, too sparse to frame anything, calibrate the walk's joints this way. (3,) or None."""
        joint = seg.joint
        B = self.rest_axes[P]
        parent = self.figure.segments[P]
        if self.markerset is None or parent.joint is None or not np.isfinite(B).all():
            return None
        placed = {m.label: parent.joint.center + m.position for m in self.markerset.markers
                  if m.position is not None and m.label in self.named and self.figure.segment(m.segment).index == P}
        found = anatomy.straddling_pair(joint.center, placed)
        if found is None:
            return None
        (la, lb), mid = found
        points = np.concatenate([np.where(self.measured[c][:, P, None],
                                          (self.named[la].raw[c] + self.named[lb].raw[c]) / 2, np.nan)
                                 for c in range(len(self.captures))])
        origins, axes = self._pooled_frame(P)
        if (np.isfinite(points).all(axis=1) & np.isfinite(origins).all(axis=1)).sum() < tol.MIN_JOINT_FRAMES:
            return None
        return anatomy.in_frame(points, origins, axes) + B.T @ (joint.center - mid)

    def _trusted_axis(self, seg, P, estimate):
        """The estimate's hinge axis (3,) for the anchor rule, where the figure's joint is a hinge
        and the measured axis lies within AXIS_TRUST_DEGREES of the figure's (pronation or a
        marker glued elsewhere can send a fitted axis anywhere); else None."""
        joint = seg.joint
        B = self.rest_axes[P]
        if estimate.kind != HINGE or joint is None or len(joint.rotations) != 1 or not np.isfinite(B).all():
            return None
        figure_axis = B.T @ joint.rotations[0].axis
        cos = abs(float(figure_axis @ estimate.axis)) / max(np.linalg.norm(figure_axis), 1e-12)
        return estimate.axis if cos >= np.cos(np.radians(tol.AXIS_TRUST_DEGREES)) else None

    def _rule_point(self, rule, seg, P, world, origins, axes):
        """(F, 3) world positions of a marker-set PRIOR rule's joint centre (None when its
        markers, or the parent's proximal joint, are missing) and the rule's source name (a key of
        PRIOR_SD): 'davis', 'chord' with a measured width, 'chord (figure depth)' without."""
        if rule.rule == "DAVIS":
            side = rule.args[0] if rule.args else rule.joint[:1].upper()
            sacrum = rule.args[1] if len(rule.args) > 1 else "SACR"
            return anatomy.davis_hip(world, side, self.parameters, sacrum), "davis"
        wand, lateral = rule.args[:2]
        if wand not in world or lateral not in world or P not in self.own_centre:
            return None, "chord"
        proximal = origins + np.einsum("fij,j->fi", axes, self.own_centre[P])
        width = anatomy.processing(self.parameters, rule.args[2]) if len(rule.args) > 2 else None
        if width is not None:
            diameter = anatomy.processing(self.parameters, "MARKERDIAMETER") or anatomy.DEFAULT_MARKER_DIAMETER
            delta, source = width / 2 + diameter / 2, "chord"
        else:
            m = self.markerset.by_label().get(lateral)
            if m is None or m.position is None:
                return None, "chord"
            owner = self.figure.segment(m.segment)
            delta, source = float(np.linalg.norm(owner.joint.center + m.position - seg.joint.center)), \
                "chord (figure depth)"
        wand_point = world[wand]
        if len(rule.args) > 3:
            angle = anatomy.rotation_parameter(self.parameters, rule.args[3])
            angle = -angle if lateral.upper().startswith("R") else angle
            wand_point = anatomy.turn_about(wand_point, proximal, world[lateral], angle)
        return anatomy.chord(proximal, wand_point, world[lateral], delta), source

    def _mechanical_axis(self, P, entries, center, axis):
        """The point of the hinge axis nearest the line from the parent's proximal joint (its
        frame origin) to the child's farthest marker."""
        origins, axes = self._pooled_frame(P)
        far = [v for v in (anatomy.in_frame(np.concatenate(e.raw), origins, axes) for e in entries)
               if np.isfinite(v).all()]
        if not far:
            return center
        b = max(far, key=lambda v: np.linalg.norm(v - center))
        a = np.zeros(3)
        u = (b - a) / max(np.linalg.norm(b - a), 1e-12)
        w0 = center - a
        ab, ad, bd = axis @ u, axis @ w0, u @ w0
        denom = 1 - ab * ab
        if denom < 1e-9:
            return center
        t = (ab * bd - ad) / denom
        return center + t * axis

    def _fixed(self, seg, parent, name):
        """A joint without freedoms: the segment moves with its parent; centre from the figure."""
        self._parent_frame(seg)
        B, o = self.rest_axes[seg.parent], self.rest_origins[seg.parent]
        known = seg.joint is not None and np.isfinite(B).all() and np.isfinite(o).all()
        center = B.T @ (seg.joint.center - o) if known else _NAN3.copy()
        return JointSolution(name, seg.name, parent.name, FIXED, bool(known), center, np.zeros(3), _NAN3.copy(),
                             warnings=() if known else ("fixed joint: the figure's rest frames are unknown",),
                             covariance=np.zeros((3, 3)) if known else np.full((3, 3), np.nan),
                             method="figure" if known else "", data_share=0.0 if known else np.nan)

    def _check_plausible(self, joints, takes):
        """Flag bones far from their figure length and centres far outside their limb.

        takes: the joints' Takes (from ``_takes``); flagging changes no centre."""
        fig = self.figure
        index = {j.segment: k for k, j in enumerate(joints)}
        out = []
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
                    got = float(np.median(length))
                    if not 1 / tol.IMPLAUSIBLE_LENGTH <= got / figure_length <= tol.IMPLAUSIBLE_LENGTH:
                        reasons.append(f"implausible: the bone from {parent.joint.name} is {got * 1000:.0f} mm, "
                                       f"the figure's {figure_length * 1000:.0f} mm")
            depth, figure_depth = self._depth(seg, takes[0].centres[:, k])
            if depth is not None and depth > tol.IMPLAUSIBLE_DEPTH + 2 * figure_depth:
                reasons.append(f"implausible: the centre is {depth * 1000:.0f} mm from its nearest marker "
                               f"(the figure's {figure_depth * 1000:.0f} mm)")
            out.append(replace(j, implausible=tuple(reasons), warnings=j.warnings + tuple(reasons)))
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
        return best, (figure_best if np.isfinite(figure_best) else 0.0)

    def _reference_frame(self):
        ok = np.isfinite(self.axes[0]).all(axis=(2, 3)).sum(axis=1)
        return int(np.argmax(ok)) if len(ok) else 0


def _subject_parameters(captures):
    """The takes' parameters with one PROCESSING group: each subject measurement from the first
    take that has it (a static trial pooled with a walk lends its knee and ankle widths)."""
    processing = {}
    for cap in captures:
        for key, value in (cap.parameters or {}).get("PROCESSING", {}).items():
            processing.setdefault(key, value)
    return {**(captures[0].parameters or {}), "PROCESSING": processing}


def _in_plane(estimate, cov):
    """A hinge estimate's covariance restricted to the plane normal to its axis: the motion says
    nothing along the axis, and adding other errors must not make it seem to."""
    if estimate.kind != HINGE:
        return cov
    P = np.eye(3) - np.outer(estimate.axis, estimate.axis)
    return P @ cov @ P


def _motion_over_jitter(track):
    """Variance of a (N, 3) track over the variance white noise alone would give it (half that
    of its frame-to-frame steps): about 1 for a marker that only jitters, far more for motion."""
    if len(track) < 3:
        return 0.0
    jitter = float(np.trace(np.cov(np.diff(track, axis=0).T))) / 2
    return float(np.trace(np.cov(track.T))) / max(jitter, 1e-300)


def _range_of_motion(tracks, result):
    """Degrees swept about the centre by the farthest marker (the best-measured direction)."""
    k = int(np.argmax(result.radii))
    d = tracks[k] - result.center
    if result.kind == HINGE:
        d = d - np.outer(d @ result.axis, result.axis)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    mean = d.mean(axis=0)
    mean /= np.linalg.norm(mean)
    angle = np.degrees(np.arccos(np.clip(d @ mean, -1, 1)))
    return float(np.percentile(angle, 98) * 2)


def solve(captures, figure, markerset=None, correlation=None, *, frames=None, sigma=None,
          refine="auto", min_samples=30, stable=True, progress=None, fusion="fused"):
    """Solve every joint of ``figure`` from one or more captures of one actor.

    Parameters
    ----------
    captures : Capture or list of Capture
        Takes of one actor; their samples pool (positions (F, M, 3) metres, NaN in gaps).
    figure : core.formats.atm.Figure
    markerset : core.formats.markerset.MarkerSet or None
        None: the bundled set that names most of the first take's labels (:func:`core.
        markerset.detect`). Model outputs stored as points are never used as markers.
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

    Returns
    -------
    Solution
        Joints that cannot be solved carry ``solved=False`` and a warning saying why.

    Raises
    ------
    CoreError
        No capture; a marker set naming a segment the figure lacks; ``markerset.NoMarkerSet``
        when no bundled set names the labels (the message lists them and how to map them).
    """
    if not isinstance(captures, (list, tuple)):
        captures = [captures]
    if not captures:
        raise CoreError("no capture given")
    if markerset is None and correlation is not None:
        raise CoreError("a correlation needs the marker set it names")
    solver = _Solver(captures, figure, markerset, correlation, frames, sigma, refine, min_samples,
                     stable, progress, fusion)
    return solver.solve()
