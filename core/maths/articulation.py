"""The tree of rigid clusters: for clusters that move against each other, the closed-form joint of
one in the other's frame (where that is poor or impossible and the other has a frame of its own,
the better of the two ways: a pelvis that barely turns in the thigh looks like a hinge there, a
lone upper-arm marker has no frame for the forearm to turn in). Its geometric residual and its
centre's standard error (a joint the motion barely turns is a poor one) are the cost of joining
them, and the skeleton is the minimum spanning tree of those costs (Prim's, docs/METHOD.md
section 17). A cluster with no joint under :data:`core.tolerances.JOINT_COST` within
``JOINT_REACH`` of both clusters' markers (or, once nothing else joins the first tree, within
``JOINT_REACH_LAST`` of one of its clusters of three or more markers) belongs to another body (a
box, a chair, a probe): it starts a tree of its own, and the trees that are not the person's are
reported and left out.

Positions are world metres, (F, M, 3), NaN where missing; frames are those of
:mod:`core.maths.frames` (columns of ``axes`` are the frame's unit axes).
"""

from dataclasses import dataclass

import numpy as np

from .. import tolerances as tol
from ..errors import CoreError
from .fit import fit_joint
from .frames import best_triple, cluster_frames, joint_frame
from .rotations import vee
from .segmentation import sample_frames


@dataclass(frozen=True, eq=False)
class Link:
    """One joint of the tree.

    Attributes
    ----------
    parent, child : int
        Cluster indices.
    centre : (f, 3) ndarray
        The joint centre in the world over the sampled frames, metres.
    cost : float
        The fit's geometric RMS residual and its centre's standard error in quadrature, metres.
    axis : (f, 3) ndarray or None
        The fit's least-moved axis in the world over the same frames, unit (a hinge's axis; a ball's
        least-determined direction). None where not known.
    """

    parent: int
    child: int
    centre: np.ndarray
    cost: float
    axis: object = None


@dataclass(frozen=True, eq=False)
class Articulation:
    """Rigid clusters joined into trees.

    Attributes
    ----------
    clusters : tuple of tuple of int
        Marker columns per cluster.
    links : tuple of Link
        Parent before child, from each tree's root.
    trees : tuple of tuple of int
        The clusters of each tree, its root first; the person's tree (the one with most markers)
        first.
    frames : (f,) ndarray of int
        The sampled frames of ``Link.centre``.
    """

    clusters: tuple
    links: tuple
    trees: tuple
    frames: np.ndarray

    def children(self, c):
        """Clusters hanging on cluster ``c``."""
        return [link.child for link in self.links if link.parent == c]

    def link(self, c):
        """The Link whose child is ``c``, or None."""
        return next((link for link in self.links if link.child == c), None)


class _Frames:
    """Cluster frames over the sampled frames: own markers (three or more) or, once joined, two
    markers and the joint centre."""

    def __init__(self, X, clusters):
        self.X, self.clusters = X, clusters
        self.frames = {}
        self.gap = _gaps(X, clusters)
        for c, members in enumerate(clusters):
            if len(members) >= 3:
                self.frames[c] = own_frames(X, members)

    def join(self, c, centre):
        members = self.clusters[c]
        if c not in self.frames and len(members) == 2:
            self.frames[c] = joint_frame(centre, [self.X[:, m] for m in members])

    def local(self, parent, columns):
        origins, axes = self.frames[parent]
        return [np.einsum("fji,fj->fi", axes, self.X[:, m] - origins) for m in columns]


def own_frames(X, members):
    """A cluster's rigid frames from its own markers (three or more).

    Parameters
    ----------
    X : (f, M, 3) ndarray
        Markers over the sampled frames, world metres.
    members : sequence of int
        The cluster's marker columns.

    Returns
    -------
    (origins (f, 3), axes (f, 3, 3)) ndarrays
    """
    tracks = X[:, list(members)].transpose(1, 0, 2)
    origins, axes, _ = cluster_frames(tracks, best_triple(tracks))
    return origins, axes


