"""The hierarchy: each joint's rotation point in its parent's frame, a tree depth at a time from
the root, takes of one actor pooled (docs/METHOD.md, sections 7 and 10-14).

The solve is a loop over named stages, each a module of its own: the labels matched once per take
and each segment's tracks (:mod:`core.maths.tracks`); segment frames built down the tree
(:class:`core.maths.framing.Framing`: from three or more markers, else from the joint centre;
smoothed for the fits, :mod:`core.maths.smoothing`); the motion's estimates with covariances that
cover soft tissue, one-sided and SCoRE/SARA (:mod:`core.maths.estimates`); an anatomical prior from
an ordered tuple of rules (:mod:`core.maths.priors`); their fusion (:mod:`core.maths.fusion`); the
left/right agreement of the subject's bones (:mod:`core.maths.symmetry`); and the skeleton's
plausibility (:mod:`core.maths.plausibility`).
"""

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace

import numpy as np

from .. import tolerances as tol
from ..errors import CoreError, FitError
from ..formats import correlation as corrmod
from ..model import fragments
from ..model.solution import BALL, FIXED, HINGE, NO_JOINT_SOLVED, PARTS, UNSOLVED, JointSolution, Solution, Take
from . import anatomy, estimates, fusion, plausibility, priors, symmetry
from . import tracks as tracksmod
from .frames import frame_axes, white_noise
from .framing import Framing, rest_marker
from .plausibility import Implausible, Uncertain
from .smoothing import noise_pass

__all__ = ["BALL", "FIXED", "HINGE", "UNSOLVED", "Implausible", "JointSolution", "Solution", "Take", "Uncertain",
           "frame_axes", "motion_part", "solve"]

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


