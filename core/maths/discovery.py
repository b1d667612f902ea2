"""The labels-free stage of the solve: segments, their tree and their place in the figure found
from the motion (docs/METHOD.md section 17), as the same marker set and column matching that
labels give.

Positions are world metres, +Z up, (F, M, 3), NaN where missing.
"""

import re
import weakref
from dataclasses import dataclass, field, replace

import numpy as np

from .. import tolerances as tol
from ..errors import CoreError, NoPerson  # noqa: F401  (NoPerson: raised here, kept as discovery.NoPerson)
from ..formats import axes
from ..formats import markerset as msmod
from ..model import points
from ..model.markerset import Marker, MarkerSet
from ..model.solution import LOWER_BODY, PARTS, UPPER_BODY
from . import anatomy, articulation, mapping, placement, segmentation
from .nans import nanmedian

AUTO_DESCRIPTION = "found from the motion"


@dataclass(frozen=True, eq=False)
class Discovery:
    """What the motion says of a capture's markers.

    Attributes
    ----------
    markerset : MarkerSet
        The capture's labels on the figure's segments (no positions: where on a segment a marker
        sits is not known from the motion).
    columns : dict
        {capture point index: Marker} of the first take.
    segments : dict
        {segment name: tuple of capture labels}, in figure order.
    objects : tuple of tuple of str
        The labels of each rigid body that is not the person (no joint to it).
    left_out : tuple of str
        Markers of the person's tree no segment took, and markers that move with nothing.
    unseen : tuple of str
        Markers seen in too few frames to tell.
    cost, margin : float
        The winning layout's score and how much worse the next one is (dimensionless).
    sides : str
        What decided left and right (:class:`core.maths.mapping.Mapping`).
    placed_as : dict
        {segment: marker-set name} of the segments whose markers took a bundled set's labels
        and positions (:mod:`core.maths.placement`).
    misplaced, judged : int
        Segments between two joints whose clusters lie far from their place at the figure's rest,
        of those laid (:class:`core.maths.mapping.Mapping`).
    unlaid : int
        The markers of a cluster left out that has more than any laid (0: none has).
    landmarks : dict
        {segment name: tuple of labels} of the landmarks other takes calibrated to the segments
        (:mod:`core.maths.calibration`).
    up : str
        The lab axis taken as up where the capture states none ('+Z' unless that laid the
        person with low confidence and another axis does not).
    part : str
        '' (the whole person), LOWER_BODY (the pelvis and legs alone) or UPPER_BODY (the trunk,
        head and arms alone) (:func:`discover`).
    set_aside : tuple of str
        A part's: the markers of the person's other clusters, left out.
    unlike : str
        The set whose placement, the best, reads the left and right markers unlike where no set
        places as many alike ('' where they are alike): the layout is then of low confidence.
    """

    markerset: MarkerSet
    columns: dict
    segments: dict
    objects: tuple
    left_out: tuple
    unseen: tuple
    cost: float
    margin: float
    sides: str
    placed_as: dict
    misplaced: int = 0
    judged: int = 0
    landmarks: dict = field(default_factory=dict)
    unlaid: int = 0
    up: str = "+Z"
    part: str = ""
    set_aside: tuple = ()
    unlike: str = ""

    @property
    def confidence(self):
        """'high', 'medium' or 'low' (:func:`core.maths.mapping.confidence`; 'low' where the
        placement reads the two sides unlike)."""
        if self.unlike:
            return "low"
        return mapping.confidence(self.margin, self.sides, self.misplaced, self.judged, self.unlaid)

    def summary(self):
        """One line for a report."""
        n = sum(len(v) for v in self.segments.values())
        text = (f"segments found from the motion: {n} markers on {len(self.segments)} segments "
                f"{'of the ' + self.part + ' ' if self.part else ''}"
                f"(confidence {self.confidence}; sides from {self.sides})")
        if self.placed_as:
            text += (f"; placed as {', '.join(sorted(set(self.placed_as.values())))}'s on "
                     f"{len(self.placed_as)} segments")
        if self.unlike:
            text += " (left and right read unlike, and no set places as many alike)"
        if self.up != "+Z":
            text += (f"; the lab's {self.up} taken as up (the capture states no POINT:X_SCREEN/Y_SCREEN, and with "
                     "+Z up the layout was uncertain)")
        if self.landmarks:
            text += (f"; {sum(len(v) for v in self.landmarks.values())} landmarks from other takes on "
                     f"{len(self.landmarks)} segments")
        if self.objects:
            text += "; left out " + "; ".join(f"an object of {len(o)} markers ({', '.join(o[:4])}"
                                              f"{' ...' if len(o) > 4 else ''})" for o in self.objects)
        if self.left_out:
            text += f"; {len(self.left_out)} marker(s) moving with no segment: {', '.join(self.left_out)}"
        if self.set_aside:
            text += (f"; {len(self.set_aside)} marker(s) of the rest of the person set aside: "
                     f"{', '.join(self.set_aside)}")
        return text

    def reasons(self):
        """{capture label: why it was left out} of the markers no segment took."""
        out = {label: "an object (no joint to the person)" for o in self.objects for label in o}
        out.update({label: "moves with no segment" for label in self.left_out})
        out.update({label: "seen too rarely to tell" for label in self.unseen})
        out.update({label: f"set aside: only the {self.part} was laid" for label in self.set_aside})
        return out

    def as_dict(self):
        """The found mapping as plain data (the solution's JSON ``found``)."""
        return {"segments": {k: list(v) for k, v in self.segments.items()},
                "objects": [list(o) for o in self.objects], "left_out": list(self.left_out),
                "unseen": list(self.unseen), "confidence": self.confidence, "sides": self.sides,
                "cost": self.cost, "margin": self.margin, "misplaced": self.misplaced,
                "judged": self.judged, "unlaid": self.unlaid, "up": self.up, "part": self.part,
                "set_aside": list(self.set_aside), "unlike": self.unlike,
                "placed_as": dict(self.placed_as), "landmarks": {k: list(v) for k, v in self.landmarks.items()}}

    def lines(self):
        """The mapping a person reads (:func:`lines`)."""
        return lines(self.as_dict())


