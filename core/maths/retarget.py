"""A figure's bones onto a solved skeleton (docs/METHOD.md, "Retargeting").

Every array is in the figure's armature space, metres. A bone's rest is its head (3,), tail
(3,) and matrix (3, 3) whose columns are its local X, Y (head to tail) and Z. Retargeting:

1. :func:`subject_scale` measures the subject's segment lengths from the solved centres and
   gives each segment a factor and a linear map for its mesh;
2. :func:`scaled_rest` moves every joint so the figure has the subject's proportions (bones keep
   their directions and rolls);
3. :func:`targets` gives each bone per frame a head on its solved joint centre, its Y axis aimed
   at its first child's solved centre and its twist from the hinge axis it turns about (or the
   segment's markers);
4. :func:`pose_channels` turns those into the bones' location and rotation channels.
"""

from dataclasses import dataclass

import numpy as np

from ..errors import CoreError
from ..model.solution import FIXED, HINGE
from ..tolerances import HINGE_TWIST_DEGREES, LIMIT_SLACK, MIN_FRAME_EDGE, STRETCH_KEY
from . import rotations
from .rotations import euler, euler_matrices, quaternions_from_matrices, quaternions_to_matrices


@dataclass(frozen=True, eq=False)
class Rest:
    """A figure's rest pose in armature space, in segment order.

    Attributes
    ----------
    heads : (S, 3) ndarray
        Metres.
    tails : (S, 3) ndarray
        Metres.
    matrices : (S, 3, 3) ndarray
        Columns: each bone's local X, Y (head to tail) and Z.
    """

    heads: np.ndarray
    tails: np.ndarray
    matrices: np.ndarray

    def homogeneous(self):
        """(S, 4, 4) bone rest matrices (Blender's ``Bone.matrix_local``)."""
        out = np.zeros((len(self.heads), 4, 4))
        out[:, :3, :3] = self.matrices
        out[:, :3, 3] = self.heads
        out[:, 3, 3] = 1.0
        return out


@dataclass(frozen=True, eq=False)
class Scale:
    """The subject's proportions against the figure's (:func:`subject_scale`).

    Attributes
    ----------
    subject : (S,) ndarray
        Metres from each segment's joint to its parent's, median over the take (NaN for the root
        and where not measured).
    figure : (S,) ndarray
        The same distances in the figure, metres.
    factors : (S,) ndarray
        subject / figure per joint offset (1 where not measured).
    measured : (S,) ndarray of bool
    maps : (S, 3, 3) ndarray
        The linear map of each segment's mesh about its head.
    lengths : (S,) ndarray
        Factor of each bone's length (its first child's factor, a leaf's parent's).
    """

    subject: np.ndarray
    figure: np.ndarray
    factors: np.ndarray
    measured: np.ndarray
    maps: np.ndarray
    lengths: np.ndarray


def root_head(figure, solution, take=0):
    """The root's joint over a take: where two or more of the root's child joints are solved, the
    middle of their centres plus the figure's offset of the root from their middle, scaled by the
    subject's spacing of them over the figure's and turned with the root's frame (the hips and the
    waist place a pelvis of the subject's size); elsewhere, and in frames missing one of them, the
    figure's rest offset carried by the root's marker frame (the frame's origin where the rest
    frame is unknown).

    Parameters
    ----------
    figure : Figure
    solution : Solution
    take : int

    Returns
    -------
    (F, 3) ndarray
        World metres, NaN where the root's frame is missing.
    """
    root = figure.root
    t = solution.takes[take]
    fallback = _own_frame_head(root, solution, t)
    if fallback is None:
        return t.origins[:, root.index]
    A, B = t.axes[:, root.index], solution.rest_axes[root.index]
    index = {j.segment: k for k, j in enumerate(solution.joints)}
    children = [figure.segments[c] for c in root.children]
    solved = [(c, index[c.name]) for c in children if c.name in index and solution.joints[index[c.name]].solved
              and c.joint is not None]
    if len(solved) >= 2:
        rest = np.array([c.joint.center for c, _ in solved])
        now = np.stack([t.centres[:, k] for _, k in solved], axis=1)                 # (F, n, 3)
        pairs = [(a, b) for a in range(len(solved)) for b in range(a + 1, len(solved))
                 if np.linalg.norm(rest[a] - rest[b]) > 1e-6]
        with np.errstate(invalid="ignore"):
            ratios = [np.nanmedian(np.linalg.norm(now[:, a] - now[:, b], axis=1)) / np.linalg.norm(rest[a] - rest[b])
                      for a, b in pairs]
        ratios = [r for r in ratios if np.isfinite(r)]
        if ratios:
            offset = float(np.median(ratios)) * (B.T @ (root.joint.center - rest.mean(axis=0)))
            scaled = now.mean(axis=1) + np.einsum("fij,j->fi", A, offset)
            # a frame missing one of the child centres keeps the figure's offset
            return np.where(np.isfinite(scaled).all(axis=1, keepdims=True), scaled, fallback)
    return fallback


