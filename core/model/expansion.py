"""A Taylor expansion of one freedom's angle over a time window."""

from dataclasses import dataclass
from math import factorial

import numpy as np


@dataclass(frozen=True, eq=False)
class Expansion:
    """One freedom's Taylor expansion over a time window.

    Attributes
    ----------
    segment, dof : int
        The segment's index and the freedom's index among its rotations.
    origin, start, end : float
        Seconds: the expansion point and the window.
    order : int
    coefficients : (order + 1,) ndarray
        theta(t0), theta'(t0), theta''(t0) ... in degrees and degrees/s^k.

    Examples
    --------
    >>> e = Expansion(0, 0, 1.0, 0.5, 1.5, 2, np.array([10.0, 2.0, 4.0]))
    >>> e(np.array([1.0, 2.0])).tolist(), e.derivative(np.array([2.0]), 1).tolist()
    ([10.0, 14.0], [6.0])
    """

    segment: int
    dof: int
    origin: float
    start: float
    end: float
    order: int
    coefficients: np.ndarray

    def __call__(self, t):
        """(N,) degrees at times t (N,) seconds."""
        return self.derivative(t, 0)

    def derivative(self, t, k=1):
        """(N,) the k-th time derivative, degrees/s^k, at times t (N,) seconds."""
        dt = np.asarray(t, dtype=np.float64) - self.origin
        return sum(c / factorial(j - k) * dt ** (j - k) for j, c in enumerate(self.coefficients) if j >= k) \
            + np.zeros_like(dt)