def lines(found):
    """What the motion found, one line per segment, then what was left out.

    Parameters
    ----------
    found : dict
        :meth:`Discovery.as_dict` (a solution's ``found``).

    Returns
    -------
    list of str
    """
    placed, landmarks = found.get("placed_as", {}), found.get("landmarks", {})
    out = [f"{seg}: {', '.join(labels)}" + (f" (placed as {placed[seg]}'s)" if seg in placed else "")
           + (f"; landmarks from another take: {', '.join(landmarks[seg])}" if seg in landmarks else "")
           for seg, labels in found["segments"].items()]
    out += [f"object (left out): {', '.join(o)}" for o in found["objects"]]
    if found["left_out"]:
        out.append(f"moving with no segment (left out): {', '.join(found['left_out'])}")
    if found["unseen"]:
        out.append(f"seen too rarely to tell (left out): {', '.join(found['unseen'])}")
    if found.get("set_aside"):
        out.append(f"set aside, only the {found['part']} laid (left out): {', '.join(found['set_aside'])}")
    return out


def _on_the_axis(s, X, art, segments, figure):
    """The clusters with each marker on its joint's axis moved onto the segment's parent, as
    labelled sets put it (a lateral epicondyle on the knee's axis moves with thigh and shank
    alike), the segments taken from the root down: a marker whose distances to the parent's
    markers keep within SEGMENT_TIGHT, or one that lies within SEGMENT_SCATTER of the axis the
    segment turns about in its parent and keeps its distances to the parent's markers (median
    spread, under SEGMENT_LOOSE) within SEGMENT_TIGHT of as well as to its own segment's (soft
    tissue moves a knee marker against thigh and shank alike; a technical cluster's marker near the
    axis stays rigid with its cluster), while the segment's other markers move against the parent
    by more than SEGMENT_LOOSE; a segment keeps at least one marker.

    ``X`` (f, M, 3): the markers over the articulation's sampled frames, metres."""
    named = {c: figure.segment(name).index for c, name in segments.items()}
    rank = {seg.index: k for k, seg in enumerate(figure.preorder())}
    clusters = [list(c) for c in art.clusters]
    for c in sorted(segments, key=lambda c: rank[named[c]]):
        p = mapping.figure_parent(named, figure, c)
        if p is None:
            continue
        axis = _joint_axis(X, art, clusters, p, c)
        for m in list(clusters[c]):
            others = [x for x in clusters[c] if x != m]
            if not others or np.nanmax(s.spread[np.ix_(others, clusters[p])]) <= tol.SEGMENT_LOOSE:
                continue
            apart, own = nanmedian(s.spread[m, clusters[p]]), nanmedian(s.spread[m, others])
            if np.nanmax(s.spread[m, clusters[p]]) <= tol.SEGMENT_TIGHT or (
                    axis is not None and apart <= min(tol.SEGMENT_LOOSE, own + tol.SEGMENT_TIGHT)
                    and _off_axis(X[:, m], *axis) <= tol.SEGMENT_SCATTER):
                clusters[c].remove(m)
                clusters[p].append(m)
    return tuple(tuple(sorted(c)) for c in clusters)


