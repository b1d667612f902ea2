"""The solved skeleton: joints, per-take frames and centres, and their JSON form.

Kinds of joint: BALL, HINGE (one rotational freedom, or planar motion), FIXED (no freedoms: its
centre comes from the figure), UNSOLVED (with the reason as its warning).
"""

from dataclasses import dataclass, field

import numpy as np

from ..errors import CoreError

BALL, HINGE, FIXED, UNSOLVED = "ball", "hinge", "fixed", "unsolved"
NO_JOINT_SOLVED = "no joint could be solved"     # how a solve says it is no result (and its warning starts)
# The parts of a person a found layout may keep alone (core.maths.discovery): its pelvis and legs,
# or its trunk, head and arms
LOWER_BODY = "lower body"
UPPER_BODY = "upper body"
PARTS = (LOWER_BODY, UPPER_BODY)
_NAN3 = np.full(3, np.nan)


def plain(value):
    """A JSON-ready copy: arrays to lists, NaN and infinities to None (strict parsers reject NaN).

    Parameters
    ----------
    value : object
        Nested dicts, lists, tuples, arrays and numbers.

    Returns
    -------
    object

    Examples
    --------
    >>> plain({"a": np.array([1.0, np.nan]), "n": np.int64(3)})
    {'a': [1.0, None], 'n': 3}
    """
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (float, np.floating)):
        return float(value) if np.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


@dataclass(frozen=True, eq=False)
class JointSolution:
    """One solved (or unsolved) joint.

    Attributes
    ----------
    name, segment, parent : str
        The joint, its segment and the parent segment.
    kind : {'ball', 'hinge', 'fixed', 'unsolved'}
    solved : bool
    center_in_parent, center_in_child : (3,) ndarray
        Metres in the parent's and the segment's marker frames.
    axis_in_parent : (3,) ndarray
        Unit hinge axis (for a ball, the least-determined direction).
    rms : float
        Geometric RMS residual, metres.
    std_error : float
        Metres: the standard error of the world centre in any one frame, its place in the parent's
        frame (sqrt(trace(covariance))) and the parent frame's frame-to-frame noise at it.
    n : int
        Samples used.
    frames_used : tuple of int
    radii : tuple of float
        Each marker's distance from the centre, metres.
    warnings : tuple of str
    covariance : (3, 3) ndarray
        Of center_in_parent, m^2, combined with the anatomical prior.
    method : {'sphere', 'score', 'figure', ''}
        One-sided closed form, symmetric SCoRE, a fixed joint's figure centre.
    data_share : float
        0-1: how much of the position the motion determined (the rest came from the prior).
    prior_in_parent : (3,) ndarray
        The prior, or NaN.
    prior_source : str
        The rule the prior came from ('davis', 'chord', 'landmarks', 'anchor', 'anchor pair',
        'centroid', ...; :data:`core.tolerances.PRIOR_SD`), '' without one.
    prior_covariance : (3, 3) ndarray
        Its covariance in the parent's frame, m^2 (tighter along a hinge axis for some rules), or
        NaN.
    data_in_parent : (3,) ndarray
        The motion's own estimate before the prior (metres, parent frame), or NaN.
    data_covariance : (3, 3) ndarray
        Its covariance, m^2 (singular along a hinge axis), or NaN.
    motion_degrees : float
        The sweep of the joint's farthest marker about the centre (the one-sided fit), or NaN.
    soft_tissue : float
        RMS slow change of the joint's segments' marker distances (m): the soft tissue the
        capture shows, or NaN.
    implausible : tuple of str
        Why the result is anatomically implausible (empty when it is not).
    """

    name: str
    segment: str
    parent: str
    kind: str
    solved: bool
    center_in_parent: np.ndarray
    center_in_child: np.ndarray
    axis_in_parent: np.ndarray
    rms: float = float("nan")
    std_error: float = float("nan")
    n: int = 0
    frames_used: tuple = ()
    radii: tuple = ()
    warnings: tuple = ()
    covariance: np.ndarray = field(default_factory=lambda: np.full((3, 3), np.nan))
    method: str = ""
    data_share: float = float("nan")
    prior_in_parent: np.ndarray = field(default_factory=lambda: _NAN3.copy())
    implausible: tuple = ()
    prior_source: str = ""
    data_in_parent: np.ndarray = field(default_factory=lambda: _NAN3.copy())
    data_covariance: np.ndarray = field(default_factory=lambda: np.full((3, 3), np.nan))
    motion_degrees: float = float("nan")
    soft_tissue: float = float("nan")
    prior_covariance: np.ndarray = field(default_factory=lambda: np.full((3, 3), np.nan))

    @property
    def prior_sd(self):
        """The prior's RMS standard deviation per axis (m), sqrt(trace / 3) of its covariance; NaN
        without one."""
        return float(np.sqrt(np.trace(self.prior_covariance) / 3))

    @classmethod
    def unsolved(cls, name, segment, parent, reason, frames_used=()):
        """A joint that could not be solved, with the reason as its one warning."""
        return cls(name, segment, parent, UNSOLVED, False, _NAN3.copy(), _NAN3.copy(), _NAN3.copy(),
                   frames_used=tuple(frames_used), warnings=(reason,))

    def as_dict(self):
        return plain({"name": self.name, "segment": self.segment, "parent": self.parent, "kind": self.kind,
                       "solved": self.solved, "center_in_parent": self.center_in_parent,
                       "center_in_child": self.center_in_child, "axis_in_parent": self.axis_in_parent,
                       "rms": self.rms, "std_error": self.std_error, "n": self.n,
                       "frames_used": list(self.frames_used), "radii": list(self.radii),
                       "warnings": list(self.warnings), "covariance": self.covariance,
                       "method": self.method, "data_share": self.data_share,
                       "prior_in_parent": self.prior_in_parent, "prior_source": self.prior_source,
                       "prior_sd": self.prior_sd, "prior_covariance": self.prior_covariance,
                       "data_in_parent": self.data_in_parent, "data_covariance": self.data_covariance,
                       "motion_degrees": self.motion_degrees, "soft_tissue": self.soft_tissue,
                       "implausible": list(self.implausible)})