def _own_frame_head(seg, solution, t):
    """(F, 3) world metres: the segment's joint where the figure's rest puts it in the segment's
    frame, carried by that frame over take ``t``; None where the rest frame or the joint is
    unknown."""
    B = solution.rest_axes[seg.index]
    rest_origin = solution.rest_origins[seg.index] if solution.rest_origins is not None else np.full(3, np.nan)
    if not (np.isfinite(B).all() and np.isfinite(rest_origin).all() and seg.joint is not None):
        return None
    offset = B.T @ (seg.joint.center - rest_origin)
    return t.origins[:, seg.index] + np.einsum("fij,j->fi", t.axes[:, seg.index], offset)


def heads(figure, solution, take=0):
    """Every segment's bone head over a take: its solved joint centre (the root: :func:`root_head`);
    where the parent has no head in any frame but the segment has a frame of its own (an upper-body
    study's chest, its pelvis unmarked), the figure's joint carried by that frame.

    Parameters
    ----------
    figure : Figure
    solution : Solution
    take : int

    Returns
    -------
    (F, S, 3) ndarray
        World metres, NaN where there is none.
    """
    t = solution.takes[take]
    out = np.full(t.origins.shape, np.nan)
    out[:, figure.root.index] = root_head(figure, solution, take)
    for k, j in enumerate(solution.joints):
        out[:, figure.segment(j.segment).index] = t.centres[:, k]
    for seg in figure.preorder():
        if seg.parent is None or np.isfinite(out[:, seg.parent]).all(axis=1).any():
            continue
        own = _own_frame_head(seg, solution, t)
        if own is not None:
            lost = ~np.isfinite(out[:, seg.index]).all(axis=1)
            out[lost, seg.index] = own[lost]
    return out


def measured_heads(figure, solution):
    """Which heads the data places: the root, and joints solved from the motion (a fixed joint's
    centre comes from the figure).

    Parameters
    ----------
    figure : Figure
    solution : Solution

    Returns
    -------
    (S,) ndarray of bool
    """
    out = np.zeros(len(figure.segments), bool)
    out[figure.root.index] = True
    for j in solution.joints:
        out[figure.segment(j.segment).index] = j.solved and j.kind != FIXED
    return out


def _median_length(a, b):
    d = np.linalg.norm(a - b, axis=1)
    d = d[np.isfinite(d)]
    return float(np.median(d)) if d.size else np.nan


def subject_scale(figure, rest, H, measured_heads=None):
    """The subject's proportions against the figure's.

    A segment's mesh map stretches it along the offsets to its children (the least change of the
    identity that gives each its factor); a leaf takes its parent's bone factor in every direction.

    Parameters
    ----------
    figure : Figure
    rest : Rest
        The figure's rest in armature space.
    H : (F, S, 3) array_like
        Bone heads over the take (:func:`heads`), metres.
    measured_heads : (S,) array_like of bool or None
        Only these heads are measured (default all; see :func:`measured_heads`).

    Returns
    -------
    Scale

    Examples
    --------
    >>> from core.model.figure import Figure, Segment
    >>> fig = Figure("two", (Segment(0, "a", "", children=(1,)), Segment(1, "b", "", parent=0)))
    >>> rest = Rest(np.array([[0, 0, 0], [0, 0, 1.0]]), np.array([[0, 0, 1.0], [0, 0, 2.0]]),
    ...             np.stack([np.eye(3)] * 2))
    >>> H = np.array([[[0, 0, 0], [0, 0, 0.8]]])
    >>> s = subject_scale(fig, rest, H)
    >>> s.factors.tolist(), s.lengths.tolist()
    ([1.0, 0.8], [0.8, 0.8])
    """
    S = len(figure.segments)
    subject, length = np.full(S, np.nan), np.full(S, np.nan)
    for seg in figure.segments:
        if seg.parent is not None:
            length[seg.index] = np.linalg.norm(rest.heads[seg.index] - rest.heads[seg.parent])
            subject[seg.index] = _median_length(H[:, seg.index], H[:, seg.parent])
    use = np.ones(S, bool) if measured_heads is None else np.asarray(measured_heads, bool)
    for seg in figure.segments:
        if seg.parent is not None and not (use[seg.index] and use[seg.parent]):
            subject[seg.index] = np.nan
    measured = np.isfinite(subject) & (length > MIN_FRAME_EDGE)
    factors = np.where(measured, subject / np.where(measured, length, 1.0), 1.0)
    maps = np.broadcast_to(np.eye(3), (S, 3, 3)).copy()
    lengths = np.ones(S)
    for seg in figure.preorder():
        kids = [c for c in seg.children if measured[c]]
        if seg.children:
            lengths[seg.index] = factors[seg.children[0]]
        elif seg.parent is not None:
            lengths[seg.index] = lengths[seg.parent]
        if kids:
            D = np.stack([rest.heads[c] - rest.heads[seg.index] for c in kids])
            T = (factors[kids] - 1.0)[:, None] * D
            X = np.linalg.lstsq(D, T, rcond=None)[0].T
            maps[seg.index] += X
        elif not seg.children:
            maps[seg.index] *= lengths[seg.index]
    return Scale(subject, length, factors, measured, maps, lengths)