class _Solver:
    """One solve of :func:`solve`: the takes windowed, matched and tracked once (:mod:`core.maths.
    tracks`), then a tree depth at a time each joint measured (its estimates, prior and fusion),
    its mirror agreed with (:mod:`core.maths.symmetry`) and its segment framed
    (:class:`core.maths.framing.Framing`); the joints' world centres and plausibility last."""

    def __init__(self, captures, figure, markerset, correlation, frames, sigma, refine,
                 min_samples, stable, progress, mode="fused", segments="auto", part=""):
        if mode not in fusion.MODES:
            raise CoreError(f"fusion must be one of {', '.join(fusion.MODES)}, not {mode!r}")
        self.fusion = mode
        self.figure = figure
        self.sigma, self.refine, self.min_samples, self.stable = sigma, refine, min_samples, stable
        self.progress = progress or _quiet
        self.warnings = []
        apart = corrmod.pieces_apart(correlation) if correlation is not None else ()
        joined = [fragments.join(_window(c, frames), apart) for c in captures]
        self.captures = [c for c, _ in joined]
        self.warnings += [note for _, notes in joined for note in notes]
        self.parameters = _subject_parameters(self.captures)
        match = tracksmod.match_takes(self.captures, markerset, correlation, figure, segments, part)
        built = tracksmod.build(self.captures, figure, match, stable, join_unnamed=correlation is None)
        self.markerset, self.matched, self.discovery = match.markerset, match.summary, match.discovery
        self.tracks, self.named, self.ignored = built.tracks, built.named, built.ignored
        self.warnings += list(built.warnings)
        self.framing = Framing(self.captures, figure)
        self._pairs = {}             # marker pairs' slow distance variances, shared by the joints

    def solve(self):
        fig = self.figure
        root = fig.root
        entries = self.tracks[root.index]
        if len(entries) < 3:
            self.warnings.append(f"the root segment {root.name!r} has {len(entries)} of the 3 markers "
                                 "its frame needs; only joints below segments with 3 markers solve")
        else:
            self.framing.from_markers(root, entries)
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
                fused.update(symmetry.agree(fig, fused, self.framing.own_centre, self.framing.origin_cov,
                                            own=self.framing.origin_own))
            for seg in level:
                m = measured[seg.index]
                solved[seg.index] = self._finish(seg, self.tracks[seg.index], fused[seg.index]) \
                    if seg.index in fused else m
            level = [fig.segments[c] for seg in level for c in seg.children]
        joints = [solved[seg.index] for seg in fig.preorder() if seg.parent is not None]
        takes = self._takes(joints)
        joints = _with_jitter(joints, takes)
        joints = plausibility.flag(joints, takes, fig, self.tracks)
        seg_markers = {fig.segments[s].name: [e.label for e in entries] for s, entries in self.tracks.items()}
        solvable = [j for j in joints if j.kind != FIXED]
        if solvable and not any(j.solved for j in solvable):
            self.warnings.append(f"{NO_JOINT_SOLVED} ({self.matched})")
        framing = self.framing
        return Solution(joints=tuple(joints), segment_names=tuple(s.name for s in fig.segments),
                        takes=tuple(takes), reference_frame=framing.reference_frame(),
                        rest_axes=framing.rest_axes, segment_markers=seg_markers, rest_origins=framing.rest_origins,
                        warnings=tuple(self.warnings + [w for j in joints for w in
                                                        (f"{j.name}: {x}" for x in j.warnings)]),
                        markerset=self.markerset.name, ignored_labels=tuple(self.ignored), matched=self.matched,
                        found=self.discovery.as_dict() if self.discovery is not None else None,
                        used_markerset=self.markerset)

    def _takes(self, joints):
        takes = []
        index = {j.segment: k for k, j in enumerate(joints)}
        for c, cap in enumerate(self.captures):
            f = self.framing.takes[c]
            centres = np.full((cap.n_frames, len(joints), 3), np.nan)
            for seg in self.figure.segments:
                if seg.parent is None or seg.name not in index:
                    continue
                j = joints[index[seg.name]]
                if not j.solved or not np.isfinite(j.center_in_parent).all():
                    continue
                world = f.to_world(seg.parent, j.center_in_parent)
                if seg.index in self.framing.independent and np.isfinite(j.center_in_child).all():
                    # the centre is fixed in both segments: average the two estimates, or take
                    # the one that exists
                    other = f.to_world(seg.index, j.center_in_child)
                    both = np.isfinite(other).all(axis=1) & np.isfinite(world).all(axis=1)
                    world = np.where(both[:, None], (world + other) / 2,
                                     np.where(np.isfinite(world), world, other))
                centres[:, index[seg.name]] = world
            takes.append(Take(f.origins, f.axes, centres, cap.rate, cap.first_frame))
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
        if not self.framing.framed(P):
            if len(entries) >= 3:
                self.framing.from_markers(seg, entries)
            return JointSolution.unsolved(name, seg.name, parent.name,
                                          f"not solved: the frame of {parent.name!r} is never available")
        if not entries:
            self.framing.from_parent(seg)
            found = self.discovery
            if found is not None and found.set_aside and seg.name not in found.segments:
                return JointSolution.unsolved(name, seg.name, parent.name, f"not solved: only the {found.part} was "
                                              "laid from the motion; the rest of the person's markers are set aside")
            return JointSolution.unsolved(name, seg.name, parent.name,
                                          "no markers on the segment; the joint cannot be solved")
        if len(entries) >= 3:
            self.framing.from_markers(seg, entries)
        samples = self.framing.samples(P, entries)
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
        center_child = self.framing.hang(seg, entries, center, best.axis, cov, fused.own, fused.shared,
                                         swung=fused.kind != HINGE)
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
        if seg.index in self.framing.independent:
            hinge = (one_sided is not None and one_sided.kind == HINGE) or figure_hinge
            try:
                candidates.append(self._score(seg, hinge, sta2))
            except FitError as exc:
                reasons.append(str(exc))
        if not candidates:
            return [], motion, sta2, f"not solved: {'; '.join(reasons)}"
        # the parent's frame hangs on its own joint centre: that centre's error moves this one
        candidates = [e if (chained := self.framing.chained(P, e.center)) is None else
                      replace(e, covariance=estimates.in_plane(e, e.covariance + chained)) for e in candidates]
        return candidates, motion, sta2, None

    def _unsolved(self, seg, entries, name, parent, frames_used, reason):
        """An unsolved joint; a segment framed by its joint centre is left without a frame."""
        self.framing.leave_unframed(seg, entries)
        return JointSolution.unsolved(name, seg.name, parent.name, reason, frames_used)

    def _soft_tissue(self, P, entries):
        """Mean square (m^2) of the slow soft-tissue motion of the joint's markers
        (:func:`core.maths.estimates.soft_tissue` over the parent's frame markers and the child's)."""
        return estimates.soft_tissue([[e.raw for e in group] for group in (self.framing.framed_by.get(P, []), entries)],
                                     self._pairs)

    def _one_sided(self, samples, kind, sta2):
        return estimates.one_sided(samples.tracks, samples.blocks, sta2, self.sigma, self.refine, kind,
                                   raw=samples.raw, noise_pass=self._noise_pass())

    def _noise_pass(self):
        """The frame smoothing's share of white noise's variance, over the takes' frames."""
        passes = [noise_pass(round(tol.FRAME_SMOOTHING_SECONDS * cap.rate)) for cap in self.captures]
        return float(np.average(passes, weights=[max(cap.n_frames, 1) for cap in self.captures]))

    def _score(self, seg, hinge, sta2):
        return estimates.symmetric(*self.framing.both(seg.parent, seg.index), sta2, hinge)

    def _prior(self, seg, P, axis=None):
        """The joint's anatomical prior in the parent's frame (:func:`core.maths.priors.joint_prior`),
        or None.

        axis: (3,) the hinge axis in the parent's frame, where the data found one and it is
        trusted: a single anchor marker's offset is then taken along it."""
        return priors.joint_prior(self._context(seg, P, axis))

    def _context(self, seg, P, axis=None):
        """What the priors know of the joint of ``seg`` below segment P (a PriorContext)."""
        framing = self.framing
        owner = {id(e): s for s, es in self.tracks.items() for e in es}
        frame_rest = {}
        for e in framing.framed_by.get(P, []):
            r = rest_marker(self.figure.segments[owner.get(id(e), P)], e)
            if r is not None:
                frame_rest[e.label] = r
        origins, axes = framing.pooled(P)
        return priors.PriorContext(
            figure=self.figure, markerset=self.markerset, parameters=self.parameters, segment=seg,
            origins=origins, axes=axes, measured=framing.measured(P),
            rest_axes=framing.rest_axes[P], rest_origin=framing.rest_origins[P],
            world={e.label: e.pooled() for es in self.tracks.values() for e in es},
            raw={label: e.pooled("raw") for label, e in self.named.items()},
            frame_rest=frame_rest, proximal=framing.own_centre.get(P), axis=axis,
            soft_tissue=estimates.soft_tissue([[e.raw for e in framing.framed_by.get(P, [])]], self._pairs))

    def _trusted_axis(self, seg, P, estimate):
        """The estimate's hinge axis (3,) for the anchor rule, where the figure's joint is a hinge
        and the measured axis lies within AXIS_TRUST_DEGREES of the figure's (pronation or a
        marker glued elsewhere can send a fitted axis anywhere); else None."""
        joint = seg.joint
        if estimate.kind != HINGE or joint is None or len(joint.rotations) != 1:
            return None
        return estimate.axis if anatomy.near_flexion_axis(estimate.axis, joint, self.framing.rest_axes[P]) else None

    def _mechanical_axis(self, P, entries, center, axis):
        """The point of the hinge axis nearest the line from the parent's frame origin (its
        proximal joint where the frame hangs on it; the origin of its own markers' frame where it
        has three or more) to the child's farthest marker. From the proximal joint for every parent,
        technical-cluster walks' knees came 40-48 mm nearer the truth clean, but nine real
        cluster captures (Eb015, Sample08) were refused as implausible (not measured why; with soft
        tissue the synthetic walks' hips, from the motion alone, lie 180-270 mm off)."""
        origins, axes = self.framing.pooled(P)
        far = [v for v in (anatomy.in_frame(e.pooled("raw"), origins, axes) for e in entries)
               if np.isfinite(v).all()]
        if not far:
            return center
        b = max(far, key=lambda v: np.linalg.norm(v - center))
        a = np.zeros(3) if P in self.framing.independent else self.framing.own_centre.get(P, np.zeros(3))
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
        self.framing.from_parent(seg)
        found = priors.centroid(self._context(seg, seg.parent)) if seg.joint is not None else None
        if found is None:
            return JointSolution(name, seg.name, parent.name, FIXED, False, _NAN3.copy(), np.zeros(3), _NAN3.copy(),
                                 warnings=("fixed joint: the figure's rest frames are unknown",))
        return JointSolution(name, seg.name, parent.name, FIXED, True, found.point, np.zeros(3), _NAN3.copy(),
                             std_error=float(np.sqrt(np.trace(found.covariance))), covariance=found.covariance,
                             method="figure", data_share=0.0, prior_in_parent=found.point, prior_source=found.source,
                             prior_covariance=found.covariance)


