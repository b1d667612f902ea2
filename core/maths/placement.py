"""Where on its segment each found marker sits: a bundled marker set's placement matched to the
found clusters by geometry (docs/METHOD.md section 17).

A segment's found markers and the joint centres at its ends (from the tree's fits) are compared
with a set's markers on that segment and the figure's joints, scaled by the segment's bone: every
assignment of found markers to the set's is scored by how far the median distances between all
of those points (markers and joints) differ at the scale that fits it best, and by the quadruples
whose handedness it flips (a mirror image keeps every distance). Distances and handedness do not
depend on the pose, so no rest frame of the capture is needed. Where the best assignment fits within PLACEMENT_RMS, the
markers take the set's labels and positions, and the segment's priors work as with labels. A
segment no set places with every joint centre is tried again without its worst-fitted centres, the
worst first, down to one (a walk's shoulders barely swing: the chest is placed from its waist and
neck).

Positions are world metres, (F, M, 3), NaN where missing.
"""

import functools
import itertools
import math
from dataclasses import dataclass

import numpy as np

from .. import tolerances as tol
from .mapping import mirror
from .nans import nanmedian


@dataclass(frozen=True, eq=False)
class Placed:
    """One segment's markers matched to a set's.

    Attributes
    ----------
    segment : str
    labels : dict
        {found marker column: the set's Marker}.
    rms : float
        The distances' RMS misfit, metres.
    """

    segment: str
    labels: dict
    rms: float


def _distances(points):
    """(n, n) median distances between (f, n, 3) points over the frames (NaN where never both seen)."""
    d = np.linalg.norm(points[:, :, None] - points[:, None], axis=-1)
    out = np.full(d.shape[1:], np.nan)
    seen = np.isfinite(d).sum(axis=0) > 0
    if seen.any():
        out[seen] = np.nanmedian(d[:, seen], axis=0)
    return out


def _volumes(p, quadruples):
    """Signed volumes (..., Q) of the quadruples (Q, 4) of indices (o, a, b, c) into points ``p``
    (..., n, 3), each about its first point."""
    q = np.asarray(quadruples, dtype=int).reshape(-1, 4)
    o, a, b, c = (p[..., q[:, x], :] for x in range(4))
    return np.einsum("...i,...i->...", np.cross(a - o, b - o), c - o)


def _median_volumes(points, quadruples):
    """(Q,) median signed volume of each quadruple over the frames of ``points`` (f, n, 3), 0 for
    a quadruple never seen whole."""
    v = _volumes(points, quadruples)
    seen = np.isfinite(v).any(axis=0)
    out = np.zeros(v.shape[1])
    if seen.any():
        out[seen] = np.nanmedian(v[:, seen], axis=0)
    return out


class FoundGeometry:
    """What a segment's found markers and joint centres show whatever set is tried on them: their
    median distances and the median signed volumes of their quadruples (each with a marker).

    Parameters
    ----------
    markers : (f, k, 3) ndarray
        World metres.
    anchors : (f, a, 3) ndarray
        The segment's joint centres, world metres.
    levelled : (f, a, 3) ndarray or None
        The same taken :func:`level` along a hinge's axis, for the volumes (default ``anchors``).
    """

    def __init__(self, markers, anchors, levelled=None):
        self.k = markers.shape[1]
        self.points = np.concatenate([markers, anchors], axis=1)
        self.handed = self.points if levelled is None else np.concatenate([markers, levelled], axis=1)

    @functools.cached_property
    def distances(self):
        """(k + a, k + a) median distances, m (NaN where never both seen)."""
        return _distances(self.points)

    @functools.cached_property
    def quadruples(self):
        """(Q, 4) point indices, each quadruple with at least one marker."""
        total = self.points.shape[1]
        return np.array([t for t in itertools.combinations(range(total), 4) if min(t) < self.k],
                        dtype=int).reshape(-1, 4)

    @functools.cached_property
    def volumes(self):
        """(Q,) median signed volumes, m^3."""
        return _median_volumes(self.handed, self.quadruples)


