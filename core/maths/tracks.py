"""The solve's first stages: the takes' labels matched to a marker set once, and each segment's
markers as tracks (as measured, gaps bridged, and the samples the joint fits may use).

Positions are world metres, (F, 3) per take, NaN where missing.
"""

from dataclasses import dataclass, replace

import numpy as np

from .. import tolerances as tol
from ..errors import CoreError, NoPerson
from ..formats import correlation as corrmod
from ..formats import markerset as msmod
from ..model import fragments, points
from .frames import fill_gaps, pair_deviations, rigidity_residual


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
        :attr:`framing` with its short gaps bridged (for frames only).
    fit : list of (F, 3) ndarray
        The samples the joint fits use: measured, away from gap edges, rigid with the segment.
    framing : list of (F, 3) ndarray
        As measured, less the samples most of the segment's other markers disown, farther from
        them than skin slides (ghosts, swaps; with one other marker, none): what a frame is
        measured from.
    rigid : list of (F, 3) ndarray or None
        Every gap put where the segment's frame places the marker (segments framed by three or
        more markers, once framed); None before.
    """

    label: str
    rest: object
    raw: list
    filled: list = None
    fit: list = None
    framing: list = None
    rigid: list = None

    def __post_init__(self):
        self._pooled = {}

    def positions(self, c):
        """(F, 3) the best positions of take ``c``: rigid-filled where framed, else bridged."""
        return (self.rigid if self.rigid is not None else self.filled)[c]

    def pooled(self, kind="positions"):
        """The takes end to end, (sum F, 3): ``'positions'`` (:meth:`positions`), ``'raw'`` or
        ``'framing'``."""
        key = (kind, self.rigid is not None)
        if key not in self._pooled:
            parts = self.raw if kind == "raw" else self.framing if kind == "framing" else \
                (self.rigid if self.rigid is not None else self.filled)
            self._pooled[key] = np.concatenate(parts)
        return self._pooled[key]


SEGMENTS = ("auto", "labels", "motion")


@dataclass(frozen=True, eq=False)
class TakeMatch:
    """The takes' labels matched to one marker set (or mapped by a correlation file, or laid on the
    figure from the motion).

    Attributes
    ----------
    markerset : MarkerSet
    mappings : list of dict
        Per take, {column: Marker}.
    ignored : tuple of str
        Labels of the first take the set does not name.
    summary : str
        One line for the user.
    notes : tuple of str
        Warnings from applying a correlation file, or why the motion decided.
    discovery : Discovery or None
        What the motion found, where it decided the segments (:mod:`core.maths.discovery`).
    """

    markerset: object
    mappings: list
    ignored: tuple
    summary: str
    notes: tuple = ()
    discovery: object = None


def match_takes(captures, markerset=None, correlation=None, figure=None, segments="auto", part=""):
    """Match every take's labels once: to ``markerset``, through a correlation file, or (neither
    given) to the bundled set naming most of the first take's labels or, where no set names at
    least LABELLED_SHARE of them, to the segments the motion finds.

    Parameters
    ----------
    captures : list of Capture
    markerset : MarkerSet or None
    correlation : Correlation or None
        Needs ``markerset``.
    figure : Figure or None
        Needed where the motion decides.
    segments : {'auto', 'labels', 'motion'}
        Without a marker set or correlation: 'labels' only a bundled set's labels, 'motion' only
        the motion, 'auto' the labels where a set names enough of them.
    part : str
        'motion': the part of the person to lay (:func:`core.maths.discovery.discover`).

    Returns
    -------
    TakeMatch

    Raises
    ------
    CoreError
        An unknown ``segments``.
    core.formats.markerset.NoMarkerSet
        'labels': no bundled set names the first take's labels; 'auto': nor does the motion find
        a person (both reasons given).
    core.errors.NoPerson
        'motion': no person found.
    """
    if segments not in SEGMENTS:
        raise CoreError(f"segments must be one of {', '.join(SEGMENTS)}, not {segments!r}")
    first = captures[0]
    if correlation is not None:
        mappings, notes = [], []
        for c, cap in enumerate(captures):
            mapping, found = corrmod.resolve(correlation, cap.labels, markerset)
            mappings.append(mapping)
            notes += [f"take {c + 1}: {n}" for n in found]
        return TakeMatch(markerset, mappings, (), f"correlation {correlation.path or '(given)'}", tuple(notes))
    if markerset is not None:
        m = msmod.match(first.labels, markerset, first.point_kinds, first.point_descriptions)
        return _by_labels(captures, m)
    if segments == "motion":
        return from_motion(captures, figure, part=part)
    source = first.file_name or "take 1"
    try:
        m = msmod.detect(first.labels, first.point_kinds, source=source, descriptions=first.point_descriptions)
    except msmod.NoMarkerSet as exc:
        if segments == "labels" or points.MARKER not in first.point_kinds:
            raise
        try:
            return from_motion(captures, figure, (f"{source}: no marker set names its markers: the motion "
                                                  "decides the segments",))
        except NoPerson as none:
            raise msmod.NoMarkerSet(f"{exc}. Nor does the motion decide: {none}") from None
    markers = sum(k == points.MARKER for k in first.point_kinds)
    share = len(m.mapping) / max(markers, 1)
    if segments == "auto" and share < tol.LABELLED_SHARE:
        why = (f"marker set {m.markerset.name!r} names only {len(m.mapping)} of the {markers} markers "
               f"(under {tol.LABELLED_SHARE:.0%}): the motion decides the segments")
        try:
            return from_motion(captures, figure, (why,))
        except NoPerson as none:
            return replace(_by_labels(captures, m), notes=(f"{none}; solved with the {len(m.mapping)} labels "
                                                           f"marker set {m.markerset.name!r} names",))
    return _by_labels(captures, m)


def _by_labels(captures, m):
    """Every take matched to the first take's set ``m.markerset``.

    Raises
    ------
    CoreError
        A later take none of whose labels the set names (another actor's, another set's).
    """
    mappings = [m.mapping] + [msmod.match(cap.labels, m.markerset, cap.point_kinds, cap.point_descriptions).mapping
                              for cap in captures[1:]]
    _shared(captures, mappings, 0, f"marker set {m.markerset.name!r}")
    return TakeMatch(m.markerset, mappings, tuple(m.ignored), m.summary())


def _shared(captures, mappings, k, named_by):
    """Refuse a take none of whose labels the matching names where take ``k``'s are named.

    Raises
    ------
    CoreError
        Naming the take and what named take ``k``'s markers.
    """
    if not mappings[k]:
        return
    for cap, mapping in zip(captures, mappings):
        if not mapping:
            raise CoreError(f"{_name(cap)}: none of its {len(cap.labels)} labels is named as in {_name(captures[k])} "
                            f"(by {named_by}): takes solved together are one actor's, in one marker set")


def _name(capture):
    return capture.file_name or "a take"


def from_motion(captures, figure, notes=(), take=None, part=""):
    """Match the takes to the segments the motion finds in the longest that moves (:func:`core.maths.
    discovery.discover`; a static trial pooled with a walk tells nothing, however long); the other
    takes by the same labels, and the landmarks they carry calibrated to the segments
    (:mod:`core.maths.calibration`).

    Parameters
    ----------
    captures : list of Capture
    figure : Figure
    notes : tuple of str
        Why the motion decides (for the warnings).
    take : int or None
        The take to find the segments in (default: the longest in which the motion finds a person).
    part : str
        The part of the person to lay (:func:`core.maths.discovery.discover`).

    Returns
    -------
    TakeMatch

    Raises
    ------
    core.errors.NoPerson
        The longest take's reason, where no take shows a person.
    CoreError
        No figure given.
    """
    from . import calibration, discovery  # the labels-free stages load only when the motion decides

    if figure is None:
        raise CoreError("finding segments from the motion needs the figure")
    order = sorted(range(len(captures)), key=lambda c: -captures[c].n_frames) if take is None else [take]
    first = None
    for k in order:
        try:
            found = discovery.discover(captures[k], figure, part=part)
            break
        except NoPerson as exc:
            first = first or exc
    else:
        raise first
    by_label = {captures[k].labels[col]: marker for col, marker in found.columns.items()}
    mappings = [found.columns if c == k else {i: by_label[lbl] for i, lbl in enumerate(cap.labels) if lbl in by_label}
                for c, cap in enumerate(captures)]
    _shared(captures, mappings, k, "the segments found from the motion")
    candidates = [ms for ms in msmod.bundled() if ms.figure in ("", figure.name)]
    cal = calibration.landmarks(found.markerset, captures, mappings, k, candidates,
                                {s.name: s.index for s in figure.segments}, found.placed_as)
    found = replace(found, markerset=cal.markerset, columns=cal.mappings[k], landmarks=cal.landmarks,
                    placed_as={s: n for s, n in found.placed_as.items() if s not in cal.unplaced})
    aside = set(found.set_aside)           # the person's other markers: none joins the part laid
    ignored = tuple(lbl for lbl, kind in zip(captures[k].labels, captures[k].point_kinds)
                    if kind == points.MARKER and lbl not in by_label and lbl not in aside)
    return TakeMatch(found.markerset, cal.mappings, ignored, found.summary(), tuple(notes) + cal.notes, found)


def found_columns(captures, figure, take=0, part=""):
    """What the motion finds in one take, with the landmarks the other takes calibrate
    (:func:`from_motion`), as that take's labels and columns for a correlation file: the landmarks'
    capture labels appended. A marker the file names in pieces is one label
    (:func:`core.model.fragments.join`).

    Parameters
    ----------
    captures : list of Capture
    figure : Figure
    take : int
        The take the segments are found in.
    part : str
        The part of the person to lay (:func:`core.maths.discovery.discover`; a solve's
        ``found["part"]``, to write what it solved).

    Returns
    -------
    (Discovery, list of str, dict, tuple of str)
        What was found, the labels, {label index: Marker}, and the notes of the pieces joined and
        of the calibration.

    Raises
    ------
    core.errors.NoPerson
    """
    joined = [fragments.join(cap) for cap in captures]
    captures = [cap for cap, _ in joined]
    match = from_motion(captures, figure, take=take, part=part)
    found, labels, columns = match.discovery, list(captures[take].labels), dict(match.mappings[take])
    landmarks = {lbl for seg in found.landmarks.values() for lbl in seg}
    for c, (cap, mapping) in enumerate(zip(captures, match.mappings)):
        for col, marker in mapping.items():
            if c != take and marker.label in landmarks and cap.labels[col] not in labels:
                columns[len(labels)] = marker
                labels.append(cap.labels[col])
    return found, labels, columns, tuple(note for _, notes in joined for note in notes) + match.notes


@dataclass(frozen=True, eq=False)
class SegmentTracks:
    """Each segment's markers.

    Attributes
    ----------
    tracks : dict
        {segment index: [Track]}.
    named : dict
        {label: Track} of every track kept.
    ignored : tuple of str
        Labels neither the set names nor any segment took.
    warnings : tuple of str
    """

    tracks: dict
    named: dict
    ignored: tuple
    warnings: tuple


def build(captures, figure, match, stable=True, join_unnamed=True):
    """Each segment's tracks from a :class:`TakeMatch`, with the markers the set does not name that
    move rigidly with a segment (wands, clusters) joined to it.

    Parameters
    ----------
    captures : list of Capture
    figure : Figure
    match : TakeMatch
    stable : bool
        Keep only stable samples for the fits (away from gap edges, no swaps, no rigidity bursts),
        and frame segments without the samples most of a marker's mates disown.
    join_unnamed : bool
        Join unnamed markers to the segment they keep their distances to.

    Returns
    -------
    SegmentTracks

    Raises
    ------
    CoreError
        A marker of the set is on a segment the figure lacks.
    """
    markerset = match.markerset
    out = {s.index: [] for s in figure.segments}
    by_label = {}
    for c, mapping in enumerate(match.mappings):
        for col, marker in mapping.items():
            by_label.setdefault(marker.label, {})[c] = col
    for marker in markerset.markers:
        if marker.label not in by_label:
            continue
        try:
            seg = figure.segment(marker.segment)
        except CoreError:
            raise CoreError(f"marker set {markerset.name!r}: marker {marker.label!r} is on "
                            f"segment {marker.segment!r}, which figure {figure.name!r} lacks") from None
        out[seg.index].append(Track(marker.label, marker.position, _columns(captures, by_label[marker.label])))
    warnings = list(match.notes)
    ignored = match.ignored
    if join_unnamed:
        ignored, joined = _join_rigid(captures, figure, out, ignored)
        warnings += joined
    named = {e.label: e for entries in out.values() for e in entries}
    for s, entries in out.items():
        seen = [(e, [len(r) > 0 and np.isfinite(r).all(axis=1).mean() >= tol.TRACK_MIN_SHARE for r in e.raw])
                for e in entries]
        warnings += [f"marker {e.label!r} is seen in under {tol.TRACK_MIN_SHARE:.0%} of the frames of "
                     f"{', '.join(_name(captures[c]) for c, ok in enumerate(takes) if not ok)}; left out of the solve"
                     for e, takes in seen if not all(takes)]
        out[s] = [e for e, takes in seen if all(takes)]
    for entries in out.values():
        for e in entries:
            e.fit, e.framing = [], []
        for c in range(len(captures)):
            raws = np.stack([e.raw[c] for e in entries]) if entries else None
            deviations = pair_deviations(raws) if stable and entries else []
            rigid = _rigid_frames(rigidity_residual(raws, deviations)) if len(entries) >= 2 and stable else None
            pairs, ghosts = _pair_outliers(deviations, len(entries), raws.shape[1]) if stable and entries \
                else (None, None)
            for i, e in enumerate(entries):
                if not stable:
                    ok = np.isfinite(e.raw[c]).all(axis=1)
                    e.framing.append(e.raw[c])
                else:
                    off, far = np.delete(pairs[i], i, axis=0), np.delete(ghosts[i], i, axis=0)
                    ok = _away_from_gaps(e.raw[c]) & ~off.any(axis=0) & (rigid if rigid is not None else True)
                    # a sample most of its mates disown (a ghost, a swap) frames nothing: it is bridged
                    # as a gap is (a lone mate cannot tell which of the two moved)
                    disowned = (2 * far.sum(axis=0) > far.shape[0]) & (far.shape[0] >= 2)
                    e.framing.append(np.where(disowned[:, None], np.nan, e.raw[c]))
                e.fit.append(np.where(ok[:, None], e.raw[c], np.nan))
        for e in entries:
            e.filled = [fill_gaps(r, cap.rate) for r, cap in zip(e.framing, captures)]
    return SegmentTracks(out, named, tuple(ignored), tuple(warnings))


def _columns(captures, cols):
    return [cap.positions[:, cols[c]] if c in cols else np.full((cap.n_frames, 3), np.nan)
            for c, cap in enumerate(captures)]


def _join_rigid(captures, figure, out, ignored):
    """Markers the set does not name join the segment they keep their distances to: (labels still
    ignored, warnings)."""
    joined = []
    for label in ignored:
        cols = {c: cap.labels.index(label) for c, cap in enumerate(captures) if label in cap.labels}
        raw = _columns(captures, cols)
        track = np.concatenate(raw)
        if np.isfinite(track).all(axis=1).sum() < tol.MIN_JOINT_FRAMES:
            continue
        scores = {}
        for s, entries in out.items():
            if not entries:
                continue
            spread = []
            for e in entries:
                d = np.linalg.norm(track - e.pooled("raw"), axis=1)
                d = d[np.isfinite(d)]
                spread.append(np.std(d) if len(d) >= tol.MIN_JOINT_FRAMES else np.inf)
            scores[s] = max(spread)
        # one distance kept tells no rigid body, but it is a rival: a shin marker that keeps its
        # distance to the ankle marker is not the thigh's however still the knee was
        framed = [(v, s) for s, v in scores.items() if len(out[s]) >= 2]
        if not framed:
            continue
        value, best = min(framed)
        runner = min((v for s, v in scores.items() if s != best), default=np.inf)
        if value < tol.JOIN_STD and runner > tol.JOIN_CONTRAST * value:
            joined.append((best, Track(label, None, raw)))
    for s, track in joined:
        out[s].append(track)
    warnings = [f"marker {t.label!r} moves rigidly with {figure.segments[s].name!r}; it joins that segment"
                for s, t in joined]
    taken = {t.label for _, t in joined}
    return tuple(lbl for lbl in ignored if lbl not in taken), warnings


def _away_from_gaps(track):
    """(F,) bool: valid samples at least GAP_EDGE_FRAMES from a gap (interpolated or ramping
    reconstructions sit at its edges)."""
    valid = np.isfinite(track).all(axis=1)
    edge = valid.copy()
    for shift in range(1, tol.GAP_EDGE_FRAMES + 1):
        edge[shift:] &= valid[:-shift]
        edge[:-shift] &= valid[shift:]
    return edge


def _pair_outliers(deviations, K, frames):
    """Two (K, K, F) bool arrays, symmetric: the frames where the distance between markers a and b
    of one segment departs from its median by more than SWAP_MADS median absolute deviations and
    SWAP_DISTANCE (a swap or a ghost, or skin sliding far), and those where it departs by more than
    GHOST_DISTANCE too (farther than skin slides over a bone: a ghost or a swap).

    deviations: :func:`core.maths.frames.pair_deviations` of the segment's K tracks of F frames."""
    off = np.zeros((K, K, frames), bool)
    far = np.zeros((K, K, frames), bool)
    for a, b, fin, dev in deviations:
        if fin.sum() < 10:
            continue
        gap = np.abs(dev)
        mad = np.median(gap[fin])
        off[a, b] = off[b, a] = gap > max(tol.SWAP_DISTANCE, tol.SWAP_MADS * mad)
        far[a, b] = far[b, a] = gap > max(tol.GHOST_DISTANCE, tol.SWAP_MADS * mad)
    return off, far


def _rigid_frames(res):
    """(F,) bool: frames whose rigidity residual res (F,) is not an outlier."""
    fin = np.isfinite(res)
    if fin.sum() < 10:
        return np.ones(len(res), bool)
    med = np.median(res[fin])
    mad = np.median(np.abs(res[fin] - med))
    return ~(fin & (res > tol.RIGIDITY_MIN + med + tol.RIGIDITY_MADS * mad))
