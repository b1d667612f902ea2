"""Taylor expansions of joint-angle paths over time windows (docs/METHOD.md section 8).

In a window [start, end] (seconds) with centre t0 and half-width h, theta(t) ~ sum a_k u^k with
u = (t - t0) / h, fitted by least squares (scaled time keeps it well conditioned); the stored
coefficients are the derivatives theta^(k)(t0) = k! a_k / h^k (degrees, degrees/s^k).
"""

from dataclasses import dataclass
from math import factorial

import numpy as np

from .. import tolerances as tol
from ..errors import CoreError
from ..model.expansion import Expansion as Expansion  # what a fit returns, re-exported


def fit_window(times, values, start, end, order=3, segment=0, dof=0):
    """Fit one window of an angle path by a polynomial in scaled time.

    Parameters
    ----------
    times, values : (F,) array_like
        Seconds and degrees; NaN values are skipped.
    start, end : float
        The window, seconds (``end > start``).
    order : int
        Polynomial order, 0 to 10.
    segment, dof : int
        Stored in the expansion: which freedom it is.

    Returns
    -------
    (Expansion, float)
        The expansion (derivatives at the window's centre) and its RMS residual, degrees.

    Raises
    ------
    CoreError
        For an order outside 0-10, ``end <= start``, or fewer valid samples than order + 1.

    Examples
    --------
    >>> t = np.arange(0, 1, 0.01)
    >>> exp, rms = fit_window(t, 5 + 2 * t - 3 * t ** 2, 0.2, 0.6, order=2)
    >>> [round(float(c), 9) for c in exp.coefficients], round(rms, 9)
    ([5.32, -0.4, -6.0], 0.0)
    """
    t = np.asarray(times, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    if not 0 <= order <= 10:
        raise CoreError(f"an expansion order from 0 to 10, got {order}")
    if not end > start:
        raise CoreError(f"a window with end after start, got {start} to {end} s")
    inside = (t >= start) & (t <= end) & np.isfinite(v)
    if inside.sum() < order + 1:
        raise CoreError(f"the window {start:g}-{end:g} s holds {int(inside.sum())} valid samples; "
                        f"order {order} needs {order + 1}")
    t0, h = (start + end) / 2, (end - start) / 2
    u = (t[inside] - t0) / h
    V = np.vander(u, order + 1, increasing=True)
    a, *_ = np.linalg.lstsq(V, v[inside], rcond=None)
    coeffs = np.array([factorial(k) * a[k] / h ** k for k in range(order + 1)])
    exp = Expansion(segment, dof, t0, float(start), float(end), order, coeffs)
    resid = v[inside] - V @ a
    return exp, float(np.sqrt(np.mean(resid ** 2)))


@dataclass(frozen=True, eq=False)
class WindowReport:
    """One window of :func:`windows`.

    Attributes
    ----------
    expansion : Expansion
    residual : float
        RMS degrees inside the window.
    prediction : float
        RMS degrees of this expansion over the next window (NaN for the last).
    worst : float
        The largest miss inside the window, degrees.
    """

    expansion: Expansion
    residual: float
    prediction: float
    worst: float = float("nan")


def windows(times, values, window, order=3, segment=0, dof=0, start=None, end=None, skipped=None,
            tolerance=None):
    """Cover [start, end] with consecutive windows of ``window`` seconds, broken where the values
    jump or stop for long (:func:`breaks`), and halved where the expansion misses them by more than
    ``tolerance``.

    Parameters
    ----------
    times, values : (F,) array_like
        Seconds and degrees (NaN in gaps).
    window : float
        Seconds per window; a last window under half of it joins the one before.
    order, segment, dof : int
        As for :func:`fit_window`.
    start, end : float or None
        Seconds (default: the first and last time).
    skipped : list or None
        Receives (start, end) seconds of each window left out because it holds fewer valid
        samples than the order needs (inside a gap).
    tolerance : float or None
        Degrees: a window whose expansion misses a value by more is split in two halves, again
        while both halves hold twice the samples the order needs (None or 0: fixed windows).

    Returns
    -------
    list of WindowReport

    Raises
    ------
    CoreError
        For ``window <= 0`` (and as :func:`fit_window` for a bad order).
    """
    t = np.asarray(times, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    start = float(t[0] if start is None else start)
    end = float(t[-1] if end is None else end)
    if window <= 0:
        raise CoreError(f"a window of more than 0 s, got {window}")
    edges = list(np.arange(start, end, window)) + [end]
    if len(edges) > 2 and edges[-1] - edges[-2] < window / 2:
        edges.pop(-2)
    cuts = breaks(t, v, start, end)
    # an edge within a quarter window of a break gives way to it, so no window is a sliver
    edges = sorted(set(e for e in edges if e in (start, end) or min((abs(e - b) for b in cuts), default=window)
                       >= window / 4) | set(cuts))
    fitted = []
    for a, b in zip(edges[:-1], edges[1:]):
        if ((t >= a) & (t <= b) & np.isfinite(v)).sum() < order + 1:
            if skipped is not None:
                skipped.append((float(a), float(b)))
            continue
        fitted += _adapted(t, v, a, b, order, segment, dof, tolerance)
    reports = []
    for k, (exp, res, worst) in enumerate(fitted):
        prediction = float("nan")
        if k + 1 < len(fitted):
            nxt = fitted[k + 1][0]
            inside = (t >= nxt.start) & (t <= nxt.end) & np.isfinite(v)
            prediction = float(np.sqrt(np.mean((exp(t[inside]) - v[inside]) ** 2)))
        reports.append(WindowReport(exp, res, prediction, worst))
    return reports


def breaks(times, values, start, end):
    """Times inside (start, end) where no window may run across: midway between two consecutive
    valid samples whose values change faster than FASTEST_TURN_DEGREES_PER_SECOND (an Euler channel
    swinging through gimbal lock, or a flip: no polynomial follows such a step), and midway across
    each run of missing values longer than MAX_FILL_SECONDS (the motion on its two sides is not one
    polynomial's: no marker path is trusted to stay near a cubic for longer).

    Parameters
    ----------
    times, values : (F,) array_like
        Seconds and degrees (NaN in gaps).
    start, end : float
        Seconds.

    Returns
    -------
    list of float
        Seconds, ascending.
    """
    t = np.asarray(times, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    ok = np.isfinite(v) & np.isfinite(t)
    t, v = t[ok], v[ok]
    if len(t) < 2:
        return []
    dt = np.diff(t)
    jump = (dt > 0) & (np.abs(np.diff(v)) > tol.FASTEST_TURN_DEGREES_PER_SECOND * np.where(dt > 0, dt, 1.0))
    mids = (t[:-1] + t[1:])[jump | (dt > tol.MAX_FILL_SECONDS)] / 2
    return [float(m) for m in mids if start < m < end]


def _adapted(t, v, a, b, order, segment, dof, tolerance):
    """[(expansion, RMS, worst miss)] over [a, b]: one window, or its halves fitted in turn while
    it misses by more than ``tolerance`` degrees and both halves hold 2 (order + 1) samples."""
    exp, res = fit_window(t, v, a, b, order, segment, dof)
    inside = (t >= a) & (t <= b) & np.isfinite(v)
    worst = float(np.max(np.abs(exp(t[inside]) - v[inside])))
    if not tolerance or worst <= tolerance:
        return [(exp, res, worst)]
    mid = (a + b) / 2
    need = 2 * (order + 1)
    if ((t >= a) & (t <= mid) & np.isfinite(v)).sum() < need or ((t >= mid) & (t <= b) & np.isfinite(v)).sum() < need:
        return [(exp, res, worst)]
    return (_adapted(t, v, a, mid, order, segment, dof, tolerance)
            + _adapted(t, v, mid, b, order, segment, dof, tolerance))


def bezier_keys(expansion, frames, fps, frame_at_zero):
    """Bezier keys on which an F-curve through ``frames`` evaluates to the expansion.

    Order 3 or less: one segment from the first frame to the last, its handles at the thirds (a
    cubic in time is exactly one Bezier segment whose handle times are at the thirds); higher
    orders: a key on every frame, each segment the cubic with the expansion's values and slopes at
    both ends. The outer handles follow the end slopes, so segments to neighbouring keys join
    smoothly.

    Parameters
    ----------
    expansion : Expansion
    frames : (K,) array_like
        Ascending contiguous integer scene frames the expansion covers.
    fps : float
        Scene frames per second.
    frame_at_zero : float
        The scene frame of time 0: t = (f - frame_at_zero) / fps seconds.

    Returns
    -------
    (co, left, right) : three (N, 2) ndarrays
        Keys and their left and right handles, (frame, degrees).

    Examples
    --------
    >>> e = Expansion(0, 0, 0.0, 0.0, 1.0, 3, np.array([1.0, 2.0, 6.0, 12.0]))
    >>> co, left, right = bezier_keys(e, np.arange(1, 5), fps=3.0, frame_at_zero=1.0)
    >>> co.tolist(), right[0].round(4).tolist(), left[1].round(4).tolist()
    ([[1.0, 1.0], [4.0, 8.0]], [2.0, 1.6667], [3.0, 3.3333])
    """
    f = np.asarray(frames, dtype=np.float64)
    t = (f - frame_at_zero) / fps
    if len(f) == 1 or expansion.order <= 3:
        ends = [0, len(f) - 1] if len(f) > 1 else [0]
    else:
        ends = list(range(len(f)))
    knots, times = f[ends], t[ends]
    value = expansion(times)
    slope = expansion.derivative(times, 1) / fps          # degrees per frame
    co = np.column_stack([knots, value])
    left = np.column_stack([knots - 1 / 3, value - slope / 3])
    right = np.column_stack([knots + 1 / 3, value + slope / 3])
    if expansion.order <= 3 and len(ends) == 2:
        span = knots[1] - knots[0]
        T = span / fps
        d1, d2 = slope[0] * fps * T, expansion.derivative(times[:1], 2)[0] * T * T / 2
        right[0] = [knots[0] + span / 3, value[0] + d1 / 3]
        left[1] = [knots[1] - span / 3, value[0] + 2 * d1 / 3 + d2 / 3]
    elif len(ends) > 1:
        step = np.diff(knots)
        right[:-1, 0] = knots[:-1] + step / 3
        left[1:, 0] = knots[1:] - step / 3
        right[:-1, 1] = value[:-1] + slope[:-1] * step / 3
        left[1:, 1] = value[1:] - slope[1:] * step / 3
    return co, left, right


def owned_frames(expansions, fps, frame_at_zero):
    """The frames each expansion alone covers: from its start to its end, less those from the start
    of a later expansion of the same freedom on (consecutive windows share their edge; the later
    one owns it).

    Parameters
    ----------
    expansions : list of Expansion
    fps : float
        Scene frames per second.
    frame_at_zero : float
        The scene frame of time 0.

    Returns
    -------
    dict
        {index into ``expansions``: (K,) int ndarray of scene frames}; an expansion that covers
        no whole frame is left out.
    """
    out = {}
    for i, e in enumerate(expansions):
        first = int(np.ceil(frame_at_zero + e.start * fps - 1e-9))
        last = int(np.floor(frame_at_zero + e.end * fps + 1e-9))
        for other in expansions:
            if other is not e and (other.segment, other.dof) == (e.segment, e.dof) and e.start < other.start <= e.end:
                last = min(last, int(np.ceil(frame_at_zero + other.start * fps - 1e-9)) - 1)
        if last >= first:
            out[i] = np.arange(first, last + 1)
    return out
