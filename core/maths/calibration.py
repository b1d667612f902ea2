"""Anatomical landmarks calibrated to the segments the motion found, from a static trial pooled with
the walk (docs/METHOD.md section 17), as labs calibrate technical clusters: a take whose extra
markers a bundled set names (RKNE, RMKN, RASI ...) places each on the found segment the set puts it
on, where it keeps its distances to that segment's markers in that take, and three or more of them
give the segment's markers places on the figure. The solve then measures each landmark in the
segment's frame where it was seen (its priors: :mod:`core.maths.priors`).

Positions are world metres, +Z up, (F, M, 3), NaN where missing.
"""

from dataclasses import dataclass, replace

import numpy as np

from .. import tolerances as tol
from ..formats import markerset as msmod
from ..model import points
from .anatomy import in_frame
from .articulation import own_frames
from .mapping import mirror


@dataclass(frozen=True, eq=False)
class Calibration:
    """The found marker set with the landmarks other takes calibrate.

    Attributes
    ----------
    markerset : MarkerSet
        The found set plus the landmarks (the bundled set's positions), its markers' places where
        the landmarks give them, and only the PRIOR rules whose markers it still names.
    mappings : list of dict
        {capture point index: Marker} per take, the landmarks' columns added.
    landmarks : dict
        {segment name: tuple of landmark labels}, in figure order.
    notes : tuple of str
        What was calibrated from which take, and each landmark left out and why.
    unplaced : tuple of str
        Segments whose markers had taken a bundled set's labels by placement
        (:mod:`core.maths.placement`) and keep their own now that landmarks place them.
    """

    markerset: object
    mappings: list
    landmarks: dict
    notes: tuple
    unplaced: tuple = ()


def _centroid(capture, cols):
    """(F, 3) the mean of the columns seen in each frame, NaN where fewer than three (or all of
    fewer) are."""
    if not cols:
        return np.full((capture.n_frames, 3), np.nan)
    P = capture.positions[:, cols]
    seen = np.isfinite(P).all(axis=2)
    count = seen.sum(axis=1)
    mean = np.sum(np.where(seen[..., None], P, 0.0), axis=1) / np.maximum(count, 1)[:, None]
    mean[count < min(3, len(cols))] = np.nan
    return mean


def _spread(a, b):
    """Half the central 90% range of the distance between two (F, 3) tracks where both are seen
    (inf where under MIN_JOINT_FRAMES frames are)."""
    d = np.linalg.norm(a - b, axis=1)
    d = d[np.isfinite(d)]
    if d.size < tol.MIN_JOINT_FRAMES:
        return np.inf
    lo, hi = np.percentile(d, [5, 95])
    return (hi - lo) / 2


def _why_not(capture, col, cols, mirror_cols, segment):
    """Why the landmark in column ``col`` does not sit on the segment whose markers are in ``cols``
    (None where it does): seen with three of them (all, of two) in MIN_JOINT_FRAMES frames, their distances kept
    within SEGMENT_LOOSE (median), within SEGMENT_EXTENT of their centroid and nearer it than the
    mirrored segment's markers' centroid."""
    track = capture.positions[:, col]
    centre = _centroid(capture, cols)
    d = np.linalg.norm(track - centre, axis=1)
    d = d[np.isfinite(d)]
    if len(cols) < 2:
        return f"{segment} has {len(cols)} marker(s) in this take, a landmark needs two to sit on"
    if d.size < tol.MIN_JOINT_FRAMES:
        return (f"seen with {min(3, len(cols))} of {segment}'s markers in {d.size} frames, under "
                f"{tol.MIN_JOINT_FRAMES}")
    spread = float(np.median([_spread(track, capture.positions[:, c]) for c in cols]))
    if spread > tol.SEGMENT_LOOSE:
        return (f"its distances to {segment}'s markers spread by {spread * 1000:.0f} mm (median), over "
                f"{tol.SEGMENT_LOOSE * 1000:.0f}: it does not move with them")
    far = float(np.median(d))
    if far > tol.SEGMENT_EXTENT:
        return f"{far:.2f} m from {segment}'s markers, over {tol.SEGMENT_EXTENT:.2f}"
    if mirror_cols:
        other = np.linalg.norm(track - _centroid(capture, mirror_cols), axis=1)
        other = other[np.isfinite(other)]
        if other.size and float(np.median(other)) < far:
            return (f"nearer {mirror(segment)}'s markers ({float(np.median(other)):.2f} m) than {segment}'s "
                    f"({far:.2f} m): its side disagrees with the side the motion found")
    return None


