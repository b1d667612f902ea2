"""Segment frames from markers: Gram-Schmidt axes, rigid cluster frames (least squares over every
visible marker, so a segment keeps its frame through one marker's gap), gap filling, and the
per-frame rigidity residual of a segment.

A frame is an origin (..., 3) and axes (..., 3, 3) whose columns are its unit axes in world
coordinates; world -> local is ``A.T @ (p - o)``. Positions are metres, NaN where missing.
"""

from dataclasses import dataclass

import numpy as np

from .. import tolerances as tol
from ..errors import CoreError
from .nans import nanmedian


@dataclass(frozen=True, eq=False)
class SegmentFrames:
    """Every segment's frame over one take (filled in place as the solve frames segments).

    Attributes
    ----------
    origins : (F, S, 3) ndarray
        World metres, NaN where a segment has no frame.
    axes : (F, S, 3, 3) ndarray
        Columns are the frame's unit axes in world coordinates.
    measured : (F, S) ndarray of bool
        Frames built from measured samples only (no bridged gap): the only ones fits use.
    """

    origins: np.ndarray
    axes: np.ndarray
    measured: np.ndarray

    @classmethod
    def empty(cls, frames, segments):
        """No segment framed yet."""
        return cls(np.full((frames, segments, 3), np.nan), np.full((frames, segments, 3, 3), np.nan),
                   np.zeros((frames, segments), bool))

    def to_world(self, s, local):
        """(F, 3) world positions of segment ``s``'s local point(s): (3,) fixed, or (F, 3) per frame."""
        local = np.asarray(local, np.float64)
        spec = "fij,j->fi" if local.ndim == 1 else "fij,fj->fi"
        return self.origins[:, s] + np.einsum(spec, self.axes[:, s], local)

    def to_local(self, s, world):
        """(F, 3) world positions ``world`` in segment ``s``'s frame: ``A.T @ (p - o)``."""
        return np.einsum("fji,fj->fi", self.axes[:, s], np.asarray(world, np.float64) - self.origins[:, s])

    def direction(self, s, local):
        """(F, 3) a direction fixed in segment ``s`` (an axis), in world coordinates."""
        return np.einsum("fij,j->fi", self.axes[:, s], np.asarray(local, np.float64))

    def copy_from(self, s, other):
        """Segment ``s`` moves in segment ``other``'s frame (a segment without markers)."""
        self.origins[:, s] = self.origins[:, other]
        self.axes[:, s] = self.axes[:, other]
        self.measured[:, s] = self.measured[:, other]


def frame_axes(a, b, c):
    """A frame per sample by Gram-Schmidt: e1 = (b - a)/|b - a|, e2 the unit part of (c - a)
    across e1, e3 = e1 x e2.

    Parameters
    ----------
    a, b, c : (F, 3) array_like
        Points, metres.

    Returns
    -------
    (F, 3, 3) ndarray
        Columns e1, e2, e3; NaN where the points are collinear.

    Examples
    --------
    >>> frame_axes(np.zeros((1, 3)), np.array([[2.0, 0, 0]]), np.array([[1.0, 3, 0]]))[0]
    array([[1., 0., 0.],
           [0., 1., 0.],
           [0., 0., 1.]])
    """
    e1 = b - a
    n1 = np.linalg.norm(e1, axis=-1, keepdims=True)
    e1 = e1 / np.where(n1 > tol.MIN_FRAME_EDGE, n1, np.nan)
    v = c - a
    e2 = v - np.sum(v * e1, axis=-1, keepdims=True) * e1
    n2 = np.linalg.norm(e2, axis=-1, keepdims=True)
    e2 = e2 / np.where(n2 > tol.MIN_FRAME_EDGE, n2, np.nan)
    return np.stack([e1, e2, np.cross(e1, e2)], axis=-1)