def scaled_rest(figure, rest, scale):
    """The figure's rest with the subject's proportions: the root's head stays, every other joint
    moves so its offset from its parent's is ``scale.factors`` times the figure's.

    Parameters
    ----------
    figure : Figure
    rest : Rest
    scale : Scale

    Returns
    -------
    Rest
        Bones keep their directions and rolls.
    """
    heads = rest.heads.copy()
    for seg in figure.preorder():
        if seg.parent is not None:
            p = seg.parent
            heads[seg.index] = heads[p] + scale.factors[seg.index] * (rest.heads[seg.index] - rest.heads[p])
    tails = heads + scale.lengths[:, None] * (rest.tails - rest.heads)
    return Rest(heads, tails, rest.matrices.copy())


def _edge_pairs(figure, use):
    """(parent index, child index) of every joint whose two heads ``use`` (S,) bools marks."""
    return [(seg.parent, seg.index) for seg in figure.segments
            if seg.parent is not None and use[seg.index] and use[seg.parent]]


def _edges_at(figure, rest, H, use, t):
    """(data (E, 3), figure (E, 3)) unit joint-to-child directions at frame t, both present."""
    pairs = _edge_pairs(figure, use)
    if not pairs:
        return np.zeros((0, 3)), np.zeros((0, 3))
    D = _unit(np.stack([H[t, c] - H[t, p] for p, c in pairs]))
    P = _unit(np.stack([rest.heads[c] - rest.heads[p] for p, c in pairs]))
    ok = np.isfinite(D).all(axis=1) & np.isfinite(P).all(axis=1)
    return D[ok], P[ok]


def _kabsch(P, Q):
    """(3, 3) rotation R minimising sum |R p - q|^2 over rows of P, Q (N, 3); identity where the
    points cannot fix one (fewer than two non-collinear)."""
    if len(P) < 2 or np.linalg.matrix_rank(P, tol=MIN_FRAME_EDGE) < 2:
        return np.eye(3)
    U, _, Vt = np.linalg.svd(Q.T @ P)
    d = np.sign(np.linalg.det(U @ Vt))
    return U @ np.diag([1.0, 1.0, d]) @ Vt


def swing(a, b):
    """The least rotation taking one unit vector onto another.

    Parameters
    ----------
    a, b : (3,) array_like
        Unit vectors.

    Returns
    -------
    (3, 3) ndarray
        Identity if either is missing or they are opposite.
    """
    v, c = np.cross(a, b), float(a @ b)
    if not (np.isfinite(v).all() and np.isfinite(c)) or c < -1 + 1e-9:
        return np.eye(3)
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + K + K @ K / (1 + c)


def _aim_in_frame(A, head, child):
    """(3,) unit direction from a bone's head to its child's, in the segment's marker frame
    (A (F, 3, 3)): the median over the frames that have both; NaN if none do."""
    d = _unit(np.einsum("fji,fj->fi", A, child - head))
    ok = np.isfinite(d).all(axis=1)
    if not ok.any():
        return np.full(3, np.nan)
    m = np.median(d[ok], axis=0)
    return m / np.linalg.norm(m)


