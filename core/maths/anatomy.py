"""Anatomy for joint centres: Plug-in Gait's regressions (the Davis hip, the knee and ankle chord),
subject measurements from a C3D's PROCESSING group, the anchor offsets the figure gives, and the
closed-form combination of an estimate with a prior.

The rules that choose a joint's prior from these are :mod:`core.maths.priors`. :func:`combine`
merges an estimate with covariance C (information H = C^+, possibly singular) and a prior of
covariance P: c = (H + P^-1)^-1 (H c_d + P^-1 c0), Cov = (H + P^-1)^-1; the data's share
tr(H Cov) / 3 says how much of the position was measured rather than assumed.
"""

from dataclasses import dataclass

import numpy as np

from .. import tolerances as tol


@dataclass(frozen=True, eq=False)
class JointPrior:
    """An anatomical prior for one joint centre.

    Attributes
    ----------
    point : (3,) ndarray
        The centre in the parent segment's marker frame, metres.
    covariance : (3, 3) ndarray
        Its covariance in that frame, m^2: the rule's measured error (:data:`core.tolerances.
        PRIOR_SD`; along and across a hinge axis where the rule is tighter along it).
    source : str
        The rule it came from: a key of :data:`core.tolerances.PRIOR_SD`.
    """

    point: np.ndarray
    covariance: np.ndarray
    source: str

    @classmethod
    def isotropic(cls, point, sd, source):
        """A prior of standard deviation ``sd`` (m) in every direction."""
        return cls(point, np.eye(3) * float(sd) ** 2, source)

    @classmethod
    def on_axis(cls, point, axis, along, across, source):
        """A prior of standard deviation ``along`` (m) along a unit ``axis`` (3,) and ``across`` in
        the directions perpendicular to it."""
        a = np.asarray(axis, dtype=np.float64)
        a = a / np.linalg.norm(a)
        A = np.outer(a, a)
        return cls(point, along ** 2 * A + across ** 2 * (np.eye(3) - A), source)

    @property
    def sd(self):
        """The RMS standard deviation per axis, metres: sqrt(trace / 3)."""
        return float(np.sqrt(np.trace(self.covariance) / 3))

# joint -> (PROCESSING width, lateral marker it is measured from)
WIDTHS = {"LeftKnee": ("LKNEEWIDTH", "LKNE"), "RightKnee": ("RKNEEWIDTH", "RKNE"),
          "LeftAnkle": ("LANKLEWIDTH", "LANK"), "RightAnkle": ("RANKLEWIDTH", "RANK")}
DEFAULT_MARKER_DIAMETER = 0.014   # metres: the usual 14 mm marker


def processing(parameters, name):
    """A PROCESSING length in metres (Vicon writes millimetres; a value under
    PROCESSING_METRES_BELOW is taken to be metres already).

    Parameters
    ----------
    parameters : dict
        A capture's C3D parameters.
    name : str
        The PROCESSING entry, 'LKneeWidth' say.

    Returns
    -------
    float or None
        None where absent or not positive.
    """
    value = (parameters or {}).get("PROCESSING", {}).get(name.upper())
    try:
        v = float(np.ravel(value)[0])
    except (TypeError, ValueError, IndexError):
        return None
    if not np.isfinite(v) or v <= 0:
        return None
    return v if v < tol.PROCESSING_METRES_BELOW else v / 1000.0


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def davis_hip(markers, side, parameters, sacrum_label="SACR"):
    """Plug-in Gait's hip centre by the Davis regression.

    Leg length (ASIS to medial malleolus) is PROCESSING ?LegLength or the 95th percentile of the
    ASIS-ankle distance; the inter-ASIS and ASIS-trochanter distances come from PROCESSING or are
    measured and regressed as Plug-in Gait does.

    Parameters
    ----------
    markers : dict
        {marker-set label: (F, 3) world positions, metres} with LASI, RASI and the sacrum (or
        LPSI and RPSI).
    side : {'L', 'R'}
    parameters : dict
        The capture's C3D parameters.
    sacrum_label : str
        The sacral marker's label (Plug-in Gait's SACR, Helen Hayes' VSAC).

    Returns
    -------
    (F, 3) ndarray or None
        World metres; None where the pelvis markers are missing.
    """
    if "LASI" not in markers or "RASI" not in markers:
        return None
    if sacrum_label in markers:
        sacrum = markers[sacrum_label]
    elif "LPSI" in markers and "RPSI" in markers:
        sacrum = (markers["LPSI"] + markers["RPSI"]) / 2
    else:
        return None
    lasi, rasi = markers["LASI"], markers["RASI"]
    origin = (lasi + rasi) / 2
    y = _unit(lasi - rasi)
    back = origin - sacrum
    x = _unit(back - np.sum(back * y, axis=1, keepdims=True) * y)
    z = np.cross(x, y)
    legs = []
    for s in "LR":
        length = processing(parameters, f"{s}LEGLENGTH")
        if length is None and f"{s}ANK" in markers:
            d = np.linalg.norm(markers[f"{s}ASI"] - markers[f"{s}ANK"], axis=1)
            length = float(np.nanpercentile(d, 95)) if np.isfinite(d).any() else None
        if length is not None:
            legs.append(length)
    if not legs:
        return None
    leg = float(np.mean(legs)) * 1000                       # the regression is in millimetres
    asis = processing(parameters, "INTERASISDISTANCE")
    if asis is None:
        asis = float(np.nanmedian(np.linalg.norm(lasi - rasi, axis=1)))
    trochanter = processing(parameters, f"{side}ASISTROCANTERDISTANCE")
    trochanter = trochanter * 1000 if trochanter is not None else 0.1288 * leg - 48.56
    diameter = processing(parameters, "MARKERDIAMETER") or DEFAULT_MARKER_DIAMETER
    C = leg * 0.115 - 15.3
    theta, beta = 0.5, 0.314
    radius = diameter * 1000 / 2
    xh = (-trochanter - radius) * np.cos(beta) + C * np.cos(theta) * np.sin(beta)
    yh = (asis * 1000 / 2 - C * np.sin(theta)) * (1 if side == "L" else -1)
    zh = (-trochanter - radius) * np.sin(beta) - C * np.cos(theta) * np.cos(beta)
    return origin + (xh * x + yh * y + zh * z) / 1000