def joint_frame(centre, markers, axis=None):
    """The frame of a segment with fewer than three markers, from its joint centre: axes by
    Gram-Schmidt from the centre towards the first marker and the second (or, with one marker,
    along the hinge axis and towards the marker), the origin at the markers' mean. A point near
    the markers then moves with them, not with the joint centre's error times its distance from it.

    Parameters
    ----------
    centre : (F, 3) array_like
        The joint centre, world metres.
    markers : list of (F, 3) array_like
        One or two markers, world metres, NaN in gaps.
    axis : (F, 3) array_like or None
        The hinge axis's world direction, needed with one marker.

    Returns
    -------
    (origins (F, 3), axes (F, 3, 3)) ndarrays
        NaN where a point is missing or the points are collinear.

    Raises
    ------
    CoreError
        One marker without an axis, or more than two markers.
    """
    centre = np.asarray(centre, np.float64)
    markers = [np.asarray(m, np.float64) for m in markers]
    if len(markers) == 2:
        axes = frame_axes(centre, markers[0], markers[1])
    elif len(markers) == 1 and axis is not None:
        axes = frame_axes(centre, centre + np.asarray(axis, np.float64), markers[0])
    else:
        raise CoreError(f"a joint frame takes one marker and an axis or two markers, not {len(markers)} "
                         f"marker(s){' without an axis' if len(markers) == 1 else ''}")
    return np.mean(markers, axis=0), axes


