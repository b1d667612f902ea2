"""The person's tree of clusters onto the figure's tree (docs/METHOD.md section 17).

By topology and geometry: every way of laying the figure's segments on the clusters (a segment on
a cluster, a segment with no cluster that its children pass through, as the neck between chest and
head, a cluster between two segments that the figure lacks, as a scapula between chest and upper
arm, or a branch of the figure missing from the capture, as the arms of a lower-body set) is
scored by how far each cluster's median height above the floor and distance from the trunk's
vertical (in the trunk's frame), over the person's size against the figure's (a few sizes tried,
each costing as unlikely as people of that size are), lie from its segment's at the figure's rest, capped so that the
topology decides where the pose misleads, plus a penalty per segment left empty or missing and per
cluster left out; the least score wins. A segment whose joint does not turn (a fixed neck) takes no
cluster: a cluster joined by a moving joint is not on it. Sides come last: a knee or elbow flexes
one way only, so a limb's bone, the way its child swings and its offset from the midline have the
handedness of its side (compared with the figure's at mid-range); a pair whose two limbs
contradict each other there (arms that barely flex in a walk) takes the body's left from the pairs
whose limbs agree; without a hinge, left is up x
forward, forward from where the feet point, else the forearms, else where the subject walks;
labels that name sides are evidence where the geometry has none, and the report says which decided.

Positions are world metres, +Z up, (F, M, 3), NaN where missing.
"""

import re
from dataclasses import dataclass

import numpy as np

from .. import tolerances as tol
from ..errors import CoreError
from .frames import best_triple, cluster_frames
from .nans import nanmedian, nanpercentile
from .rotations import rotvec_to_matrix


@dataclass(frozen=True, eq=False)
class Mapping:
    """Clusters laid on figure segments.

    Attributes
    ----------
    segments : dict
        {cluster index: figure segment name}.
    cost : float
        The winning layout's score (dimensionless).
    margin : float
        How much worse the next layout is (0: a tie).
    misplaced : int
        Clusters of the layout on segments between two joints (not hands, feet, a head) lying
        beyond PLACE_CAP of their segment's place at the figure's rest (at the layout's scale):
        where most do, the pose, not the geometry, laid them.
    judged : int
        The layout's clusters on segments between two joints.
    sides : str
        What decided left and right: 'hinges', 'feet', 'forearms', 'walking', 'labels' or 'none',
        joined by '+' where limbs differ.
    left_out : dict
        {cluster index: reason} of the person's clusters no segment took.
    unlaid : int
        The markers of a cluster left out that has more than any cluster laid (0 if none has):
        a layout without the person's largest rigid piece has not found the body.
    """

    segments: dict
    cost: float
    margin: float
    sides: str
    left_out: dict
    misplaced: int = 0
    judged: int = 0
    unlaid: int = 0

    @property
    def confidence(self):
        """:func:`confidence` of this layout."""
        return confidence(self.margin, self.sides, self.misplaced, self.judged, self.unlaid)


def mostly_misplaced(misplaced, judged):
    """Whether over MISPLACED_SHARE of the ``judged`` segments laid between two joints have
    clusters far from their place (``misplaced`` of them): then the topology alone laid them.

    Parameters
    ----------
    misplaced, judged : int

    Returns
    -------
    bool
    """
    return misplaced > tol.MISPLACED_SHARE * judged


def confidence(margin, sides, misplaced, judged, unlaid=0):
    """'high', 'medium' or 'low': 'low' where over MISPLACED_SHARE of the ``judged`` clusters on
    segments between two joints lie far from their place (``misplaced`` of them: then the topology
    alone laid them), the layout leaves out a cluster larger than any it lays (``unlaid``
    markers), or nothing told a limb's left from its right, or the layout lays no limb (``sides``
    'none', alone or joined: a chain of three clusters is then as much an arm as a trunk), else
    from the ``margin`` to the next layout and what decided the ``sides``.

    Parameters
    ----------
    margin : float
    sides : str
    misplaced, judged : int
    unlaid : int

    Returns
    -------
    str
    """
    if mostly_misplaced(misplaced, judged) or unlaid or "none" in sides.split("+"):
        return "low"
    if margin >= tol.CONFIDENT_MARGIN and sides != "labels":
        return "high"
    return "medium" if margin >= tol.CONFIDENT_MARGIN / 4 else "low"


