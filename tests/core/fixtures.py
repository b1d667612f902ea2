"""Small captures with known content, built from arrays."""

import numpy as np

from core.formats import c3d


def sample_capture(frames=40, markers=5, channels=3, per_frame=4, seed=0, events=True):
    """A capture with gaps, residuals, camera masks, analog channels and events."""
    rng = np.random.default_rng(seed)
    pos = rng.normal(scale=0.5, size=(frames, markers, 3)) + np.array([0.0, 0.0, 1.0])
    pos[3, 1] = np.nan
    pos[10:20, min(2, markers - 1)] = np.nan
    valid = np.isfinite(pos).all(axis=2)
    res = np.where(valid, rng.uniform(0, 0.002, (frames, markers)), np.nan)
    cam = np.where(valid, rng.integers(1, 127, (frames, markers)), 0).astype(np.uint8)
    labels = tuple(f"Sub:M{i}" if i == 0 else f"M{i}" for i in range(markers))
    ev = (c3d.Event("Foot Strike", "Left", 0.05), c3d.Event("Foot Off", "Right", 75.25)) if events else ()
    return c3d.Capture(
        labels=labels, positions=pos, residuals=res, camera_masks=cam, rate=120.0, first_frame=7,
        analog=rng.normal(size=(frames * per_frame, channels)) if channels else np.zeros((0, 0)),
        analog_labels=tuple(f"ch{i}" for i in range(channels)),
        analog_units=tuple("V" for _ in range(channels)), analog_rate=120.0 * per_frame,
        events=ev)