def swings(a, b):
    """The least rotations taking unit vectors a onto b, per row.

    Parameters
    ----------
    a, b : (F, 3) array_like
        Unit vectors.

    Returns
    -------
    (F, 3, 3) ndarray
        NaN where either is missing or they are opposite (no least rotation).
    """
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    v, c = np.cross(a, b), np.einsum("fi,fi->f", a, b)
    K = np.zeros((len(a), 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -v[:, 2], v[:, 1], -v[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = v[:, 2], -v[:, 1], v[:, 0]
    with np.errstate(all="ignore"):
        R = np.eye(3) + K + (K @ K) / (1 + c)[:, None, None]
    R[~(c > -1 + 1e-9)] = np.nan
    return R


def swing_frame(centre, marker, reference, parent_axes):
    """The frame of a segment with one marker on a ball joint: the parent's axes turned the least
    way that takes ``reference`` onto the direction from the centre to the marker. The marker
    cannot tell the turn about that direction, so the segment keeps its parent's twist: no
    frame flips where the marker passes a fixed axis, as a Gram-Schmidt frame on one would.

    Parameters
    ----------
    centre, marker : (F, 3) array_like
        World metres, NaN in gaps.
    reference : (F, 3) array_like
        The marker's usual direction from the centre, carried by the parent (unit, world).
    parent_axes : (F, 3, 3) array_like

    Returns
    -------
    (origins (F, 3), axes (F, 3, 3)) ndarrays
        Origins at the marker; NaN where a point is missing.
    """
    marker = np.asarray(marker, np.float64)
    d = marker - np.asarray(centre, np.float64)
    n = np.linalg.norm(d, axis=1, keepdims=True)
    with np.errstate(all="ignore"):
        u = d / np.where(n > tol.MIN_FRAME_EDGE, n, np.nan)
    return marker.copy(), swings(reference, u) @ np.asarray(parent_axes, np.float64)


def meeting_point(centre, markers, weight, steps=5):
    """A joint centre per frame where its two segments meet: fixed in the parent's frame
    (``centre``, which wobbles with the parent markers' soft tissue), moved to keep the child's
    markers at their distances from it, by ``weight``. Minimises per frame
    ``sum_k (|c - m_k| - r_k)^2 + weight |c - centre|^2`` (r_k each marker's median distance from
    ``centre``) by Gauss-Newton steps; markers missing in a frame drop out of it.

    Parameters
    ----------
    centre : (F, 3) array_like
        The centre fixed in the parent's frame, world metres, NaN where unknown.
    markers : list of (F, 3) array_like
        The child's markers, world metres, NaN where missing.
    weight : float
        The child markers' soft-tissue variance over the parent's (> 0): the smaller, the more the
        child's markers decide.
    steps : int

    Returns
    -------
    (F, 3) ndarray
        World metres; ``centre`` where it is unknown.
    """
    centre = np.asarray(centre, np.float64)
    markers = [np.asarray(m, np.float64) for m in markers]
    radii = []
    for m in markers:
        d = np.linalg.norm(m - centre, axis=1)
        d = d[np.isfinite(d)]
        radii.append(float(np.median(d)) if len(d) else np.nan)
    known = np.isfinite(centre).all(axis=1)
    fixed = np.where(known[:, None], centre, 0.0).T
    c = fixed.copy()
    for _ in range(steps):
        jtj = [np.full(len(known), weight) for _ in range(3)] + [np.zeros(len(known)) for _ in range(3)]
        g = list(weight * (fixed - c))
        for m, r in zip(markers, radii):
            d = c - m.T
            n = np.sqrt(np.sum(d * d, axis=0))
            seen = np.isfinite(n) & (n > tol.MIN_FRAME_EDGE) & np.isfinite(r)
            u = np.where(seen, d / np.where(seen, n, 1.0), 0.0)
            res = np.where(seen, n - r, 0.0)
            for k, (i, j) in enumerate(((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))):
                jtj[k] = jtj[k] + u[i] * u[j]
            g = [g[i] - u[i] * res for i in range(3)]
        c = c + np.array(_symmetric_solve(jtj, g))
    return np.where(known[:, None], c.T, centre)


def centre_sensitivity(centre, markers, point, axis=None, step=1e-4):
    """How a point fixed in the world moves in a :func:`joint_frame` when its joint centre moves:
    the (3, 3) Jacobian d(local point) / d(centre), everything given in that frame at rest.

    Parameters
    ----------
    centre : (3,) array_like
        The joint centre, metres, in the segment's frame.
    markers : (n, 3) array_like
        Its one or two markers there.
    point : (3,) array_like
        The point (the next joint's estimate).
    axis : (3,) array_like, 'swing' or None
        The hinge axis there (one marker), or 'swing' for a :func:`swing_frame` (one marker on a
        ball joint, its frame the identity there).
    step : float
        Central-difference step, metres.

    Returns
    -------
    (3, 3) ndarray
        Metres per metre; a covariance C of the centre moves the point by ``J @ C @ J.T``.
    """
    centre, markers, point = (np.asarray(x, np.float64) for x in (centre, markers, point))
    swung = isinstance(axis, str) and axis == "swing"
    direction = None if axis is None or swung else np.asarray(axis, np.float64)[None]
    ref = (markers[0] - centre) / np.linalg.norm(markers[0] - centre) if swung else None

    def local(c):
        if swung:
            origin, A = swing_frame(c[None], markers[:1], ref[None], np.eye(3)[None])
        else:
            origin, A = joint_frame(c[None], [m[None] for m in markers], direction)
        return A[0].T @ (point - origin[0])

    J = np.empty((3, 3))
    for k in range(3):
        h = np.zeros(3)
        h[k] = step
        J[:, k] = (local(centre + h) - local(centre - h)) / (2 * step)
    return J


def best_triple(tracks, prefer=None):
    """The three tracks that span the largest median triangle: the markers a segment's frame is
    built from.

    Parameters
    ----------
    tracks : (K, F, 3) array_like
        Metres, NaN in gaps; K >= 3.
    prefer : (K,) array_like of bool or None
        When three or more are True, the triple is chosen among those only.

    Returns
    -------
    tuple of int
        (i, j, k).
    """
    n = len(tracks)
    pool = [i for i in range(n) if prefer is None or prefer[i]]
    if len(pool) < 3:
        pool = list(range(n))
    best, area = None, -1.0
    for a, i in enumerate(pool):
        for b, j in enumerate(pool[a + 1:], start=a + 1):
            for k in pool[b + 1:]:
                s = np.linalg.norm(np.cross(tracks[j] - tracks[i], tracks[k] - tracks[i]), axis=1)
                fin = s[np.isfinite(s)]
                med = float(np.median(fin)) if fin.size else 0.0
                if med > area:
                    best, area = (i, j, k), med
    return best


def cluster_frames(tracks, triple, shape=None):
    """Rigid least-squares frames of one segment's markers: the markers' shape in the frame of
    ``triple`` is fitted to every frame with three or more visible markers (Kabsch).

    Parameters
    ----------
    tracks : (K, F, 3) array_like
        Marker positions, metres, NaN where missing.
    triple : tuple of int
        The three markers whose Gram-Schmidt frame (:func:`frame_axes`) defines the axes.
    shape : (K, 3) array_like or None
        The markers in that frame, metres (default: their median over the frames).

    Returns
    -------
    (origins, axes, shape)
        (F, 3), (F, 3, 3) and (K, 3) ndarrays, metres; NaN where fewer than three markers are
        seen or they are collinear.
    """
    tracks = np.asarray(tracks, dtype=np.float64)
    if shape is None:
        i, j, k = triple
        o0 = tracks[i]
        A0 = frame_axes(o0, tracks[j], tracks[k])
        local = np.einsum("fji,kfj->kfi", A0, tracks - o0[None])
        with np.errstate(all="ignore"):
            shape = nanmedian(np.where(np.isfinite(local).all(axis=2, keepdims=True), local, np.nan), axis=1)
    seen = np.isfinite(tracks).all(axis=2) & np.isfinite(shape).all(axis=1)[:, None]      # (K, F)
    w = seen.astype(np.float64)
    count = w.sum(axis=0)                                                                 # (F,)
    p = np.where(seen[..., None], tracks, 0.0)
    ref = np.where(np.isfinite(shape), shape, 0.0)
    with np.errstate(all="ignore"):
        pc = p.sum(axis=0) / count[:, None]                                               # (F, 3)
        rc = (w.T @ ref) / count[:, None]                                                 # (F, 3)
    dp = (p - pc[None]) * w[..., None]
    dr = (ref[:, None, :] - rc[None]) * w[..., None]
    K = np.matmul(dp.transpose(1, 2, 0), dr.transpose(1, 0, 2))                          # (F, 3, 3)
    ok = count >= 3
    K[~ok] = np.eye(3)
    i, j, k = triple
    start = np.matmul(frame_axes(tracks[i], tracks[j], tracks[k]),
                      frame_axes(*ref[[i, j, k]][:, None]).transpose(0, 2, 1))
    R, S = best_rotations(K, start)
    ok &= S[:, 1] > tol.CLUSTER_MIN_SPREAD * np.maximum(S[:, 0], 1e-300)
    origins = pc - np.einsum("fij,fj->fi", R, rc)
    origins[~ok] = np.nan
    R[~ok] = np.nan
    return origins, R, shape


def too_fast(axes, rate, limit=None):
    """Frames a segment could not have turned to: each frame is compared with the last frame kept
    before it and left out while it lies farther than ``limit`` allows in the time between (a swap
    or a ghost flings a marker frame away at thousands of degrees per second). A lasting change is
    kept from the frame the limit reaches it: a half turn within 180 / ``limit`` seconds.

    Parameters
    ----------
    axes : (F, 3, 3) array_like
        The segment's frames, NaN where missing.
    rate : float
        Frames per second.
    limit : float or None
        Degrees per second (default FASTEST_TURN_DEGREES_PER_SECOND).

    Returns
    -------
    (F,) ndarray of bool
    """
    R = np.asarray(axes, dtype=np.float64)
    step = np.radians(tol.FASTEST_TURN_DEGREES_PER_SECOND if limit is None else limit) / rate
    out = np.zeros(len(R), bool)
    ok = np.flatnonzero(np.isfinite(R).all(axis=(1, 2)))
    if len(ok) < 2:
        return out
    cos = (np.einsum("fij,fij->f", R[ok[:-1]], R[ok[1:]]) - 1) / 2
    fast = np.flatnonzero(np.arccos(np.clip(cos, -1, 1)) > step * np.diff(ok))
    k = 0
    while k < len(fast):
        ref, i = ok[fast[k]], fast[k] + 1
        while i < len(ok):
            c = (np.trace(R[ref].T @ R[ok[i]]) - 1) / 2
            if np.arccos(np.clip(c, -1, 1)) <= step * (ok[i] - ref):
                break
            out[ok[i]] = True
            i += 1
        k = int(np.searchsorted(fast, i))
    return out


def best_rotations(K, start, steps=3):
    """The rotations R maximising tr(R^T K) (Kabsch: K = sum of data x reference^T over a
    cluster's centred markers, so that data = R reference), by Newton steps on SO(3) from a nearby
    start (the Gram-Schmidt frame of three of the markers); rows without a start or that do not
    settle are solved by SVD. The nine entries are handled as separate (F,) arrays: far faster
    than a batched SVD of 3 x 3 matrices.

    Parameters
    ----------
    K : (F, 3, 3) ndarray
    start : (F, 3, 3) ndarray
        Rotations near the answer, NaN where unknown.
    steps : int

    Returns
    -------
    (R (F, 3, 3), S (F, 3)) ndarrays
        The rotations and K's singular values, largest first (the smallest signed as the
        rotation's fit leaves it).
    """
    known = np.isfinite(start).all(axis=(1, 2))
    R0 = np.where(known[:, None, None], start, np.eye(3))
    k = [[np.ascontiguousarray(K[:, i, j]) for j in range(3)] for i in range(3)]
    r = [[np.ascontiguousarray(R0[:, i, j]) for j in range(3)] for i in range(3)]
    for _ in range(steps):
        g = _product(r, k, transpose_first=True)
        a = (0.5 * (g[2][1] - g[1][2]), 0.5 * (g[0][2] - g[2][0]), 0.5 * (g[1][0] - g[0][1]))
        s01, s02, s12 = 0.5 * (g[0][1] + g[1][0]), 0.5 * (g[0][2] + g[2][0]), 0.5 * (g[1][2] + g[2][1])
        t = g[0][0] + g[1][1] + g[2][2]
        # omega = 2 M^-1 a with M = t I - sym(G)
        omega = _symmetric_solve((t - g[0][0], t - g[1][1], t - g[2][2], -s01, -s02, -s12),
                                 (2 * a[0], 2 * a[1], 2 * a[2]))
        r = _product(r, _rodrigues(omega))
    g = _product(r, k, transpose_first=True)
    R = np.stack([np.stack(row, axis=1) for row in r], axis=1)
    six = (g[0][0], g[1][1], g[2][2], 0.5 * (g[0][1] + g[1][0]), 0.5 * (g[0][2] + g[2][0]), 0.5 * (g[1][2] + g[2][1]))
    scale = np.maximum(np.abs(g[0][0]) + np.abs(g[1][1]) + np.abs(g[2][2]), 1e-300)
    skew = np.maximum(np.maximum(np.abs(g[0][1] - g[1][0]), np.abs(g[0][2] - g[2][0])), np.abs(g[1][2] - g[2][1]))
    S = _symmetric_eigenvalues(*six)
    known &= skew < 1e-10 * scale
    rows = np.flatnonzero(~(known & np.isfinite(R).all(axis=(1, 2))))
    if len(rows):
        U, sv, Vt = np.linalg.svd(K[rows].transpose(0, 2, 1))
        V = np.swapaxes(Vt, 1, 2)
        V[:, :, 2] *= np.sign(np.linalg.det(V) * np.linalg.det(U))[:, None]
        R[rows] = np.matmul(V, np.swapaxes(U, 1, 2))
        S[rows] = sv
    return R, S


def _symmetric_solve(m, rhs):
    """x = M^-1 rhs for symmetric 3 x 3 matrices M = [[a, d, e], [d, b, f], [e, f, c]] given as
    m = (a, b, c, d, e, f) and rhs as three (F,) arrays, by the adjugate (inf or NaN where M is
    singular)."""
    a, b, c, d, e, f = m
    c00, c11, c22 = b * c - f * f, a * c - e * e, a * b - d * d
    c01, c02, c12 = e * f - d * c, d * f - b * e, d * e - a * f
    x, y, z = rhs
    with np.errstate(all="ignore"):
        k = 1.0 / (a * c00 + d * c01 + e * c02)
        return (k * (c00 * x + c01 * y + c02 * z), k * (c01 * x + c11 * y + c12 * z),
                k * (c02 * x + c12 * y + c22 * z))


def _product(a, b, transpose_first=False):
    """The product of two 3 x 3 matrices given as nested lists of (F,) arrays (a^T b with
    ``transpose_first``)."""
    at = (lambda i, m: a[m][i]) if transpose_first else (lambda i, m: a[i][m])
    return [[at(i, 0) * b[0][j] + at(i, 1) * b[1][j] + at(i, 2) * b[2][j] for j in range(3)] for i in range(3)]


def _rodrigues(omega):
    """The rotation matrices (nested lists of (F,) arrays) of rotation vectors given as three (F,)
    arrays, radians."""
    x, y, z = omega
    theta2 = x * x + y * y + z * z
    theta = np.sqrt(theta2)
    small = theta < 1e-8
    with np.errstate(all="ignore"):
        s = np.where(small, 1.0 - theta2 / 6, np.sin(theta) / theta)
        c = np.where(small, 0.5 - theta2 / 24, (1 - np.cos(theta)) / theta2)
    return [[1 - c * (y * y + z * z), c * x * y - s * z, c * x * z + s * y],
            [c * x * y + s * z, 1 - c * (x * x + z * z), c * y * z - s * x],
            [c * x * z - s * y, c * y * z + s * x, 1 - c * (x * x + y * y)]]


def _symmetric_eigenvalues(a, b, c, d, e, f):
    """(F, 3) eigenvalues of the symmetric matrices [[a, d, e], [d, b, f], [e, f, c]] (entries (F,)
    arrays), largest first, by the trigonometric closed form."""
    q = (a + b + c) / 3
    p1 = d * d + e * e + f * f
    a, b, c = a - q, b - q, c - q
    p = np.sqrt((a * a + b * b + c * c + 2 * p1) / 6)
    with np.errstate(all="ignore"):
        det = a * (b * c - f * f) - d * (d * c - f * e) + e * (d * f - b * e)
        r = np.clip(det / (2 * p ** 3), -1.0, 1.0)
    r = np.where(p > 0, r, 1.0)
    phi = np.arccos(r) / 3
    first = q + 2 * p * np.cos(phi)
    third = q + 2 * p * np.cos(phi + 2 * np.pi / 3)
    return np.stack([first, 3 * q - first - third, third], axis=1)


def rigid_fill(tracks, origins, axes, shape):
    """Tracks with every missing sample put where the segment's shape places it in its frame.

    Parameters
    ----------
    tracks : (K, F, 3) array_like
        Metres, NaN in gaps.
    origins : (F, 3) array_like
    axes : (F, 3, 3) array_like
        The segment's frame per frame.
    shape : (K, 3) array_like
        Each marker in the segment's frame, metres.

    Returns
    -------
    (K, F, 3) ndarray
    """
    filled = np.einsum("fij,kj->kfi", axes, np.where(np.isfinite(shape), shape, np.nan)) + origins[None]
    return np.where(np.isfinite(tracks), tracks, filled)


def fill_gaps(track, rate, max_seconds=None):
    """A track with short gaps filled by cubic Hermite interpolation (tangents from the two
    samples either side); longer gaps and the ends stay NaN.

    Parameters
    ----------
    track : (F, 3) array_like
        Metres, NaN in gaps.
    rate : float
        Frames per second.
    max_seconds : float
        The longest gap filled.

    Returns
    -------
    (F, 3) ndarray
    """
    max_seconds = tol.MAX_FILL_SECONDS if max_seconds is None else max_seconds
    ok = np.isfinite(track).all(axis=1)
    out = track.copy()
    if ok.all() or ok.sum() < 2:
        return out
    idx = np.flatnonzero(ok)
    gaps = np.flatnonzero(np.diff(idx) > 1)
    limit = max_seconds * rate
    for g in gaps:
        a, b = idx[g], idx[g + 1]
        if b - a - 1 > limit:
            continue
        pa, pb = track[a], track[b]
        chord = (pb - pa) / (b - a)
        ma, mb = _slope(track, ok, a, -1, chord), _slope(track, ok, b, 1, chord)
        s = (np.arange(a + 1, b) - a) / (b - a)
        h = b - a
        h00, h10 = 2 * s ** 3 - 3 * s ** 2 + 1, s ** 3 - 2 * s ** 2 + s
        h01, h11 = -2 * s ** 3 + 3 * s ** 2, s ** 3 - s ** 2
        out[a + 1:b] = (h00[:, None] * pa + h10[:, None] * h * ma + h01[:, None] * pb
                        + h11[:, None] * h * mb)
    return out


def _slope(track, ok, end, direction, default):
    """Velocity (per frame) at a gap's edge sample ``end``: the slope at ``end`` of a least-squares
    parabola through up to FILL_SLOPE_SAMPLES contiguous samples on the side away from the gap
    (a line through fewer than four)."""
    run = [end]
    while len(run) < tol.FILL_SLOPE_SAMPLES:
        nxt = run[-1] + direction
        if not (0 <= nxt < len(track)) or not ok[nxt]:
            break
        run.append(nxt)
    if len(run) < 2:
        return default
    t = np.array(run, dtype=np.float64) - end
    if len(run) < 4:
        t -= t.mean()
        return (t @ track[run]) / (t @ t)
    coeffs = np.polyfit(t, track[run], 2)          # a parabola: its slope at the edge itself
    return coeffs[1]


def pair_deviations(tracks):
    """Each marker pair's distance less its median over the frames that see both.

    Parameters
    ----------
    tracks : (K, F, 3) array_like
        Metres.

    Returns
    -------
    list of (int, int, (F,) ndarray of bool, (F,) ndarray)
        (a, b, frames seeing both, metres: 0 where not seen) for every pair seen in two frames or
        more.
    """
    out = []
    for a in range(len(tracks)):
        for b in range(a + 1, len(tracks)):
            d = np.linalg.norm(tracks[a] - tracks[b], axis=1)
            fin = np.isfinite(d)
            if fin.sum() < 2:
                continue
            out.append((a, b, fin, np.where(fin, d - np.median(d[fin]), 0.0)))
    return out


def rigidity_residual(tracks, deviations=None):
    """How far a segment's markers depart from rigid: the RMS change of their inter-marker
    distances from their medians, over the pairs seen in each frame.

    Parameters
    ----------
    tracks : (K, F, 3) array_like
        Metres, K >= 2.
    deviations : list or None
        :func:`pair_deviations` of ``tracks``, where already computed.

    Returns
    -------
    (F,) ndarray
        Metres; NaN where no pair is seen.
    """
    total = np.zeros(np.shape(tracks)[1])
    count = np.zeros(np.shape(tracks)[1])
    for _, _, fin, dev in (pair_deviations(tracks) if deviations is None else deviations):
        total += dev ** 2
        count += fin
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, np.sqrt(total / count), np.nan)


def white_noise(track):
    """The variance (m^2, summed over the axes) of a track's frame-to-frame noise: its third
    differences' variance over 20, which white noise of variance s^2 per axis gives as 3 s^2 and a
    body's motion at 100 Hz or more barely reaches (its jerk times the frame time cubed).

    Parameters
    ----------
    track : (F, 3) ndarray
        World metres, NaN where unseen (differences across a gap are left out).

    Returns
    -------
    float
        NaN with no four consecutive samples.
    """
    d3 = np.diff(np.asarray(track, dtype=np.float64), n=3, axis=0)
    d3 = d3[np.isfinite(d3).all(axis=1)]
    return float(np.sum(np.var(d3, axis=0)) / 20) if len(d3) else float("nan")
