"""Captures with known content for the Blender suite (built with the installed extension's core)."""

import numpy as np


def sample_capture(ext, frames=40, markers=5, seed=0):
    c3d = ext.core.formats.c3d
    rng = np.random.default_rng(seed)
    pos = rng.normal(scale=0.5, size=(frames, markers, 3)) + np.array([0.0, 0.0, 1.0])
    pos[3, 1] = np.nan
    pos[10:20, 2] = np.nan
    valid = np.isfinite(pos).all(axis=2)
    res = np.where(valid, rng.uniform(0, 0.002, (frames, markers)), np.nan)
    labels = tuple(["Sub:M0"] + [f"M{i}" for i in range(1, markers)])
    return c3d.Capture(
        labels=labels, positions=pos, residuals=res, rate=120.0, first_frame=7,
        analog=rng.normal(size=(frames * 4, 3)), analog_labels=("ch0", "ch1", "ch2"),
        analog_units=("V", "V", "V"), analog_rate=480.0,
        events=(c3d.Event("Foot Strike", "Left", 0.05), c3d.Event("Foot Off", "Right", 0.25)))
