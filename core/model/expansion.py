"""A Taylor expansion of one freedom's angle over a time window."""

from dataclasses import dataclass
from math import factorial

import numpy as np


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
        return self.derivative(t, 0)

    def derivative(self, t, k=1):
        """(N,) the k-th time derivative, degrees/s^k, at times t (N,) seconds."""
        dt = np.asarray(t, dtype=np.float64) - self.origin
        return sum(c / factorial(j - k) * dt ** (j - k) for j, c in enumerate(self.coefficients) if j >= k) \
            + np.zeros_like(dt)
