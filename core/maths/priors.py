"""Anatomical priors for joint centres: an ordered tuple of rules with one signature.

Each rule takes a :class:`PriorContext` (what the solve knows of the joint's parent segment) and
returns a :class:`core.maths.anatomy.JointPrior` in the parent's marker frame, or None where it
does not apply; :func:`joint_prior` returns the first rule's answer. In order:

1. :func:`marker_set_rule`: the marker set's PRIOR line for the joint (Plug-in Gait's Davis hip,
   its knee and ankle chord);
2. :func:`landmark_midpoint`: two palpated landmarks that straddle the joint (a static trial's
   medial condyles and malleoli calibrate a walk);
3. :func:`anchor`: the figure's offset from an anchor marker (the lateral knee marker) or from the
   middle of two that straddle the joint, scaled to the subject;
4. :func:`centroid`: the figure's offset from the parent's markers' centroid, scaled.

Each rule's spread is :data:`core.tolerances.PRIOR_SD`, measured on synthetic subjects unlike the
figure (or the literature's, for a regression).
"""

import functools
from dataclasses import dataclass

import numpy as np

from .. import tolerances as tol
from . import anatomy
from .anatomy import JointPrior


@dataclass(frozen=True, eq=False)
class PriorContext:
    """What the solve knows of one joint when its prior is asked for. Frames pool the takes end to
    end (F frames in all).

    Attributes
    ----------
    figure : Figure
    markerset : MarkerSet or None
    parameters : dict
        The takes' C3D parameters, one PROCESSING group (subject measurements).
    segment : Segment
        The joint's child segment.
    origins : (F, 3) ndarray
        The parent's frame origin, world metres, NaN where unknown.
    axes : (F, 3, 3) ndarray
        The parent's frame axes (columns), NaN where unknown.
    measured : (F,) ndarray of bool
        Frames whose parent frame was built from measured samples (no bridged gap).
    rest_axes : (3, 3) ndarray
        The parent's frame at rest on the figure (NaN where unknown).
    rest_origin : (3,) ndarray
        Its origin at rest, figure metres.
    world : dict
        {label: (F, 3) world metres, short gaps bridged} of every marker of the solve.
    raw : dict
        {label: (F, 3) world metres as measured} of the marker set's markers.
    frame_rest : dict
        {label: (3,) figure rest position} of the markers that frame the parent.
    proximal : (3,) ndarray or None
        The parent's own joint centre in its frame, where solved.
    axis : (3,) ndarray or None
        The joint's trusted hinge axis in the parent's frame (the anchor's offset goes along it).
    soft_tissue : float
        m^2, the slow soft-tissue motion of the markers that frame the parent
        (:func:`core.maths.estimates.soft_tissue`): a prior hung on one of them moves with it.
    """

    figure: object
    markerset: object
    parameters: dict
    segment: object
    origins: np.ndarray
    axes: np.ndarray
    measured: np.ndarray
    rest_axes: np.ndarray
    rest_origin: np.ndarray
    world: dict
    raw: dict
    frame_rest: dict
    proximal: object = None
    axis: object = None
    soft_tissue: float = 0.0

    @property
    def parent(self):
        return self.figure.segments[self.segment.parent]

    @property
    def rest_known(self):
        return bool(np.isfinite(self.rest_axes).all() and np.isfinite(self.rest_origin).all())

    @functools.cached_property
    def frame_markers(self):
        """The parent's frame markers seen in its frame: ((K, 3) measured medians, (K, 3) figure
        rest positions in the rest frame), once per joint for every rule that asks; None where none
        is seen or the rest is unknown."""
        if not self.rest_known or not self.frame_rest:
            return None
        labels = list(self.frame_rest)
        data = np.array([anatomy.in_frame(self.world[lbl], self.origins, self.axes) for lbl in labels])
        ok = np.isfinite(data).all(axis=1)
        if not ok.any():
            return None
        ref = np.array([self.rest_axes.T @ (self.frame_rest[lbl] - self.rest_origin)
                        for lbl, k in zip(labels, ok) if k])
        return data[ok], ref


