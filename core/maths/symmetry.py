"""One subject has one skeleton: the left and right bones of a limb agree within what anatomy
allows.

A bone runs from its segment's proximal joint centre p to the distal joint centre c, both in the
segment's frame; its length is L = |c - p|. Left and right lengths differ by an anatomical spread
(:data:`core.tolerances.SYMMETRY_SD`), so L_left - L_right = 0 is one more observation with that
spread. Its closed-form (Kalman) update moves each distal centre along its bone in proportion to
its own uncertainty there: a centre the motion measured well hardly moves, one the anatomy
guessed moves most. Metres in the parent segment's frame, covariances m^2.
"""

from dataclasses import replace

import numpy as np

from .. import tolerances as tol

SIDES = ("Left", "Right")


def pairs(figure):
    """The limb bones that come in left/right pairs: segments named Left*/Right* whose parents are
    a left/right pair too (thigh and shank, upper arm and forearm: the knees, ankles, elbows and
    wrists are their distal joints).

    Parameters
    ----------
    figure : Figure

    Returns
    -------
    list of (int, int)
        (left segment index, right segment index) of each pair's child segment: the distal joint
        of the bone is that segment's joint.
    """
    by_name = {s.name: s for s in figure.segments}
    out = []
    for seg in figure.segments:
        if not seg.name.startswith(SIDES[0]) or seg.parent is None:
            continue
        other = by_name.get(SIDES[1] + seg.name[len(SIDES[0]):])
        parent = figure.segments[seg.parent]
        if other is None or other.parent is None:
            continue
        if parent.name.startswith(SIDES[0]) and \
                figure.segments[other.parent].name == SIDES[1] + parent.name[len(SIDES[0]):]:
            out.append((seg.index, other.index))
    return out


def agree(figure, fused, proximal, proximal_cov, sd=None, own=None):
    """Left and right bones brought to agree: the distal centres of each pair updated by the
    observation L_left - L_right = 0 +- ``sd``.

    Parameters
    ----------
    figure : Figure
    fused : dict
        {segment index: an estimate with ``center`` (3,), ``covariance`` (3, 3) in the parent's
        frame}, for the joints of one depth.
    proximal : dict
        {segment index: (3,) its own proximal joint centre in its frame} of the parents.
    proximal_cov : dict
        {segment index: (3, 3)} that centre's covariance, where known.
    sd : float or None
        The anatomical spread of a left/right length difference, metres (default SYMMETRY_SD).
    own : dict or None
        {segment index: ((3, 3) the data's part of its proximal centre's covariance, the source
        of the prior it shares with its mirror joint or '')}. Where both bones' proximal centres
        hang on one segment and were placed by one shared rule (the hips by the pelvis's
        centroid), the rule's error moves both alike and cancels in the difference: only the
        data's parts count.

    Returns
    -------
    dict
        {segment index: the estimate with its centre and covariance updated}, for the pairs
        updated; a pair whose difference is past SYMMETRY_GATE standard deviations (a real
        difference, or a marker on the wrong segment) keeps its centres and gets a warning.
    """
    sd = tol.SYMMETRY_SD if sd is None else sd
    out = {}
    for left, right in pairs(figure):
        if left not in fused or right not in fused:
            continue
        parents = [figure.segments[s].parent for s in (left, right)]
        covs = _unshared(figure, parents, own) or proximal_cov
        bones = [_bone(fused[s], p, proximal, covs) for s, p in zip((left, right), parents)]
        if any(b is None for b in bones):
            continue
        (ul, ll, vl), (ur, lr, vr) = bones
        Cl, Cr = fused[left].covariance, fused[right].covariance
        gl, gr = Cl @ ul, Cr @ ur
        S = ul @ gl + ur @ gr + vl + vr + sd ** 2
        residual = ll - lr
        if abs(residual) > tol.SYMMETRY_GATE * np.sqrt(S):
            note = (f"the left and right bones to this joint differ by {abs(residual) * 1000:.0f} mm, more than "
                    f"anatomy and the data allow ({tol.SYMMETRY_GATE:g} x {np.sqrt(S) * 1000:.0f} mm): "
                    "left as measured")
            out[left] = replace(fused[left], warnings=fused[left].warnings + (note,))
            out[right] = replace(fused[right], warnings=fused[right].warnings + (note,))
            continue
        out[left] = replace(fused[left], center=fused[left].center - gl * residual / S,
                            covariance=Cl - np.outer(gl, gl) / S)
        out[right] = replace(fused[right], center=fused[right].center + gr * residual / S,
                             covariance=Cr - np.outer(gr, gr) / S)
    return out


def _unshared(figure, parents, own):
    """{parent: covariance} of the data's parts of two proximal centres that share their prior's
    error, or None where they do not."""
    if own is None or any(p not in own for p in parents):
        return None
    (cov_l, source_l), (cov_r, source_r) = (own[p] for p in parents)
    one_segment = figure.segments[parents[0]].parent == figure.segments[parents[1]].parent
    return {parents[0]: cov_l, parents[1]: cov_r} if source_l and source_l == source_r and one_segment else None


def _bone(estimate, parent, proximal, proximal_cov):
    """(unit direction (3,), length m, the proximal centre's variance along it m^2) of the bone
    from the parent's proximal centre to the estimate's centre, or None."""
    p = proximal.get(parent)
    if p is None or not np.isfinite(p).all() or not np.isfinite(estimate.center).all():
        return None
    d = estimate.center - p
    length = float(np.linalg.norm(d))
    if length < tol.MIN_FRAME_EDGE or not np.isfinite(estimate.covariance).all():
        return None
    u = d / length
    cov = proximal_cov.get(parent)
    return u, length, float(u @ cov @ u) if cov is not None and np.isfinite(cov).all() else 0.0
