"""The hierarchy (METHOD.md section 7): segment frames from markers, each joint's rotation
point fitted in its parent's frame, pre-order from the root, takes of one actor pooled.

Frames: origin (3,) and axes A (3, 3) whose columns are the frame's unit axes in world
coordinates; world -> local is ``A.T @ (p - o)``.
"""

from dataclasses import dataclass, field, replace

import numpy as np

from . import correlation as corrmod
from . import fit as fitmod
from . import tolerances as tol
from .errors import CoreError, FitError


def frame_axes(a, b, c):
    """Axes(a, b, c) by Gram-Schmidt for (F, 3) points -> (F, 3, 3); NaN where collinear."""
    e1 = b - a
    n1 = np.linalg.norm(e1, axis=-1, keepdims=True)
    e1 = e1 / np.where(n1 > tol.MIN_FRAME_EDGE, n1, np.nan)
    v = c - a
    e2 = v - np.sum(v * e1, axis=-1, keepdims=True) * e1
    n2 = np.linalg.norm(e2, axis=-1, keepdims=True)
    e2 = e2 / np.where(n2 > tol.MIN_FRAME_EDGE, n2, np.nan)
    return np.stack([e1, e2, np.cross(e1, e2)], axis=-1)


@dataclass(frozen=True, eq=False)
class JointSolution:
    """One joint: centre in the parent's and in its own segment's frame (metres), hinge or
    least-variance axis in the parent's frame, fit quality; solved False when it could not be."""

    name: str
    segment: str
    parent: str
    kind: str
    solved: bool
    center_in_parent: np.ndarray
    center_in_child: np.ndarray
    axis_in_parent: np.ndarray
    rms: float = float("nan")
    std_error: float = float("nan")
    n: int = 0
    frames_used: tuple = ()
    radii: tuple = ()
    warnings: tuple = ()

    def as_dict(self):
        return {"name": self.name, "segment": self.segment, "parent": self.parent, "kind": self.kind,
                "solved": self.solved, "center_in_parent": self.center_in_parent.tolist(),
                "center_in_child": self.center_in_child.tolist(),
                "axis_in_parent": self.axis_in_parent.tolist(), "rms": self.rms,
                "std_error": self.std_error, "n": self.n, "frames_used": list(self.frames_used),
                "radii": list(self.radii), "warnings": list(self.warnings)}


@dataclass(frozen=True, eq=False)
class Take:
    """Per-frame results of one capture: origins (F, S, 3), axes (F, S, 3, 3), joint centres
    (F, J, 3) in world metres, NaN where unavailable."""

    origins: np.ndarray
    axes: np.ndarray
    centres: np.ndarray
    rate: float
    first_frame: int = 1


@dataclass(frozen=True, eq=False)
class Solution:
    joints: tuple
    segment_names: tuple
    takes: tuple
    reference_frame: int
    rest_axes: np.ndarray           # (S, 3, 3) the figure's rest frames, NaN where unknown
    segment_markers: dict = field(default_factory=dict)
    rest_origins: np.ndarray = None  # (S, 3) origins of those rest frames
    warnings: tuple = ()

    @property
    def joint_names(self):
        return tuple(j.name for j in self.joints)

    def joint(self, name):
        for j in self.joints:
            if j.name == name or j.segment == name:
                return j
        raise CoreError(f"no joint {name!r} in the solution")

    def as_dict(self):
        return {"segments": list(self.segment_names), "reference_frame": self.reference_frame,
                "joints": [j.as_dict() for j in self.joints], "warnings": list(self.warnings),
                "takes": [{"frames": len(t.origins), "rate": t.rate, "first_frame": t.first_frame}
                          for t in self.takes]}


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


def _best_triple(tracks):
    """Indices of the three markers spanning the largest median triangle."""
    best, area = None, -1.0
    n = len(tracks)
    for i in range(n):
        for j in range(i + 1, n):
            for k in range(j + 1, n):
                a = np.linalg.norm(np.cross(tracks[j] - tracks[i], tracks[k] - tracks[i]), axis=1)
                fin = a[np.isfinite(a)]
                med = float(np.median(fin)) if fin.size else 0.0
                if med > area:
                    best, area = (i, j, k), med
    return best


