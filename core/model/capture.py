"""A motion capture and its events: positions (frames, markers, 3) metres with NaN for missing
samples, residuals, camera masks, analog channels and the file's parameters."""

import math
from dataclasses import dataclass, field, replace
from pathlib import PurePath

import numpy as np

from ..errors import CoreError
from . import points


@dataclass(frozen=True, eq=False)
class Event:
    """A C3D event.

    Attributes
    ----------
    label : str
    context : str
        'Left', 'Right', 'General' ...
    time : float
        Seconds from the start of the recording (frame 1).
    """

    label: str
    context: str
    time: float


def _all_finite(xyz):
    """(..., 3) -> (...) bool; three elementwise tests beat a reduction over a length-3 axis."""
    return np.isfinite(xyz[..., 0]) & np.isfinite(xyz[..., 1]) & np.isfinite(xyz[..., 2])


def _empty_analog():
    return np.zeros((0, 0))


@dataclass(frozen=True, eq=False)
class Capture:
    """A motion capture.

    Attributes
    ----------
    labels : tuple of str
        One per point.
    positions : (F, M, 3) ndarray
        float64 metres, NaN where a sample is invalid.
    residuals : (F, M) ndarray
        float64 metres, NaN where invalid.
    camera_masks : (F, M) ndarray
        uint8, 0 where invalid.
    rate : float
        Point frames per second.
    first_frame : int
        The file's number of the first stored frame.
    source_units : str
        The length unit the file stated (or was read in).
    analog : (S, C) ndarray
        float64 in each channel's units, S = F * samples per frame.
    analog_labels, analog_units : tuple of str
    analog_rate : float
        Analog samples per second.
    events : tuple of Event
    processor : str
        'intel', 'dec' or 'mips'.
    parameters : dict
        ``{GROUP: {NAME: value}}`` as the file holds them.
    warnings : tuple of str
        What the reader repaired or ignored.
    source : str
        The file it came from.
    """

    labels: tuple
    positions: np.ndarray
    residuals: np.ndarray = None
    camera_masks: np.ndarray = None
    rate: float = 100.0
    first_frame: int = 1
    source_units: str = "m"
    analog: np.ndarray = field(default_factory=_empty_analog)
    analog_labels: tuple = ()
    analog_units: tuple = ()
    analog_rate: float = 0.0
    events: tuple = ()
    processor: str = "intel"
    parameters: dict = field(default_factory=dict)
    warnings: tuple = ()
    source: str = ""

    def __post_init__(self):
        pos = np.asarray(self.positions, dtype=np.float64)
        if pos.ndim != 3 or pos.shape[2] != 3:
            raise CoreError(f"positions must have shape (frames, markers, 3), got {pos.shape}")
        frames, markers = pos.shape[:2]
        if len(self.labels) != markers:
            raise CoreError(f"{len(self.labels)} labels for {markers} markers")
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "labels", tuple(str(s) for s in self.labels))
        if self.residuals is None:
            object.__setattr__(self, "residuals", np.where(_all_finite(pos), 0.0, np.nan))
        if self.camera_masks is None:
            object.__setattr__(self, "camera_masks", np.zeros((frames, markers), np.uint8))
        for name in ("residuals", "camera_masks"):
            if np.shape(getattr(self, name)) != (frames, markers):
                raise CoreError(f"{name} must have shape {(frames, markers)}, "
                                f"got {np.shape(getattr(self, name))}")
        analog = np.asarray(self.analog, dtype=np.float64)
        if analog.size == 0:
            analog = np.zeros((0, 0))
        elif analog.ndim != 2 or frames == 0 or analog.shape[0] % frames:
            raise CoreError(f"analog must have shape (frames * samples per frame, channels) "
                            f"with {frames} frames, got {analog.shape}")
        object.__setattr__(self, "analog", analog)
        if not (math.isfinite(self.rate) and self.rate > 0):
            raise CoreError(f"rate must be a positive number of frames per second, got {self.rate}")

    @property
    def n_frames(self):
        return self.positions.shape[0]

    @property
    def file_name(self):
        """The file's name without its folder, as messages name the take ('' when not from a file)."""
        return PurePath(self.source).name if self.source else ""

    @property
    def n_markers(self):
        return self.positions.shape[1]

    @property
    def valid(self):
        """(F, M) bool: the sample is present."""
        return _all_finite(self.positions)

    @property
    def times(self):
        """(F,) seconds from the start of the recording (frame 1 at 0 s)."""
        return (np.arange(self.n_frames) + (self.first_frame - 1)) / self.rate

    @property
    def point_kinds(self):
        """(M,) tuple: 'marker', 'model' or a quantity kind per point (:mod:`core.model.points`).

        Only 'marker' points are lab positions; model outputs and quantities (angles, forces,
        moments, powers) stored in point slots are never used as markers."""
        return points.kinds(self.labels, self.parameters)

    @property
    def point_descriptions(self):
        """(M,) tuple of str: POINT:DESCRIPTIONS per point ('' where the file has none). Motion
        Analysis keeps its full marker names there (R.Knee.Medial) when labels are cut to four
        characters (RKNE)."""
        value = (self.parameters or {}).get("POINT", {}).get("DESCRIPTIONS", ())
        values = (value,) if isinstance(value, str) else value if isinstance(value, tuple) else ()
        texts = [v.strip() if isinstance(v, str) else "" for v in values[:len(self.labels)]]
        return tuple(texts + [""] * (len(self.labels) - len(texts)))

    @property
    def marker_indices(self):
        """(K,) int array: the indices of the points that are markers."""
        return np.array([i for i, k in enumerate(self.point_kinds) if k == points.MARKER], dtype=np.int64)

    def marker(self, label):
        """(F, 3) track of the marker called ``label``."""
        try:
            return self.positions[:, self.labels.index(label)]
        except ValueError:
            raise CoreError(f"no marker {label!r} in the capture") from None

    def with_residual_limit(self, max_residual):
        """A copy in which samples with residual above ``max_residual`` metres are invalid."""
        bad = self.residuals > max_residual
        pos = self.positions.copy()
        pos[bad] = np.nan
        res = np.where(bad, np.nan, self.residuals)
        cam = np.where(bad, 0, self.camera_masks).astype(np.uint8)
        return replace(self, positions=pos, residuals=res, camera_masks=cam)
