"""Marker sets: which segment each marker label sits on, and where; matching a capture's
labels to a set, and choosing the bundled set that fits a capture.

    MARKERSET cmu41
    FIGURE human16                  # optional
    DESCRIPTION CMU 41-marker set   # optional
    PRIOR LeftHip DAVIS             # optional: an anatomical rule for a joint's prior
    PRIOR LeftKnee CHORD LTHI LKNE LKNEEWIDTH LTHIGHROTATION
    LFWT  Hips  0.12 -0.08 0.05  Left front waist
    RASI|R.ASIS  Hips  -0.12 -0.09 0.05  Right ASIS   # a label, then the other labels it goes by

Positions are metres in the segment's rest frame: origin at the segment's joint centre, axes
those of the figure at rest. Capture labels match marker-set labels after :func:`normalise`
(subject prefix, case, ``_``, ``-``, spaces and dots ignored).
"""

import functools
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import CoreError, FormatError
from ..files import ASSETS, read_text
from ..model import points

# the marker-set types this format reads and writes (core.model.markerset), re-exported
from ..model.markerset import PRIOR_RULES
from ..model.markerset import Marker as Marker
from ..model.markerset import MarkerSet as MarkerSet
from ..model.markerset import Prior as Prior
from ..model.markerset import normalise as normalise
from .atomic import write_text

BUNDLED = ("cmu41", "pig_lowerbody", "pig_fullbody", "helen_hayes", "landmarks_lowerbody", "pig_kad", "qualisys_ior",
           "optitrack_baseline", "optitrack_conventional", "shogun_frontwaist", "bts_davis")
# A set is taken for a capture only when this many of its labels are found: fewer cannot frame
# a root segment and one limb.
MIN_DETECTED = 4


def _strip(line):
    return re.split(r"//|#", line, maxsplit=1)[0].rstrip()


def _float(tok):
    try:
        value = float(tok)
    except ValueError:
        return None
    return value if np.isfinite(value) else None


def read(path):
    """Read a marker set file.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    MarkerSet
        Positions on the figure in metres (None where the file gives none).

    Raises
    ------
    FormatError
        Naming the file and line: a missing ``MARKERSET name`` header, a line that is not
        ``label segment [x y z] [description]``, a bad PRIOR rule, a label given twice (both lines).
    """
    path = Path(path)
    lines = read_text(path).splitlines()
    name, figure, description, markers, seen, priors = None, "", "", [], {}, []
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
        if words[0].upper() == "DESCRIPTION" and not markers:
            description = line.split(maxsplit=1)[1] if len(words) > 1 else ""
            continue
        if words[0].upper() == "PRIOR":
            priors.append(_prior(path, number, words, priors))
            continue
        if len(words) < 2:
            raise FormatError(path, f"line {number}", f"'label segment [x y z] [description]', got {line!r}")
        label, *aliases = words[0].split("|")
        segment = words[1]
        if not all([label, *aliases]):
            raise FormatError(path, f"line {number}", f"labels separated by single '|', got {words[0]!r}")
        coords = [_float(t) for t in words[2:5]]
        position, rest = None, words[2:]
        if len(coords) == 3 and all(c is not None for c in coords):
            position, rest = np.array(coords), words[5:]
        elif any(c is not None for c in coords[:1]):
            raise FormatError(path, f"line {number}", f"three coordinates for {label}, got {words[2:5]}")
        for name_ in (label, *aliases):
            if name_ in seen:
                raise FormatError(path, f"line {number}",
                                  f"a new label; {name_!r} is already on line {seen[name_]}")
            seen[name_] = number
        markers.append(Marker(label, segment, position, " ".join(rest), tuple(aliases)))
    if name is None:
        raise FormatError(path, "line 1", "a MARKERSET line")
    return MarkerSet(name=name, markers=tuple(markers), figure=figure, path=str(path), description=description,
                     priors=tuple(priors))


def _prior(path, number, words, priors):
    rules = ", ".join(PRIOR_RULES)
    if len(words) < 3 or words[2].upper() not in PRIOR_RULES:
        raise FormatError(path, f"line {number}", f"'PRIOR joint RULE [args]' with RULE one of {rules}, "
                                                  f"got {' '.join(words)!r}")
    joint, rule, args = words[1], words[2].upper(), tuple(words[3:])
    low, high = PRIOR_RULES[rule]
    if not low <= len(args) <= high:
        raise FormatError(path, f"line {number}", f"PRIOR {rule} takes {low} to {high} words after it, "
                                                  f"got {len(args)}")
    if rule == "DAVIS" and args and args[0].upper() not in ("L", "R"):
        raise FormatError(path, f"line {number}", f"PRIOR DAVIS's first word is the side, L or R, got {args[0]!r}")
    if any(p.joint == joint for p in priors):
        raise FormatError(path, f"line {number}", f"one PRIOR per joint; {joint!r} has one already")
    return Prior(joint, rule, args)


