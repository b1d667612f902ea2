"""Segment frames from markers: Gram-Schmidt axes, rigid cluster frames (least squares over every
visible marker, so a segment keeps its frame through one marker's gap), gap filling, and the
per-frame rigidity residual of a segment.

A frame is an origin (..., 3) and axes (..., 3, 3) whose columns are its unit axes in world
coordinates; world -> local is ``A.T @ (p - o)``. Positions are metres, NaN where missing.
"""

import numpy as np

from .. import tolerances as tol


def frame_axes(a, b, c):
    """Axes(a, b, c) by Gram-Schmidt for (F, 3) points -> (F, 3, 3); NaN where collinear.

    e1 = (b - a)/|b - a|, e2 = the unit part of (c - a) orthogonal to e1, e3 = e1 x e2.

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


def best_triple(tracks, prefer=None):
    """Indices (i, j, k) of the three of (K, F, 3) ``tracks`` spanning the largest median triangle.

    prefer: (K,) bool; when three or more are True, the triple is chosen among those only.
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
    """Rigid least-squares frames of one segment's markers.

    tracks: (K, F, 3) marker positions, NaN where missing; triple: the three markers whose
    Gram-Schmidt frame (:func:`frame_axes`) defines the axes. The markers' shape in that frame
    (median over frames, or ``shape`` (K, 3) when given) is fitted to every frame with three or
    more visible markers (Kabsch).
    Returns origins (F, 3), axes (F, 3, 3) and the shape (K, 3) in the frame, metres; NaN where
    fewer than three markers are seen or they are collinear.
    """
    tracks = np.asarray(tracks, dtype=np.float64)
    if shape is None:
        i, j, k = triple
        o0 = tracks[i]
        A0 = frame_axes(o0, tracks[j], tracks[k])
        local = np.einsum("fji,kfj->kfi", A0, tracks - o0[None])
        with np.errstate(all="ignore"):
            shape = np.nanmedian(np.where(np.isfinite(local).all(axis=2, keepdims=True), local, np.nan), axis=1)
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
    H = np.einsum("kfi,kfj->fij", dr, dp)                                                 # (F, 3, 3)
    ok = count >= 3
    H[~ok] = np.eye(3)
    U, S, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(np.einsum("fji,fkj->fik", Vt, U)))
    D = np.broadcast_to(np.eye(3), H.shape).copy()
    D[:, 2, 2] = d
    R = np.einsum("fji,fjk,flk->fil", Vt, D, U)                                           # V D U^T
    ok &= S[:, 1] > tol.CLUSTER_MIN_SPREAD * np.maximum(S[:, 0], 1e-300)
    origins = pc - np.einsum("fij,fj->fi", R, rc)
    origins[~ok] = np.nan
    R[~ok] = np.nan
    return origins, R, shape


def rigid_fill(tracks, origins, axes, shape):
    """(K, F, 3) tracks with every missing sample put at its shape position in the frame."""
    filled = np.einsum("fij,kj->kfi", axes, np.where(np.isfinite(shape), shape, np.nan)) + origins[None]
    return np.where(np.isfinite(tracks), tracks, filled)


def fill_gaps(track, rate, max_seconds=None):
    """(F, 3) ``track`` with gaps of up to ``max_seconds`` filled by cubic Hermite interpolation
    (tangents from the two samples either side); longer gaps and the ends stay NaN."""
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


def rigidity_residual(tracks):
    """(F,) RMS change (metres) of a segment's inter-marker distances from their medians, over
    the pairs seen in each frame; NaN where no pair is seen. tracks: (K, F, 3), K >= 2."""
    K = len(tracks)
    total = np.zeros(tracks.shape[1])
    count = np.zeros(tracks.shape[1])
    for a in range(K):
        for b in range(a + 1, K):
            d = np.linalg.norm(tracks[a] - tracks[b], axis=1)
            fin = np.isfinite(d)
            if fin.sum() < 2:
                continue
            dev = np.where(fin, d - np.median(d[fin]), 0.0)
            total += dev ** 2
            count += fin
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, np.sqrt(total / count), np.nan)