def _joint_axis(X, art, clusters, p, c):
    """(parent frame origins (f, 3), axes (f, 3, 3), the joint centre (3,) and unit axis (3,) in
    that frame) of the joint between clusters p and c, both framed by three or more markers and
    joined in the tree; else None."""
    link = next((k for k in art.links if {k.parent, k.child} == {p, c}), None)
    if link is None or len(clusters[p]) < 3 or len(clusters[c]) < 3:
        return None
    origins, axes = articulation.own_frames(X, clusters[p])
    axis = articulation.turn_axis(axes, articulation.own_frames(X, clusters[c])[1])
    centre = anatomy.in_frame(link.centre, origins, axes)
    return None if axis is None or not np.isfinite(centre).all() else (origins, axes, centre, axis)


def _off_axis(track, origins, axes, centre, axis):
    """Metres from the axis line through ``centre`` to the marker's median place in the frame."""
    d = anatomy.in_frame(track, origins, axes) - centre
    return float(np.linalg.norm(d - (d @ axis) * axis))


def _other_up(P, art, figure, labels, found):
    """The layout with the lab's up along another axis, where +Z lays the person with low
    confidence and the capture states no axes (a Y-up lab's export without POINT:X_SCREEN /
    Y_SCREEN): of the five others, the least-cost layout that is not low; else ``found``.
    Returns (Mapping, the up axis it takes)."""
    best, up = None, "+Z"
    for axis, right in (("+Y", "+X"), ("-Y", "+X"), ("+X", "+Y"), ("-X", "+Y"), ("-Z", "+X")):
        turn = axes.screen_matrix(right, axis)
        turned = replace(art, links=tuple(replace(link, centre=link.centre @ turn.T,
                                                  axis=None if link.axis is None else link.axis @ turn.T)
                                          for link in art.links))
        other = mapping.onto_figure(P @ turn.T, turned, figure, labels)
        if other.confidence != "low" and (best is None or other.cost < best.cost):
            best, up = other, axis
    return (best, up) if best is not None else (found, "+Z")


def tokens(labels, taken=()):
    """Capture labels as marker-set labels: one word with no ``# | / = "`` or backslash
    (``r knee 1`` -> ``r_knee_1``), one repeated or among ``taken`` numbered (``RKNE_2``).

    Parameters
    ----------
    labels : sequence of str
    taken : iterable of str
        Labels already in use.

    Returns
    -------
    list of str
        One per label, unique.
    """
    seen, out = set(taken), []
    for label in labels:
        base = re.sub(r'[\s|#/="\\]+', "_", label).strip("_") or "marker"
        name, k = base, 1
        while name in seen:
            k += 1
            name = f"{base}_{k}"
        seen.add(name)
        out.append(name)
    return out


@dataclass(frozen=True, eq=False)
class _Whole:
    """A capture's markers, rigid clusters, tree and whole-figure layout: what every part of the
    person is laid from (the passes before :func:`discover` lays a part).

    P (F, M, 3) the markers, +Z up, metres; labels and cols their labels and point columns; spreads
    (:class:`core.maths.segmentation.Spreads`); clusters, unseen, art (Articulation), found
    (Mapping) and up as :class:`Discovery` names them."""

    P: np.ndarray
    labels: list
    cols: list
    spreads: object
    clusters: tuple
    unseen: tuple
    art: object
    found: object
    up: str


# capture -> (figure, _Whole) of the last whole layout found in it: a solve that lays a part alone
# after the whole (skeleton's 'auto') lays it from the same tree. Captures and figures are frozen
# and compared by identity; an entry goes with its capture.
_WHOLES = weakref.WeakKeyDictionary()


