"""Taylor expansions of joint-angle paths over time windows (docs/METHOD.md section 8).

In a window [start, end] (seconds) with centre t0 and half-width h, theta(t) ~ sum a_k u^k with
u = (t - t0) / h, fitted by least squares (scaled time keeps it well conditioned); the stored
coefficients are the derivatives theta^(k)(t0) = k! a_k / h^k (degrees, degrees/s^k).
"""

from dataclasses import dataclass
from math import comb, factorial

import numpy as np

from .errors import CoreError


@dataclass(frozen=True, eq=False)
class Expansion:
    """One freedom's expansion: segment index, freedom index, origin/start/end seconds, order,
    coefficients (order + 1,) = theta(t0), theta'(t0), ... in degrees and degrees/s^k."""

    segment: int
    dof: int
    origin: float
    start: float
    end: float
    order: int
    coefficients: np.ndarray

    def __call__(self, t):
        """(N,) degrees at times t (N,) seconds."""
        dt = np.asarray(t, dtype=np.float64) - self.origin
        return sum(c / factorial(k) * dt ** k for k, c in enumerate(self.coefficients))


def fit_window(times, values, start, end, order=3, segment=0, dof=0):
    """Fit one window; returns ``(Expansion, rms residual degrees)``. NaN samples are skipped."""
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
    expansion: Expansion
    residual: float          # RMS degrees inside the window
    prediction: float        # RMS degrees of this expansion over the next window (NaN for the last)


def windows(times, values, window, order=3, segment=0, dof=0, start=None, end=None, skipped=None):
    """Cover [start, end] with consecutive windows of ``window`` seconds; a report per window.

    A window holding fewer valid samples than the order needs (inside a gap) is left out; its
    (start, end) seconds are appended to ``skipped`` when a list is given."""
    t = np.asarray(times, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    start = float(t[0] if start is None else start)
    end = float(t[-1] if end is None else end)
    if window <= 0:
        raise CoreError(f"a window of more than 0 s, got {window}")
    edges = list(np.arange(start, end, window)) + [end]
    if len(edges) > 2 and edges[-1] - edges[-2] < window / 2:
        edges.pop(-2)
    fitted = []
    for a, b in zip(edges[:-1], edges[1:]):
        if ((t >= a) & (t <= b) & np.isfinite(v)).sum() < order + 1:
            if skipped is not None:
                skipped.append((float(a), float(b)))
            continue
        fitted.append(fit_window(t, v, a, b, order, segment, dof))
    reports = []
    for k, (exp, res) in enumerate(fitted):
        prediction = float("nan")
        if k + 1 < len(fitted):
            nxt = fitted[k + 1][0]
            inside = (t >= nxt.start) & (t <= nxt.end) & np.isfinite(v)
            prediction = float(np.sqrt(np.mean((exp(t[inside]) - v[inside]) ** 2)))
        reports.append(WindowReport(exp, res, prediction))
    return reports


def frame_polynomial(expansion, fps, frame_at_zero):
    """Coefficients c_j (order + 1,) of sum c_j f^j in scene frames f, where time t (s) is
    (f - frame_at_zero) / fps. Expanded in float64; Blender stores them as float32."""
    f0 = frame_at_zero + expansion.origin * fps
    c = np.zeros(expansion.order + 1)
    for k, d in enumerate(expansion.coefficients):
        scale = d / factorial(k) / fps ** k
        for j in range(k + 1):
            c[j] += scale * comb(k, j) * (-f0) ** (k - j)
    return c
