"""Truth unlike the figure: synthetic subjects with proportions and marker placement of their own,
soft-tissue artefact as bone-pin studies measured it, and the captures they give.

A solver tuned on captures of the bundled figure cannot show whether the motion decided anything:
its priors are exactly right there. A :class:`Subject` differs from the figure the way people
differ from each other and from their marker sets (docs/METHOD.md section 16):

- height 0.9-1.1 of the figure's and each segment a further few per cent, left and right a few
  millimetres apart (anatomical leg-length differences average about 5 mm);
- markers where a person puts them: each a centimetre or so from where the marker set says;
- soft tissue: each segment's markers move over the bone linearly in the adjacent joints' angles
  (Bonci et al. 2014), mostly together as a rigid cluster (translation and rotation) and partly
  each on its own (Andersen et al. 2012: four modes carry 95%), with amplitudes relative to the
  thigh's from the bone-pin literature (:data:`STA_RELATIVE`).

The solve is then run with the bundled figure and marker set, and scored against the subject's
own joint centres and hinge axes.
"""

from dataclasses import dataclass, replace

import numpy as np

from ..errors import CoreError
from ..model.figure import with_segments
from ..model.markerset import MarkerSet
from .synth import figure_capture, missing_runs

# Soft-tissue amplitude of each segment relative to the thigh's (RMS over markers and frames).
# Upper arm of the thigh's order, forearm and shank about half, pelvis and trunk 5-10 mm where the
# thigh shows 15-27 mm (Andersen et al. 2012; Fiorentino et al. 2017; Cappozzo et al. 2005).
# Head, hands and feet carry caps, gloves and shoes over little soft tissue: a quarter.
STA_RELATIVE = {"Thigh": 1.0, "UpperArm": 1.0, "Shin": 0.5, "Forearm": 0.5, "Hips": 0.4, "Chest": 0.4,
                "Neck": 0.25, "Head": 0.25, "Hand": 0.25, "Foot": 0.25}
# The share of the artefact's variance that moves the segment's markers together (a rigid
# cluster: translation and rotation); the rest moves each marker on its own.
STA_CLUSTER_SHARE = 0.8


@dataclass(frozen=True, eq=False)
class Subject:
    """A synthetic person: a figure of their own proportions and their markers where they were put.

    Attributes
    ----------
    figure : Figure
        The subject's true skeleton (joint centres, metres; the bundled figure's freedoms).
    markerset : MarkerSet
        The subject's true marker positions (metres, segment rest frames), the bundled labels.
    scale : dict
        {segment name: length factor against the figure}.
    seed : int
    """

    figure: object
    markerset: MarkerSet
    scale: dict
    seed: int = 0


def _side_key(name):
    """A segment's name without its side ('LeftThigh' -> 'Thigh'), and its side (+1, -1, 0)."""
    for prefix, side in (("Left", 1), ("Right", -1)):
        if name.startswith(prefix):
            return name[len(prefix):], side
    return name, 0


def make_subject(figure, markerset, seed=0, proportions=0.05, height=None, asymmetry=0.004, placement=0.01,
                 wands=(), wand_placement=0.0):
    """A subject unlike ``figure``: scaled as a whole, each segment further, left and right apart,
    markers displaced from where ``markerset`` puts them.

    Parameters
    ----------
    figure : Figure
    markerset : MarkerSet
        Markers with positions on ``figure``.
    seed : int
    proportions : float
        Standard deviation of each segment's own length factor (0.05: 5%).
    height : float or None
        The overall factor; None draws it from U(0.9, 1.1) (1.0 when ``proportions`` is 0).
    asymmetry : float
        Standard deviation (m) of the left/right difference of each paired segment's length.
    placement : float
        Standard deviation (m, per axis) of each marker's displacement from the set's position.
    wands : collection of str
        Labels of markers placed by eye rather than on a bony landmark (a thigh or shin wand, an
        upper-arm or forearm marker), displaced further by ``wand_placement``.
    wand_placement : float
        Standard deviation (m, per axis over the skin) of those markers' further displacement.

    Returns
    -------
    Subject
    """
    rng = np.random.default_rng(seed)
    if height is None:
        height = float(rng.uniform(0.9, 1.1)) if proportions > 0 else 1.0
    base = {}
    scale = {}
    for seg in figure.segments:
        key, side = _side_key(seg.name)
        if key not in base:
            base[key] = height * (1.0 + proportions * float(np.clip(rng.normal(), -2, 2)))
        length = _segment_length(figure, seg)
        half = asymmetry * float(rng.normal()) / 2 if side and length > 0 else 0.0
        scale[seg.name] = base[key] + (side * half / length if length > 0 else 0.0)
    centres = {}
    for seg in figure.preorder():
        c = seg.joint.center if seg.joint is not None else np.zeros(3)
        if seg.parent is None:
            centres[seg.index] = np.asarray(c, float) * height
            continue
        p = figure.segments[seg.parent]
        pc = p.joint.center if p.joint is not None else np.zeros(3)
        centres[seg.index] = centres[p.index] + scale[p.name] * (np.asarray(c) - pc)
    segments = [replace(seg, joint=replace(seg.joint, center=centres[seg.index])) if seg.joint is not None else seg
                for seg in figure.segments]
    markers = []
    for m in markerset.markers:
        if m.position is None:
            markers.append(m)
            continue
        seg = figure.segment(m.segment)
        offset = scale.get(m.segment, height) * np.asarray(m.position, float)
        bone = _bone(figure, seg)
        moved = _misplaced(rng, offset, bone, placement)
        if m.label in wands:
            moved = moved + _misplaced(rng, offset, bone, wand_placement)
        markers.append(replace(m, position=offset + moved))
    subject_figure = with_segments(figure, segments)
    return Subject(subject_figure, replace(markerset, markers=tuple(markers)), scale, seed)