def _words(name):
    return {"Left": "Right", "Right": "Left"}.get(name, name)


def mirror(name):
    """A segment name with Left and Right (and a leading L/R before a capital) swapped.

    Parameters
    ----------
    name : str

    Returns
    -------
    str

    Examples
    --------
    >>> mirror("LeftThigh"), mirror("RightHand"), mirror("Chest")
    ('RightThigh', 'LeftHand', 'Chest')
    """
    swapped = re.sub(r"Left|Right", lambda m: _words(m.group(0)), name)
    if swapped != name:
        return swapped
    return re.sub(r"^([LR])(?=[A-Z_.])", lambda m: "R" if m.group(1) == "L" else "L", name)


def has_mirror(name, names):
    """Whether a segment ``name`` has a left/right twin among ``names`` (a limb's segment).

    Parameters
    ----------
    name : str
    names : collection of str

    Returns
    -------
    bool
    """
    return mirror(name) != name and mirror(name) in names


def _figure_places(figure):
    """Per segment (height m, distance from the root's vertical m) at rest: the middle of its joint
    and its first child's, or for a leaf LEAF_REACH beyond its joint away from its parent's."""
    root = figure.root.joint.center
    places = {}
    for seg in figure.segments:
        j = seg.joint.center
        if seg.children:
            p = (j + figure.segments[seg.children[0]].joint.center) / 2
        elif seg.parent is not None:
            d = j - figure.segments[seg.parent].joint.center
            p = j + tol.LEAF_REACH * d / max(np.linalg.norm(d), 1e-9)
        else:
            p = j
        places[seg.index] = (float(p[2]), float(np.hypot(*(p[:2] - root[:2]))))
    return places


def _centroids(X, clusters):
    """(f, C, 3) each cluster's marker mean per sampled frame (NaN where none is seen)."""
    out = np.full((len(X), len(clusters), 3), np.nan)
    for c, members in enumerate(clusters):
        seen = np.isfinite(X[:, list(members)]).all(axis=2)
        total = np.where(seen[..., None], X[:, list(members)], 0.0).sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            out[:, c] = total / seen.sum(axis=1)[:, None]
    return out


@dataclass(frozen=True, eq=False)
class _Body:
    """The person at a standstill in the trunk cluster's frame: medians over the sampled frames.

    trunk the framed cluster at the tree's centre (:func:`_centre`), whose frame this is; place
    (C, 3) each cluster's mean, swing {(a, b): (3,)} cluster b's mean from the centre of its
    joint with a, up (3,) the world's up, in that frame, metres; centroids (f, C, 3) each
    cluster's mean per sampled frame, world metres."""

    trunk: int
    centroids: np.ndarray
    place: np.ndarray
    swing: dict
    up: np.ndarray
    floor: float
    travel: np.ndarray


def adjacency(art, tree):
    """The joints of a tree of clusters.

    Parameters
    ----------
    art : Articulation
    tree : sequence of int
        Cluster indices of one of ``art.trees``.

    Returns
    -------
    dict
        {cluster: [clusters joined to it within ``tree``]}.
    """
    members = set(tree)
    adjacency = {c: [] for c in tree}
    for link in art.links:
        if link.parent in members and link.child in members:
            adjacency[link.parent].append(link.child)
            adjacency[link.child].append(link.parent)
    return adjacency