def turn_axis(parent_axes, child_axes):
    """The axis the child's frame turns about in the parent's: the dominant direction of the
    rotation axes between each frame's relative turn and a middle frame's.

    Parameters
    ----------
    parent_axes, child_axes : (F, 3, 3) array_like
        Frame axes (columns) over the same frames, NaN where unknown.

    Returns
    -------
    (3,) ndarray or None
        Unit axis in the parent's frame; None with fewer than MIN_JOINT_FRAMES frames known.
    """
    turn = np.einsum("fji,fjk->fik", np.asarray(parent_axes, float), np.asarray(child_axes, float))
    turn = turn[np.isfinite(turn).all(axis=(1, 2))]
    if len(turn) < tol.MIN_JOINT_FRAMES:
        return None
    v = vee(np.einsum("fij,kj->fik", turn, turn[len(turn) // 2]))
    return np.linalg.eigh(v.T @ v)[1][:, 2]


def _gaps(X, clusters):
    """(C, C) median over the frames of the smallest distance between two clusters' markers,
    metres (inf where never both seen)."""
    d = np.linalg.norm(X[:, :, None] - X[:, None], axis=-1)                          # (f, M, M)
    to = [np.fmin.reduce(d[:, list(members)], axis=1) for members in clusters]       # (f, M) each
    C = len(clusters)
    out = np.full((C, C), np.inf)
    for a in range(C):
        for b in range(a + 1, C):
            near = np.fmin.reduce(to[a][:, list(clusters[b])], axis=1)
            near = near[np.isfinite(near)]
            if near.size:
                out[a, b] = out[b, a] = float(np.median(near))
    return out


def _cost(F, parent, child, reach=None):
    """(rank, world centre (f, 3), cost metres, world axis (f, 3)) of joining ``child`` to
    ``parent``. The cost is the fit's geometric RMS residual and its centre's standard error in
    quadrature; a lone marker ranks by its residual alone (a hand's one marker sweeping a narrow
    arc about the wrist leaves the centre undetermined along the arc's radius, yet keeps to the
    forearm). Rank inf where the
    fit fails, its residual exceeds JOINT_COST, or the centre lies beyond ``reach`` (metres,
    default JOINT_REACH; and twice its standard error) of either cluster's nearest marker (so
    clusters whose markers stay over twice that apart are not fitted: the centre, fixed to the
    parent, keeps its distance to the parent's nearest marker)."""
    reach = tol.JOINT_REACH if reach is None else reach
    if not F.gap[parent, child] <= 2 * reach:
        return _NO_JOINT
    columns = list(F.clusters[child])
    tracks = F.local(parent, columns)
    try:
        fit = fit_joint(tracks, refine="never")
    except CoreError:
        return _NO_JOINT
    origins, axes = F.frames[parent]
    centre = origins + np.einsum("fij,j->fi", axes, fit.center)
    near = 0.0
    for side in (F.clusters[parent], columns):
        d = np.fmin.reduce([np.linalg.norm(F.X[:, m] - centre, axis=1) for m in side], axis=0)
        d = d[np.isfinite(d)]
        near = max(near, float(np.median(d)) if d.size else np.inf)
    cost = float(np.hypot(fit.rms, fit.std_error))
    if not (np.isfinite(cost) and fit.rms <= tol.JOINT_COST and near <= reach + 2 * fit.std_error):
        return _NO_JOINT
    return (float(fit.rms) if len(columns) == 1 else cost), centre, cost, np.einsum("fij,j->fi", axes, fit.axis)


_NO_JOINT = (np.inf, None, np.inf, None)


def _farther(F, tree, left):
    """(rank, parent, child, world centre, cost, world axis) of the best joint of a cluster in
    ``left`` to one of the ``tree``'s clusters with three or more markers, its centre within
    JOINT_REACH_LAST."""
    best = (np.inf, None, None, None, np.inf, None)
    for p in [q for q in tree if len(F.clusters[q]) >= 3]:
        for c in left:
            found = _cost(F, p, c, tol.JOINT_REACH_LAST)
            if found[0] < best[0]:
                best = (found[0], p, c, *found[1:])
    return best


def articulate(positions, clusters, frames=None):
    """Join rigid clusters into trees by the cost of their joints.

    Parameters
    ----------
    positions : (F, M, 3) array_like
        World metres, NaN in gaps.
    clusters : sequence of sequence of int
        Marker columns per cluster (:func:`core.maths.segmentation.rigid_clusters`).
    frames : (f,) array_like of int or None
        Frames the fits use (default: :data:`core.tolerances.JOINT_FRAMES` evenly spaced).

    Returns
    -------
    Articulation

    Raises
    ------
    CoreError
        No cluster has the three markers a frame needs.
    """
    positions = np.asarray(positions, np.float64)
    frames = sample_frames(len(positions), tol.JOINT_FRAMES) if frames is None else np.asarray(frames, int)
    clusters = tuple(tuple(int(m) for m in c) for c in clusters)
    F = _Frames(positions[frames], clusters)
    if not F.frames:
        raise CoreError(f"no rigid cluster of three or more markers among {len(clusters)} clusters "
                        f"({sum(map(len, clusters))} markers): a tree needs one to start from")
    left = set(range(len(clusters)))
    links, trees, costs = [], [], {}
    while any(c in F.frames for c in left):
        root = max((c for c in left if c in F.frames), key=lambda c: (len(clusters[c]), -c))
        left.discard(root)
        tree = [root]
        while True:
            best = (np.inf, None, None, None, np.inf, None)
            for p in tree:
                for c in left:
                    if (p, c) not in costs:
                        costs[p, c] = _cost(F, p, c) if p in F.frames else _NO_JOINT
                        if c in F.frames and not costs[p, c][0] <= tol.JOINT_COST / 2:
                            costs[p, c] = min(costs[p, c], _cost(F, c, p), key=lambda x: x[0])
                    if costs[p, c][0] < best[0]:
                        best = (costs[p, c][0], p, c, *costs[p, c][1:])
            if not np.isfinite(best[0]) and not trees:          # the first tree: the person's, most often
                best = _farther(F, tree, left)
            rank, p, c, centre, cost, axis = best
            if not np.isfinite(rank):
                break
            F.join(c, centre)
            links.append(Link(p, c, centre, cost, axis))
            tree.append(c)
            left.discard(c)
        trees.append(tuple(tree))
    trees += [(c,) for c in sorted(left)]
    trees.sort(key=lambda t: -sum(len(clusters[c]) for c in t))
    return Articulation(clusters, tuple(links), tuple(trees), frames)