def _assignable(k, n):
    """Whether k found markers can be given n set markers: 1 <= k <= n, at most PLACEMENT_MAX, in
    at most PLACEMENT_ASSIGNMENTS ways (a marker-set file is the user's)."""
    return 1 <= k <= min(n, tol.PLACEMENT_MAX) and math.perm(n, k) <= tol.PLACEMENT_ASSIGNMENTS


@functools.lru_cache(maxsize=64)
def _permutations(n, k):
    """(perm(n, k), k) read-only array of every ordered choice of k of n indices."""
    out = np.array(list(itertools.permutations(range(n), k)), dtype=int).reshape(-1, k)
    out.flags.writeable = False
    return out


def place_segment(markers, anchors, set_markers, figure_anchors, scale=1.0, geometry=None, levelled=None):
    """The best assignment of a segment's found markers to a set's markers on it.

    Parameters
    ----------
    markers : (f, k, 3) ndarray
        The found markers over sampled frames, world metres.
    anchors : (f, a, 3) ndarray
        The segment's joint centres over the same frames.
    set_markers : (n, 3) ndarray
        The set's markers on the segment, figure metres at rest.
    figure_anchors : (a, 3) ndarray
        The figure's joint centres matching ``anchors``.
    scale : float
        The subject's segment over the figure's, roughly: each assignment takes the scale that
        fits it best within PLACEMENT_SCALE times of it.
    geometry : FoundGeometry or None
        ``markers`` and ``anchors``' distances and volumes, where several sets are tried on them.
    levelled : (a, 3) ndarray or None
        ``figure_anchors`` taken :func:`level` along a hinge's axis, for the volumes (default
        ``figure_anchors``); ``geometry``'s found volumes are then of the levelled anchors too.

    Returns
    -------
    (tuple of int, float) or None
        The set marker index per found marker and the RMS misfit (m); None where no assignment
        fits within PLACEMENT_RMS without flipping the quadruples' handedness, or there are more
        found markers than the set has (or over PLACEMENT_MAX, or over PLACEMENT_ASSIGNMENTS ways
        to assign them: a marker-set file is the user's).
    """
    k, n, a = markers.shape[1], len(set_markers), anchors.shape[1]
    if not _assignable(k, n) or k + a < 2:
        return None
    geometry = geometry or FoundGeometry(markers, anchors)
    D = geometry.distances
    fpoints = np.concatenate([np.asarray(set_markers, float), np.asarray(figure_anchors, float)])
    fD = np.linalg.norm(fpoints[:, None] - fpoints[None], axis=-1)
    fhand = fpoints if levelled is None else np.concatenate([np.asarray(set_markers, float), levelled])
    perms = _permutations(n, k)
    pairs = np.array([(i, j) for i in range(k) for j in [*range(i + 1, k), *range(k, k + a)]
                      if np.isfinite(D[i, j])], dtype=int).reshape(-1, 2)
    if not len(pairs):
        return None
    index = np.concatenate([perms, np.broadcast_to(n + np.arange(a), (len(perms), a))], axis=1)  # (N, k + a)
    d, f = D[pairs[:, 0], pairs[:, 1]], fD[index[:, pairs[:, 0]], index[:, pairs[:, 1]]]         # (T,), (N, T)
    with np.errstate(invalid="ignore", divide="ignore"):
        best_scale = np.clip((f @ d) / np.einsum("nt,nt->n", f, f), scale / tol.PLACEMENT_SCALE,
                             scale * tol.PLACEMENT_SCALE)
    cost = np.einsum("nt,nt->n", d - best_scale[:, None] * f, d - best_scale[:, None] * f)
    terms = len(d)
    order = np.argsort(cost)[:tol.PLACEMENT_CANDIDATES]
    quadruples, vols = geometry.quadruples, geometry.volumes
    fitting = []
    for row in order:
        rms = float(np.sqrt(cost[row] / terms))
        if rms > tol.PLACEMENT_RMS or (fitting and rms > fitting[0][0] + tol.PLACEMENT_TIE):
            break
        flipped, big = _flips(vols, _volumes(fhand * best_scale[row], index[row][quadruples]))
        if big < tol.PLACEMENT_QUADRUPLES or flipped <= tol.PLACEMENT_FLIPS:
            fitting.append((rms, flipped, row))
    if not fitting:
        return None
    rms, _, row = min(fitting, key=lambda f: (f[1], f[0]))
    return tuple(int(x) for x in perms[row]), rms