def chord(proximal, wand, lateral, delta):
    """Plug-in Gait's chord point: at ``delta`` from ``lateral``, with the line to ``proximal``
    square to the line to ``lateral``, in the plane of the three points, on the side away from
    ``wand``.

    Parameters
    ----------
    proximal, wand, lateral : (F, 3) array_like
        World metres.
    delta : float or (F,) array_like
        Metres.

    Returns
    -------
    (F, 3) ndarray

    Examples
    --------
    >>> hip, wand, knee = np.array([[0.0, 0, 0.4]]), np.array([[0.08, 0, 0.2]]), np.array([[0.05, 0, 0]])
    >>> p = chord(hip, wand, knee, 0.05)
    >>> round(float(np.linalg.norm(p - knee)), 6), bool(abs(((hip - p) @ (knee - p).T)[0, 0]) < 1e-12)
    (0.05, True)
    """
    u = lateral - proximal
    length = np.linalg.norm(u, axis=1, keepdims=True)
    u = u / length
    w = wand - proximal
    n = w - np.sum(w * u, axis=1, keepdims=True) * u
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    t = delta ** 2 / length
    side = np.sqrt(np.maximum(delta ** 2 - t ** 2, 0.0))
    return lateral - t * u - side * n


def turn_about(points, a, b, angle):
    """Points turned (right-handed) about the lines from ``a`` to ``b``.

    Parameters
    ----------
    points, a, b : (F, 3) array_like
        Metres.
    angle : float
        Radians.

    Returns
    -------
    (F, 3) ndarray
    """
    from .rotations import rotvec_to_matrix
    u = b - a
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    return a + np.einsum("fij,fj->fi", rotvec_to_matrix(u * angle), points - a)


def rotation_parameter(parameters, name):
    """A PROCESSING angle, radians as Vicon writes them.

    Parameters
    ----------
    parameters : dict
    name : str

    Returns
    -------
    float
        0 where absent.
    """
    value = (parameters or {}).get("PROCESSING", {}).get(name.upper())
    try:
        v = float(np.ravel(value)[0])
    except (TypeError, ValueError, IndexError):
        return 0.0
    return v if np.isfinite(v) else 0.0


def in_frame(world, origins, axes):
    """World points expressed in moving frames: their median position in the frame.

    Parameters
    ----------
    world : (F, 3) array_like
    origins : (F, 3) array_like
    axes : (F, 3, 3) array_like

    Returns
    -------
    (3,) ndarray
        Metres; NaN if never seen.
    """
    q = np.einsum("fji,fj->fi", axes, world - origins)
    q = q[np.isfinite(q).all(axis=1)]
    return np.median(q, axis=0) if len(q) else np.full(3, np.nan)


def straddling_pair(joint_rest, rest):
    """The two markers whose midpoint lies nearest a joint at rest, within ANCHOR_PAIR (lateral
    and medial epicondyles or malleoli, the two wrist markers).

    Parameters
    ----------
    joint_rest : (3,) array_like
        The joint's rest position, world metres.
    rest : dict
        {label: (3,) world rest position}.

    Returns
    -------
    (tuple of str, (3,) ndarray) or None
        The two labels and their midpoint (world metres at rest); None where no pair straddles it.
    """
    labels = list(rest)
    best = None
    for a in range(len(labels)):
        for b in range(a + 1, len(labels)):
            mid = (rest[labels[a]] + rest[labels[b]]) / 2
            d = np.linalg.norm(mid - joint_rest)
            if d < tol.ANCHOR_PAIR and (best is None or d < best[0]):
                best = (d, (labels[a], labels[b]), mid)
    return None if best is None else best[1:]


