"""Small captures with known content, built from arrays, and synthetic subjects' takes."""

from dataclasses import replace

import numpy as np

from core.formats import c3d
from core.synthetic import subjects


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


def subject_take(figure, marker_set, seed=3, sta=0.0, frames=3000, motion="random"):
    """(subject, capture, truth) of a synthetic subject unlike the figure (proportions 5% apart,
    markers 1 cm from the set's places), thigh soft tissue ``sta`` metres RMS, 2% gaps."""
    subject = subjects.make_subject(figure, marker_set, seed=seed, proportions=0.05, placement=0.01)
    cap, truth = subjects.subject_capture(subject, frames=frames, seed=seed, thigh_sta=sta, gaps=0.02, motion=motion)
    return subject, cap, truth


def numbered(cap, seed):
    """The same take with its labels replaced by M01..Mnn in random order."""
    order = np.random.default_rng(seed).permutation(len(cap.labels))
    return replace(cap, labels=tuple(f"M{order[i] + 1:02d}" for i in range(len(cap.labels))), source="numbered.c3d")


def without_segments(cap, marker_set, segments, source):
    """The take without the markers ``marker_set`` puts on ``segments``, named ``source``."""
    segment = {m.label: m.segment for m in marker_set.markers}
    keep = [k for k, label in enumerate(cap.labels) if segment[label] not in segments]
    return replace(cap, labels=tuple(cap.labels[k] for k in keep), positions=cap.positions[:, keep],
                   residuals=cap.residuals[:, keep], camera_masks=cap.camera_masks[:, keep], source=source)
