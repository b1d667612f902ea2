"""A marker set: which labelled marker sits on which segment (with its position on the figure,
metres, where known) and the anatomical rules for joints' priors; and the label key markers are
matched by."""

import re
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Marker:
    """One labelled marker on a segment.

    Attributes
    ----------
    label : str
    segment : str
        The figure segment it sits on.
    position : (3,) ndarray or None
        Where on the figure, metres, in its rest pose (None: not given).
    description : str
    aliases : tuple of str
        Other labels it goes by in captures (Helen Hayes' long R.ASIS for RASI); rules and
        correlation files name it by ``label``.
    """

    label: str
    segment: str
    position: np.ndarray = None
    description: str = ""
    aliases: tuple = ()


# PRIOR rules and the number of label/parameter words each takes
PRIOR_RULES = {"DAVIS": (0, 2), "CHORD": (2, 4)}


@dataclass(frozen=True, eq=False)
class Prior:
    """An anatomical rule for one joint's prior (:mod:`core.maths.anatomy`).

    DAVIS [L|R [SACRUM]]: Plug-in Gait's hip regression from LASI, RASI and the sacrum: the
    ``SACRUM`` marker (default SACR), else the middle of LPSI and RPSI; the side defaults to the
    joint name's first letter. CHORD wand lateral [WIDTH [ROTATION]]: the joint lies
    half the PROCESSING WIDTH plus a marker radius (else the figure's depth) from the ``lateral``
    marker, perpendicular to the line from the parent's proximal joint, in the plane of that
    joint, ``wand`` and ``lateral``, the wand first turned about that line by the PROCESSING
    ROTATION offset (radians; right-handed for a lateral label starting with L, mirrored for R):
    Plug-in Gait's knee and ankle.

    Attributes
    ----------
    joint : str
    rule : {'DAVIS', 'CHORD'}
    args : tuple of str
        The rule's labels and parameter names.
    """

    joint: str
    rule: str
    args: tuple = ()


@dataclass(frozen=True, eq=False)
class MarkerSet:
    """Which marker sits on which segment, and the anatomical rules for joints' priors.

    Attributes
    ----------
    name : str
    markers : tuple of Marker
    figure : str
        The figure it is made for ('' for any).
    path : str
        The file it came from.
    description : str
    priors : tuple of Prior
    """

    name: str
    markers: tuple
    figure: str = ""
    path: str = ""
    description: str = ""
    priors: tuple = ()

    def prior(self, joint):
        """The :class:`Prior` rule for ``joint``, or None."""
        return next((p for p in self.priors if p.joint == joint), None)

    def by_label(self):
        return {m.label: m for m in self.markers}

    def by_name(self):
        """{label or alias: Marker}."""
        return {name: m for m in self.markers for name in (m.label, *m.aliases)}

    def on_segment(self, segment):
        return [m for m in self.markers if m.segment == segment]


def normalise(label):
    """The key a label is matched by: no ``Subject:`` prefix, upper case, no ``_ - . space``.

    Parameters
    ----------
    label : str

    Returns
    -------
    str

    Examples
    --------
    >>> normalise("Jim:l_asi"), normalise("R-KNE"), normalise("LKNE#12")
    ('LASI', 'RKNE', 'LKNE')
    """
    bare = label.rpartition(":")[2].split("#")[0]
    return re.sub(r"[_\-.\s]", "", bare).upper()
