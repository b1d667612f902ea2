"""Synthetic captures with known answers."""

import numpy as np

from .c3d import Capture
from .rotations import rotvec_to_matrix


def smooth_path(rng, frames, rate, dims, amplitude, max_hz=0.8, terms=4):
    """(frames, dims) smooth random signal: a sum of ``terms`` sinusoids per dimension,
    each below ``max_hz``, scaled so every dimension peaks near ``amplitude``."""
    t = np.arange(frames)[:, None, None] / rate
    freq = rng.uniform(0.1, max_hz, (1, dims, terms))
    phase = rng.uniform(0, 2 * np.pi, (1, dims, terms))
    weight = rng.uniform(0.5, 1.0, (1, dims, terms))
    signal = (weight * np.sin(2 * np.pi * freq * t + phase)).sum(axis=2)
    peak = np.abs(signal).max(axis=0)
    return signal / np.where(peak > 0, peak, 1.0) * amplitude


def rotating_segment(frames=600, rate=120.0, n_markers=4, centre=(0.0, 0.0, 1.0),
                     radii=(0.1, 0.3), amplitude_deg=60.0, noise=0.001, seed=0, label="M"):
    """Markers fixed on one segment that turns about a fixed ball joint at ``centre``.

    Returns ``(capture, truth)``: positions (frames, n_markers, 3) metres with Gaussian noise of
    ``noise`` metres per coordinate; truth holds 'centre' (3,), 'radii' (n_markers,) and
    'rotations' (frames, 3, 3).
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