def _centre(art, tree):
    """The cluster of ``tree`` framed by three or more markers with fewest joints to its farthest
    cluster (of those, the one with most markers): a pelvis or chest, where the tree's largest
    cluster may be a limb's."""
    joined = adjacency(art, tree)

    def eccentricity(c):
        depth, level, seen = 0, [c], {c}
        while level:
            level = [k for x in level for k in joined[x] if k not in seen]
            seen.update(level)
            depth += bool(level)
        return depth

    framed = [c for c in tree if len(art.clusters[c]) >= 3] or [tree[0]]
    return min(framed, key=lambda c: (eccentricity(c), -len(art.clusters[c]), tree.index(c)))


def _body(X, art, tree):
    clusters = art.clusters
    root = _centre(art, tree)
    if len(clusters[root]) < 3:
        raise CoreError("no cluster of three or more markers frames the trunk")
    tracks = X[:, list(clusters[root])].transpose(1, 0, 2)
    origins, axes, _ = cluster_frames(tracks, best_triple(tracks))
    local = lambda p: np.einsum("fji,f...j->f...i", axes, p - origins.reshape(-1, *([1] * (p.ndim - 2)), 3))  # noqa: E731
    world = _centroids(X, clusters)
    with np.errstate(invalid="ignore"):
        cent = local(world)
        place = nanmedian(cent, axis=0)
        swing = {}
        for link in art.links:
            for a, b in ((link.parent, link.child), (link.child, link.parent)):
                swing[a, b] = nanmedian(cent[:, b] - local(link.centre), axis=0)
        up = nanmedian(axes[:, 2, :], axis=0)
        up /= np.linalg.norm(up)
        members = [m for c in tree for m in clusters[c]]
        floor = min(0.0, float(nanpercentile(X[:, members, 2], tol.FLOOR_PERCENTILE)))
        trunk_height = float(nanmedian(world[:, root, 2])) - floor
        floor = float(place[root] @ up) - trunk_height                  # the floor's height in the trunk frame
        fin = np.isfinite(origins).all(axis=1)
        travel = np.zeros(3)
        if fin.sum() >= 2:
            step = origins[fin][-1] - origins[fin][0]
            step[2] = 0.0
            if np.linalg.norm(step) > tol.WALK_TRAVEL:
                travel = nanmedian(np.einsum("fji,j->fi", axes[fin], step / np.linalg.norm(step)), axis=0)
    return _Body(root, world, place, swing, up, floor, travel)


def _data_places(body, tree, scale=1.0):
    """Per cluster of ``tree`` (height above the floor, distance from the trunk's vertical), metres
    divided by ``scale`` (the person's size over the figure's): in the trunk's frame, the trunk at
    its median height above the lab's floor (z = 0, or the person's lowest markers where they are
    lower), so that a capture without feet keeps its heights."""
    places = {}
    for c in tree:
        p = body.place[c] - body.place[body.trunk]
        h = float(body.place[c] @ body.up - body.floor)
        places[c] = (h / scale, float(np.linalg.norm(p - (p @ body.up) * body.up)) / scale)
    return places


def _place_cost(figure_place, data_place):
    """A cluster's (height, distance from the trunk's vertical) against its segment's at rest: the
    squared distance over PLACE_SCALE^2, at most PLACE_CAP."""
    (hf, rf), (hd, rd) = figure_place, data_place
    return min(((hf - hd) ** 2 + (rf - rd) ** 2) / tol.PLACE_SCALE ** 2, tol.PLACE_CAP)


