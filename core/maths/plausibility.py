"""Whether a solved skeleton is a person's: bones near their figure length, left and right bones
close, centres inside their limb; and whether a layout the motion found is confident enough to
return. Flagging changes no centre; the refusals are :class:`Implausible` and :class:`Uncertain`.
"""

from dataclasses import replace

import numpy as np

from .. import tolerances as tol
from ..errors import CoreError
from ..model.solution import FIXED
from . import symmetry
from .framing import rest_marker


class Implausible(CoreError):
    """Neither the labels nor the motion give a plausible skeleton."""


class Uncertain(CoreError):
    """The segments found from the motion are laid on the figure with low confidence."""


def flag(joints, takes, figure, tracks):
    """The joints, each bone far from its figure length, each left and right bone far apart (both,
    unless one is flagged already) and each centre far outside its limb flagged ``implausible``.

    Parameters
    ----------
    joints : list of JointSolution
        In the figure's preorder.
    takes : list of Take
        Their world centres; the first take is judged.
    figure : Figure
    tracks : dict
        {segment index: the segment's marker tracks (:class:`core.maths.tracks.Track`)}.

    Returns
    -------
    list of JointSolution
    """
    index = {j.segment: k for k, j in enumerate(joints)}
    out, lengths = [], {}
    for k, j in enumerate(joints):
        if not j.solved or j.kind == FIXED:
            out.append(j)
            continue
        seg = figure.segment(j.segment)
        reasons = []
        parent = figure.segments[seg.parent]
        pk = index.get(parent.name)
        if pk is not None and joints[pk].solved and parent.joint is not None:
            length = np.linalg.norm(takes[0].centres[:, k] - takes[0].centres[:, pk], axis=1)
            length = length[np.isfinite(length)]
            figure_length = float(np.linalg.norm(seg.joint.center - parent.joint.center))
            if len(length) and figure_length > 0:
                got = lengths[seg.index] = float(np.median(length))
                if not tol.IMPLAUSIBLE_SHORT <= got / figure_length <= tol.IMPLAUSIBLE_LONG:
                    reasons.append(f"implausible: the bone from {parent.joint.name} is {got * 1000:.0f} mm, "
                                   f"the figure's {figure_length * 1000:.0f} mm")
        depth, figure_depth = _depth(figure, tracks, seg, takes[0].centres[:, k])
        if depth is not None and depth > tol.IMPLAUSIBLE_DEPTH + 2 * figure_depth:
            reasons.append(f"implausible: the centre is {depth * 1000:.0f} mm from its nearest marker "
                           f"(the figure's {figure_depth * 1000:.0f} mm)")
        out.append(replace(j, implausible=tuple(reasons), warnings=j.warnings + tuple(reasons)))
    for pair in symmetry.pairs(figure):
        if not all(s in lengths for s in pair):
            continue
        gap = abs(lengths[pair[0]] - lengths[pair[1]])
        if gap <= tol.IMPLAUSIBLE_LEFT_RIGHT or any(out[index[figure.segments[s].name]].implausible for s in pair):
            continue        # a bone flagged for its own length already says which side
        for s, other in (pair, pair[::-1]):
            k = index[figure.segments[s].name]
            why = (f"implausible: the bone from {figure.segments[figure.segments[s].parent].joint.name} is "
                   f"{gap * 1000:.0f} mm {'longer' if lengths[s] > lengths[other] else 'shorter'} than its "
                   "other side's")
            out[k] = replace(out[k], implausible=out[k].implausible + (why,), warnings=out[k].warnings + (why,))
    return out


def _depth(figure, tracks, seg, centre):
    """Median distance (m) from the (F, 3) world centre to the nearest marker of the joint's two
    segments, and the figure's at rest; (None, None) without markers."""
    best, figure_best = None, np.inf
    for s in (seg, figure.segments[seg.parent]):
        for e in tracks[s.index]:
            d = np.linalg.norm(centre - e.raw[0], axis=1)
            d = d[np.isfinite(d)]
            if len(d):
                best = min(best, float(np.median(d))) if best is not None else float(np.median(d))
            r = rest_marker(s, e)
            if r is not None:
                figure_best = min(figure_best, float(np.linalg.norm(r - seg.joint.center)))
    if not np.isfinite(figure_best) and best is not None:
        # markers with no place on the figure (found from the motion) may sit anywhere along
        # either segment: half the longer bone
        bones = [np.linalg.norm(figure.segments[s.children[0]].joint.center - s.joint.center)
                 for s in (seg, figure.segments[seg.parent]) if s.children]
        figure_best = float(max(bones, default=0.0)) / 2
    return best, (figure_best if np.isfinite(figure_best) else 0.0)


def reasons(solution):
    """The implausible joints' reasons in one line.

    Parameters
    ----------
    solution : Solution

    Returns
    -------
    str
        '' where no joint is flagged.
    """
    return "; ".join(f"{j.name}: {', '.join(j.implausible)}" for j in solution.joints if j.implausible)


def check_certain(solution):
    """Refuse a layout the motion found with low confidence (another scores almost as well, or most
    of its clusters lie far from their place in the figure's standing pose).

    Parameters
    ----------
    solution : Solution
        A solve whose segments the motion found (``solution.found``).

    Raises
    ------
    Uncertain
    """
    from .mapping import mostly_misplaced

    found = solution.found
    if found["confidence"] == "low":
        why = (f"{found['misplaced']} of {found['judged']} segments between two joints lie far from their place "
               "in the figure's standing pose; " if mostly_misplaced(found["misplaced"], found["judged"]) else "")
        if found["unlaid"]:
            why += f"it leaves out a cluster of {found['unlaid']} markers, more than any it lays; "
        if "none" in found["sides"].split("+"):
            why += "nothing tells its left from its right, or it lays no limb; "
        if found.get("unlike"):
            why += (f"its placement as {found['unlike']}'s lays the left and right markers unlike, and no set "
                    "places as many alike; ")
        raise Uncertain(f"the segments found from the motion are uncertain (confidence low: {why}the next layout "
                        f"scores {found['margin']:.2f} worse; sides from {found['sides']}); {solution.matched}. "
                        "Map the labels in a correlation file (python -m core correlate CAPTURE.c3d --auto -o corr.txt "
                        "writes what was found, to edit), or see the result with --segments motion")