def rest_like_frame(figure, rest, H, use=None):
    """The frame where the solved skeleton looks most like the figure's rest pose: the directions
    from each joint to its children's, turned as a whole (Kabsch) onto the figure's, differ least
    (among the frames that have at least 80% of the most joints seen).

    Parameters
    ----------
    figure : Figure
    rest : Rest
    H : (F, S, 3) array_like
        Bone heads, metres.
    use : (S,) array_like of bool or None
        The heads to compare (default all).

    Returns
    -------
    (int, (3, 3) ndarray)
        The frame index and the rotation that best turns the data onto the figure there.
    """
    edges = _edge_pairs(figure, np.ones(len(figure.segments), bool) if use is None else use)
    if not edges:
        return 0, np.eye(3)
    P = _unit(np.stack([rest.heads[c] - rest.heads[p] for p, c in edges]))
    D = _unit(np.stack([H[:, c] - H[:, p] for p, c in edges], axis=1))
    have = np.isfinite(D).all(axis=2) & np.isfinite(P).all(axis=1)
    counts = have.sum(axis=1)
    if counts.max() < 2:
        return 0, np.eye(3)
    D = np.where(have[..., None], D, 0.0)
    M = np.einsum("fei,fej->fij", np.where(np.isfinite(P), P, 0.0)[None] * have[..., None], D)
    U, sv, Vt = np.linalg.svd(M)
    d = np.sign(np.linalg.det(U @ Vt))
    sv[:, -1] *= d
    residual = np.where(counts >= 0.8 * counts.max(), counts - sv.sum(axis=1), np.inf)
    t0 = int(np.argmin(residual))
    turn = U[t0] @ np.diag([1.0, 1.0, d[t0]]) @ Vt[t0]
    return t0, turn


def calibration_rotations(figure, solution, rest, H, take=0, calibration="REFERENCE", t0=None):
    """Rotations taking each segment from the figure's rest to the data.

    Parameters
    ----------
    figure : Figure
    solution : Solution
    rest : Rest
    H : (F, S, 3) array_like
        Bone heads, metres.
    take : int
    calibration : {'REFERENCE', 'FIGURE'}
        'REFERENCE': at frame ``t0`` the subject stands in the figure's rest pose turned as a
        whole (the turn that best carries the figure's joints onto the solved ones there), each
        bone swung the least way onto its solved direction there. 'FIGURE': the marker set's
        positions on the figure give each segment's frame at rest (the REFERENCE frame where they
        do not).
    t0 : int or None
        The reference frame (default: :func:`rest_like_frame`).

    Returns
    -------
    (F, S, 3, 3) ndarray
        NaN where a segment's marker frame is missing.

    Raises
    ------
    CoreError
        For another calibration name.
    """
    if calibration not in ("REFERENCE", "FIGURE"):
        raise CoreError(f"calibration must be 'REFERENCE' or 'FIGURE', got {calibration!r}")
    A = solution.takes[take].axes
    use = measured_heads(figure, solution)
    best, turn = rest_like_frame(figure, rest, H, use)
    if t0 is not None and int(t0) != best:
        t0 = int(t0)
        turn = _kabsch(*_edges_at(figure, rest, H, use, t0))
    else:
        t0 = best
    B = np.einsum("ij,sjk->sik", turn, A[t0])
    for seg in figure.segments:
        if seg.children and np.isfinite(A[t0, seg.index]).all():
            aim = A[t0, seg.index] @ _aim_in_frame(A[:, seg.index], H[:, seg.index], H[:, seg.children[0]])
            least = swing(turn.T @ rest.matrices[seg.index][:, 1], aim)
            B[seg.index] = turn @ least.T @ A[t0, seg.index]
    if calibration == "FIGURE":
        B = np.where(np.isfinite(solution.rest_axes), solution.rest_axes, B)
    return np.einsum("fsij,skj->fsik", A, B)


def _unit(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > MIN_FRAME_EDGE, n, np.nan)