def marker_set_rule(ctx):
    """The marker set's PRIOR rule for the joint: DAVIS (Plug-in Gait's hip regression) or CHORD
    (its knee and ankle, half the measured width plus a marker radius from the lateral marker).

    Parameters
    ----------
    ctx : PriorContext

    Returns
    -------
    JointPrior or None
        Source 'davis', 'chord', or 'chord (figure depth)' where no width is measured.
    """
    rule = ctx.markerset.prior(ctx.segment.joint.name) if ctx.markerset is not None else None
    if rule is None:
        return None
    point, source = _rule_point(ctx, rule)
    c0 = anatomy.in_frame(point, ctx.origins, ctx.axes) if point is not None else None
    if c0 is None or not np.isfinite(c0).all():
        return None
    return JointPrior.isotropic(c0, tol.PRIOR_SD[source], source)


def _rule_point(ctx, rule):
    """(F, 3) world positions of a PRIOR rule's joint centre (None when its markers, or the
    parent's proximal joint, are missing) and the rule's source name."""
    world, parameters = ctx.world, ctx.parameters
    if rule.rule == "DAVIS":
        side = rule.args[0] if rule.args else rule.joint[:1].upper()
        sacrum = rule.args[1] if len(rule.args) > 1 else "SACR"
        return anatomy.davis_hip(world, side, parameters, sacrum), "davis"
    wand, lateral = rule.args[:2]
    if wand not in world or lateral not in world or ctx.proximal is None:
        return None, "chord"
    proximal = ctx.origins + np.einsum("fij,j->fi", ctx.axes, ctx.proximal)
    width = anatomy.processing(parameters, rule.args[2]) if len(rule.args) > 2 else None
    if width is not None:
        diameter = anatomy.processing(parameters, "MARKERDIAMETER") or anatomy.DEFAULT_MARKER_DIAMETER
        delta, source = width / 2 + diameter / 2, "chord"
    else:
        m = ctx.markerset.by_label().get(lateral)
        if m is None or m.position is None:
            return None, "chord"
        owner = ctx.figure.segment(m.segment)
        delta = float(np.linalg.norm(owner.joint.center + m.position - ctx.segment.joint.center))
        source = "chord (figure depth)"
    wand_point = world[wand]
    if len(rule.args) > 3:
        angle = anatomy.rotation_parameter(parameters, rule.args[3])
        angle = -angle if lateral.upper().startswith("R") else angle
        wand_point = anatomy.turn_about(wand_point, proximal, world[lateral], angle)
    return anatomy.chord(proximal, wand_point, world[lateral], delta), source


def landmark_midpoint(ctx):
    """The middle of two palpated landmarks of the marker set that straddle the joint (their
    midpoint within ANCHOR_PAIR of it at rest), measured in the parent's frame over every frame
    where both were seen with the parent framed, plus the figure's offset from it.

    Parameters
    ----------
    ctx : PriorContext

    Returns
    -------
    JointPrior or None
        Source 'landmarks'.
    """
    parent = ctx.parent
    if ctx.markerset is None or parent.joint is None or not np.isfinite(ctx.rest_axes).all():
        return None
    placed = {m.label: parent.joint.center + m.position for m in ctx.markerset.markers
              if m.position is not None and m.label in ctx.raw and ctx.figure.segment(m.segment).index == parent.index}
    found = anatomy.straddling_pair(ctx.segment.joint.center, placed)
    if found is None:
        return None
    (la, lb), mid = found
    points = np.where(ctx.measured[:, None], (ctx.raw[la] + ctx.raw[lb]) / 2, np.nan)
    if (np.isfinite(points).all(axis=1) & np.isfinite(ctx.origins).all(axis=1)).sum() < tol.MIN_JOINT_FRAMES:
        return None
    point = anatomy.in_frame(points, ctx.origins, ctx.axes) + ctx.rest_axes.T @ (ctx.segment.joint.center - mid)
    return JointPrior.isotropic(point, tol.PRIOR_SD["landmarks"], "landmarks")


