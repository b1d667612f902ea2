"""Synthetic captures with known answers."""

import numpy as np

from ..maths.rotations import rotvec_to_matrix
from ..model.capture import Capture


def smooth_path(rng, frames, rate, dims, amplitude, max_hz=0.8, terms=4):
    """A smooth random signal: a sum of ``terms`` sinusoids per dimension, each below ``max_hz``,
    scaled so every dimension peaks near ``amplitude``.

    Parameters
    ----------
    rng : numpy.random.Generator
    frames : int
    rate : float
        Frames per second.
    dims : int
    amplitude : float
    max_hz : float
    terms : int

    Returns
    -------
    (frames, dims) ndarray
    """
    t = np.arange(frames)[:, None, None] / rate
    freq = rng.uniform(0.1, max_hz, (1, dims, terms))
    phase = rng.uniform(0, 2 * np.pi, (1, dims, terms))
    weight = rng.uniform(0.5, 1.0, (1, dims, terms))
    signal = (weight * np.sin(2 * np.pi * freq * t + phase)).sum(axis=2)
    peak = np.abs(signal).max(axis=0)
    return signal / np.where(peak > 0, peak, 1.0) * amplitude


def sphere_cap(rng, n, radius, degrees, sigma, center=(0.1, -0.2, 0.9), axis=(0, 0, 1)):
    """Points uniform on a spherical cap, with noise.

    Parameters
    ----------
    rng : numpy.random.Generator
    n : int
    radius : float
        Metres.
    degrees : float
        The cap's half-angle.
    sigma : float
        Gaussian noise per coordinate, metres.
    center : (3,) array_like
    axis : (3,) array_like
        The cap's direction from the centre.

    Returns
    -------
    ((n, 3) ndarray, (3,) ndarray)
        Points and the true centre, metres.
    """
    u = rng.uniform(np.cos(np.radians(degrees)), 1, n)
    phi = rng.uniform(0, 2 * np.pi, n)
    s = np.sqrt(1 - u * u)
    d = np.stack([s * np.cos(phi), s * np.sin(phi), u], 1)
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    v = np.cross([0.0, 0.0, 1.0], a)
    if np.linalg.norm(v) > 1e-12:
        d = d @ rotvec_to_matrix(v / np.linalg.norm(v) * np.arccos(np.clip(a[2], -1, 1))).T
    elif a[2] < 0:
        d = -d
    return np.asarray(center) + radius * d + rng.normal(scale=sigma, size=(n, 3)), np.asarray(center, float)


def rotating_segment(frames=600, rate=120.0, n_markers=4, centre=(0.0, 0.0, 1.0),
                     radii=(0.1, 0.3), amplitude_deg=60.0, noise=0.001, seed=0, label="M"):
    """Markers fixed on one segment that turns about a fixed ball joint.

    Parameters
    ----------
    frames : int
    rate : float
    n_markers : int
    centre : (3,) array_like
        The joint, metres.
    radii : (float, float)
        Range of the markers' distances from it, metres.
    amplitude_deg : float
        Peak-to-peak turn.
    noise : float
        Gaussian noise per coordinate, metres.
    seed : int
    label : str
        Marker labels are label1, label2 ...

    Returns
    -------
    (Capture, dict)
        The capture and its truth: 'centre' (3,), 'radii' (n_markers,), 'rotations' (frames, 3, 3).
    """
    rng = np.random.default_rng(seed)
    directions = rng.normal(size=(n_markers, 3))
    directions[:, 2] = -np.abs(directions[:, 2]) - 0.5
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    marker_radii = rng.uniform(radii[0], radii[1], n_markers)
    local = directions * marker_radii[:, None]
    rotvec = smooth_path(rng, frames, rate, 3, np.radians(amplitude_deg) / 2)
    rotations = rotvec_to_matrix(rotvec)
    centre = np.asarray(centre, dtype=np.float64)
    positions = centre + np.einsum("fij,mj->fmi", rotations, local)
    positions += rng.normal(scale=noise, size=positions.shape)
    labels = tuple(f"{label}{i + 1}" for i in range(n_markers))
    capture = Capture(labels=labels, positions=positions, rate=rate)
    return capture, {"centre": centre, "radii": marker_radii, "rotations": rotations}


def _marker_rest(figure, markerset):
    """[(label, segment index, offset (3,) from the segment's joint centre)] with positions."""
    out = []
    for m in markerset.markers:
        if m.position is None:
            continue
        out.append((m.label, figure.segment(m.segment).index, np.asarray(m.position, float)))
    return out


