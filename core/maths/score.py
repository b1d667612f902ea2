"""The symmetric joint solution (SCoRE, Ehrig et al. 2006) and its axis (SARA, Ehrig et al. 2007).

Two segments with frames (R_p, t_p) and (R_c, t_c) that do not depend on the joint share one
point: R_p c_p + t_p = R_c c_c + t_c for every frame. With x = (c_p, c_c), A_t = [R_p | -R_c] and
b_t = t_c - t_p the normal equations (sum A_t^T A_t) x = sum A_t^T b_t are a 6x6 system summed in
one pass, with no initial guess. For a hinge the 6x6 matrix has a near-null eigenvector
(v_p, v_c): the axis in both frames; the centre then slides along it and is fixed elsewhere (an
anatomical prior). Sums are kept per time block so that a leave-one-block-out jackknife costs one
6x6 solve per block.
"""

from dataclasses import dataclass

import numpy as np

from .. import tolerances as tol
from ..errors import FitError


@dataclass(frozen=True, eq=False)
class ScoreFit:
    """A SCoRE/SARA solution, metres, in the two segments' frames.

    Attributes
    ----------
    center_parent, center_child : (3,) ndarray
        The joint in each frame.
    axis_parent, axis_child : (3,) ndarray
        Unit axis (the least-determined direction; the hinge axis when ``kind == 'hinge'``).
    kind : {'ball', 'hinge'}
    cramer_rao, jackknife : (3, 3) ndarray
        m^2 covariances of center_parent (restricted to the plane normal to the axis for a hinge).
    per_frame : (3, 3) ndarray
        The covariance one frame would give per m^2 of residual variance.
    sigma : float
        The residual per coordinate, metres.
    rms : float
        RMS distance between the two images of the centre, metres.
    n : int
        Frames used.
    """

    center_parent: np.ndarray
    center_child: np.ndarray
    axis_parent: np.ndarray
    axis_child: np.ndarray
    kind: str
    cramer_rao: np.ndarray
    jackknife: np.ndarray
    per_frame: np.ndarray
    sigma: float
    rms: float
    n: int


def relative_motion(Rp, Rc):
    """How far a child turns against its parent: twice the 98th percentile of the angle of
    R_p^T R_c from its mean rotation.

    Parameters
    ----------
    Rp, Rc : (F, 3, 3) array_like

    Returns
    -------
    float
        Degrees.
    """
    Q = np.einsum("fji,fjk->fik", Rp, Rc)
    U, _, Vt = np.linalg.svd(Q.mean(axis=0))
    M = U @ Vt
    cos = (np.einsum("ij,fij->f", M, Q) - 1) / 2
    return float(2 * np.percentile(np.degrees(np.arccos(np.clip(cos, -1, 1))), 98))


def _sums(Rp, tp, Rc, tc, blocks, K):
    """Per-block normal matrices (K, 6, 6), right-hand sides (K, 6), b.b sums and counts (K,)."""
    N = np.zeros((K, 6, 6))
    r = np.zeros((K, 6))
    bb = np.zeros(K)
    n = np.bincount(blocks, minlength=K).astype(np.float64)
    cross = np.einsum("fji,fjk->fik", Rp, Rc)          # R_p^T R_c
    b = tc - tp
    rp = np.einsum("fji,fj->fi", Rp, b)
    rc = -np.einsum("fji,fj->fi", Rc, b)
    for k in range(K):
        sel = blocks == k
        C = cross[sel].sum(axis=0)
        N[k, :3, :3] = n[k] * np.eye(3)
        N[k, 3:, 3:] = n[k] * np.eye(3)
        N[k, :3, 3:] = -C
        N[k, 3:, :3] = -C.T
        r[k, :3] = rp[sel].sum(axis=0)
        r[k, 3:] = rc[sel].sum(axis=0)
        bb[k] = float(np.einsum("ij,ij->", b[sel], b[sel]))
    return N, r, bb, n