def _hinges(figure, solution, take, H):
    """{segment index: (rest axis (3,), world axis (F, 3), limits (lo, hi) degrees or None)} of
    the solved hinges each segment turns about: its own joint's (with its limits), else its first
    child's. Only joints the figure gives one rotational freedom, the solve found a hinge, and
    whose axis lies within HINGE_TWIST_DEGREES of square to the bones it turns."""
    A = solution.takes[take].axes
    own = {}
    for j in solution.joints:
        seg = figure.segment(j.segment)
        if (j.kind != HINGE or not j.solved or not np.isfinite(j.axis_in_parent).all()
                or len(seg.joint.rotations) != 1):
            continue
        world = np.einsum("fij,j->fi", A[:, seg.parent], j.axis_in_parent)
        square = True
        for s in (seg.index, seg.parent):
            bone = figure.segments[s]
            if bone.children:
                y = _unit(H[:, bone.children[0]] - H[:, s])
                c = np.abs(np.einsum("fi,fi->f", y, world))
                limit = np.sin(np.radians(HINGE_TWIST_DEGREES))
                square &= bool(np.isfinite(c).any() and np.nanmedian(c) < limit)
        if square:
            dof = seg.joint.rotations[0]
            own[seg.index] = (dof.axis, world, (dof.lower, dof.upper))
    out = dict(own)
    for seg in figure.segments:
        if seg.index not in out and seg.children and seg.children[0] in own:
            r0, world, _ = own[seg.children[0]]
            out[seg.index] = (r0, world, None)
    return out


def _hinge_sign(figure, seg, rest, H, axis, limits):
    """+1 or -1: the sign of a hinge's solved axis (F, 3) that puts its flexion (the turn from the
    parent's bone to this one about the axis, against the figure's rest) inside the figure's
    limits (lo, hi) degrees most often; None when both signs do equally well."""
    if limits is None or seg.parent is None or not seg.children or not figure.segments[seg.parent].children:
        return None
    p = seg.parent
    parent_y = _unit(H[:, figure.segments[p].children[0]] - H[:, p])
    child_y = _unit(H[:, seg.children[0]] - H[:, seg.index])
    rest_p, rest_c = rest.matrices[p][:, 1], rest.matrices[seg.index][:, 1]
    scores = []
    for sign in (1.0, -1.0):
        a = sign * axis
        turn = np.arctan2(np.einsum("fi,fi->f", np.cross(parent_y, child_y), a),
                          np.einsum("fi,fi->f", parent_y, child_y))
        r0 = figure.segments[seg.index].joint.rotations[0].axis
        at_rest = np.arctan2(np.cross(rest_p, rest_c) @ r0, rest_p @ rest_c)
        deg = np.degrees(turn - at_rest)
        deg = deg[np.isfinite(deg)]
        scores.append(int(((deg >= limits[0] - 5) & (deg <= limits[1] + 5)).sum()))
    if scores[0] == scores[1]:
        return None
    return 1.0 if scores[0] > scores[1] else -1.0


def targets(figure, solution, rest, H, Q, take=0):
    """Bone matrices that follow the data.

    The head is the solved joint centre (where missing: carried by the parent's pose); Y aims at
    the first child's solved centre (where missing: the rest Y turned by ``Q``); the twist about Y
    keeps the bone's hinge axis on the solved axis (its own joint's, else its first child's), or
    for a joint the figure gives one rotational freedom, on that axis as the parent carries it;
    else the rest X turned by ``Q``.

    Parameters
    ----------
    figure : Figure
    solution : Solution
    rest : Rest
        The (scaled) rest the bones are posed from.
    H : (F, S, 3) array_like
        Bone heads, metres.
    Q : (F, S, 3, 3) array_like
        :func:`calibration_rotations`.
    take : int

    Returns
    -------
    (F, S, 4, 4) ndarray
        Armature-space bone matrices, NaN where a bone has no data (only the rotation NaN where
        its head is solved but not its turn).
    """
    frames, S = H.shape[:2]
    out = np.full((frames, S, 4, 4), np.nan)
    hinges = _hinges(figure, solution, take, H)
    signs = {}
    for seg in figure.preorder():
        s = seg.index
        G = rest.matrices[s]
        q = Q[:, s]
        head = H[:, s].copy()
        if seg.parent is not None:
            p = seg.parent
            carried = out[:, p, :3, 3] + np.einsum("fij,jk,k->fi", out[:, p, :3, :3], rest.matrices[p].T,
                                                   rest.heads[s] - rest.heads[p])
            head = np.where(np.isfinite(head), head, carried)
        y = q @ G[:, 1]
        if seg.children:
            aim = _unit(H[:, seg.children[0]] - head)
            y = np.where(np.isfinite(aim), aim, y)
        if s in hinges:
            r0, r, lim = hinges[s]
            owner = s if lim is not None else seg.children[0]
            if owner not in signs:
                sign = _hinge_sign(figure, figure.segments[owner], rest, H, r, hinges[owner][2])
                if sign is None:
                    agree = np.einsum("fi,fi->f", r, q @ r0)
                    sign = np.sign(np.nanmedian(agree)) if np.isfinite(agree).any() else 1.0
                signs[owner] = sign
            r = r * signs[owner]
        elif seg.parent is not None and seg.joint is not None and len(seg.joint.rotations) == 1:
            r0 = seg.joint.rotations[0].axis
            r = np.einsum("fij,jk,k->fi", out[:, seg.parent, :3, :3], rest.matrices[seg.parent].T, r0)
        else:
            r0, r = G[:, 0], q @ G[:, 0]
        rest_frame = _frame(G[:, 1][None], np.asarray(r0, float)[None])[0]
        frame = _frame(y, r)
        fallback = q @ rest_frame
        frame = np.where(np.isfinite(frame).all(axis=(1, 2))[:, None, None], frame, fallback)
        out[:, s, :3, :3] = np.einsum("fij,kj,kl->fil", frame, rest_frame, G)
        out[:, s, :3, 3] = head
        out[:, s, 3] = [0.0, 0.0, 0.0, 1.0]
    _root_from_child(figure, rest, out)
    # a bone whose turn is unknown keeps a solved head (its rotation NaN); without a head, nothing
    headless = ~np.isfinite(out[:, :, :3, 3]).all(axis=2)
    out[headless] = np.nan
    out[..., :3, :3][~np.isfinite(out[..., :3, :3]).all(axis=(2, 3))] = np.nan
    return out