def dumps(markerset):
    """Marker-set file text (what :func:`write` writes).

    Parameters
    ----------
    markerset : MarkerSet

    Returns
    -------
    str
    """
    out = [f"MARKERSET {markerset.name}"]
    if markerset.figure:
        out.append(f"FIGURE {markerset.figure}")
    if markerset.description:
        out.append(f"DESCRIPTION {markerset.description}")
    for p in markerset.priors:
        out.append(" ".join(["PRIOR", p.joint, p.rule, *p.args]))
    out.append("# label  segment  x  y  z  description (metres, segment rest frame)")
    for m in markerset.markers:
        pos = "" if m.position is None else " " + " ".join(f"{v:.6g}" for v in m.position)
        out.append(f"{'|'.join((m.label, *m.aliases))} {m.segment}{pos} {m.description}".rstrip())
    return "\n".join(out) + "\n"


def write(path, markerset):
    """Write a marker set atomically.

    Parameters
    ----------
    path : str or Path
    markerset : MarkerSet

    Raises
    ------
    WriteError
        When the file cannot be written (an old file of that name is kept).
    """
    write_text(path, dumps(markerset))


def check_against(markerset, figure):
    """Check a marker set's segments against a figure.

    Parameters
    ----------
    markerset : MarkerSet
    figure : Figure

    Returns
    -------
    None

    Raises
    ------
    CoreError
        For markers on segments the figure lacks (by name or index).
    """
    names = {s.name for s in figure.segments} | {str(s.index) for s in figure.segments}
    missing = sorted({m.segment for m in markerset.markers} - names)
    if missing:
        raise CoreError(f"marker set {markerset.name!r} names segments that figure {figure.name!r} "
                        f"lacks: {', '.join(missing)}")


def _common_prefix(labels):
    """A prefix ending in ``_`` that at least 80% of the labels share (``251112_KUO_LASI``), or ''."""
    bare = [lbl.rpartition(":")[2] for lbl in labels]
    counts = {}
    for lbl in bare:
        for k, ch in enumerate(lbl[:-1]):
            if ch == "_":
                counts[lbl[:k + 1]] = counts.get(lbl[:k + 1], 0) + 1
    best = max((p for p, n in counts.items() if n >= 0.8 * len(bare) and len(bare) >= 4),
               key=len, default="")
    return best


@dataclass(frozen=True, eq=False)
class Match:
    """How a capture's labels meet a marker set.

    Attributes
    ----------
    markerset : MarkerSet
    mapping : dict
        {capture point index: Marker}.
    ignored : tuple of str
        The capture's marker labels the set does not name.
    outputs : tuple of str
        Points that are not markers (model outputs, angles, forces ...).
    """

    markerset: MarkerSet
    mapping: dict
    ignored: tuple
    outputs: tuple

    def summary(self):
        """One line for a report: the set, how many labels it matched, what it ignored."""
        text = f"marker set {self.markerset.name!r}: {len(self.mapping)} markers matched"
        if self.ignored:
            text += f"; ignored {len(self.ignored)} unknown marker(s): {', '.join(self.ignored)}"
        if self.outputs:
            text += f"; {len(self.outputs)} model output(s) not used as markers"
        return text