def _flips(vols, figure_vols):
    """How much an assignment flips the handedness of the point quadruples: the share of the
    volume of those over PLACEMENT_VOLUME in both whose signs differ (a mirror image flips them
    all; a centimetre of misplacement, the odd flat one), and how many are that large.

    Parameters
    ----------
    vols : (Q,) ndarray
        The found points' median signed volumes, m^3.
    figure_vols : (Q,) ndarray
        The same quadruples of the set's points as assigned, m^3.

    Returns
    -------
    (float, int)
        The flipped share in [0, 1] (0 where none is large) and the number of large quadruples.
    """
    size = np.minimum(np.abs(vols), np.abs(figure_vols))
    big = size > tol.PLACEMENT_VOLUME
    total = float(size[big].sum())
    flipped = float(size[big & (np.sign(vols) != np.sign(figure_vols))].sum())
    return (flipped / total if total > 0 else 0.0), int(big.sum())


def _at_rest(figure, markers):
    """(n, 3) the markers' figure positions at rest, metres (each on its segment's joint)."""
    return np.array([figure.segment(m.segment).joint.center + m.position for m in markers]).reshape(-1, 3)


def _ancestors(figure, seg):
    out = set()
    while seg.parent is not None:
        seg = figure.segments[seg.parent]
        out.add(seg.index)
    return out


def _anchors(art, cluster, segments, figure):
    """The joint centres at a found segment's ends: ((f, a, 3) found, (a, 3) figure at rest, (a,)
    their links' costs, metres, and per joint its :class:`_Hinge` or None). A tree's link joins
    two clusters whichever way the figure's tree runs: its figure joint is the one of the segment
    further from the figure's root."""
    seg = figure.segment(segments[cluster])
    found, rest, costs, hinges = [], [], [], []
    links = [art.link(cluster)] + [art.link(child) for child in art.children(cluster)]
    for link in links:
        if link is None:
            continue
        other = link.parent if link.child == cluster else link.child
        if other not in segments:
            continue
        oseg = figure.segment(segments[other])
        deeper = oseg if seg.index in _ancestors(figure, oseg) else seg
        found.append(link.centre)
        rest.append(deeper.joint.center)
        costs.append(link.cost)
        one = deeper.joint.rotations
        hinges.append(_Hinge(link.axis, art.clusters[cluster] + art.clusters[other], (seg.name, oseg.name),
                             one[0].axis / np.linalg.norm(one[0].axis))
                      if len(one) == 1 and link.axis is not None else None)
    if not found:
        return np.zeros((len(art.frames), 0, 3)), np.zeros((0, 3)), np.zeros(0), ()
    return np.stack(found, axis=1), np.array(rest), np.array(costs), tuple(hinges)


@dataclass(frozen=True, eq=False)
class _Hinge:
    """A joint of one freedom at a found segment's end: the link's fitted axis (f, 3) world unit,
    the marker columns of the two clusters it joins, their figure segments and the figure's axis
    (3,) at rest."""

    axis: np.ndarray
    columns: tuple
    segments: tuple
    figure_axis: np.ndarray