def centre_errors(solution, truth, figure, take=0):
    """How far each solved joint lies from the truth of a :func:`figure_capture`.

    Parameters
    ----------
    solution : Solution
    truth : dict
        From :func:`figure_capture`.
    figure : Figure
    take : int

    Returns
    -------
    dict
        {joint name: RMS metres of its world centre against ``truth['centres']``}, solved joints only.
    """
    centres = solution.takes[take].centres
    out = {}
    for k, j in enumerate(solution.joints):
        if j.solved:
            e = np.linalg.norm(centres[:, k] - truth["centres"][:, figure.segment(j.segment).index], axis=1)
            out[j.name] = float(np.sqrt(np.nanmean(e ** 2)))
    return out


def missing_runs(rng, positions, fraction):
    """Blank runs of 5-40 frames of every marker, in place, until ``fraction`` of its frames are
    missing.

    Parameters
    ----------
    rng : numpy.random.Generator
    positions : (F, M, 3) ndarray
        Set to NaN in the runs.
    fraction : float

    Returns
    -------
    None
        ``positions`` is changed in place.
    """
    frames = positions.shape[0]
    for k in range(positions.shape[1]):
        missing = int(fraction * frames)
        while missing > 0:
            run = int(min(missing, rng.integers(5, 40)))
            start = int(rng.integers(0, max(frames - run, 1)))
            positions[start:start + run, k] = np.nan
            missing -= run


def figure_capture(figure, markerset, frames=1200, rate=120.0, noise=0.001, seed=0,
                   range_fraction=0.8, gaps=0.0, wobble=0.0, walk=0.5, subject="", angles=None):
    """A synthetic capture of a figure carrying a marker set's markers: every rotational freedom
    follows a smooth random path over ``range_fraction`` of its limits (centred in them); the root
    also walks and turns.

    Parameters
    ----------
    figure : Figure
    markerset : MarkerSet
        Markers with positions on the figure.
    frames : int
    rate : float
    noise : float
        Metres per coordinate.
    seed : int
    range_fraction : float
    gaps : float
        Fraction of each marker's frames missing, in runs.
    wobble : float
        Metres of slow soft-tissue drift per marker.
    walk : float
        Metres the root walks.
    subject : str
        Labels get a ``subject:`` prefix when given.
    angles : dict or None
        {segment index: (frames, k) degrees} of the non-root freedoms to use instead of random
        paths (:func:`core.synthetic.subjects.gait_angles`); the root still walks and turns.

    Returns
    -------
    (Capture, dict)
        The capture and its truth: 'centres' (F, S, 3) world joint centres, 'rotations'
        (F, S, 3, 3) segment rotations from rest, 'angles' {segment index: (F, k) degrees},
        'root_translation' (F, 3).
    """
    from ..maths.kinematics import forward
    rng = np.random.default_rng(seed)
    rotations, angles_deg = {}, {}
    for seg in figure.segments:
        if seg.joint is None or not seg.joint.rotations:
            continue
        dofs = seg.joint.rotations
        lo = np.array([d.lower for d in dofs])
        hi = np.array([d.upper for d in dofs])
        if seg.parent is None:
            lo, hi = np.maximum(lo, [-15, -15, -60][:len(dofs)]), np.minimum(hi, [15, 15, 60][:len(dofs)])
        mid, half = (lo + hi) / 2, (hi - lo) / 2 * range_fraction
        path = smooth_path(rng, frames, rate, len(dofs), 1.0)
        deg = mid + half * path
        if angles is not None and seg.parent is not None:
            deg = np.asarray(angles[seg.index], float)
        angles_deg[seg.index] = deg
        rotations[seg.index] = np.radians(deg)
    root_t = smooth_path(rng, frames, rate, 3, walk, max_hz=0.3) * np.array([1.0, 1.0, 0.1])
    origins, world = forward(figure, rotations, root_t)
    rest = _marker_rest(figure, markerset)
    pos = np.empty((frames, len(rest), 3))
    for k, (_, s, offset) in enumerate(rest):
        pos[:, k] = origins[:, s] + np.einsum("fij,j->fi", world[:, s], offset)
    if wobble > 0:
        pos += smooth_path(rng, frames, rate, 3 * len(rest), wobble, max_hz=1.5).reshape(frames, -1, 3)
    pos += rng.normal(scale=noise, size=pos.shape)
    if gaps > 0:
        missing_runs(rng, pos, gaps)
    prefix = f"{subject}:" if subject else ""
    labels = tuple(prefix + label for label, _, _ in rest)
    capture = Capture(labels=labels, positions=pos, rate=rate)
    truth = {"centres": origins, "rotations": world, "angles": angles_deg, "root_translation": root_t}
    return capture, truth