def _whole(capture, figure, source):
    """The capture's :class:`_Whole` (once per capture and figure). Raises NoPerson as
    :func:`discover` says."""
    cached = _WHOLES.get(capture)
    if cached is not None and cached[0] is figure:
        return cached[1]
    cols = [i for i, k in enumerate(capture.point_kinds) if k == points.MARKER]
    if not cols:
        raise NoPerson(f"{source}: no markers to find segments in ({len(capture.labels)} points, none a marker)")
    lab, _ = axes.capture_matrix(capture.parameters)       # the floor and the standing pose need +Z up
    P = capture.positions[:, cols] @ lab.T
    labels = [capture.labels[i] for i in cols]
    s = segmentation.spreads(P)
    try:
        segmentation.check_motion(P, s)
        clusters = segmentation.rigid_clusters(P, s)
        art = articulation.articulate(P, clusters)
        found = mapping.onto_figure(P, art, figure, labels)
    except CoreError as exc:            # no motion, no rigid cluster of three, no trunk to frame
        raise NoPerson(f"{source}: no person found: {exc}") from None
    clustered = {m for c in clusters for m in c}
    unseen = tuple(labels[m] for m in range(len(cols)) if m not in clustered)
    point = capture.parameters.get("POINT", {})
    up = "+Z"
    if found.confidence == "low" and "X_SCREEN" not in point and "Y_SCREEN" not in point:
        found, up = _other_up(P, art, figure, labels, found)
    whole = _Whole(P, labels, cols, s, clusters, unseen, art, found, up)
    _WHOLES[capture] = (figure, whole)
    return whole


def discover(capture, figure, name=None, candidates=None, part=""):
    """Find a capture's segments, their tree and their place in the figure from the motion.

    Parameters
    ----------
    capture : Capture
        Positions (F, M, 3) world metres, +Z up, NaN in gaps.
    figure : Figure
    name : str or None
        The marker set's name (default: the capture file's stem + '_auto').
    candidates : sequence of MarkerSet or None
        Sets whose placement the found markers may take (default: the bundled sets).
    part : str
        '' the whole person; LOWER_BODY the clusters the whole layout lays on the pelvis and legs
        (:func:`part_segments`), laid again without the rest: where arms and head barely move against
        the trunk (a walk) and their segments cannot be told apart, the legs still can; UPPER_BODY
        the clusters laid on the trunk, head and arms alone (:func:`part_segments`), the figure's
        pelvis and legs taking none: an upper-body study (a seated subject, no leg markers), whose
        head the whole figure could as well lay on a pelvis.

    Returns
    -------
    Discovery

    Raises
    ------
    NoPerson
        No markers; markers that do not move (:class:`core.maths.segmentation.NoMotion`'s
        reason); no rigid cluster of three markers; fewer than MIN_PERSON_SEGMENTS segments laid;
        LOWER_BODY: a pelvis or leg segment the whole layout leaves empty, or a layout of the legs
        alone that differs from the whole one's; UPPER_BODY: no cluster on the trunk, or a layout
        that differs without the clusters it leaves out; a part: no cluster of its own of three
        markers to frame its trunk, no bundled set places its left and right alike where the best
        does not, or none places a segment it lays between two joints (where the motion alone
        would decide those joints: a walk's arms).
    """
    source = capture.file_name or "the capture"
    whole = _whole(capture, figure, source)
    P, labels, cols, s, clusters, unseen, art, found, up = (
        whole.P, whole.labels, whole.cols, whole.spreads, whole.clusters, whole.unseen, whole.art, whole.found,
        whole.up)
    sets = [ms for ms in (candidates if candidates is not None else msmod.bundled()) if ms.figure in ("", figure.name)]
    aside = ()
    if part in PARTS:
        person = art.trees[0]
        try:
            art, found = (_lower_body if part == LOWER_BODY else _upper_body)(P, art, found, figure, labels, source)
        except NoPerson:
            raise
        except CoreError as exc:
            raise NoPerson(f"{source}: no {part} found: {exc}") from None
        aside = tuple(labels[m] for c in person if c not in art.trees[0] for m in art.clusters[c])
    elif part:
        raise CoreError(f"part must be '', {LOWER_BODY!r} or {UPPER_BODY!r}, not {part!r}")
    if len(found.segments) < tol.MIN_PERSON_SEGMENTS:
        raise NoPerson(f"{source}: no person found: the motion joins {len(found.segments)} segment(s) of "
                       f"figure {figure.name!r}, a person needs {tol.MIN_PERSON_SEGMENTS} (markers in "
                       f"{len(clusters)} rigid clusters)")
    art = replace(art, clusters=_on_the_axis(s, P[art.frames], art, found.segments, figure))
    placed_by, placed, unlike = _alike_placement(P[art.frames], art, found.segments, figure, sets)
    if part and unlike:
        raise NoPerson(f"{source}: no {part} found: its placement as {unlike}'s lays the left and right "
                       "markers unlike, and no set places as many alike")
    laid, placed_on = set(found.segments.values()), {p.segment for p in placed}
    bare = [seg.name for seg in figure.segments if seg.children and seg.name in laid - placed_on]
    if part and bare:
        raise NoPerson(f"{source}: no {part} found: no set places the markers of its {', '.join(bare)}, "
                       "which its joints' anatomy hangs on")
    transferred = {m: marker for p in placed for m, marker in p.labels.items()}
    taken = {marker.label for marker in transferred.values()}
    unique = tokens(labels, taken)
    order = {s.name: s.index for s in figure.segments}
    by_segment = {}
    for c, seg in found.segments.items():
        by_segment.setdefault(seg, []).extend(sorted(art.clusters[c]))
    markers, columns, segments = [], {}, {}
    for seg in sorted(by_segment, key=order.get):
        segments[seg] = tuple(labels[m] for m in by_segment[seg])
        for m in by_segment[seg]:
            marker = transferred.get(m) or Marker(unique[m], seg, None, AUTO_DESCRIPTION)
            markers.append(marker)
            columns[cols[m]] = marker
    objects = tuple(tuple(labels[m] for c in tree for m in art.clusters[c]) for tree in art.trees[1:]
                    if sum(len(art.clusters[c]) for c in tree) >= 2)
    lone = [labels[m] for tree in art.trees[1:] for c in tree for m in art.clusters[c]
            if sum(len(art.clusters[x]) for x in tree) < 2]
    left_out = tuple(labels[m] for c in found.left_out for m in art.clusters[c]) + tuple(lone)
    stem = source.rsplit(".", 1)[0] or "capture"
    description = f"{AUTO_DESCRIPTION} of {source}"
    if placed_by is not None:
        description += f"; {len(transferred)} markers placed as {placed_by.name}'s"
    ms = MarkerSet(name=name or f"{stem}_auto", markers=tuple(markers), figure=figure.name, description=description,
                   priors=placed_by.priors if placed_by is not None else ())
    placed_as = {p.segment: placed_by.name for p in placed}
    return Discovery(ms, columns, segments, objects, left_out, unseen, found.cost, found.margin, found.sides,
                     placed_as, found.misplaced, found.judged, up=up, unlaid=found.unlaid, part=part,
                     set_aside=aside, unlike=unlike)