def level(points, origin, axis):
    """A hinge's centre taken level with the points nearest its axis: moved along the axis to the
    mean of the points' places along it, each weighted by 1 / (its distance from the axis line)^2
    (an epicondyle marker on the axis outweighs markers down the limb). Along its axis a hinge's
    fitted centre is where the motion cannot say: it lies level with the child's markers, and an
    axis tilted by soft tissue carries it far from the joint (the numbered takes of
    `benchmarks/any_markerset.py`, seeds 3-6: knees and elbows 13-43 mm along their axes from the
    joint clean, up to 152 mm with 8-15 mm of soft tissue), while the axis line still passes near
    it. The figure's joint, taken level with the set's markers in the same way, is then
    comparable.

    Parameters
    ----------
    points : (f, m, 3) ndarray
        Metres, NaN where missing.
    origin : (f, 3) ndarray
        A point of the axis line per frame, metres.
    axis : (f, 3) ndarray
        Its unit direction per frame.

    Returns
    -------
    (f, 3) ndarray
        ``origin`` where no point is seen.

    Examples
    --------
    >>> points = np.array([[[0.04, 0.0, 0.0], [-0.2, 0.1, 0.3]]])
    >>> level(points, np.zeros((1, 3)), np.array([[1.0, 0.0, 0.0]])).round(3).tolist()
    [[0.04, 0.0, 0.0]]
    """
    d = points - origin[:, None]
    along = np.einsum("fmi,fi->fm", d, axis)
    off = np.linalg.norm(d - along[..., None] * axis[:, None], axis=-1)
    along, off = nanmedian(along, axis=0), nanmedian(off, axis=0)
    ok = np.isfinite(along) & np.isfinite(off)
    if not ok.any():
        return origin
    w = 1.0 / np.maximum(off[ok], tol.HINGE_LEVEL_FLOOR) ** 2
    return origin + float(w @ along[ok] / w.sum()) * axis


def _levelled(X, found, hinges, pick):
    """(f, a, 3) the found joint centres, each of one freedom taken :func:`level` with the markers
    of the two clusters it joins (X (f, M, 3) over the picked frames)."""
    out = found.copy()
    for i, hinge in enumerate(hinges):
        if hinge is not None:
            out[:, i] = level(X[:, list(hinge.columns)], found[:, i], hinge.axis[pick])
    return out


def _scale(found, rest):
    """A limb's length over the figure's, from its two joints (a trunk's joints, fitted to several
    limbs, scale with the subject's median limb instead)."""
    if len(rest) < 2:
        return None
    d = np.linalg.norm(found[:, 0] - found[:, 1], axis=1)
    d = d[np.isfinite(d)]
    figure_d = float(np.linalg.norm(rest[0] - rest[1]))
    return float(np.median(d)) / figure_d if d.size and figure_d > 0 else None


def _without_worst_joints(markers, ends, set_markers, scale, levelled=None):
    """The placement leaving out the segment's worst-fitted joint centres, the worst first, down to
    one (the motion's centres, which a walk may put poorly: a shoulder that barely swings), at
    ``scale``, the subject's (a segment's own, from its two joints, is as poor as the worst of
    them: a hand's one marker puts the wrist anywhere along its narrow arc); None where none
    fits. ``levelled``: (found (f, a, 3), figure (a, 3)) anchors for the volumes, or None."""
    anchors, figure_anchors, costs = ends
    order = list(np.argsort(-costs, kind="stable"))
    for k in range(1, len(order)):
        keep = sorted(order[k:])
        hand = None if levelled is None else levelled[0][:, keep]
        found = place_segment(markers, anchors[:, keep], set_markers, figure_anchors[keep], scale,
                              FoundGeometry(markers, anchors[:, keep], hand),
                              None if levelled is None else levelled[1][keep])
        if found is not None:
            return found
    return None


