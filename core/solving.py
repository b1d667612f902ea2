"""Solving files: the one path from C3D files and options to a written solution, shared by
``python -m core solve`` and ``python -m core batch`` so both give the same centres and JSON."""

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import CoreError
from .files import ASSETS
from .maths.tracks import SEGMENTS as SEGMENTS  # the choices of --segments
from .model.solution import NO_JOINT_SOLVED as UNSOLVED


@dataclass(frozen=True)
class SolveOptions:
    """The solve's settings, as the command line names them.

    Attributes
    ----------
    figure : str
        The figure's .atm path.
    markerset : str or None
        A marker-set file; None: the bundled set that fits the labels, or the motion.
    correlation : str or None
        A correlation file; its marker set is looked up beside it (bundled first).
    frames : (start, stop) or None
        Python slice of frame indices of each take.
    segments : {'auto', 'labels', 'motion'}
    """

    figure: str = str(ASSETS / "human16.atm")
    markerset: str = None
    correlation: str = None
    frames: tuple = None
    segments: str = "auto"


def parse_frames(text):
    """``--frames A:B`` as a (start, stop) slice.

    Parameters
    ----------
    text : str or None

    Returns
    -------
    (int or None, int or None) or None

    Raises
    ------
    CoreError
        When the text is not ``A:B`` with integers (either may be empty).
    """
    if not text:
        return None
    a, sep, b = text.partition(":")
    try:
        if not sep:
            raise ValueError
        return (int(a) if a else None, int(b) if b else None)
    except ValueError:
        raise CoreError(f"--frames takes A:B frame indices, got {text!r}") from None


def read_inputs(options):
    """The figure, marker set and correlation the options name, checked against each other.

    Parameters
    ----------
    options : SolveOptions

    Returns
    -------
    (Figure, MarkerSet or None, Correlation or None)

    Raises
    ------
    CoreError
        Naming the file that cannot be read, or the ``markerset``'s segment the figure lacks.
    """
    from .formats import atm, correlation, markerset
    fig = atm.read(options.figure)
    ms = markerset.named(options.markerset) if options.markerset else None
    if ms is not None:
        markerset.check_against(ms, fig)
    corr = correlation.read(options.correlation) if options.correlation else None
    if corr is not None and ms is None:
        own = "" if (ASSETS / corr.markerset).is_file() else Path(options.correlation).parent   # bundled first
        ms = markerset.read(correlation.markerset_path(corr, own))
    return fig, ms, corr


def read_captures(paths, progress=None):
    """The C3D captures, their read warnings passed to ``progress`` after the file's name.

    Parameters
    ----------
    paths : list of str or Path
    progress : callable(str) or None

    Returns
    -------
    list of Capture

    Raises
    ------
    CoreError
        Naming the file that cannot be read or parsed.
    """
    from .formats import c3d
    caps = [c3d.read(p) for p in paths]
    for cap in caps:
        for w in cap.warnings:
            (progress or _quiet)(f"{cap.file_name}: {w}")
    return caps


def solve(captures, inputs, options, progress=None):
    """Solve captures of one actor with the options' settings.

    Parameters
    ----------
    captures : list of Capture
    inputs : (Figure, MarkerSet or None, Correlation or None)
        From :func:`read_inputs`.
    options : SolveOptions
    progress : callable(str) or None

    Returns
    -------
    Solution

    Raises
    ------
    CoreError
        As :func:`core.maths.skeleton.solve`.
    """
    from .maths import skeleton
    fig, ms, corr = inputs
    return skeleton.solve(captures, fig, ms, corr, frames=options.frames, progress=progress,
                          segments=options.segments)


def solution_json(solution):
    """The text ``solve --json`` writes.

    Parameters
    ----------
    solution : Solution

    Returns
    -------
    str
    """
    return json.dumps(solution.as_dict(), indent=1, allow_nan=False) + "\n"


def write_json(path, solution):
    """Write :func:`solution_json` atomically.

    Parameters
    ----------
    path : str or Path
    solution : Solution

    Raises
    ------
    WriteError
        When the file cannot be written (an old file is kept).
    """
    from .formats.atomic import write_text
    write_text(path, solution_json(solution))


def write_npz(path, solution):
    """Write the first take's per-frame centres (F, J, 3) and segment frames, origins (F, S, 3)
    and axes (F, S, 3, 3), metres, atomically.

    Parameters
    ----------
    path : str or Path
    solution : Solution

    Raises
    ------
    WriteError
        When the file cannot be written (an old file is kept).
    """
    from .formats.atomic import atomic_open
    take = solution.takes[0]
    with atomic_open(path, "wb") as fh:
        np.savez(fh, joint_names=np.array(solution.joint_names), centres=take.centres,
                 segment_names=np.array(solution.segment_names), origins=take.origins, axes=take.axes)


def unsolved(solution):
    """Why the solution is no result, or None: a figure with solvable joints of which none solved,
    with the solve's first reasons (the solve's own warnings first, then its joints').

    Parameters
    ----------
    solution : Solution

    Returns
    -------
    str or None
    """
    solvable = [j for j in solution.joints if j.kind != "fixed"]
    if not solvable or any(j.solved for j in solvable):
        return None
    names = {j.name for j in solution.joints}
    by_reason = {}
    for w in solution.warnings:
        name, sep, rest = w.partition(": ")
        if w.startswith(UNSOLVED):
            continue
        if sep and name in names:
            by_reason.setdefault(rest, []).append(name)
        else:
            by_reason.setdefault(w, [])
    reasons = [reason if not who else f"{who[0]}{_others(len(who) - 1)}: {reason}"
               for reason, who in list(by_reason.items())[:UNSOLVED_REASONS]]
    return f"{UNSOLVED}: {'; '.join(reasons)}" if reasons else UNSOLVED


def _others(n):
    return "" if n == 0 else f" and {n} other joint{'s' if n > 1 else ''}"


UNSOLVED_REASONS = 3          # the message's length: the first causes, not every joint's echo of them


def _quiet(message):
    return None