def _bone(figure, seg):
    """Unit direction (3,) of a segment's bone at rest (joint to first child), or None for a leaf."""
    if seg.joint is None or not seg.children or figure.segments[seg.children[0]].joint is None:
        return None
    d = figure.segments[seg.children[0]].joint.center - seg.joint.center
    n = np.linalg.norm(d)
    return d / n if n > 0 else None


def _misplaced(rng, offset, bone, placement):
    """(3,) metres a marker lands from where the set says: over the skin (along the bone and
    around it, ``placement`` each), a third of that in depth (skin and tissue thickness), each
    within two standard deviations."""
    radial = offset - (offset @ bone) * bone if bone is not None else offset
    n = np.linalg.norm(radial)
    if n < 1e-9:
        return np.clip(rng.normal(scale=placement, size=3), -2 * placement, 2 * placement)
    radial = radial / n
    a = np.cross(radial, [1.0, 0.0, 0.0] if abs(radial[0]) < 0.9 else [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(radial, a)
    z = np.clip(rng.normal(size=3), -2, 2) * placement
    return z[0] * a + z[1] * b + z[2] / 3 * radial


def _segment_length(figure, seg):
    """Metres from a segment's joint to its first child's (0 for a leaf)."""
    if seg.joint is None or not seg.children:
        return 0.0
    child = figure.segments[seg.children[0]]
    return float(np.linalg.norm(child.joint.center - seg.joint.center)) if child.joint is not None else 0.0


def soft_tissue(figure, markerset, truth, thigh_rms, rng, cluster_share=STA_CLUSTER_SHARE):
    """Soft-tissue displacements of every marker: linear in the angles of the joints at both ends
    of its segment, mostly shared by the segment's markers as a rigid motion.

    Parameters
    ----------
    figure : Figure
    markerset : MarkerSet
        The markers, in the order of the capture's columns (those with positions).
    truth : dict
        From :func:`core.synthetic.synth.figure_capture`: 'angles' {segment index: (F, k)
        degrees} and 'rotations' (F, S, 3, 3).
    thigh_rms : float
        RMS displacement (m) of the thigh markers over the take; other segments by
        :data:`STA_RELATIVE`.
    rng : numpy.random.Generator
    cluster_share : float
        Share of the variance the segment's markers move with together.

    Returns
    -------
    (F, M, 3) ndarray
        World metres to add to the markers' positions.
    """
    markers = [m for m in markerset.markers if m.position is not None]
    rotations = truth["rotations"]
    frames = rotations.shape[0]
    out = np.zeros((frames, len(markers), 3))
    if thigh_rms <= 0:
        return out
    for seg in figure.segments:
        cols = [k for k, m in enumerate(markers) if m.segment == seg.name]
        relative = STA_RELATIVE.get(_side_key(seg.name)[0], 0.25)
        adjacent = [figure.segments[c].index for c in seg.children]
        if seg.parent is not None:
            adjacent.append(seg.index)
        angles = [np.radians(truth["angles"][a]) for a in adjacent if a in truth["angles"]]
        if not cols or not angles:
            continue
        theta = np.concatenate(angles, axis=1)
        theta = theta - theta.mean(axis=0)                      # (F, K) radians about the take's mean
        offsets = np.array([markers[k].position for k in cols])
        arm = offsets - offsets.mean(axis=0)                    # (n, 3) lever arms in the cluster
        K = theta.shape[1]
        shift = theta @ rng.normal(size=(K, 3))                 # (F, 3) the cluster's translation
        turn = theta @ rng.normal(size=(K, 3))                  # (F, 3) its rotation vector
        together = shift[:, None] + np.cross(turn[:, None] * _turn_scale(arm), arm[None])
        alone = np.einsum("fk,nkj->fnj", theta, rng.normal(size=(len(cols), K, 3)))
        target = thigh_rms * relative
        together *= np.sqrt(cluster_share) * target / _rms(together)
        alone *= np.sqrt(1 - cluster_share) * target / _rms(alone)
        local = together + alone
        out[:, cols] = np.einsum("fij,fnj->fni", rotations[:, seg.index], local)
    return out


def _turn_scale(arm):
    """Radians of cluster turn per unit rotation vector: a turn moving the farthest marker as far
    as a unit translation does, so both parts of the rigid motion count alike."""
    reach = float(np.max(np.linalg.norm(arm, axis=1))) if len(arm) else 0.0
    return 1.0 / reach if reach > 1e-6 else 0.0


def _rms(x):
    value = float(np.sqrt(np.mean(np.sum(x * x, axis=-1))))
    return value if value > 0 else 1.0


def subject_capture(subject, frames=3000, rate=120.0, noise=0.001, seed=0, thigh_sta=0.0, gaps=0.0,
                    range_fraction=0.8, motion="random", walk=0.5, cluster_share=STA_CLUSTER_SHARE):
    """A capture of a subject, with soft tissue, noise and gaps, labelled with the marker set's
    labels.

    Parameters
    ----------
    subject : Subject
    frames : int
    rate : float
    noise : float
        Metres per coordinate.
    seed : int
    thigh_sta : float
        RMS soft-tissue displacement of the thigh markers, metres.
    gaps : float
        Fraction of each marker's frames missing, in runs.
    range_fraction : float
        'random' motion: the share of each freedom's limits it sweeps.
    motion : {'random', 'gait', 'static'}
        'random': every freedom on a smooth random path; 'gait': walking cycles (hips 40 degrees
        of flexion, knees 60, ankles 30, arms swinging, a few degrees elsewhere); 'static': the
        rest pose held (a static trial: noise only).
    walk : float
        Metres the root travels ('random').
    cluster_share : float
        The share of the soft tissue's variance each segment's markers move with together (1: on
        a rigid plate, a technical cluster).

    Returns
    -------
    (Capture, dict)
        The capture and its truth (:func:`core.synthetic.synth.figure_capture`'s, plus 'artefact'
        (F, M, 3) the soft-tissue displacements in metres).
    """
    rng = np.random.default_rng(seed + 7919)
    if motion not in ("random", "gait", "static"):
        raise CoreError(f"motion {motion!r}: expected 'random', 'gait' or 'static'")
    angles = gait_angles(subject.figure, frames, rate, rng) if motion == "gait" else None
    if motion == "static":
        angles = {s.index: np.zeros((frames, len(s.joint.rotations))) for s in subject.figure.segments
                  if s.joint is not None and s.joint.rotations}
        range_fraction, walk = 0.0, 0.0
    capture, truth = figure_capture(subject.figure, subject.markerset, frames=frames, rate=rate, noise=0.0,
                                    seed=seed, range_fraction=range_fraction, walk=walk, angles=angles)
    artefact = soft_tissue(subject.figure, subject.markerset, truth, thigh_sta, rng, cluster_share)
    positions = capture.positions + artefact + rng.normal(scale=noise, size=capture.positions.shape)
    if gaps > 0:
        missing_runs(rng, positions, gaps)
    return replace(capture, positions=positions), {**truth, "artefact": artefact}


# freedom (segment key, dof index) -> (mean, amplitude) degrees of a walking cycle; the rest +-3
_GAIT = {("Thigh", 0): (-10, 20), ("Shin", 0): (30, 30), ("Foot", 0): (5, 15), ("UpperArm", 0): (-5, 15),
         ("Forearm", 0): (30, 15), ("Chest", 2): (0, 5), ("Thigh", 1): (5, 4), ("Hand", 0): (0, 12)}


def gait_angles(figure, frames, rate, rng, cadence=0.9):
    """Walking: each freedom a cycle at ``cadence`` Hz with a little random drift, left and right in
    antiphase, arms against legs.

    Parameters
    ----------
    figure : Figure
    frames : int
    rate : float
    rng : numpy.random.Generator
    cadence : float
        Strides per second.

    Returns
    -------
    dict
        {segment index: (frames, k) degrees}, within the figure's limits.
    """
    t = np.arange(frames) / rate
    out = {}
    for seg in figure.segments:
        if seg.joint is None or not seg.joint.rotations or seg.parent is None:
            continue
        key, side = _side_key(seg.name)
        phase = 0.0 if side >= 0 else np.pi
        if key in ("UpperArm", "Forearm"):
            phase += np.pi
        deg = np.empty((frames, len(seg.joint.rotations)))
        for k, dof in enumerate(seg.joint.rotations):
            mean, amplitude = _GAIT.get((key, k), (0.0, 3.0))
            knee_like = key in ("Shin", "Forearm")
            wave = np.sin(2 * np.pi * cadence * t + phase + (np.pi / 3 if knee_like else 0.0))
            drift = rng.uniform(-1, 1) * np.sin(2 * np.pi * rng.uniform(0.05, 0.2) * t + rng.uniform(0, 2 * np.pi))
            deg[:, k] = np.clip(mean + amplitude * wave + 2.0 * drift, dof.lower, dof.upper)
        out[seg.index] = deg
    return out