@dataclass(frozen=True, eq=False)
class Take:
    """Per-frame results of one capture, world metres, NaN where unavailable.

    Attributes
    ----------
    origins : (F, S, 3) ndarray
        Each segment's marker-frame origin.
    axes : (F, S, 3, 3) ndarray
        Each segment's marker-frame axes (columns).
    centres : (F, J, 3) ndarray
        Each joint's centre, in :attr:`Solution.joints` order.
    rate : float
        Frames per second.
    first_frame : int
    """

    origins: np.ndarray
    axes: np.ndarray
    centres: np.ndarray
    rate: float
    first_frame: int = 1


@dataclass(frozen=True, eq=False)
class Solution:
    """The solved skeleton.

    Attributes
    ----------
    joints : tuple of JointSolution
        In figure pre-order, the root excluded.
    segment_names : tuple of str
    takes : tuple of Take
    reference_frame : int
        The frame the rest pose is taken at where the marker set gives no positions.
    rest_axes : (S, 3, 3) ndarray
        Each segment's marker frame at the figure's rest pose (NaN where unknown).
    segment_markers : dict
        {segment: marker labels}.
    rest_origins : (S, 3) ndarray or None
    warnings : tuple of str
    markerset : str
        The marker set used.
    ignored_labels : tuple of str
        Capture labels it left out.
    matched : str
        How the labels were matched, in words.
    found : dict or None
        Where the motion decided the segments: what it found
        (:meth:`core.maths.discovery.Discovery.as_dict`).
    used_markerset : MarkerSet or None
        The marker set the solve used (bundled, given, or found from the motion).
    """

    joints: tuple
    segment_names: tuple
    takes: tuple
    reference_frame: int
    rest_axes: np.ndarray
    segment_markers: dict = field(default_factory=dict)
    rest_origins: np.ndarray = None
    warnings: tuple = ()
    markerset: str = ""
    ignored_labels: tuple = ()
    matched: str = ""
    found: dict = None
    used_markerset: object = None

    @property
    def joint_names(self):
        return tuple(j.name for j in self.joints)

    def joint(self, name):
        for j in self.joints:
            if j.name == name or j.segment == name:
                return j
        raise CoreError(f"no joint {name!r} in the solution")

    def as_dict(self):
        return plain({"segments": list(self.segment_names), "reference_frame": self.reference_frame,
                       "markerset": self.markerset, "matched": self.matched,
                       "ignored_labels": list(self.ignored_labels), "found": self.found,
                       "joints": [j.as_dict() for j in self.joints], "warnings": list(self.warnings),
                       "takes": [{"frames": len(t.origins), "rate": t.rate, "first_frame": t.first_frame}
                                 for t in self.takes]})