class _Layout:
    """The recursive search: best(s, c, up) lays figure segment ``s`` on cluster ``c`` entered from
    cluster ``up``, returning (score, ((cluster, segment index), ...)). ``bones`` {(up, c, d): (length m,
    standard error m)} are the found distances between the centres of cluster c's joints with up
    and d, over the person's size; a limb's segment (one with a mirror image) laid on c whose child
    segment lies on d scores how far that length lies from the figure's between their joints (a
    trunk's joints are not points: a spine bends over its length)."""

    def __init__(self, figure, adjacency, fplace, dplace, bones=None):
        self.figure, self.adj, self.fplace, self.dplace = figure, adjacency, fplace, dplace
        self.bones = bones or {}
        names = {seg.name for seg in figure.segments}
        self.limb = [has_mirror(seg.name, names) for seg in figure.segments]
        joints = np.array([seg.joint.center for seg in figure.segments])
        self.lengths = np.linalg.norm(joints[:, None] - joints[None], axis=-1)
        self.turns = [bool(seg.joint.rotations) for seg in figure.segments]
        self.memo, self.assigned, self.sizes, self.subtrees = {}, {}, {}, {}

    def geo(self, s, c):
        return _place_cost(self.fplace[s], self.dplace[c])

    def bone(self, entry, s, d):
        """Cost of the bone from the joint of limb segment ``entry[1]`` (None: not a limb's), laid
        on cluster ``entry[0][1]`` entered from ``entry[0][0]``, to segment ``s``'s joint laid on
        cluster ``d``."""
        (up, c), s_c = entry
        found = self.bones.get((up, c, d)) if s_c is not None else None
        if found is None:
            return 0.0
        length, error = found
        figure_length = self.lengths[s_c, s]
        z2 = (length - figure_length) ** 2 / ((tol.BONE_SPREAD * figure_length) ** 2 + error ** 2)
        return min(max(z2 - tol.BONE_FREE ** 2, 0.0), tol.BONE_CAP)

    def subtree(self, s):
        if s not in self.subtrees:
            self.subtrees[s] = 1 + sum(self.subtree(k) for k in self.figure.segments[s].children)
        return self.subtrees[s]

    def data_size(self, c, up):
        if (c, up) not in self.sizes:
            self.sizes[c, up] = 1 + sum(self.data_size(k, c) for k in self.adj[c] if k != up)
        return self.sizes[c, up]

    def best(self, s, c, up):
        key = (s, c, up)
        if key not in self.memo:
            rest, chosen = self.assign(tuple(self.figure.segments[s].children),
                                       tuple(k for k in self.adj[c] if k != up),
                                       ((up, c), s if self.limb[s] else None))
            self.memo[key] = (self.geo(s, c) + rest, ((c, s),) + chosen)
        return self.memo[key]

    def assign(self, slots, data, entry):
        """Lay figure segments ``slots`` on clusters ``data`` (children of cluster ``entry[0][1]``,
        which holds limb segment ``entry[1]``, or None for another)."""
        key = (slots, data, entry)
        if key not in self.assigned:
            self.assigned[key] = self._assign(slots, data, entry)
        return self.assigned[key]

    def _assign(self, slots, data, entry):
        c = entry[0][1]
        if not slots:
            return sum(tol.EXTRA_CLUSTER * self.data_size(d, c) for d in data), ()
        s, others = slots[0], slots[1:]
        options = [(tol.MISSING_SEGMENT + tol.MISSING_BELOW * (self.subtree(s) - 1), (), data, others)]
        kids = tuple(self.figure.segments[s].children)
        if kids:
            empty = tol.MISSING_SEGMENT if self.turns[s] else tol.EMPTY_SEGMENT
            options.append((empty, (), data, kids + others))
        for d in data if self.turns[s] else ():
            left = tuple(x for x in data if x != d)
            score, chosen = self.best(s, d, c)
            options.append((score + self.bone(entry, s, d), chosen, left, others))
            for g in self.adj[d]:                    # d between the figure's segments (a scapula)
                if g == c:
                    continue
                score, chosen = self.best(s, g, d)
                rest = sum(self.data_size(x, d) for x in self.adj[d] if x not in (c, g))
                options.append((score + tol.BETWEEN_CLUSTER + tol.EXTRA_CLUSTER * rest, chosen, left, others))
        best = (np.inf, ())
        for score, chosen, left, slots_left in sorted(options, key=lambda o: o[0]):
            if score >= best[0]:
                break
            more, extra = self.assign(slots_left, left, entry)
            if score + more < best[0]:
                best = (score + more, chosen + extra)
        return best