def _quiet(message):
    """Progress nobody asked for."""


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
        says why); where the motion's whole layout is implausible or of low confidence, its pelvis
        and legs alone where they lay the same without the rest and solve plausibly, else its
        trunk, head and arms alone where they do (a warning says why, the rest set aside), else a
        refusal.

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
    bad = plausibility.reasons(solution)
    if solution.found is not None:
        return _whole_or_part(solution, bad, args, progress, Implausible(
            f"the segments found from the motion give an implausible skeleton ({bad}); {solution.matched}. Map the "
            "labels in a correlation file (python -m core correlate CAPTURE.c3d --auto -o corr.txt writes what was "
            "found, to edit), or see the flagged result with --segments motion"))
    if not bad:
        return solution
    why = f"marker set {solution.markerset!r} gives an implausible skeleton ({bad})"
    (progress or _quiet)(f"{why}; finding the segments from the motion")
    try:
        motion = _Solver(*args, "motion").solve()
    except CoreError as exc:
        raise Implausible(f"{why}, and the motion gives none: {exc}") from None
    worse = plausibility.reasons(motion)
    motion = _whole_or_part(motion, worse, args, progress, Implausible(f"{why}, and so does the motion ({worse})"))
    return replace(motion, warnings=(f"{why}: the segments were found from the motion",) + motion.warnings)