def _root_from_child(figure, rest, out):
    """Where the root bone has no pose in any frame (an upper-body study's pelvis, unmarked) but a
    child has one, the root is posed as it stands at rest to the first such child: that child then
    keys no turn of its own, and the root carries the body. ``out`` (F, S, 4, 4), changed in
    place."""
    root = figure.root.index
    if np.isfinite(out[:, root]).all(axis=(1, 2)).any():
        return
    for c in figure.root.children:
        lost = ~np.isfinite(out[:, root]).all(axis=(1, 2)) & np.isfinite(out[:, c]).all(axis=(1, 2))
        if not lost.any():
            continue
        R = out[lost, c, :3, :3] @ rest.matrices[c].T
        out[lost, root, :3, :3] = R @ rest.matrices[root]
        out[lost, root, :3, 3] = out[lost, c, :3, 3] + R @ (rest.heads[root] - rest.heads[c])
        out[lost, root, 3] = [0.0, 0.0, 0.0, 1.0]


def _frame(y, r):
    """(F, 3, 3) orthonormal frames, columns (x, y, z): y (F, 3) unit, x the part of r (F, 3)
    across y."""
    x = _unit(r - np.einsum("fi,fi->f", r, y)[:, None] * y)
    return np.stack([x, y, np.cross(x, y)], axis=-1)


def _continuous(values, limits):
    """Unwrap each Euler channel (F, 3) and move it by whole turns so its median lies nearest its
    limit range's middle (0 where it has none)."""
    out = values.copy()
    for i in range(3):
        ok = np.isfinite(out[:, i])
        if not ok.any():
            continue
        v = np.unwrap(out[ok, i])
        middle = 0.0 if limits[i] is None else 0.5 * (limits[i][0] + limits[i][1])
        v -= 2 * np.pi * np.round((np.median(v) - middle) / (2 * np.pi))
        out[ok, i] = v
    return out


def outside(values, limits):
    """Which samples lie outside their limits (a range of a full turn or more limits nothing).

    Parameters
    ----------
    values : (F, 3) array_like
        Euler channels, radians.
    limits : sequence of 3 (lo, hi) or None
        Radians per local axis.

    Returns
    -------
    (F, 3) ndarray of bool
        True where a finite sample passes its limit by more than LIMIT_SLACK.
    """
    out = np.zeros(values.shape, bool)
    for i, lim in enumerate(limits):
        if lim is None or lim[1] - lim[0] >= 2 * np.pi - LIMIT_SLACK:
            continue
        v = values[:, i]
        out[:, i] = (v < lim[0] - LIMIT_SLACK) | (v > lim[1] + LIMIT_SLACK)
    return out