class _Solver:
    def __init__(self, captures, figure, markerset, correlation, frames, sigma, refine,
                 min_samples, stable, progress):
        self.figure, self.markerset = figure, markerset
        self.sigma, self.refine, self.min_samples = sigma, refine, min_samples
        self.progress = progress or (lambda message: None)
        self.warnings = []
        self.captures = [self._window(c, frames) for c in captures]
        self.tracks = self._tracks(correlation, stable)
        S = len(figure.segments)
        self.origins = [np.full((c.n_frames, S, 3), np.nan) for c in self.captures]
        self.axes = [np.full((c.n_frames, S, 3, 3), np.nan) for c in self.captures]
        self.rest_axes = np.full((S, 3, 3), np.nan)
        self.rest_origins = np.full((S, 3), np.nan)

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

    def _tracks(self, correlation, stable):
        """{segment index: [(label, rest offset or None, [raw (F,3) per take], [fit (F,3) per take])]}"""
        out = {s.index: [] for s in self.figure.segments}
        by_label = {}
        for c, cap in enumerate(self.captures):
            corr = correlation or corrmod.template(cap.labels, self.markerset)
            mapping, notes = corrmod.resolve(corr, cap.labels, self.markerset)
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
            raw = []
            for c, cap in enumerate(self.captures):
                col = by_label[marker.label].get(c)
                raw.append(cap.positions[:, col] if col is not None else np.full((cap.n_frames, 3), np.nan))
            out[seg.index].append([marker.label, marker.position, raw, None])
        for entries in out.values():
            for e in entries:
                fits = []
                for c in range(len(self.captures)):
                    others = [o[2][c] for o in entries if o is not e]
                    group = np.stack(others, axis=1) if others else np.zeros((len(e[2][c]), 0, 3))
                    ok = _stable(e[2][c], group) if stable else np.isfinite(e[2][c]).all(axis=1)
                    fits.append(np.where(ok[:, None], e[2][c], np.nan))
                e[3] = fits
        return out

    def _rest_marker(self, seg, entry):
        if entry[1] is None or seg.joint is None:
            return None
        return seg.joint.center + entry[1]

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
        t0 = self._reference_frame()
        takes = []
        index = {j.segment: k for k, j in enumerate(joints)}
        for c, cap in enumerate(self.captures):
            centres = np.full((cap.n_frames, len(joints), 3), np.nan)
            for seg in fig.segments:
                if seg.parent is None or seg.name not in index:
                    continue
                j = joints[index[seg.name]]
                if not np.isfinite(j.center_in_parent).all():
                    continue
                o, A = self.origins[c][:, seg.parent], self.axes[c][:, seg.parent]
                world = o + np.einsum("fij,j->fi", A, j.center_in_parent)
                if len(self.tracks[seg.index]) >= 3 and np.isfinite(j.center_in_child).all():
                    # the centre is fixed in both segments: average the two estimates
                    oc, Ac = self.origins[c][:, seg.index], self.axes[c][:, seg.index]
                    other = oc + np.einsum("fij,j->fi", Ac, j.center_in_child)
                    world = np.where(np.isfinite(other), (world + other) / 2, world)
                centres[:, index[seg.name]] = world
            takes.append(Take(self.origins[c], self.axes[c], centres, cap.rate, cap.first_frame))
        seg_markers = {fig.segments[s].name: [e[0] for e in entries] for s, entries in self.tracks.items()}
        unsolved = [j for j in joints if not j.solved and j.kind != "fixed"]
        if len(unsolved) == len([j for j in joints if j.kind != "fixed"]) and unsolved:
            self.warnings.append("no joint could be solved")
        return Solution(joints=tuple(joints), segment_names=tuple(s.name for s in fig.segments),
                        takes=tuple(takes), reference_frame=t0, rest_axes=self.rest_axes,
                        segment_markers=seg_markers, rest_origins=self.rest_origins,
                        warnings=tuple(self.warnings + [w for j in joints for w in
                                                        (f"{j.name}: {x}" for x in j.warnings)]))

    def _frame_from_markers(self, seg, entries):
        i, j, k = _best_triple(np.concatenate([np.stack([e[2][c] for e in entries], axis=1)
                                               for c in range(len(self.captures))], axis=0).transpose(1, 0, 2))
        for c in range(len(self.captures)):
            a, b, d = entries[i][2][c], entries[j][2][c], entries[k][2][c]
            self.origins[c][:, seg.index] = a
            self.axes[c][:, seg.index] = frame_axes(a, b, d)
        rest = [self._rest_marker(seg, entries[x]) for x in (i, j, k)]
        if all(r is not None for r in rest):
            self.rest_origins[seg.index] = rest[0]
            self.rest_axes[seg.index] = frame_axes(*(r[None] for r in rest))[0]

    def _joint(self, seg, entries):
        fig = self.figure
        parent = fig.segments[seg.parent]
        joint = seg.joint
        name = joint.name if joint is not None else seg.name
        nan3 = np.full(3, np.nan)
        P = seg.parent
        if joint is not None and not joint.dofs:
            return self._fixed(seg, parent, name)
        if len(entries) >= 3 and not any(np.isfinite(self.axes[c][:, P]).any() for c in range(len(self.captures))):
            self._frame_from_markers(seg, entries)
            return JointSolution(name, seg.name, parent.name, "unsolved", False, nan3, nan3, nan3,
                                 warnings=(f"not solved: the frame of {parent.name!r} is never available",))
        if not entries:
            self._parent_frame(seg)
            return JointSolution(name, seg.name, parent.name, "unsolved", False, nan3, nan3, nan3,
                                 warnings=("no markers on the segment; the joint cannot be solved",))
        tracks, used = [], []
        for e in entries:
            pieces, count = [], []
            for c in range(len(self.captures)):
                o, A = self.origins[c][:, P], self.axes[c][:, P]
                q = np.einsum("fji,fj->fi", A, e[3][c] - o)
                q = q[np.isfinite(q).all(axis=1)]
                pieces.append(q)
                count.append(len(q))
            tracks.append(np.concatenate(pieces))
            used.append(count)
        frames_used = tuple(int(max(u[c] for u in used)) for c in range(len(self.captures)))
        if sum(frames_used) < tol.MIN_JOINT_FRAMES:
            self._child_frame(seg, entries, None, None)
            return JointSolution(name, seg.name, parent.name, "unsolved", False, nan3, nan3, nan3,
                                 frames_used=frames_used,
                                 warnings=(f"not solved: {sum(frames_used)} frames see the joint's markers "
                                           f"and its parent's frame; at least {tol.MIN_JOINT_FRAMES} needed",))
        try:
            result = fitmod.fit_joint(tracks, self.sigma, refine=self.refine)
        except FitError as exc:
            self._child_frame(seg, entries, None, None)
            return JointSolution(name, seg.name, parent.name, "unsolved", False, nan3, nan3, nan3,
                                 frames_used=frames_used, warnings=(f"not solved: {exc}",))
        warnings = list(result.warnings)
        if result.n < self.min_samples:
            warnings.append(f"few samples ({result.n})")
        motion = _range_of_motion(tracks, result)
        if motion < tol.MIN_MOTION_DEGREES:
            self._child_frame(seg, entries, None, None)
            return JointSolution(name, seg.name, parent.name, "unsolved", False, nan3, nan3, nan3,
                                 frames_used=frames_used,
                                 warnings=(f"not solved: the markers do not move about the joint "
                                           f"({motion:.1f} degrees)",))
        if motion < tol.LOW_MOTION_DEGREES:
            warnings.append(f"low range of motion ({motion:.0f} degrees)")
        center = result.center
        prior = self._figure_centre_in_parent(seg)
        if result.kind == "hinge" and prior is not None:
            center = center + result.axis * ((prior - center) @ result.axis)
        center_child = self._child_frame(seg, entries, center, result.axis)
        return JointSolution(name, seg.name, parent.name, result.kind, True, center, center_child,
                             result.axis, result.rms, result.std_error, result.n, frames_used,
                             tuple(float(r) for r in result.radii), tuple(warnings))

    def _figure_centre_in_parent(self, seg):
        """The figure's joint centre in the parent's marker frame at rest, or None.

        Pins a hinge's centre along its axis, where the motion leaves it free (METHOD.md 6)."""
        B, o = self.rest_axes[seg.parent], self.rest_origins[seg.parent]
        if seg.joint is None or not (np.isfinite(B).all() and np.isfinite(o).all()):
            return None
        return B.T @ (seg.joint.center - o)

    def _parent_frame(self, seg):
        """A segment without markers of its own moves in its parent's frame (METHOD.md 7)."""
        P = seg.parent
        for c in range(len(self.captures)):
            self.origins[c][:, seg.index] = self.origins[c][:, P]
            self.axes[c][:, seg.index] = self.axes[c][:, P]
        self.rest_axes[seg.index] = self.rest_axes[P]
        self.rest_origins[seg.index] = self.rest_origins[P]

    def _fixed(self, seg, parent, name):
        """A joint without freedoms: the segment moves with its parent; centre from the figure."""
        self._parent_frame(seg)
        center = self._figure_centre_in_parent(seg)
        center = np.full(3, np.nan) if center is None else center
        return JointSolution(name, seg.name, parent.name, "fixed", bool(np.isfinite(center).all()),
                             center, np.zeros(3), np.full(3, np.nan),
                             warnings=() if np.isfinite(center).all() else
                             ("fixed joint: the figure's rest frames are unknown",))

    def _child_frame(self, seg, entries, center, axis):
        """Build the segment's own frame (METHOD.md section 7); returns its centre in that frame."""
        P = seg.parent
        n = len(entries)
        if n >= 3:
            self._frame_from_markers(seg, entries)
            if center is None:
                return np.full(3, np.nan)
            acc = []
            for c in range(len(self.captures)):
                world = self.origins[c][:, P] + np.einsum("fij,j->fi", self.axes[c][:, P], center)
                local = np.einsum("fji,fj->fi", self.axes[c][:, seg.index], world - self.origins[c][:, seg.index])
                acc.append(local[np.isfinite(local).all(axis=1)])
            acc = np.concatenate(acc)
            return acc.mean(axis=0) if len(acc) else np.full(3, np.nan)
        if center is None:
            return np.full(3, np.nan)
        for c in range(len(self.captures)):
            o = self.origins[c][:, P] + np.einsum("fij,j->fi", self.axes[c][:, P], center)
            self.origins[c][:, seg.index] = o
            if n == 2:
                self.axes[c][:, seg.index] = frame_axes(o, entries[0][2][c], entries[1][2][c])
            else:
                v = np.einsum("fij,j->fi", self.axes[c][:, P], axis)
                self.axes[c][:, seg.index] = frame_axes(o, o + v, entries[0][2][c])
        rest = [self._rest_marker(seg, e) for e in entries]
        B = self.rest_axes[P]
        if seg.joint is not None and all(r is not None for r in rest) and np.isfinite(B).all():
            o = seg.joint.center
            self.rest_origins[seg.index] = o
            if n == 2:
                self.rest_axes[seg.index] = frame_axes(o[None], rest[0][None], rest[1][None])[0]
            else:
                self.rest_axes[seg.index] = frame_axes(o[None], (o + B @ axis)[None], rest[0][None])[0]
        return np.zeros(3)

    def _reference_frame(self):
        ok = np.isfinite(self.axes[0]).all(axis=(2, 3)).sum(axis=1)
        return int(np.argmax(ok)) if len(ok) else 0