def _solve(N, r, hinge):
    values, vectors = np.linalg.eigh(N)
    if values[-1] <= 0 or values[1] <= 1e-12 * values[-1]:
        raise FitError("the two segments do not move against each other: no joint is defined")
    null = vectors[:, 0]
    if hinge:
        U = vectors[:, 1:]
        x = U @ ((U.T @ r) / values[1:])
    else:
        x = np.linalg.solve(N, r)
    return x, null, values


def fit(Rp, tp, Rc, tc, blocks=None, K=10, hinge=False):
    """SCoRE centre (and SARA axis) of a joint between two framed segments.

    Parameters
    ----------
    Rp, Rc : (F, 3, 3) array_like
        Rotations (columns: the frames' axes in the world); frames with any NaN are skipped.
    tp, tc : (F, 3) array_like
        Origins, metres.
    blocks : (F,) int array_like or None
        Block index in [0, K) for the jackknife (default: K contiguous blocks).
    K : int
    hinge : bool
        Solve in the complement of the SARA axis (the centre's slide along it is left to the
        caller).

    Returns
    -------
    ScoreFit

    Raises
    ------
    FitError
        Fewer than 2K usable frames, or no relative motion between the segments.
    """
    ok = (np.isfinite(Rp).all(axis=(1, 2)) & np.isfinite(Rc).all(axis=(1, 2))
          & np.isfinite(tp).all(axis=1) & np.isfinite(tc).all(axis=1))
    F = int(ok.sum())
    if F < 2 * K:
        raise FitError(f"SCoRE: {F} frames see both segments' frames; at least {2 * K} needed")
    if blocks is None:
        blocks = (np.arange(len(ok)) * K) // max(len(ok), 1)
    Rp, tp, Rc, tc, blocks = Rp[ok], tp[ok], Rc[ok], tc[ok], np.asarray(blocks)[ok]
    blocks = np.clip(blocks, 0, K - 1)
    turn = relative_motion(Rp, Rc)
    if turn < tol.MIN_MOTION_DEGREES:
        raise FitError(f"SCoRE: the segments turn {turn:.1f} degrees against each other; "
                       f"at least {tol.MIN_MOTION_DEGREES:g} needed")
    Nb, rb, bbb, nb = _sums(Rp, tp, Rc, tc, blocks, K)
    N, r, bb = Nb.sum(axis=0), rb.sum(axis=0), bbb.sum()
    x, null, values = _solve(N, r, hinge)
    sse = max(float(x @ N @ x - 2 * x @ r + bb), 0.0)
    dof = max(3 * F - 6, 1)
    s2 = sse / dof
    axis_p, axis_c = null[:3], null[3:]
    axis_p = axis_p / max(np.linalg.norm(axis_p), 1e-300)
    axis_c = axis_c / max(np.linalg.norm(axis_c), 1e-300)
    if hinge:
        U = np.linalg.eigh(N)[1][:, 1:]
        inv = U @ np.diag(1 / values[1:]) @ U.T
    else:
        inv = np.linalg.inv(N)
    cr = inv[:3, :3] * s2
    used = [k for k in range(K) if nb[k] > 0]
    loo = []
    for k in used:
        try:
            xk, _, _ = _solve(N - Nb[k], r - rb[k], hinge)
        except FitError:
            continue
        loo.append(xk[:3])
    jk = np.zeros((3, 3))
    if len(loo) >= 2:
        d = np.array(loo) - np.mean(loo, axis=0)
        jk = (len(loo) - 1) / len(loo) * d.T @ d
    per_frame = inv[:3, :3] * F
    if hinge:
        P = np.eye(3) - np.outer(axis_p, axis_p)
        cr, jk, per_frame = P @ cr @ P, P @ jk @ P, P @ per_frame @ P
    return ScoreFit(center_parent=x[:3], center_child=x[3:], axis_parent=axis_p, axis_child=axis_c,
                    kind="hinge" if hinge else "ball", cramer_rao=cr, jackknife=jk, per_frame=per_frame,
                    sigma=float(np.sqrt(s2)), rms=float(np.sqrt(sse / F)), n=F)