def subject_scale(ctx, data, ref):
    """The subject's size against the figure's on the parent segment: the median ratio of the
    distances between its frame markers (and its proximal joint centre, where solved), measured
    over the figure's at rest.

    Parameters
    ----------
    ctx : PriorContext
    data : (K, 3) array_like
        The frame markers in the parent's frame, metres.
    ref : (K, 3) array_like
        The same markers in the parent's rest frame on the figure, metres.

    Returns
    -------
    float
        1 where nothing measures it.
    """
    points, rest = list(data), list(ref)
    parent = ctx.parent
    if ctx.proximal is not None and parent.joint is not None and np.isfinite(ctx.proximal).all():
        points.append(ctx.proximal)
        rest.append(ctx.rest_axes.T @ (parent.joint.center - ctx.rest_origin))
    ratios = [np.linalg.norm(points[a] - points[b]) / np.linalg.norm(rest[a] - rest[b])
              for a in range(len(points)) for b in range(a + 1, len(points))
              if np.linalg.norm(rest[a] - rest[b]) > tol.MIN_FRAME_EDGE]
    return float(np.median(ratios)) if ratios else 1.0


def anchor(ctx):
    """The figure's offset from the marker nearest the joint (within ANCHOR_MAX; along a trusted
    hinge axis; half a measured knee or ankle width plus a marker radius), or from the middle of
    two markers that straddle it, scaled to the subject.

    Parameters
    ----------
    ctx : PriorContext

    Returns
    -------
    JointPrior or None
        Source 'anchor' or 'anchor pair'.
    """
    if ctx.frame_markers is None:
        return None
    data, ref = ctx.frame_markers
    scale = subject_scale(ctx, data, ref)
    found = anatomy.anchor_offset(ctx.segment.joint.center, ctx.frame_rest, ctx.rest_axes, ctx.parameters,
                                  ctx.segment.joint.name, ctx.axis, scale)
    if found is None:
        return None
    anchors, offset = found
    point = anatomy.in_frame(np.mean([ctx.world[lbl] for lbl in anchors], axis=0), ctx.origins, ctx.axes)
    if not np.isfinite(point).all():
        return None
    if len(anchors) == 2:
        return JointPrior.isotropic(point + offset, tol.PRIOR_SD["anchor pair"], "anchor pair")
    # one skin marker carries the centre: its soft tissue moves the centre with it
    if _on_flexion_axis(ctx, offset):
        along, across = tol.PRIOR_AXIS_SD
        return JointPrior.on_axis(point + offset, offset, float(np.sqrt(along ** 2 + ctx.soft_tissue)),
                                  float(np.sqrt(across ** 2 + ctx.soft_tissue)), "anchor")
    return JointPrior.isotropic(point + offset, float(np.sqrt(tol.PRIOR_SD["anchor"] ** 2 + ctx.soft_tissue)),
                                "anchor")


def _on_flexion_axis(ctx, offset):
    """Whether an anchor's offset runs along the joint's flexion axis (a lateral epicondyle or
    malleolus, half the joint's width from its centre): taken along a trusted fitted axis, or
    within AXIS_TRUST_DEGREES of the figure's first rotation axis."""
    if not np.linalg.norm(offset) > 0:
        return False
    return ctx.axis is not None or anatomy.near_flexion_axis(offset, ctx.segment.joint, ctx.rest_axes)


def centroid(ctx):
    """The figure's offset of the joint from the centroid of the parent's frame markers, scaled to
    the subject.

    Parameters
    ----------
    ctx : PriorContext

    Returns
    -------
    JointPrior or None
        Source 'centroid'.
    """
    if ctx.frame_markers is None:
        return None
    data, ref = ctx.frame_markers
    scale = subject_scale(ctx, data, ref)
    offset = ctx.rest_axes.T @ (ctx.segment.joint.center - ctx.rest_origin) - ref.mean(axis=0)
    return JointPrior.isotropic(data.mean(axis=0) + scale * offset, tol.PRIOR_SD["centroid"], "centroid")


RULES = (marker_set_rule, landmark_midpoint, anchor, centroid)

# Rules whose point comes from the parent's markers as a whole (their centroid, a regression on
# the pelvis's landmarks), the same on both sides: a left and a right joint of one parent placed by
# one of them share the rule's error, which cancels between them (a length difference).
SHARED_SOURCES = frozenset({"centroid", "davis"})


def joint_prior(ctx, rules=RULES):
    """The first rule's prior for the joint.

    Parameters
    ----------
    ctx : PriorContext
    rules : tuple of callables
        Each ``rule(ctx) -> JointPrior or None``, best first.

    Returns
    -------
    JointPrior or None
    """
    for rule in rules:
        found = rule(ctx)
        if found is not None:
            return found
    return None
