"""One marker in pieces under one label. A labeller that loses a marker and finds it again can
give the new piece the old label; the C3D file then names two points alike, and the reader keeps
the first name and renames the others ``LABEL#index``. Pieces that are never seen in the same
frame are one marker: :func:`join` puts their samples in the first piece's column and drops the
others, so that the solve sees one track per marker. Pieces seen in the same frame are two
markers (Motion Analysis writes RKNE for the knee and its medial marker) and stay apart."""

import re
from dataclasses import replace

import numpy as np

from . import points

_SUFFIX = re.compile(r"^(.+)#\d+$")


def piece_of(label):
    """The label a ``LABEL#n`` namesake repeats ('' for any other label).

    Parameters
    ----------
    label : str

    Returns
    -------
    str

    Examples
    --------
    >>> piece_of("CLAVD#23"), piece_of("CLAVD"), piece_of("#4")
    ('CLAVD', '', '')
    """
    found = _SUFFIX.match(label)
    return found.group(1) if found else ""


def pieces(capture):
    """The marker points a capture names alike: ``LABEL`` and ``LABEL#n``.

    Parameters
    ----------
    capture : Capture

    Returns
    -------
    dict
        {column of the point labelled ``LABEL``: [columns of its ``LABEL#n`` namesakes]}, only
        labels that have namesakes; marker points only.
    """
    kinds = capture.point_kinds
    bare = {lbl: i for i, (lbl, k) in enumerate(zip(capture.labels, kinds)) if k == points.MARKER}
    out = {}
    for i, (label, kind) in enumerate(zip(capture.labels, kinds)):
        base = piece_of(label)
        if kind == points.MARKER and base and base in bare:
            out.setdefault(bare[base], []).append(i)
    return out


def join(capture, apart=()):
    """The capture with each marker's pieces joined (see the module's text).

    Pieces are taken in the order they are first seen; a piece seen in a frame that the pieces
    joined so far already hold stays a marker of its own. A piece with no sample is dropped with
    the others.

    Parameters
    ----------
    capture : Capture
    apart : collection of str
        Labels of pieces to keep as markers of their own (a correlation file maps them to another
        marker than their first piece).

    Returns
    -------
    (Capture, tuple of str)
        The capture (the same object where nothing joins), and one note per joined label naming
        its pieces.
    """
    named = pieces(capture)
    if not named:
        return capture, ()
    valid = capture.valid
    name = capture.file_name or "the capture"
    take, notes = {}, []
    for first, others in named.items():
        group = sorted([first, *others], key=lambda c: _first_seen(valid[:, c]))
        held = valid[:, first].copy()
        joined = []
        for c in group:
            if c == first or capture.labels[c] in apart or (held & valid[:, c]).any():
                continue
            held |= valid[:, c]
            joined.append(c)
        if not joined:
            continue
        take[first] = joined
        notes.append(f"{name}: {capture.labels[first]!r} is one marker in {len(joined) + 1} pieces the file "
                     f"names alike, never seen in one frame ({', '.join(capture.labels[c] for c in joined)}): "
                     "joined")
    if not take:
        return capture, ()
    positions = capture.positions.copy()
    residuals = capture.residuals.copy()
    masks = capture.camera_masks.copy()
    for first, joined in take.items():
        for c in joined:
            seen = valid[:, c]
            positions[seen, first] = capture.positions[seen, c]
            residuals[seen, first] = capture.residuals[seen, c]
            masks[seen, first] = capture.camera_masks[seen, c]
    keep = np.setdiff1d(np.arange(capture.n_markers), [c for joined in take.values() for c in joined])
    joined_capture = replace(capture, labels=tuple(capture.labels[k] for k in keep), positions=positions[:, keep],
                             residuals=residuals[:, keep], camera_masks=masks[:, keep],
                             parameters=_point_lists_kept(capture.parameters, keep, capture.n_markers))
    return joined_capture, tuple(notes)


def _first_seen(seen):
    found = np.flatnonzero(seen)
    return int(found[0]) if len(found) else len(seen)


def _point_lists_kept(parameters, keep, count):
    """The parameters with POINT's per-point lists (LABELS, DESCRIPTIONS) cut to the points kept
    and POINT:USED their number; the other groups as they are."""
    point = dict((parameters or {}).get("POINT", {}))
    if not point:
        return parameters
    for name in ("LABELS", "DESCRIPTIONS"):
        value = point.get(name)
        if isinstance(value, tuple) and len(value) >= count:
            point[name] = tuple(value[k] for k in keep) + value[count:]
    if "USED" in point:
        point["USED"] = len(keep)
    return {**parameters, "POINT": point}