def _bones(art, tree):
    """{(up, c, d): (median distance m, standard error m)} between the centres of cluster c's
    joints with its neighbours up and d in the tree, both ways; the error is the two joints'
    costs in quadrature. Joints to a lone marker are not used: its narrow arc can leave the
    centre anywhere along the arc's radius, farther than its standard error says."""
    members = set(tree)
    by_cluster = {}
    for link in art.links:
        if link.parent in members and link.child in members and min(
                len(art.clusters[link.parent]), len(art.clusters[link.child])) >= 2:
            by_cluster.setdefault(link.parent, []).append((link.child, link))
            by_cluster.setdefault(link.child, []).append((link.parent, link))
    out = {}
    for c, ends in by_cluster.items():
        for k, (a, la) in enumerate(ends):
            for b, lb in ends[k + 1:]:
                d = np.linalg.norm(la.centre - lb.centre, axis=1)
                d = d[np.isfinite(d)]
                if d.size:
                    out[a, c, b] = out[b, c, a] = (float(np.median(d)), float(np.hypot(la.cost, lb.cost)))
    return out


def _layouts(figure, art, tree, dplace, bones=None, within=None):
    """Every (score, {cluster: segment index}) worth comparing, best first; rooted at the segments
    ``within`` (default: every segment)."""
    layout = _Layout(figure, adjacency(art, tree), _figure_places(figure), dplace, bones)
    roots = range(len(figure.segments)) if within is None else within
    out = []
    for seg in (figure.segments[k] for k in sorted(roots)):
        above = len(roots) - layout.subtree(seg.index)
        for c in tree:
            score, chosen = layout.best(seg.index, c, None)
            out.append((score + tol.MISSING_SEGMENT * above, dict(chosen)))
    out.sort(key=lambda x: x[0])
    return out


def figure_parent(named, figure, c):
    """The cluster laid on the nearest figure ancestor of cluster c's segment that has one.

    Parameters
    ----------
    named : dict
        {cluster: figure segment index}.
    figure : Figure
    c : int
        A cluster of ``named``.

    Returns
    -------
    int or None
    """
    by_segment = {s: x for x, s in named.items()}
    seg = figure.segments[named[c]]
    while seg.parent is not None:
        seg = figure.segments[seg.parent]
        if seg.index in by_segment:
            return by_segment[seg.index]
    return None


def _forward(body, named, figure):
    """(3,) forward in the trunk's frame and what gave it, or (None, 'none')."""
    for word, source in (("Foot", "feet"), ("Forearm", "forearms")):
        pairs = [(figure_parent(named, figure, c), c) for c, s in named.items() if word in figure.segments[s].name]
        vs = [body.swing[pair] for pair in pairs if pair in body.swing and np.isfinite(body.swing[pair]).all()]
        if vs:
            v = np.mean(vs, axis=0)
            v -= (v @ body.up) * body.up
            if np.linalg.norm(v) > 0:
                return v / np.linalg.norm(v), source
    if np.linalg.norm(body.travel) > 0:
        v = body.travel - (body.travel @ body.up) * body.up
        return v / np.linalg.norm(v), "walking"
    return None, "none"


_SIDE = re.compile(r"^(?:[^:]*:)?\s*(L|R|left|right|l|r|gauche|droite?)(?=[^a-z]|$|[A-Z])", re.IGNORECASE)


def label_side(label):
    """+1 for a label that names the left side, -1 the right, 0 neither ('LTH1', 'r knee 1',
    'Jim:RASI', 'STYLr' -> 0: only a leading side word counts).

    Parameters
    ----------
    label : str

    Returns
    -------
    int
    """
    m = _SIDE.match(label)
    if not m:
        return 0
    word = m.group(1).lower()
    return 1 if word in ("l", "left", "gauche") else -1


