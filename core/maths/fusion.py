"""Fusion: the motion's estimate of a joint centre merged with its anatomical prior.

c = (H + P^-1)^-1 (H c_d + P^-1 c0), Cov = (H + P^-1)^-1, H = Cov_d^+ (:func:`core.maths.anatomy.
combine`): directions the motion measured follow it, the rest follow anatomy. Where the two
disagree by more than their covariances allow (PRIOR_CONFLICT_CHI2), the prior (a population's figure)
is the suspect, not this subject's motion: the motion decides alone, and the user is told.
Metres in the parent segment's frame, covariances m^2.
"""

from dataclasses import dataclass

import numpy as np

from .. import tolerances as tol
from . import anatomy

MODES = ("fused", "data", "prior")


@dataclass(frozen=True, eq=False)
class Fusion:
    """A fused joint centre.

    Attributes
    ----------
    center : (3,) ndarray
        Metres, the parent's frame.
    covariance : (3, 3) ndarray
        m^2.
    share : float
        The data's share, 0-1 (:func:`core.maths.anatomy.combine`).
    used_prior : bool
        Whether the prior went in.
    note : str
        Why the prior was set aside ('' when it was not).
    own : (3, 3) ndarray or None
        m^2, the covariance of the part of the error the data bring, ``C H C``: what is left when
        the prior's part cancels (two joints whose priors share one rule on one segment's markers).
        None: all of ``covariance``.
    """

    center: np.ndarray
    covariance: np.ndarray
    share: float
    used_prior: bool
    note: str = ""
    own: object = None

    @property
    def own_covariance(self):
        """(3, 3) m^2: ``own``, or the whole covariance where the data alone decided."""
        return self.covariance if self.own is None else self.own


def conflict(estimate_center, estimate_cov, prior_center, prior_cov):
    """The squared Mahalanobis distance between the data and the prior over the directions the data
    measure, and how many directions those are.

    Parameters
    ----------
    estimate_center : (3,) array_like
    estimate_cov : (3, 3) array_like
        Singular where the data say nothing (a hinge's axis).
    prior_center : (3,) array_like
    prior_cov : (3, 3) array_like
        m^2.

    Returns
    -------
    (float, int)
        d^T (C_d + P)^+ d on the data's support, and its rank (0: the data measure nothing).
    """
    S = anatomy.support(estimate_cov)
    rank = int(round(np.trace(S)))
    if rank == 0:
        return 0.0, 0
    d = S @ (np.asarray(estimate_center) - np.asarray(prior_center))
    combined = S @ (estimate_cov + prior_cov) @ S
    return float(max(d @ np.linalg.pinv(combined, hermitian=True) @ d, 0.0)), rank


def fuse(estimate_center, estimate_cov, prior, mode="fused"):
    """The joint centre from the data estimate and its prior.

    Parameters
    ----------
    estimate_center : (3,) array_like
    estimate_cov : (3, 3) array_like
    prior : JointPrior or None
    mode : {'fused', 'data', 'prior'}
        'data' and 'prior' give each alone (the truth benchmark's columns).

    Returns
    -------
    Fusion
    """
    if prior is None or mode == "data":
        return Fusion(np.asarray(estimate_center), np.asarray(estimate_cov), 1.0, False)
    if mode == "prior":
        return Fusion(prior.point, prior.covariance, 0.0, True, own=np.zeros((3, 3)))
    d2, rank = conflict(estimate_center, estimate_cov, prior.point, prior.covariance)
    if rank and d2 > tol.PRIOR_CONFLICT_CHI2[rank] * tol.DATA_SD_SLACK ** 2:
        gap = float(np.linalg.norm(anatomy.support(estimate_cov) @ (np.asarray(estimate_center) - prior.point)))
        note = (f"the motion puts the centre {gap * 1000:.0f} mm from the {prior.source} prior, more than both "
                f"uncertainties allow (chi-square {d2:.0f} on {rank}): the motion decides")
        return Fusion(np.asarray(estimate_center), np.asarray(estimate_cov) + _along_unmeasured(estimate_cov, prior),
                      1.0, False, note, own=np.asarray(estimate_cov))
    center, cov, share = anatomy.combine(estimate_center, estimate_cov, prior.point, prior.covariance)
    return Fusion(center, cov, share, True, own=cov @ anatomy.information(estimate_cov) @ cov)


def _along_unmeasured(cov, prior):
    """The prior's variance in the directions the data does not measure (a hinge's axis), so the
    covariance stays finite there."""
    N = np.eye(3) - anatomy.support(cov)
    return N @ prior.covariance @ N