def place(X, art, segments, figure, candidates, cache=None):
    """Give found markers a bundled set's labels and positions where its placement fits.

    Parameters
    ----------
    X : (f, M, 3) ndarray
        The capture's markers over the tree's sampled frames (``art.frames``), world metres.
    art : Articulation
    segments : dict
        {cluster: figure segment name} (:class:`core.maths.mapping.Mapping`).
    figure : Figure
    candidates : sequence of MarkerSet
        Sets with positions on this figure's segments.
    cache : dict or None
        Keeps what does not depend on the sets (the found geometry) and each set's fit per
        segment across calls with the same ``X``, ``art``, ``segments`` and ``figure`` (the sets
        tried together, then each alone).

    Returns
    -------
    (MarkerSet or None, list of Placed)
        The set whose placement fits most markers and each segment it fits; (None, []) where
        none fits a segment.
    """
    cache = {} if cache is None else cache
    if "found" not in cache:
        cache["found"] = _FoundSegments(X, art, segments, figure)
    found_segments = cache["found"]
    X = found_segments.X
    on = {(id(ms), name): [m for m in ms.on_segment(name) if m.position is not None]
          for ms in candidates for name in segments.values()}

    def attempt(ms, c, every=True):
        key = ("fit", id(ms), c, every)
        if key not in cache:
            cache[key] = found_segments.attempt(c, lambda name: on.get((id(ms), name), ()), every)
        return cache[key]

    tries = [(ms, c) for ms in candidates for c in segments if on[id(ms), segments[c]]]
    found = {(id(ms), c): attempt(ms, c) for ms, c in tries}
    placed_by_some = {c for (_, c), f in found.items() if f is not None}
    found.update({(id(ms), c): attempt(ms, c, every=False) for ms, c in tries if c not in placed_by_some})
    best, best_key = (None, []), (0, 0.0)
    for ms in candidates:
        placed = [Placed(segments[c], {art.clusters[c][i]: on[id(ms), segments[c]][j] for i, j in enumerate(f[0])},
                         f[1]) for c in segments if (f := found.get((id(ms), c))) is not None]
        key = (sum(len(p.labels) for p in placed), -sum(p.rms for p in placed))
        if key > best_key:
            best, best_key = (ms, placed), key
    ms, placed = best
    if ms is not None:
        placed = placed + by_neighbours(X, art, segments, figure, ms, placed, found_segments.overall)
    return ms, placed


class _FoundSegments:
    """What placement measures of a layout's found segments whatever set is tried on them: the
    markers over PLACEMENT_FRAMES of the tree's frames, each segment's joint centres (levelled for
    its hinges), scale and geometry."""

    def __init__(self, X, art, segments, figure):
        pick = np.unique(np.linspace(0, len(X) - 1, min(len(X), tol.PLACEMENT_FRAMES)).astype(int))
        self.X, self.art, self.segments, self.figure = X[pick], art, segments, figure
        ends = {c: _anchors(art, c, segments, figure) for c in segments}
        self.hinges = {c: ends[c][3] for c in segments}
        self.ends = {c: (found[pick], rest, costs) for c, (found, rest, costs, _) in ends.items()}
        self.levelled = {c: _levelled(self.X, self.ends[c][0], self.hinges[c], pick) for c in segments}
        self.scales = {c: _scale(*self.ends[c][:2]) if len(self.ends[c][1]) == 2 else None for c in segments}
        known = [v for v in self.scales.values() if v is not None]
        self.overall = float(np.median(known)) if known else 1.0
        self.geometry = {c: FoundGeometry(self.X[:, list(art.clusters[c])], self.ends[c][0], self.levelled[c])
                         for c in segments}

    def attempt(self, c, on, every=True):
        """Cluster c's placement with the set whose markers on a segment ``on(name)`` gives
        (:func:`place_segment`, or where ``every`` is False :func:`_without_worst_joints`)."""
        figure, ends = self.figure, self.ends[c]
        markers = self.X[:, list(self.art.clusters[c])]
        rest = _at_rest(figure, on(self.segments[c]))
        joints = ends[1].copy()
        for i, hinge in enumerate(self.hinges[c]):
            if hinge is not None:
                near = _at_rest(figure, [m for n in hinge.segments for m in on(n)])
                joints[i] = level(near[None], joints[i][None], hinge.figure_axis[None])[0]
        if every:
            return place_segment(markers, ends[0], rest, ends[1], self.scales[c] or self.overall, self.geometry[c],
                                 joints)
        return _without_worst_joints(markers, ends, rest, self.overall, (self.levelled[c], joints))