def _mirror_limbs(named, figure, roots):
    """Mirror the segment of every cluster laid in the figure subtrees of segments ``roots`` (in
    place)."""
    index = {s.name: s.index for s in figure.segments}
    below, stack = set(), list(roots)
    while stack:
        s = stack.pop()
        below.add(s)
        stack += list(figure.segments[s].children)
    for c, s in list(named.items()):
        if s in below:
            named[c] = index.get(mirror(figure.segments[s].name), s)


def _limb_pairs(figure):
    """(left segment index, right segment index) at the root of each mirrored limb."""
    index = {s.name: s.index for s in figure.segments}
    pairs = []
    for seg in figure.segments:
        other = index.get(mirror(seg.name))
        if other is None or other == seg.index or not seg.name.startswith("L"):
            continue
        parent = figure.segments[seg.parent] if seg.parent is not None else None
        if parent is None or mirror(parent.name) == parent.name:
            pairs.append((seg.index, other))
    return pairs


def _hinge_turn(figure, seg):
    """For a limb's root segment: (distal, flexed) at rest in the figure, the bone's direction and
    where its child swings when its one-sided hinge is at mid-range, across the bone; or None."""
    kids = [figure.segments[k] for k in seg.children]
    hinge = next((k for k in kids if len(k.joint.rotations) == 1), None)
    if hinge is None:
        return None
    dof = hinge.joint.rotations[0]
    if not dof.lower * dof.upper >= 0 or dof.lower == dof.upper:
        return None
    end = hinge.joint.center
    nxt = figure.segments[hinge.children[0]].joint.center if hinge.children else end + (end - seg.joint.center)
    distal = (end - seg.joint.center) / np.linalg.norm(end - seg.joint.center)
    swung = rotvec_to_matrix(np.radians((dof.lower + dof.upper) / 2) * dof.axis) @ (nxt - end)
    flexed = swung - (swung @ distal) * distal
    return distal, flexed / np.linalg.norm(flexed)


def _between(art, a, b):
    """The Link joining clusters a and b either way, or None."""
    return next((k for k in art.links if {k.parent, k.child} == {a, b}), None)


def _hinge_vote(art, cent, parent, root, child, middle):
    """The handedness of a found limb (cluster ``root`` between ``parent`` and ``child`` in the
    figure's order) whose child flexes one way: the sum over frames of the lateral offset (its
    proximal joint from ``middle``) along distal x flexed, weighted by the flexion; None where a
    joint is missing."""
    hip, knee = _between(art, parent, root), _between(art, root, child)
    if hip is None or knee is None:
        return None
    knee = knee.centre
    distal = knee - hip.centre
    distal /= np.linalg.norm(distal, axis=1, keepdims=True)
    swing = cent[:, child] - knee
    flexed = swing - np.einsum("fi,fi->f", swing, distal)[:, None] * distal
    lateral = hip.centre - middle
    v = np.einsum("fi,fi->f", lateral, np.cross(distal, flexed))
    v = v[np.isfinite(v)]
    return float(np.sum(v)) if v.size else None


def _hinge_child(named, figure, c):
    """The cluster laid on the child of cluster c's segment whose joint is a one-sided hinge."""
    by_segment = {s: x for x, s in named.items()}
    kids = [k for k in figure.segments[named[c]].children if len(figure.segments[k].joint.rotations) == 1]
    return next((by_segment[k] for k in kids if k in by_segment), None)


def _laid_in(by_segment, figure, seg):
    """The cluster laid on segment ``seg`` or, where it has none, on the nearest segment below it
    (an arm found as one cluster laid on the forearm); None where the limb has none."""
    level = [seg]
    while level:
        laid = [by_segment[s] for s in level if s in by_segment]
        if laid:
            return laid[0]
        level = [k for s in level for k in figure.segments[s].children]
    return None