def motion_part(captures, figure):
    """The part of the person an 'auto' solve with the default options lays once the motion finds
    the segments (what ``correlate --auto`` writes).

    Parameters
    ----------
    captures : list of Capture
    figure : Figure

    Returns
    -------
    str
        '' the whole person (also where 'auto' would refuse it and each part alone), or the part
        of :data:`core.model.solution.PARTS` it solves alone.

    Raises
    ------
    CoreError
        The motion finds no person (``discovery.NoPerson``).
    """
    args = (list(captures), figure, None, None, None, None, "auto", 30, True, None, "fused")
    solution = _Solver(*args, "motion").solve()
    try:
        return _whole_or_part(solution, plausibility.reasons(solution), args, None, Implausible("")).found["part"]
    except (Implausible, Uncertain):
        return ""


def _whole_or_part(solution, bad, args, progress, implausible):
    """A solve whose segments the motion found: as it is where plausible (``bad`` empty) and
    confident; else the first part of the person of PARTS (the lower body, then the upper body,
    :func:`core.maths.discovery.discover`) that lays alone and solves plausibly and confidently,
    with a warning; else the refusal (``implausible``, or :class:`Uncertain`)."""
    try:
        if bad:
            raise implausible
        plausibility.check_certain(solution)
        return solution
    except (Implausible, Uncertain) as refusal:
        whole = (f"the segments found from the motion give an implausible skeleton ({bad})" if bad else
                 f"the segments found from the motion are uncertain (confidence {solution.found['confidence']})")
        for part in PARTS:
            (progress or _quiet)(f"{whole}; laying the {part} alone")
            try:
                alone = _Solver(*args, "motion", part).solve()
            except CoreError:
                continue
            if plausibility.reasons(alone) or alone.found["confidence"] == "low":
                continue
            aside = len(alone.found["set_aside"])
            note = (f"{whole}: the {part} alone was laid and solved (its layout the same without the rest, "
                    f"confidence {alone.found['confidence']})" +
                    (f"; {aside} markers of the rest of the person set aside" if aside else ""))
            return replace(alone, warnings=(note,) + alone.warnings)
        raise refusal from None
