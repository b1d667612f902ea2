"""Marker sets: which segment each marker label sits on, and where (FORMATS.md).

    MARKERSET cmu41
    FIGURE human16                  # optional
    LFWT  Hips  0.12 -0.08 0.05  Left front waist

Positions are metres in the segment's rest frame: origin at the segment's joint centre, axes
those of the figure at rest.
"""

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .atomic import write_text
from .errors import CoreError, FormatError
from .files import read_text


@dataclass(frozen=True, eq=False)
class Marker:
    label: str
    segment: str
    position: np.ndarray = None     # (3,) metres or None
    description: str = ""


@dataclass(frozen=True, eq=False)
class MarkerSet:
    name: str
    markers: tuple
    figure: str = ""
    path: str = ""

    def by_label(self):
        return {m.label: m for m in self.markers}

    def on_segment(self, segment):
        return [m for m in self.markers if m.segment == segment]


def _strip(line):
    return re.split(r"//|#", line, maxsplit=1)[0].rstrip()


def _float(tok):
    try:
        value = float(tok)
    except ValueError:
        return None
    return value if np.isfinite(value) else None


def read(path):
    """Read a marker set; duplicate labels are an error naming both lines."""
    path = Path(path)
    lines = read_text(path).splitlines()
    name, figure, markers, seen = None, "", [], {}
    for number, raw in enumerate(lines, start=1):
        line = _strip(raw)
        words = line.split()
        if not words:
            continue
        if name is None:
            if words[0].upper() != "MARKERSET" or len(words) != 2:
                raise FormatError(path, f"line {number}", f"'MARKERSET name' first, got {line.strip()!r}")
            name = words[1]
            continue
        if words[0].upper() == "FIGURE" and not markers and len(words) == 2:
            figure = words[1]
            continue
        if len(words) < 2:
            raise FormatError(path, f"line {number}", f"'label segment [x y z] [description]', got {line!r}")
        label, segment = words[0], words[1]
        coords = [_float(t) for t in words[2:5]]
        position, rest = None, words[2:]
        if len(coords) == 3 and all(c is not None for c in coords):
            position, rest = np.array(coords), words[5:]
        elif any(c is not None for c in coords[:1]):
            raise FormatError(path, f"line {number}", f"three coordinates for {label}, got {words[2:5]}")
        if label in seen:
            raise FormatError(path, f"line {number}",
                              f"a new label; {label!r} is already on line {seen[label]}")
        seen[label] = number
        markers.append(Marker(label, segment, position, " ".join(rest)))
    if name is None:
        raise FormatError(path, "line 1", "a MARKERSET line")
    return MarkerSet(name=name, markers=tuple(markers), figure=figure, path=str(path))


def dumps(markerset):
    out = [f"MARKERSET {markerset.name}"]
    if markerset.figure:
        out.append(f"FIGURE {markerset.figure}")
    out.append("# label  segment  x  y  z  description (metres, segment rest frame)")
    for m in markerset.markers:
        pos = "" if m.position is None else " " + " ".join(f"{v:.6g}" for v in m.position)
        out.append(f"{m.label} {m.segment}{pos} {m.description}".rstrip())
    return "\n".join(out) + "\n"


def write(path, markerset):
    write_text(path, dumps(markerset))


def check_against(markerset, figure):
    """Raise CoreError for markers on segments the figure lacks (by name or index)."""
    names = {s.name for s in figure.segments} | {str(s.index) for s in figure.segments}
    missing = sorted({m.segment for m in markerset.markers} - names)
    if missing:
        raise CoreError(f"marker set {markerset.name!r} names segments that figure {figure.name!r} "
                        f"lacks: {', '.join(missing)}")