def _alike_placement(X, art, segments, figure, sets):
    """The placement, (MarkerSet or None, [Placed], unlike): the best set's where it places left and
    right alike (each segment between two joints laid on both sides, :func:`core.maths.placement.
    mirrored`), else, of the sets that alone place as many markers alike, the one that misfits
    least; else the best set's, ``unlike`` its name ('' otherwise). Two markers and two joints cannot
    tell a lateral knee marker from a medial one in a set that has both (and placing with every set
    at once leaves a set the segments another places)."""
    laid = set(segments.values())
    paired = {name for name in laid if figure.segment(name).children and mapping.mirror(name) in laid}
    count = lambda placed: sum(len(p.labels) for p in placed)       # noqa: E731
    cache = {}
    by, placed = placement.place(X, art, segments, figure, sets, cache)
    if placement.mirrored(placed, paired):
        return by, placed, ""
    alike = [(count(p), -sum(x.rms for x in p), k, b, p) for k, (b, p) in
             enumerate(placement.place(X, art, segments, figure, [ms], cache) for ms in sets)
             if b is not None and count(p) >= count(placed) and placement.mirrored(p, paired)]
    if not alike:
        return by, placed, by.name
    return (*max(alike)[3:], "")


def part_segments(figure, part):
    """The figure's segments of a part of the person: LOWER_BODY its root segment and the subtrees
    of the root's children that come in left/right pairs (the pelvis and legs); UPPER_BODY the
    subtrees of the root's children that have no twin (the chest, head and arms, for a figure
    rooted at the pelvis).

    Parameters
    ----------
    figure : Figure
    part : {LOWER_BODY, UPPER_BODY}

    Returns
    -------
    set of int
        Segment indices (UPPER_BODY: closed under children).

    Raises
    ------
    CoreError
        Another part.
    """
    if part not in PARTS:
        raise CoreError(f"part must be {LOWER_BODY!r} or {UPPER_BODY!r}, not {part!r}")
    if part == LOWER_BODY:
        return {figure.root.index} | _subtrees(figure, paired=True)
    return _subtrees(figure, paired=False)


