"""A solve scored against a synthetic truth: each joint's error, a hinge's error along and across
its true axis, its data share and its error over its reported standard error."""

from dataclasses import dataclass

import numpy as np

from ..model.solution import FIXED, HINGE


@dataclass(frozen=True)
class JointScore:
    """How far one solved joint lies from the truth.

    Attributes
    ----------
    name : str
    kind : str
        The solved kind (ball, hinge, fixed).
    error : float
        RMS over frames of the world centre's distance to the true centre, metres.
    along : float
        Hinges: RMS offset along the true axis (m); NaN otherwise.
    across : float
        Hinges: RMS distance to the true axis line (m); NaN otherwise.
    data_share : float
        The share measured rather than assumed, 0-1.
    std_error : float
        The reported standard error, metres.
    """

    name: str
    kind: str
    error: float
    along: float
    across: float
    data_share: float
    std_error: float

    @property
    def ratio(self):
        """Error over the reported standard error (about 1 when the uncertainty is honest)."""
        return self.error / self.std_error if self.std_error > 0 else np.nan


def score(solution, truth, figure, take=0):
    """Score every solved joint of a solution against the truth of a synthetic capture.

    Parameters
    ----------
    solution : Solution
    truth : dict
        From :func:`core.synthetic.synth.figure_capture` or :func:`core.synthetic.subjects.
        subject_capture`: 'centres' (F, S, 3) and 'rotations' (F, S, 3, 3).
    figure : Figure
        The figure the truth was made with (the subject's), for the true hinge axes.
    take : int

    Returns
    -------
    dict
        {joint name: JointScore}, solved joints only.
    """
    centres = solution.takes[take].centres
    out = {}
    for k, j in enumerate(solution.joints):
        if not j.solved:
            continue
        seg = figure.segment(j.segment)
        error = centres[:, k] - truth["centres"][:, seg.index]
        ok = np.isfinite(error).all(axis=1)
        if not ok.any():
            continue
        error = error[ok]
        along = across = np.nan
        rotations = seg.joint.rotations if seg.joint is not None else ()
        if j.kind == HINGE and len(rotations) == 1:
            axis = np.einsum("fij,j->fi", truth["rotations"][ok, seg.parent], rotations[0].axis)
            t = np.sum(error * axis, axis=1)
            along = _rms(t)
            across = _rms(np.linalg.norm(error - t[:, None] * axis, axis=1))
        out[j.name] = JointScore(j.name, j.kind, _rms(np.linalg.norm(error, axis=1)), along, across,
                                 float(j.data_share) if j.kind != FIXED else 0.0, float(j.std_error))
    return out


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def prior_offsets(solution, truth, figure, take=0):
    """Each prior's offset from the true centre, in the parent segment's frame.

    Parameters
    ----------
    solution : Solution
    truth : dict
        'centres' (F, S, 3) world metres.
    figure : Figure
        The figure the truth was made with.
    take : int

    Returns
    -------
    dict
        {joint name: (source, (3,) ndarray metres)} for the solved joints with a prior.
    """
    from ..maths.anatomy import in_frame
    t = solution.takes[take]
    out = {}
    for j in solution.joints:
        if not j.solved or not j.prior_source or not np.isfinite(j.prior_in_parent).all():
            continue
        seg = figure.segment(j.segment)
        true = in_frame(truth["centres"][:, seg.index], t.origins[:, seg.parent], t.axes[:, seg.parent])
        if np.isfinite(true).all():
            out[j.name] = (j.prior_source, j.prior_in_parent - true)
    return out