def pose_channels(rest, posed, parents, modes, order=None, limits=None, clamp=False, locations=None,
                  locks=None, step=None):
    """Per bone, the channels of Blender's ``matrix_basis`` that give ``posed``.

    Each bone's channels are rounded to float32 (what an F-curve stores) and its matrix rebuilt
    from the rounded values before its children's, so rounding does not accumulate down a chain. A
    bone with data in some frames turns through each gap from its pose against its parent before
    it to its pose after it (:func:`bridged`), and holds its nearest pose before the first and after
    the last data, so it stays on its parent and its children's keys are computed against what
    Blender shows.

    Parameters
    ----------
    rest : (S, 4, 4) array_like
        Bone rest matrices (``Rest.homogeneous``).
    posed : (F, S, 4, 4) array_like
        Wanted bone matrices, NaN rows where a bone has no data (it then follows its parent); a
        row with a head but a NaN rotation keeps that head, its turn bridged.
    parents : sequence of int or None
        Each bone's parent index.
    modes : sequence of str
        'QUATERNION', 'AXIS_ANGLE' or an Euler order per bone.
    order : sequence of int or None
        Bone indices with every parent before its children (default 0..S-1).
    limits : sequence of 3 (lo, hi) or None, or None
        Radians per local axis, per bone.
    clamp : bool
        Hold Euler channels within their limits and each locked channel at its value.
    locations : sequence of bool or 'stretch', or None
        Per bone: location channels, none, or only where the data moves the head more than
        STRETCH_KEY off its rest offset (default all True).
    locks : sequence of 3 float or None, or None
        Per bone and local axis, the value a locked channel is held at with ``clamp``.
    step : callable() or None
        Called after each bone (progress).

    Returns
    -------
    list of dict
        Per bone: 'location' (F, 3) or None, 'rotation' (F, 3) radians or (F, 4), 'outside'
        (F, 3) bools (before any clamping), 'valid' (F,) bools (frames with data), 'keyed' (F,)
        bools (all, or none for a bone without data).

    Raises
    ------
    CoreError
        When a parent comes after its child in ``order``.
    """
    frames, S = posed.shape[:2]
    limits = limits if limits is not None else [(None, None, None)] * S
    locations = locations if locations is not None else [True] * S
    locks = locks if locks is not None else [(None, None, None)] * S
    inv = np.linalg.inv
    actual = np.empty_like(posed)
    out = [None] * S
    for s in (range(S) if order is None else order):
        p = parents[s]
        if p is not None and out[p] is None:
            raise CoreError(f"bone {s}'s parent {p} comes after it in the order")
        ref = np.broadcast_to(rest[s], (frames, 4, 4)) if p is None else actual[:, p] @ (inv(rest[p]) @ rest[s])
        valid = np.isfinite(posed[:, s]).all(axis=(1, 2))
        keyed = np.full(frames, valid.any())
        basis = np.broadcast_to(np.eye(4), (frames, 4, 4)).copy()
        if valid.any():
            basis[valid] = inv(ref[valid]) @ posed[valid, s]
            basis = bridged(basis, valid)
            # a solved head without a turn: the turn bridged, the head where the data puts it
            headed = ~valid & np.isfinite(posed[:, s, :3, 3]).all(axis=1)
            if headed.any():
                local = np.einsum("fij,fj->fi", inv(ref[headed]), np.column_stack([posed[headed, s, :3, 3],
                                                                                   np.ones(headed.sum())]))
                basis[headed, :3, 3] = local[:, :3]
        loc = basis[:, :3, 3] if locations[s] else np.zeros((frames, 3))
        keep = bool(locations[s])
        if locations[s] == "stretch" and not (np.abs(loc[keyed]) > STRETCH_KEY).any():
            loc, keep = np.zeros((frames, 3)), False
        loc = loc.astype(np.float32).astype(np.float64)
        rot, R, count = _rotation(basis[:, :3, :3], keyed, modes[s], limits[s], clamp, locks[s])
        count &= valid[:, None]
        m = np.zeros((frames, 4, 4))
        m[:, :3, :3] = R
        m[:, :3, 3] = loc
        m[:, 3, 3] = 1.0
        actual[:, s] = ref @ m
        out[s] = {"location": loc if keep else None, "rotation": rot, "outside": count,
                  "valid": valid, "keyed": keyed}
        if step is not None:
            step()
    return out