def anchor_offset(joint_rest, rest, B, parameters, joint_name, axis=None, scale=1.0):
    """The anchor rule of a joint's prior: which markers it hangs from and its offset in the
    parent's frame.

    Parameters
    ----------
    joint_rest : (3,) array_like
        The joint's rest position, world metres.
    rest : dict
        {label: (3,) world rest position} of the markers that frame the parent.
    B : (3, 3) array_like
        The parent's rest axes.
    parameters : dict
        The capture's C3D parameters.
    joint_name : str
    axis : (3,) array_like or None
        A measured hinge axis in the parent's frame; a single anchor's offset is then taken along
        it, on the side the figure puts the joint.
    scale : float
        The subject's size over the figure's: the figure's offset is scaled by it (a measured
        width is not).

    Returns
    -------
    (tuple of str, (3,) ndarray) or None
    """
    found = straddling_pair(joint_rest, rest)
    if found is None:
        near = min(rest, key=lambda lbl: np.linalg.norm(rest[lbl] - joint_rest), default=None)
        if near is None or np.linalg.norm(rest[near] - joint_rest) > tol.ANCHOR_MAX:
            return None
        found = (near,), rest[near]
    anchors, point = found
    offset = scale * (B.T @ (joint_rest - point))
    if axis is not None and len(anchors) == 1 and np.linalg.norm(offset) > 0:
        offset = np.linalg.norm(offset) * (axis if axis @ offset >= 0 else -axis)
    width = WIDTHS.get(joint_name)
    if width is not None and anchors == (width[1],):
        measured = processing(parameters, width[0])
        if measured is not None and np.linalg.norm(offset) > 0:
            diameter = processing(parameters, "MARKERDIAMETER") or DEFAULT_MARKER_DIAMETER
            offset = offset / np.linalg.norm(offset) * (measured / 2 + diameter / 2)
    return anchors, offset


def near_flexion_axis(direction, joint, rest_axes):
    """Whether a direction lies within AXIS_TRUST_DEGREES of the joint's flexion axis (the figure's
    first rotation axis), either way.

    Parameters
    ----------
    direction : (3,) array_like
        In the parent segment's frame, any length but zero.
    joint : Joint
        The figure's joint (False where it has no rotation).
    rest_axes : (3, 3) array_like
        The parent's frame at rest on the figure (columns; False where not finite).

    Returns
    -------
    bool
    """
    rest_axes = np.asarray(rest_axes, dtype=np.float64)
    if joint is None or not joint.rotations or not np.isfinite(rest_axes).all():
        return False
    axis = rest_axes.T @ joint.rotations[0].axis
    scale = float(np.linalg.norm(axis) * np.linalg.norm(direction))
    return scale > 0 and abs(float(axis @ direction)) >= np.cos(np.radians(tol.AXIS_TRUST_DEGREES)) * scale


def combine(center, cov, prior, prior_cov=None):
    """Closed-form merge of an estimate and a prior.

    Parameters
    ----------
    center : (3,) array_like
        The data's estimate, metres.
    cov : (3, 3) array_like
        Its covariance, m^2 (singular where the data say nothing).
    prior : (3,) array_like or None
        The prior's centre (None: the estimate is returned as it is).
    prior_cov : (3, 3) array_like or None
        The prior's covariance, m^2 (default: PRIOR_SD's centroid rule in every direction).

    Returns
    -------
    ((3,) ndarray, (3, 3) ndarray, float)
        Centre, covariance and the data's share in [0, 1].

    Examples
    --------
    >>> c, cov, share = combine(np.zeros(3), np.diag([1e-6, 1e-6, 0.0]), np.array([0, 0, 0.05]))
    >>> np.round(c, 4), round(share, 2)
    (array([0.  , 0.  , 0.05]), 0.66)
    """
    if prior is None or not np.isfinite(prior).all():
        return center, cov, 1.0
    P = tol.PRIOR_SD["centroid"] ** 2 * np.eye(3) if prior_cov is None else np.asarray(prior_cov, dtype=np.float64)
    H = information(cov)
    Pi = np.linalg.inv(P)
    out = np.linalg.inv(H + Pi)
    c = out @ (H @ center + Pi @ prior)
    return c, out, float(np.trace(H @ out) / 3)


def information(cov):
    """The information (3, 3) m^-2 an estimate's covariance carries: its pseudo-inverse, with
    COVARIANCE_FLOOR added in the directions it measures (none where it measures nothing).

    Parameters
    ----------
    cov : (3, 3) array_like
        m^2.

    Returns
    -------
    (3, 3) ndarray
    """
    cov = np.asarray(cov, dtype=np.float64)
    return np.linalg.pinv(cov + tol.COVARIANCE_FLOOR ** 2 * support(cov), hermitian=True)


def support(cov):
    """The projector onto the directions in which a covariance carries information (its range).

    Parameters
    ----------
    cov : (3, 3) array_like

    Returns
    -------
    (3, 3) ndarray
    """
    values, vectors = np.linalg.eigh((cov + cov.T) / 2)
    keep = values > 1e-12 * max(values.max(), 1e-300)
    return vectors[:, keep] @ vectors[:, keep].T