def similarity(P, Q):
    """The scale, rotation and shift taking points P onto Q in least squares (Umeyama 1991).

    Parameters
    ----------
    P, Q : (N, 3) array_like
        Matching points, N >= 3 not on one line.

    Returns
    -------
    (scale float, R (3, 3), t (3,), rms float)
        ``q ~ scale * R @ p + t``; rms the residual in Q's units.
    """
    P, Q = np.asarray(P, np.float64), np.asarray(Q, np.float64)
    p0, q0 = P.mean(axis=0), Q.mean(axis=0)
    A, B = P - p0, Q - q0
    U, sv, Vt = np.linalg.svd(B.T @ A)
    d = np.sign(np.linalg.det(U @ Vt)) or 1.0
    R = U @ np.diag([1.0, 1.0, d]) @ Vt
    scale = float((sv[0] + sv[1] + d * sv[2]) / max(np.sum(A * A), 1e-18))
    t = q0 - scale * R @ p0
    rms = float(np.sqrt(np.mean(np.sum((scale * P @ R.T + t - Q) ** 2, axis=1))))
    return scale, R, t, rms


def _placed(capture, segment_cols, landmark_cols, landmark_rest):
    """Rest positions (K, 3) on the figure of a segment's markers in ``segment_cols`` from the
    landmarks seen with them (their median places in the markers' own frames taken onto the
    set's rest positions by :func:`similarity`) and the fit's RMS; else why not (str)."""
    X = capture.positions
    if len(segment_cols) < 3:
        return f"the segment has {len(segment_cols)} markers, a frame needs 3"
    origins, axes = own_frames(X, segment_cols)
    local = np.array([in_frame(X[:, c], origins, axes) for c in segment_cols + landmark_cols])
    if not np.isfinite(local).all():
        return "they are never seen with the segment framed"
    marks = local[len(segment_cols):]
    if np.linalg.matrix_rank(marks - marks.mean(axis=0), tol=tol.CALIBRATION_SPAN) < 2:
        return f"they lie on one line (within {tol.CALIBRATION_SPAN * 1000:.0f} mm)"
    scale, R, t, rms = similarity(marks, landmark_rest)
    if rms > tol.CALIBRATION_RMS:
        return (f"they fit the set's places by {rms * 1000:.0f} mm RMS, over "
                f"{tol.CALIBRATION_RMS * 1000:.0f}")
    return scale * local[:len(segment_cols)] @ R.T + t, rms


def _position(cap, source, mapping, good, by_segment, positions, markerset):
    """Rest positions for the found markers of each segment without any, from the take's
    landmarks on it (three or more: :func:`_placed`), into ``positions`` {label: (3,)}; returns
    the notes."""
    known = {m.label for m in markerset.markers if m.position is not None}
    notes = []
    cols = {m.label: col for col, m in mapping.items()}
    for segment, labels in by_segment.items():
        marks = [lbl for lbl in good if mapping[cols[lbl]].segment == segment]
        if len(marks) < 3 or labels & (known | set(positions)):
            continue
        own = [lbl for lbl in sorted(labels) if lbl in cols]
        fit = _placed(cap, [cols[lbl] for lbl in own], [cols[lbl] for lbl in marks],
                      np.array([mapping[cols[lbl]].position for lbl in marks]))
        if isinstance(fit, str):
            notes.append(f"{source}: {segment}'s markers keep no place on the figure: its landmarks "
                         f"{', '.join(marks)}: {fit}")
            continue
        rest, rms = fit
        positions.update(zip(own, rest))
        notes.append(f"{source}: {segment}'s markers placed on the figure by its landmarks "
                     f"{', '.join(marks)} ({rms * 1000:.0f} mm RMS)")
    return notes


def _unplace(markerset, captures, mappings, k, named_by_take, placed_as):
    """The found markers of each segment placed as a bundled set's (labels and positions from
    their distances alone) given back their own labels, without positions, where another take
    names three of the segment's landmarks that sit on it (``named_by_take`` {take: (set,
    {col: Marker})}): the landmarks place them better. Returns (markerset, mappings, ((segment,
    set name), ...))."""
    placed = {}
    for m in markerset.markers:
        if m.position is not None:
            placed.setdefault(m.segment, []).append(m)
    if not placed:
        return markerset, mappings, ()
    names = {marker.label: captures[k].labels[col] for col, marker in mappings[k].items()}
    redo = {}
    for c, (_, named) in named_by_take.items():
        cap = captures[c]
        for segment in placed:
            cols = [i for i, m in mappings[c].items() if m.segment == segment]
            mirror_cols = [i for i, m in mappings[c].items() if m.segment == mirror(segment)]
            sitting = [col for col, marker in named.items() if marker.segment == segment
                       and _why_not(cap, col, cols, mirror_cols, segment) is None]
            if len(sitting) >= 3 and segment not in redo:
                redo[segment] = placed_as.get(segment, "a bundled set")
    if not redo:
        return markerset, mappings, ()
    from .discovery import AUTO_DESCRIPTION, tokens

    keep = [m.label for m in markerset.markers if m.segment not in redo]
    moved = [m for m in markerset.markers if m.segment in redo]
    fresh = dict(zip([m.label for m in moved], tokens([names.get(m.label, m.label) for m in moved], keep)))
    new = {m.label: replace(m, label=fresh[m.label], position=None, description=AUTO_DESCRIPTION) for m in moved}
    markers = tuple(new.get(m.label, m) for m in markerset.markers)
    mappings = [{col: new.get(m.label, m) for col, m in mapping.items()} for mapping in mappings]
    return replace(markerset, markers=markers), mappings, tuple(sorted(redo.items()))