def bridged(basis, valid):
    """Local matrices with each run of frames without data bridged: the rotation turned at an even
    rate from the pose before the run to the pose after it (quaternion slerp), the location moved
    in a straight line; before the first and after the last frame with data, the nearest pose held.
    No frame of the run turns the bone more than the motion does across it.

    Parameters
    ----------
    basis : (F, 4, 4) array_like
        Rigid local matrices, meaningful where ``valid``.
    valid : (F,) array_like of bool

    Returns
    -------
    (F, 4, 4) ndarray
    """
    basis = np.asarray(basis, dtype=np.float64)
    valid = np.asarray(valid, dtype=bool)
    out = basis[held_frames(valid)].copy()
    known = np.flatnonzero(valid)
    runs = np.flatnonzero(np.diff(known) > 1)
    if not runs.size:
        return out
    a, b = known[runs], known[runs + 1]
    lengths = b - a - 1
    frames = np.concatenate([np.arange(x + 1, y) for x, y in zip(a, b)])
    start, end = np.repeat(a, lengths), np.repeat(b, lengths)
    t = ((frames - start) / (end - start))[:, None]
    qa = quaternions_from_matrices(basis[start, :3, :3])
    qb = quaternions_from_matrices(basis[end, :3, :3])
    dot = np.einsum("ij,ij->i", qa, qb)
    qb = np.where(dot[:, None] < 0, -qb, qb)
    angle = np.arccos(np.clip(np.abs(dot), -1.0, 1.0))[:, None]
    sin = np.sin(angle)
    near = sin[:, 0] < 1e-9
    wa = np.where(near[:, None], 1 - t, np.sin((1 - t) * angle) / np.where(near[:, None], 1.0, sin))
    wb = np.where(near[:, None], t, np.sin(t * angle) / np.where(near[:, None], 1.0, sin))
    out[frames, :3, :3] = quaternions_to_matrices(wa * qa + wb * qb)
    out[frames, :3, 3] = (1 - t) * basis[start, :3, 3] + t * basis[end, :3, 3]
    return out


def held_frames(valid):
    """The frame each frame takes its value from: itself where valid, else the nearest valid frame
    before it (after it, before the first).

    Parameters
    ----------
    valid : (F,) array_like of bool

    Returns
    -------
    (F,) int ndarray

    Examples
    --------
    >>> held_frames(np.array([False, True, False, False, True])).tolist()
    [1, 1, 1, 1, 4]
    """
    index = np.where(valid, np.arange(len(valid)), -1)
    index = np.maximum.accumulate(index)
    index[index < 0] = int(np.argmax(valid))
    return index


def _rotation(R, valid, mode, limits, clamp, locks):
    """Channel values (float32-rounded; the rest's where not ``valid`` (F,)), the rotation they
    give (F, 3, 3) and the counts of valid samples outside the limits."""
    if mode in ("QUATERNION", "AXIS_ANGLE"):
        q = np.tile([1.0, 0.0, 0.0, 0.0], (len(R), 1))
        q[valid] = rotations.continuous_quaternions(rotations.quaternions_from_matrices(R[valid]))
        q = q.astype(np.float32).astype(np.float64)
        back = rotations.quaternions_to_matrices(q)
        if mode == "AXIS_ANGLE":
            w = np.clip(q[:, 0], -1.0, 1.0)
            half = np.sqrt(np.maximum(1.0 - w * w, 0.0))
            axis = np.where(half[:, None] > 1e-9, q[:, 1:] / np.where(half > 1e-9, half, 1.0)[:, None], [0, 1, 0])
            q = np.column_stack([2 * np.arccos(w), axis]).astype(np.float32).astype(np.float64)
        return q, back, np.zeros((len(R), 3), bool)
    values = np.full((len(R), 3), np.nan)
    values[valid] = euler(R[valid], mode)
    values = _continuous(values, limits)
    count = outside(values, limits)
    values[~valid] = 0.0
    if clamp:
        for i, lim in enumerate(limits):
            if lim is not None and lim[1] - lim[0] < 2 * np.pi - LIMIT_SLACK:
                values[:, i] = np.clip(values[:, i], lim[0], lim[1])
            if locks[i] is not None:
                values[:, i] = locks[i]
    values = values.astype(np.float32).astype(np.float64)
    return values, euler_matrices(values, mode), count


def moved(solution, take, matrix):
    """The solution with one take's origins, axes and centres carried by a rigid transform (world
    to an armature's space, say); the other takes as they are.

    Parameters
    ----------
    solution : Solution
    take : int
    matrix : (4, 4) array_like
        Rigid.

    Returns
    -------
    Solution
    """
    from dataclasses import replace
    M = np.asarray(matrix, dtype=np.float64)
    if np.allclose(M, np.eye(4)):
        return solution
    R, t = M[:3, :3], M[:3, 3]
    old = solution.takes[take]
    new = replace(old, origins=old.origins @ R.T + t, axes=np.einsum("ij,fsjk->fsik", R, old.axes),
                  centres=old.centres @ R.T + t)
    takes = list(solution.takes)
    takes[take] = new
    return replace(solution, takes=tuple(takes))