def _range_of_motion(tracks, result):
    """Degrees swept about the centre by the farthest marker (the best-measured direction)."""
    k = int(np.argmax(result.radii))
    d = tracks[k] - result.center
    if result.kind == "hinge":
        d = d - np.outer(d @ result.axis, result.axis)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    mean = d.mean(axis=0)
    mean /= np.linalg.norm(mean)
    angle = np.degrees(np.arccos(np.clip(d @ mean, -1, 1)))
    return float(np.percentile(angle, 98) * 2)


def solve(captures, figure, markerset, correlation=None, *, frames=None, sigma=None,
          refine="auto", min_samples=30, stable=True, progress=None):
    """Solve every joint of ``figure`` from one or more captures of one actor.

    captures: a Capture or a list (takes pool). correlation: a :class:`core.correlation.
    Correlation` or None to match labels with their ``Subject:`` prefix removed. frames:
    (start, stop) indices applied to each take. Joints that cannot be solved carry solved=False
    and a warning saying why; the root needs at least 3 markers.
    """
    if not isinstance(captures, (list, tuple)):
        captures = [captures]
    if not captures:
        raise CoreError("no capture given")
    solver = _Solver(captures, figure, markerset, correlation, frames, sigma, refine, min_samples,
                     stable, progress)
    return solver.solve()