def mirrored(placed, paired=()):
    """Whether left and right segments are placed alike: each placed with the mirror labels of
    its other side where both are placed (LKNE and RKNE; not LKNE and the medial RKNI, which two
    markers and two joints cannot tell from RKNE), none of ``paired`` without its other side.

    Parameters
    ----------
    placed : list of Placed
    paired : collection of str
        Segments whose other side must be placed with them (those between two joints, whose
        markers carry their joints' priors).

    Returns
    -------
    bool

    Examples
    --------
    >>> from core.model.markerset import Marker
    >>> def on(segment, *labels):
    ...     return Placed(segment, {k: Marker(lbl, segment, None) for k, lbl in enumerate(labels)}, 0.0)
    >>> mirrored([on("LeftThigh", "LTHI", "LKNE"), on("RightThigh", "RTHI", "RKNE"), on("Hips", "SACR")])
    True
    >>> mirrored([on("LeftThigh", "LTHI", "LKNE"), on("RightThigh", "RTHI", "RKNI")])
    False
    >>> mirrored([on("LeftThigh", "LTHI", "LKNE")]), mirrored([on("LeftThigh", "LTHI", "LKNE")], {"LeftThigh"})
    (True, False)
    """
    by_segment = {p.segment: {m.label for m in p.labels.values()} for p in placed}
    return all({mirror(label) for label in labels} == by_segment[mirror(seg)] if mirror(seg) in by_segment
               else seg not in paired for seg, labels in by_segment.items() if mirror(seg) != seg)


def by_neighbours(X, art, segments, figure, ms, placed, scale):
    """Segments no joint centre lets a set place, placed by their markers' distances to the markers
    already placed on the segments they join (a walk's elbow and shoulder centres lie anywhere
    along their axes, yet an upper arm's elbow marker stays nearer the forearm's markers than its
    other one): the assignment whose median distances to those markers and among its own lie
    within PLACEMENT_NEIGHBOUR_RMS of the set's at rest, at ``scale``, and PLACEMENT_CONTRAST
    times nearer than any other; repeated while one places another's neighbour.

    Parameters
    ----------
    X : (f, M, 3) ndarray
        The found markers over sampled frames, world metres.
    art : Articulation
    segments : dict
        {cluster: figure segment name}.
    figure : Figure
    ms : MarkerSet
        The set the others were placed as.
    placed : list of Placed
    scale : float
        The subject's size over the figure's.

    Returns
    -------
    list of Placed
        The segments placed here.
    """
    done = {p.segment: p for p in placed}
    added = []
    while True:
        found = None
        for c, name in segments.items():
            on = [m for m in ms.on_segment(name) if m.position is not None]
            k = len(art.clusters[c])
            if name in done or not _assignable(k, len(on)):
                continue
            near = [done[segments[d]] for d in art.children(c) + [getattr(art.link(c), "parent", None)]
                    if segments.get(d) in done]
            columns = [m for p in near for m in p.labels]
            if not columns:
                continue
            rest = _at_rest(figure, on + [mk for p in near for mk in p.labels.values()])
            D = _distances(X[:, list(art.clusters[c]) + columns])[:k]                  # (k, k + N)
            fD = np.linalg.norm(rest[:, None] - rest[None], axis=-1)
            perms = _permutations(len(on), k)
            index = np.concatenate([perms, np.broadcast_to(np.arange(len(on), len(rest)),
                                                           (len(perms), len(columns)))], axis=1)
            pairs = [(i, j) for i in range(k) for j in range(i + 1, k + len(columns)) if np.isfinite(D[i, j])]
            if not pairs:
                continue
            a, b = np.array(pairs).T
            rms = np.sqrt(np.mean((D[a, b] - scale * fD[index[:, a], index[:, b]]) ** 2, axis=1))
            order = np.argsort(rms)
            first = rms[order[0]]
            rival = rms[order[1]] if len(order) > 1 else np.inf
            if first > tol.PLACEMENT_NEIGHBOUR_RMS or rival < tol.PLACEMENT_CONTRAST * first:
                continue
            found = Placed(name, {art.clusters[c][i]: on[j] for i, j in enumerate(perms[order[0]])}, float(first))
            break
        if found is None:
            return added
        done[found.segment] = found
        added.append(found)