def _serves(prior, labels):
    """Whether a PRIOR rule's markers are all among ``labels``."""
    if prior.rule == "DAVIS":
        sacrum = prior.args[1] if len(prior.args) > 1 else "SACR"
        return {"LASI", "RASI"} <= labels and (sacrum in labels or {"LPSI", "RPSI"} <= labels)
    return set(prior.args[:2]) <= labels


def _best_set(capture, cols, found_segments, candidates):
    """The candidate set naming most of the columns on the found segments, and its {col: Marker}."""
    labels = [capture.labels[c] for c in cols]
    best, best_mapping = None, {}
    for ms in candidates:
        m = msmod.match(labels, ms, [points.MARKER] * len(labels))
        named = {cols[i]: marker for i, marker in m.mapping.items() if marker.segment in found_segments}
        if len(named) > len(best_mapping):
            best, best_mapping = ms, named
    return best, best_mapping


def landmarks(markerset, captures, mappings, k, candidates, segment_order, placed_as=None):
    """Landmarks of the takes other than ``k`` (the one the motion found the segments in) that a
    candidate set names, on the found segments.

    Parameters
    ----------
    markerset : MarkerSet
        The found set: its markers' segments are the found segments.
    captures : list of Capture
        Positions (F, M, 3) world metres, NaN in gaps.
    mappings : list of dict
        {capture point index: Marker} per take (the found markers, by label).
    k : int
        The take the segments were found in.
    candidates : sequence of MarkerSet
        Sets whose labels and positions the landmarks may take.
    segment_order : dict
        {segment name: index in the figure}.
    placed_as : dict or None
        {segment: marker-set name} of the segments whose markers took a set's labels by placement.

    Returns
    -------
    Calibration
        The set and mappings unchanged where no other take has a landmark.
    """
    original, original_mappings = markerset, mappings
    found_segments = {m.segment for m in markerset.markers}
    named_by_take = {c: _best_set(cap, [i for i, kind in enumerate(cap.point_kinds)
                                        if kind == points.MARKER and i not in mappings[c]], found_segments, candidates)
                     for c, cap in enumerate(captures) if c != k}
    markerset, mappings, unplaced = _unplace(markerset, captures, mappings, k, named_by_take, placed_as or {})
    by_segment = {}
    for marker in markerset.markers:
        by_segment.setdefault(marker.segment, set()).add(marker.label)
    taken = {m.label for m in markerset.markers}
    added, notes, out = {}, [], [dict(m) for m in mappings]
    positions = {}
    for c, (ms, named) in named_by_take.items():
        cap = captures[c]
        source = cap.file_name or f"take {c + 1}"
        good = []
        for col, marker in named.items():
            earlier = added.get(marker.label)      # the same landmark calibrated in another take
            segment = (earlier or marker).segment
            segment_cols = [i for i, m in mappings[c].items() if m.label in by_segment[segment]]
            mirror_cols = [i for i, m in mappings[c].items() if m.label in by_segment.get(mirror(segment), ())]
            if marker.label in taken and earlier is None:
                why = "a found marker already has its label"
            else:
                why = _why_not(cap, col, segment_cols, mirror_cols, segment)
            if why is not None:
                notes.append(f"{source}: landmark {cap.labels[col]!r} ({ms.name}'s {marker.label} on "
                             f"{marker.segment}) not calibrated: {why}")
                continue
            if earlier is None:
                taken.add(marker.label)
                earlier = added[marker.label] = replace(
                    marker, description=f"{marker.description}; calibrated in {source}".lstrip("; "))
            out[c][col] = earlier
            good.append(marker.label)
        if good:
            notes.append(f"{source}: {len(good)} landmark(s) of marker set {ms.name!r} calibrated to the segments "
                         f"found from the motion: {', '.join(good)}")
        notes += _position(cap, source, out[c], good, by_segment, positions, markerset)
    if not added:
        return Calibration(original, original_mappings, {}, tuple(notes), ())
    notes += [f"{seg}: its markers keep their own labels, placed by another take's landmarks, not as {name}'s by "
              "their distances" for seg, name in unplaced]
    priors = [p for p in markerset.priors if _serves(p, taken)]
    placed = {m.label: replace(m, position=positions[m.label]) for m in markerset.markers if m.label in positions}
    out = [{col: placed.get(m.label, m) for col, m in mapping.items()} for mapping in out]
    markers = tuple(placed.get(m.label, m) for m in markerset.markers) + tuple(added.values())
    new = replace(markerset, markers=markers, priors=tuple(priors),
                  description=f"{markerset.description}; {len(added)} landmarks calibrated in other takes")
    found = {}
    for marker in added.values():
        found.setdefault(marker.segment, []).append(marker.label)
    ordered = {seg: tuple(found[seg]) for seg in sorted(found, key=segment_order.get)}
    return Calibration(new, out, ordered, tuple(notes), tuple(seg for seg, _ in unplaced))