def _pair_hinge_votes(body, art, named, figure, left_seg, right_seg, a, b):
    """Each limb's hinge vote for a left/right pair, signed so that a positive vote keeps the limb
    where it lies (the left limb on ``left_seg``): a list of floats, empty where no limb has a
    one-sided hinge with both its joints found."""
    turn = _hinge_turn(figure, figure.segments[left_seg])
    if turn is None:
        return []
    distal, flexed = turn
    fig_side = np.sign((figure.segments[left_seg].joint.center - figure.segments[right_seg].joint.center)
                       @ np.cross(distal, flexed))
    cent = body.centroids
    limbs = [(c, sign, figure_parent(named, figure, c), _hinge_child(named, figure, c))
             for c, sign in ((a, 1), (b, -1)) if c is not None]
    ends = [_between(art, p, c) for c, _, p, _ in limbs]
    ends = [e.centre for e in ends if e is not None]
    middle = np.mean(ends, axis=0) if len(ends) == 2 else cent[:, body.trunk]
    votes = [(_hinge_vote(art, cent, p, c, k, middle), sign) for c, sign, p, k in limbs]
    return [v * sign * fig_side for v, sign in votes if v is not None and v != 0]


def _decide_sides(body, art, named, figure, labels):
    """Put each limb on its side (in place); returns what decided: 'hinges' (knees and elbows
    flex one way), 'feet', 'forearms' or 'walking' (left is up x forward), 'labels' or 'none'.

    A pair whose two limbs' hinges agree decides by them. Where they contradict each other (an arm
    that barely flexes while walking), the pair takes the body's left from the pairs that agreed:
    the limb on the same side as their left limbs is the left one."""
    clusters = art.clusters
    forward, source = _forward(body, named, figure)
    by_segment = {s: c for c, s in named.items()}
    ref = body.place[body.trunk]
    found = [(ls, rs, _laid_in(by_segment, figure, ls), _laid_in(by_segment, figure, rs))
             for ls, rs in _limb_pairs(figure)]
    found = [(ls, rs, a, b, _pair_hinge_votes(body, art, named, figure, ls, rs, by_segment.get(ls),
                                              by_segment.get(rs)))
             for ls, rs, a, b in found if a is not None or b is not None]
    agreed = lambda v: len(v) == 2 and v[0] * v[1] > 0                                     # noqa: E731
    left = np.zeros(3)
    for _, _, a, b, votes in found:
        if a is not None and b is not None and agreed(votes):
            left += np.sign(sum(votes)) * (body.place[a] - body.place[b])
    left -= (left @ body.up) * body.up
    used = set()
    for left_seg, right_seg, a, b, votes in found:
        vote = np.nan
        lateral = (body.place[a] if a is not None else ref) - (body.place[b] if b is not None else ref)
        if votes and (agreed(votes) or len(votes) == 1 or not np.linalg.norm(left) > 0):
            vote = float(sum(votes))
        elif np.linalg.norm(left) > 0:
            vote = float(lateral @ left)
        if np.isfinite(vote) and vote != 0.0:
            used.add("hinges")
        if not np.isfinite(vote) and forward is not None:
            vote = float(lateral @ np.cross(body.up, forward))
            used.add(source)
        if not np.isfinite(vote) or vote == 0.0:
            vote = float(sum(label_side(labels[m]) for m in (clusters[a] if a is not None else ()))
                         - sum(label_side(labels[m]) for m in (clusters[b] if b is not None else ())))
            used.add("labels" if vote else "none")
        if vote < 0:
            _mirror_limbs(named, figure, (left_seg, right_seg))
    return "+".join(sorted(used)) or "none"