def _subtrees(figure, paired):
    """The segments of the subtrees of the root's children that have (``paired``) or lack a
    left/right twin."""
    names = {seg.name for seg in figure.segments}
    out = set()
    stack = [c for c in figure.root.children if mapping.has_mirror(figure.segments[c].name, names) == paired]
    while stack:
        k = stack.pop()
        out.add(k)
        stack.extend(figure.segments[k].children)
    return out


def _lower_body(P, art, found, figure, labels, source):
    """The person's tree cut to the clusters ``found`` lays on the pelvis and legs (joined to the
    pelvis's cluster through them), laid again: (Articulation, Mapping), the clusters cut away
    set aside. Raises NoPerson where a pelvis or leg segment between two joints has no cluster or the
    legs alone lay otherwise."""
    lower = part_segments(figure, LOWER_BODY)
    index = {seg.name: seg.index for seg in figure.segments}
    on = {c: index[name] for c, name in found.segments.items()}
    empty = sorted(figure.segments[s].name for s in lower
                   if figure.segments[s].children and s not in on.values())
    if empty:
        raise NoPerson(f"{source}: no lower body found: the motion lays no cluster on {', '.join(empty)}")
    keep = {next(c for c, s in on.items() if s == figure.root.index)}
    grown = True
    while grown:
        grown = False
        for link in art.links:
            for a, b in ((link.parent, link.child), (link.child, link.parent)):
                if a in keep and b not in keep and on.get(b) in lower:
                    keep.add(b)
                    grown = True
    cut = replace(art, trees=(tuple(c for c in art.trees[0] if c in keep),) + art.trees[1:])
    again = mapping.onto_figure(P, cut, figure, labels)
    if again.segments != {c: found.segments[c] for c in keep}:
        raise NoPerson(f"{source}: no lower body found: without the rest of the person its clusters lay "
                       "otherwise")
    return cut, again


def _upper_body(P, art, found, figure, labels, source):
    """The person's tree laid on the trunk, head and arms alone, cut to the clusters that layout
    lays and those between them, laid again: (Articulation, Mapping), the clusters cut away set
    aside. ``found`` (the whole layout) is not used: it may lay a head on the pelvis. Raises
    NoPerson where the figure has no upper body, no cluster lies on its trunk, or the cut tree
    lays otherwise."""
    upper = part_segments(figure, UPPER_BODY)
    if not upper:
        raise NoPerson(f"{source}: no upper body found: figure {figure.name!r} has no segment above its pelvis")
    again = mapping.onto_figure(P, art, figure, labels, within=upper)
    trunks = sorted(figure.segments[k].name for k in figure.root.children
                    if k in upper and figure.segments[k].joint.rotations)
    empty = [name for name in trunks if name not in again.segments.values()]
    if empty:
        raise NoPerson(f"{source}: no upper body found: the motion lays no cluster on {', '.join(empty)}")
    keep = _spanning(art, art.trees[0], set(again.segments))
    cut = replace(art, trees=(tuple(c for c in art.trees[0] if c in keep),) + art.trees[1:])
    relaid = mapping.onto_figure(P, cut, figure, labels, within=upper)
    if relaid.segments != again.segments:
        raise NoPerson(f"{source}: no upper body found: without the clusters it leaves out its clusters lay "
                       "otherwise")
    return cut, relaid


def _spanning(art, tree, laid):
    """The clusters of ``tree`` on the paths between the ``laid`` ones (a scapula between a chest
    and an upper arm): the tree with every branch that holds no laid cluster pruned."""
    adjacency = mapping.adjacency(art, tree)
    keep = set(tree)
    leaves = [c for c in keep if len(adjacency[c]) <= 1 and c not in laid]
    while leaves:
        c = leaves.pop()
        keep.discard(c)
        for k in adjacency[c]:
            if k in keep and k not in laid and sum(x in keep for x in adjacency[k]) <= 1:
                leaves.append(k)
    return keep