def match(labels, markerset, kinds=None, descriptions=None):
    """Match capture labels to a marker set by :func:`normalise` (subject prefix, case and
    separators ignored); points that are not markers are left out, and of two capture labels on
    one marker-set label the first is kept. A point whose label names no free marker of the set
    is matched by its description where that names one (four-character labels given twice, as
    Motion Analysis writes RKNE for both R.Knee and R.Knee.Medial).

    Parameters
    ----------
    labels : sequence of str
    markerset : MarkerSet
    kinds : sequence of str or None
        The points' kinds (:func:`core.model.points.kinds`), guessed from the labels when None.
    descriptions : sequence of str or None
        The points' POINT:DESCRIPTIONS (``Capture.point_descriptions``).

    Returns
    -------
    Match
    """
    kinds = points.kinds(labels) if kinds is None else kinds
    prefix = _common_prefix([lbl for lbl, k in zip(labels, kinds) if k == points.MARKER])
    known = {normalise(name_): m for name_, m in markerset.by_name().items()}
    mapping, ignored, outputs, taken = {}, [], [], set()
    for i, (label, kind) in enumerate(zip(labels, kinds)):
        if kind != points.MARKER:
            outputs.append(label)
            continue
        bare = label.rpartition(":")[2]
        key = normalise(bare[len(prefix):] if prefix and bare.startswith(prefix) else bare)
        marker = known.get(key)
        if (marker is None or marker.label in taken) and descriptions is not None and descriptions[i]:
            marker = known.get(normalise(descriptions[i])) or marker
        if marker is None or marker.label in taken:
            ignored.append(label)
            continue
        taken.add(marker.label)
        mapping[i] = marker
    return Match(markerset, mapping, tuple(ignored), tuple(outputs))


class NoMarkerSet(CoreError):
    """No bundled marker set names enough of a capture's labels."""


def bundled(folder=ASSETS):
    """The bundled marker sets (:data:`BUNDLED`).

    Parameters
    ----------
    folder : str or Path
        Where they are read from (default: the bundled assets).

    Returns
    -------
    list of MarkerSet
    """
    paths = [Path(folder) / f"{name}.txt" for name in BUNDLED]
    return tuple(_read_unchanged(str(p), *_stamp(p)) for p in paths)


def named(name):
    """A marker set given by its file, or by a bundled set's name (:data:`BUNDLED`) where no file
    of that name exists.

    Parameters
    ----------
    name : str or Path

    Returns
    -------
    MarkerSet

    Raises
    ------
    FormatError
        As :func:`read`.
    CoreError
        A bare name that is neither a file nor a bundled set.
    """
    path = Path(name)
    if not path.exists() and str(name) in BUNDLED:
        path = ASSETS / f"{name}.txt"
    elif not path.exists() and path.parent == Path(".") and path.suffix == "":
        raise CoreError(f"{name}: no such marker set file, nor a bundled set of that name (the bundled sets "
                        f"are {', '.join(BUNDLED)})")
    return read(path)


def _stamp(path):
    """(modification time ns, size) of a file, or (-1, -1) where it cannot be read (read() then
    raises its own error)."""
    try:
        st = Path(path).stat()
    except OSError:
        return -1, -1
    return st.st_mtime_ns, st.st_size


@functools.lru_cache(maxsize=64)
def _read_unchanged(path, mtime_ns, size):
    """:func:`read` once per version of a file: a solve's detection reads no disk after the first."""
    return read(path)


def detect(labels, kinds=None, candidates=None, source="the capture", descriptions=None):
    """The marker set among ``candidates`` that names most of a capture's labels (ties go to the
    smaller set).

    Parameters
    ----------
    labels : sequence of str
    kinds : sequence of str or None
        As for :func:`match`.
    candidates : sequence of MarkerSet or None
        Default: :func:`bundled`.
    source : str
        How messages name the capture.
    descriptions : sequence of str or None
        As for :func:`match`.

    Returns
    -------
    Match

    Raises
    ------
    NoMarkerSet
        When no set names at least :data:`MIN_DETECTED` of the labels; the message lists the
        capture's marker labels and how to map them.
    """
    kinds = points.kinds(labels) if kinds is None else kinds
    candidates = bundled() if candidates is None else candidates
    matches = [match(labels, ms, kinds, descriptions) for ms in candidates]
    best = max(matches, key=lambda m: (len(m.mapping), -len(m.markerset.markers)), default=None)
    if best is None or len(best.mapping) < MIN_DETECTED:
        markers = [lbl for lbl, k in zip(labels, kinds) if k == points.MARKER]
        if not markers:
            raise NoMarkerSet(f"{source}: no markers to match ({len(labels)} point(s), none a marker: "
                              "model outputs, virtual points or none at all)")
        shown = ", ".join(markers[:40]) + (f" and {len(markers) - 40} more" if len(markers) > 40 else "")
        names = ", ".join(ms.name for ms in candidates)
        raise NoMarkerSet(
            f"{source}: no marker set names its markers (found {len(markers)}: {shown or 'none'}); "
            f"the bundled sets are {names}. Map the labels in a correlation file: "
            f"python -m core correlate CAPTURE.c3d -o corr.txt, edit each 'label = unknown' line, "
            f"then solve with --correlation corr.txt (or give --markerset)")
    return best