def _sized_layouts(figure, art, tree, body, within=None):
    """Every layout worth comparing at the person's likeliest size, best first, as (score,
    {cluster: segment index}, the clusters' places at its scale): each layout at its best scale of
    STATURE_SCALES, plus that scale's cost, the scales tried from the one nearest the figure's own
    size outwards while the best score improves; rooted ``within`` (:func:`_layouts`)."""
    bones, best, tried = _bones(art, tree), {}, {}
    scales = sorted(tol.STATURE_SCALES)

    def score(k):
        if k not in tried:
            scale = scales[k]
            size = (np.log(scale) / tol.STATURE_SD) ** 2
            scaled = {key: (length / scale, error / scale) for key, (length, error) in bones.items()}
            places = _data_places(body, tree, scale)
            layouts = _layouts(figure, art, tree, places, scaled, within)
            for total, chosen in layouts:
                key = tuple(sorted(chosen.items()))
                if total + size < best.get(key, (np.inf,))[0]:
                    best[key] = (total + size, chosen, places)
            tried[k] = layouts[0][0] + size if layouts else np.inf
        return tried[k]

    start = int(np.argmin(np.abs(np.log(scales))))
    score(start)
    for step in (-1, 1):
        k = start + step
        while 0 <= k < len(scales) and score(k) < score(k - step):
            k += step
    return sorted(best.values(), key=lambda x: x[0])


def _misplaced(figure, chosen, places):
    """(how many, of how many) clusters of a layout on segments between two joints lie beyond
    PLACE_CAP of their segment's place at rest (a leaf's place is a guess, LEAF_REACH beyond its
    joint, and hands and feet sweep far)."""
    fplace = _figure_places(figure)
    judged = [(c, s) for c, s in chosen.items() if figure.segments[s].children]
    return sum(_place_cost(fplace[s], places[c]) >= tol.PLACE_CAP for c, s in judged), len(judged)


def _sideless(figure, chosen):
    """A layout ({cluster: segment index}) with left and right not told apart: its mirror image is
    the same layout, whose sides :func:`_decide_sides` decides after."""
    names = [seg.name for seg in figure.segments]
    return {c: frozenset((names[s], mirror(names[s]))) for c, s in chosen.items()}


def onto_figure(positions, art, figure, labels, within=None):
    """Lay the person's clusters on the figure's segments.

    Parameters
    ----------
    positions : (F, M, 3) array_like
        World metres, +Z up.
    art : Articulation
    figure : Figure
    labels : sequence of str
        The capture's labels (evidence for sides only).
    within : set of int or None
        Segment indices, closed under children (whole subtrees of the figure): the part of the
        figure the clusters may lie on (the trunk, head and arms of an upper-body study); None the
        whole figure.

    Returns
    -------
    Mapping

    Raises
    ------
    CoreError
        No cluster of the tree has three markers to frame the trunk; no layout lays a segment on
        any cluster; ``within`` holds a segment without its children.
    """
    if within is not None:
        within = set(within)
        open_ = sorted(figure.segments[k].name for k in within
                       if not set(figure.segments[k].children) <= within)
        if open_:
            raise CoreError(f"within must hold whole subtrees of the figure: {', '.join(open_)} without all "
                            "its children")
    X = np.asarray(positions, np.float64)[art.frames]
    tree = art.trees[0]
    body = _body(X, art, tree)
    layouts = _sized_layouts(figure, art, tree, body, within)
    if not layouts or not layouts[0][1]:
        raise CoreError("no segment of the figure fits the clusters found")
    score, chosen, places = layouts[0]
    key = _sideless(figure, chosen)
    second = next((s for s, ch, _ in layouts[1:] if _sideless(figure, ch) != key), np.inf)
    named = dict(chosen)
    sides = _decide_sides(body, art, named, figure, labels)
    left_out = {c: "no segment of the figure fits it" for c in tree if c not in named}
    largest = max((len(art.clusters[c]) for c in left_out), default=0)
    unlaid = largest if largest > max(len(art.clusters[c]) for c in named) else 0
    return Mapping({c: figure.segments[s].name for c, s in named.items()}, float(score),
                   float(second - score), sides, left_out, *_misplaced(figure, chosen, places), unlaid)
