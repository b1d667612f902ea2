"""Segments, their tree and their place in the figure found from the motion (core.maths.discovery
and its stages), against synthetic subjects with known segments and centres and real captures
whose labels name sides and segments (evidence the motion never uses beyond a tie)."""

from dataclasses import replace

import numpy as np
import pytest
from conftest import shared_or_skip
from fixtures import numbered, subject_take, without_segments

from core import cli
from core import tolerances as tol
from core.errors import CoreError
from core.formats import c3d, markerset
from core.maths import articulation, discovery, mapping, placement, segmentation, skeleton
from core.maths.rotations import rotvec_to_matrix
from core.model import points
from core.synthetic import scoring, synth


def _with_points(cap, labels, tracks):
    """A capture with markers (F, 3) world metres added."""
    positions = np.concatenate([cap.positions, np.stack(tracks, axis=1)], axis=1)
    extra = len(tracks)
    masks = np.zeros((cap.n_frames, extra), cap.camera_masks.dtype)
    return replace(cap, positions=positions, labels=cap.labels + tuple(labels),
                   residuals=np.concatenate([cap.residuals, np.zeros((cap.n_frames, extra))], axis=1),
                   camera_masks=np.concatenate([cap.camera_masks, masks], axis=1))


def _box(rng, frames, rate, centre=(2.5, 0.0, 0.8), size=0.3):
    """Eight corners of a box turning and drifting on smooth paths, away from the subject."""
    turn = synth.smooth_path(rng, frames, rate, 3, np.radians(60))
    drift = synth.smooth_path(rng, frames, rate, 3, 0.3)
    R = rotvec_to_matrix(turn)
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * size / 2
    return [np.asarray(centre) + drift + np.einsum("fij,j->fi", R, k) for k in corners]


def _uncertain(shown, reason):
    """The exact refusal of a layout of low confidence (``shown``: its 'motion' solve) for ``reason``."""
    found = shown.found
    return (f"the segments found from the motion are uncertain (confidence low: {reason}the next layout scores "
            f"{found['margin']:.2f} worse; sides from {found['sides']}); {shown.matched}. Map the labels in a "
            "correlation file (python -m core correlate CAPTURE.c3d --auto -o corr.txt writes what was found, to "
            "edit), or see the result with --segments motion")


@pytest.mark.parametrize("sta", [0.0, 0.008])
def test_numbered_labels_in_random_order_solve_as_the_labelled_take(figure, marker_set, sta):
    """The issue's goal: every segment found, every joint within 1.2x (+0.5 mm) of the labelled
    solve's error from the truth."""
    _assert_found_as_labelled(figure, marker_set, seed=3, sta=sta)


def _assert_found_as_labelled(figure, marker_set, *, seed, joints=True, **take):
    """The take with its labels numbered in random order: every marker found on the segment its
    label names, and (``joints``) every joint within 1.2x (+0.5 mm) of the labelled solve's error
    from the truth."""
    subject, cap, truth = subject_take(figure, marker_set, seed=seed, **take)
    anon = numbered(cap, seed)
    free = skeleton.solve(anon, figure)
    by_number = dict(zip(anon.labels, cap.labels))
    found = {by_number[label]: seg for seg, labels in free.found["segments"].items() for label in labels}
    assert found == {m.label: m.segment for m in marker_set.markers}
    if joints:
        labelled = skeleton.solve(cap, figure)
        assert labelled.found is None
        a, b = scoring.score(labelled, truth, subject.figure), scoring.score(free, truth, subject.figure)
        assert set(a) == set(b)
        for name in a:
            assert b[name].error <= 1.2 * a[name].error + 0.0005, name


@pytest.mark.parametrize("seed", [3, 4])
def test_a_numbered_walk_finds_every_segment_of_its_arms(figure, marker_set, seed):
    """A walk's elbow flexes 30 degrees, and the upper arm's marker sits where its distances to the
    forearm's markers hardly change (under 6 mm): only their frames tell the segments apart. The
    hand's one marker sweeps too narrow an arc to place the wrist, yet keeps to the forearm, and
    the subject is not the figure's size. Every marker is found on its segment and every joint
    within 1.2x (+0.5 mm) of the labelled solve's error from the truth."""
    _assert_found_as_labelled(figure, marker_set, seed=seed, frames=5000, motion="gait")


@pytest.mark.parametrize("seed", [3, 4])
def test_a_numbered_walk_with_soft_tissue_finds_every_marker_on_its_segment(figure, marker_set, seed):
    """With 8 mm of thigh soft tissue (upper arms as much, pelvis and trunk 3 mm) a walk's pelvis
    and chest barely turn against each other: a pelvis marker and a shoulder marker keep their
    distance as if rigid, and four or five arm markers keep theirs across the elbow or wrist.
    Each pair is split onto the rigid clusters its markers keep to, each such cluster where a pair
    or a marker turns against the rest, and every marker is found on its segment."""
    _assert_found_as_labelled(figure, marker_set, seed=seed, joints=False, sta=0.008, frames=5000, motion="gait")


def test_a_box_and_a_wandering_marker_are_reported_and_left_out(figure, marker_set):
    _, cap, _ = subject_take(figure, marker_set, seed=4)
    rng = np.random.default_rng(1)
    wander = synth.smooth_path(rng, cap.n_frames, cap.rate, 3, 0.4) + [0.0, 2.0, 1.0]
    box = _box(rng, cap.n_frames, cap.rate)
    labels = tuple(f"box{k}" for k in range(8)) + ("stray",)
    scene = _with_points(numbered(cap, 4), labels, box + [wander])
    found = discovery.discover(scene, figure)
    assert found.objects == (labels[:8],)
    assert found.left_out == ("stray",)
    assert sum(len(v) for v in found.segments.values()) == len(cap.labels)
    assert found.reasons() == {**{k: "an object (no joint to the person)" for k in labels[:8]},
                               "stray": "moves with no segment"}
    solution = skeleton.solve(scene, figure)
    assert all(j.solved for j in solution.joints if j.kind != "fixed")
    assert not any(j.implausible for j in solution.joints)
    assert solution.found["objects"] == [list(labels[:8])]


def test_swaps_and_ghosts_never_merge_two_segments(figure, marker_set):
    """A knee marker swapped with the ankle marker in three bursts, and a ghost that sits on the
    left thigh's marker for a tenth of the take and on the right shin's for another."""
    _, cap, _ = subject_take(figure, marker_set, seed=5)
    P = cap.positions.copy()
    L = list(cap.labels)
    knee, ankle = L.index("LKNE"), L.index("LANK")
    for start in (400, 1400, 2400):
        sl = slice(start, start + 20)
        P[sl, [knee, ankle]] = P[sl, [ankle, knee]]
    ghost = np.full((cap.n_frames, 3), np.nan)
    ghost[500:800] = P[500:800, L.index("LTHI")] + 0.002
    ghost[1500:1800] = P[1500:1800, L.index("RSHN")] + 0.002
    scene = _with_points(replace(cap, positions=P), ("ghost",), [ghost])
    clusters = segmentation.rigid_clusters(scene.positions)
    segment = {m.label: m.segment for m in marker_set.markers}
    for members in clusters:
        named = {segment[scene.labels[m]] for m in members if scene.labels[m] in segment}
        assert len(named) <= 1, [scene.labels[m] for m in members]


def test_a_capture_without_a_person_says_so(figure, marker_set):
    _, cap, _ = subject_take(figure, marker_set, seed=6, frames=600)
    rng = np.random.default_rng(2)
    empty = replace(cap, positions=cap.positions[:, :0], labels=(), residuals=cap.residuals[:, :0],
                    camera_masks=cap.camera_masks[:, :0])
    two = _box(rng, cap.n_frames, cap.rate) + _box(rng, cap.n_frames, cap.rate, centre=(-2.0, 1.0, 0.5))
    boxes = replace(_with_points(empty, [f"b{k}" for k in range(16)], two), source="/lab/boxes.c3d")
    with pytest.raises(discovery.NoPerson) as err:
        discovery.discover(boxes, figure)
    assert str(err.value) == ("boxes.c3d: no person found: the motion joins 1 segment(s) of figure 'human16', "
                              "a person needs 3 (markers in 2 rigid clusters)")
    with pytest.raises(discovery.NoPerson) as err:
        discovery.discover(replace(empty, source="/lab/boxes.c3d"), figure)
    assert str(err.value) == "boxes.c3d: no markers to find segments in (0 points, none a marker)"
    # solved with no option: one message, the motion not tried on what holds no marker
    with pytest.raises(CoreError) as err:
        skeleton.solve(replace(empty, source="/lab/forces.c3d"), figure)
    assert str(err.value) == ("forces.c3d: no markers to match (0 point(s), none a marker: model outputs, virtual "
                              "points or none at all)")
    still = replace(cap, positions=np.repeat(cap.positions[:1], cap.n_frames, axis=0), source="still.c3d")
    with pytest.raises(discovery.NoPerson) as err:
        discovery.discover(still, figure)
    assert str(err.value) == ("still.c3d: no person found: no two markers change their distance by more than "
                              "0.0 mm over 600 frames; telling segments apart from the motion needs joints that "
                              "move (distances that change by over 20 mm)")


def test_a_set_naming_under_the_labelled_share_lets_the_motion_decide(figure, marker_set):
    _, cap, truth = subject_take(figure, marker_set, seed=3)
    labels = list(cap.labels)
    for k in range(20):
        labels[k] = f"X{k:02d}"
    partial = replace(cap, labels=tuple(labels))
    solution = skeleton.solve(partial, figure)
    assert solution.found is not None
    assert solution.warnings[0] == ("marker set 'cmu41' names only 21 of the 41 markers (under 60%): the motion "
                                    "decides the segments")
    with pytest.raises(Exception) as err:
        skeleton.solve(partial, figure, segments="sideways")
    assert str(err.value) == "segments must be one of auto, labels, motion, not 'sideways'"
    labelled_only = skeleton.solve(partial, figure, segments="labels")
    assert labelled_only.found is None and labelled_only.markerset == "cmu41"


def test_an_implausible_labelled_skeleton_gives_way_to_the_motion(figure, marker_set):
    """The left and right thigh and shank labels swapped: the labels' thighs cross the pelvis."""
    subject, cap, truth = subject_take(figure, marker_set, seed=3)
    swap = {"LTHI": "RTHI", "RTHI": "LTHI", "LKNE": "RKNE", "RKNE": "LKNE", "LSHN": "RSHN", "RSHN": "LSHN",
            "LANK": "RANK", "RANK": "LANK"}
    crossed = replace(cap, labels=tuple(swap.get(label, label) for label in cap.labels))
    flagged = skeleton.solve(crossed, figure, segments="labels")
    reasons = "; ".join(f"{j.name}: {', '.join(j.implausible)}" for j in flagged.joints if j.implausible)
    assert reasons
    solution = skeleton.solve(crossed, figure)
    assert solution.warnings[0] == (f"marker set 'cmu41' gives an implausible skeleton ({reasons}): the segments "
                                    "were found from the motion")
    assert not any(j.implausible for j in solution.joints)
    right = scoring.score(skeleton.solve(cap, figure), truth, subject.figure)
    got = scoring.score(solution, truth, subject.figure)
    assert all(got[name].error <= 1.2 * right[name].error + 0.0005 for name in right)


def test_mirror_and_label_sides():
    assert [mapping.mirror(n) for n in ("LeftThigh", "RightHand", "Chest", "L_Arm", "Lung")] == \
        ["RightThigh", "LeftHand", "Chest", "R_Arm", "Lung"]
    assert [mapping.label_side(n) for n in ("LTH1", "r knee 1", "Jim:RASI", "STYLr", "left_toe", "Head")] == \
        [1, -1, -1, 0, 1, 0]


def test_placement_finds_a_rotated_set_and_refuses_its_mirror():
    rng = np.random.default_rng(0)
    rest = np.array([[0.05, -0.08, -0.15], [0.06, 0.02, -0.40], [-0.04, 0.07, -0.25]])
    joints = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -0.42]])
    R = rotvec_to_matrix(rng.normal(size=(50, 3)))
    order = [2, 0, 1]
    found = np.einsum("fij,kj->fki", R, rest[order]) * 1.1 + rng.normal(scale=0.002, size=(50, 3, 3))
    anchors = np.einsum("fij,kj->fki", R, joints) * 1.1
    perm, rms = placement.place_segment(found, anchors, rest, joints, 1.1)
    assert perm == tuple(order) and rms < 0.004
    mirrored = found * [1, 1, -1]
    assert placement.place_segment(mirrored, anchors * [1, 1, -1], rest, joints, 1.1) is None
    assert placement.place_segment(found[:, :1] + 0.2, anchors, rest, joints, 1.1) is None


def test_placement_tells_two_markers_that_keep_every_distance_apart_by_their_side():
    """A forearm's two wrist markers mirror each other across the plane of the forearm marker and
    the elbow: swapped they keep every distance, and with one joint a single quadruple says which
    is which (too few for the mirror test): the assignment that keeps its handedness is chosen,
    whichever order the markers come in."""
    rng = np.random.default_rng(5)
    rest = np.array([[-0.04, 0.0, 0.11], [0.0, -0.035, 0.0], [0.0, 0.035, 0.0]])
    joints = np.array([[0.01, 0.0, 0.25]])
    R = rotvec_to_matrix(rng.normal(size=(50, 3)))
    for order in ([0, 1, 2], [0, 2, 1], [2, 0, 1], [1, 2, 0]):
        found = np.einsum("fij,kj->fki", R, rest[order]) + rng.normal(scale=0.001, size=(50, 3, 3))
        anchors = np.einsum("fij,kj->fki", R, joints)
        perm, rms = placement.place_segment(found, anchors, rest, joints, 1.0)
        assert perm == tuple(order) and rms < 0.003


def _neighbour_case(figure, arm, forearm, upper, rng):
    """An upper arm's two found markers and its forearm's three, placed, moving as one body: the
    found positions (upper arm first, in the order ``upper`` names the set's), the articulation,
    the set and the forearm's placement. ``arm`` and ``forearm``: {label: (3,) offset from the
    segment's joint, m}."""
    from core.model.markerset import Marker, MarkerSet
    ms = MarkerSet("two", tuple([Marker(k, "RightUpperArm", np.array(v)) for k, v in arm.items()] +
                                [Marker(k, "RightForearm", np.array(v)) for k, v in forearm.items()]))
    rest = [figure.segment("RightUpperArm").joint.center + arm[k] for k in upper] + \
        [figure.segment("RightForearm").joint.center + forearm[k] for k in forearm]
    R = rotvec_to_matrix(rng.normal(size=(60, 3)))
    X = np.einsum("fij,kj->fki", R, np.array(rest)) + rng.normal(scale=0.002, size=(60, 5, 3))
    art = articulation.Articulation(((0, 1), (2, 3, 4)), (articulation.Link(1, 0, X[:, 3], 0.01),),
                                    ((1, 0),), np.arange(60))
    placed = [placement.Placed("RightForearm", dict(zip((2, 3, 4), ms.on_segment("RightForearm"))), 0.002)]
    return X, art, ms, placed


ARM = {"A": [0.03, 0.0, 0.12], "B": [0.04, 0.0, -0.26]}
FOREARM = {"C": [0.03, 0.02, -0.12], "D": [0.0, -0.04, -0.25], "E": [0.0, 0.04, -0.25]}
SEGMENTS = {0: "RightUpperArm", 1: "RightForearm"}


def test_a_segment_no_joint_places_takes_its_labels_from_its_neighbours_placed_markers(figure):
    """Without joint centres an upper arm's two markers are told apart by their distances to the
    forearm's placed markers, whichever order they come in; markers that fit no assignment well
    enough are left unplaced."""
    rng = np.random.default_rng(7)
    for upper in ("AB", "BA"):
        X, art, ms, placed = _neighbour_case(figure, ARM, FOREARM, upper, rng)
        (got,) = placement.by_neighbours(X, art, SEGMENTS, figure, ms, placed, 1.0)
        assert got.segment == "RightUpperArm" and got.rms < 0.004
        assert [got.labels[m].label for m in (0, 1)] == list(upper)
    far = X.copy()
    far[:, :2] += 0.2
    assert placement.by_neighbours(far, art, SEGMENTS, figure, ms, placed, 1.0) == []


def test_a_segment_whose_markers_its_neighbours_cannot_tell_apart_stays_unplaced(figure):
    """Two markers mirror images across the plane of the forearm's three: every distance is kept
    when they swap, so neither assignment is PLACEMENT_CONTRAST times nearer and neither is
    guessed, though both fit."""
    rng = np.random.default_rng(8)
    arm = {"A": [0.05, 0.0, -0.1], "B": [-0.05, 0.0, -0.1]}
    forearm = {"C": [0.0, 0.0, -0.1], "D": [0.0, 0.05, -0.2], "E": [0.0, -0.05, -0.2]}
    X, art, ms, placed = _neighbour_case(figure, arm, forearm, "AB", rng)
    assert placement.by_neighbours(X, art, SEGMENTS, figure, ms, placed, 1.0) == []
    placed_apart = dict(arm, B=[-0.05, 0.0, -0.2])
    X, art, ms, placed = _neighbour_case(figure, placed_apart, forearm, "BA", rng)
    (got,) = placement.by_neighbours(X, art, SEGMENTS, figure, ms, placed, 1.0)
    assert [got.labels[m].label for m in (0, 1)] == ["B", "A"]


def test_eb015_technical_clusters_solve_from_the_motion_on_their_sides(figure):
    """Four-marker clusters RTH1-4, RSK1-4, three-marker feet and a pelvis cluster, named by no
    bundled set: the labels' side letters and segment words agree with what the motion found, the
    bones are plausible and left and right agree."""
    words = {"PV": "Hips", "TH": "Thigh", "SK": "Shin", "FT": "Foot"}
    for name in ("ioanim_sample01_Eb015sr.c3d", "ktk_Sample01_Eb015vr.c3d"):
        cap = c3d.read(shared_or_skip("c3d", name))
        solution = skeleton.solve(cap, figure)
        assert solution.found is not None
        for seg, labels in solution.found["segments"].items():
            for label in labels:
                side = {"L": "Left", "R": "Right"}.get(label[0].upper(), "") if label[:2].upper() != "PV" else ""
                assert seg == side + words[label[-3:-1].upper() if label[:2].upper() != "PV" else "PV"], label
        assert not any(j.implausible for j in solution.joints)
        take = solution.takes[0]
        index = {j.name: k for k, j in enumerate(solution.joints)}
        length = {}
        for side in ("Left", "Right"):
            for a, b in (("Hip", "Knee"), ("Knee", "Ankle")):
                d = np.linalg.norm(take.centres[:, index[side + a]] - take.centres[:, index[side + b]], axis=1)
                length[side, a] = float(np.nanmedian(d))
                near, far = ("Thigh", "Shin") if a == "Hip" else ("Shin", "Foot")
                figure_length = np.linalg.norm(figure.segment(side + near).joint.center
                                               - figure.segment(side + far).joint.center)
                assert tol.IMPLAUSIBLE_SHORT < length[side, a] / figure_length < tol.IMPLAUSIBLE_LONG
        for a in ("Hip", "Knee"):
            assert abs(length["Left", a] - length["Right", a]) < 0.015, (name, a)


def test_a_shoulder_study_finds_the_box_and_refuses_an_implausible_skeleton(figure):
    cap = c3d.read(shared_or_skip("c3d", "ezc3dtf_Vicon.c3d"))
    found = discovery.discover(cap, figure)
    assert found.objects == tuple(tuple(label for label in cap.labels if label.startswith("boite:")) for _ in (0,))
    flagged = skeleton.solve(cap, figure, segments="motion")
    bad = "; ".join(f"{j.name}: {', '.join(j.implausible)}" for j in flagged.joints if j.implausible)
    assert bad
    with pytest.raises(skeleton.Implausible) as err:
        skeleton.solve(cap, figure)
    assert str(err.value) == (
        f"the segments found from the motion give an implausible skeleton ({bad}); {flagged.matched}. Map the "
        "labels in a correlation file (python -m core correlate CAPTURE.c3d --auto -o corr.txt writes what was "
        "found, to edit), or see the flagged result with --segments motion")


def test_markers_on_a_hinge_axis_go_to_the_proximal_segment(figure, marker_set):
    """On the bundled figure itself the lateral knee and elbow markers sit exactly on the hinge
    axes, so they keep their distances to the shank and forearm as well as to the thigh and upper
    arm; the motion puts them where labelled sets do, on the proximal segment."""
    cap, _ = synth.figure_capture(figure, marker_set, frames=1500, seed=5)
    found = discovery.discover(numbered(cap, 5), figure)
    back = dict(zip(numbered(cap, 5).labels, cap.labels))
    placed = {back[label]: seg for seg, labels in found.segments.items() for label in labels}
    assert placed == {m.label: m.segment for m in marker_set.markers}
    s = segmentation.spreads(cap.positions)
    knee, shin = cap.labels.index("LKNE"), [cap.labels.index(x) for x in ("LSHN", "LANK")]
    assert s.spread[knee, shin].max() < tol.SEGMENT_TIGHT


def test_the_turn_axis_is_the_axis_the_child_turns_about_in_the_parent():
    """A child turning 0-70 degrees about a known axis fixed in a parent that itself tumbles, with
    a degree of wobble about the other axes: the axis comes back in the parent's frame."""
    rng = np.random.default_rng(4)
    frames = 400
    parent = rotvec_to_matrix(synth.smooth_path(rng, frames, 100.0, 3, 1.0))
    axis = np.array([0.3, -0.2, 0.93])
    axis /= np.linalg.norm(axis)
    angle = np.radians(35 + 35 * np.sin(np.linspace(0, 6 * np.pi, frames)))
    wobble = rotvec_to_matrix(rng.normal(scale=np.radians(1.0), size=(frames, 3)))
    child = np.einsum("fij,fjk,fkl->fil", parent, rotvec_to_matrix(angle[:, None] * axis), wobble)
    child[10] = np.nan
    got = articulation.turn_axis(parent, child)
    assert np.degrees(np.arccos(min(abs(got @ axis), 1.0))) < 2.0
    assert articulation.turn_axis(parent[:5], child[:5]) is None


def test_a_walks_knee_and_ankle_markers_go_where_its_labels_put_them(figure):
    """Plug-in Gait with thigh and shank wands, labels removed: the lateral knee marker moves
    against the thigh's markers by 6-11 mm of soft tissue, as much as against the shank's, and the
    lateral malleolus keeps its distances to the foot's markers as to the shank's; both lie on the
    axis their segment turns about in its parent, so they go on the proximal segment, as the lab's
    labels have them (its own heel, 80-100 mm off the ankle's axis, stays on the foot)."""
    cap = c3d.read(shared_or_skip("c3d", "ioanim_sample00_Vicon_pyCGM2_CGM24_Walking01.c3d"))
    labelled = skeleton.solve(cap, figure)
    truth = {label: seg for seg, labels in labelled.segment_markers.items() for label in labels}
    order = np.random.default_rng(7).permutation(len(cap.labels))
    anon = replace(cap, labels=tuple(f"M{order[i] + 1:02d}" if kind == points.MARKER else label
                                     for i, (label, kind) in enumerate(zip(cap.labels, cap.point_kinds))))
    back = dict(zip(anon.labels, cap.labels))
    found = discovery.discover(anon, figure)
    placed = {back[label]: seg for seg, labels in found.segments.items() for label in labels}
    for label in ("LKNE", "RKNE", "LANK", "RANK", "LHEE", "RHEE"):
        assert placed[label] == truth[label], label
    assert all(placed[label] == truth[label] for label in placed)


@pytest.mark.parametrize("name", ["ezc3dtf_read_NOTworking2.c3d", "ktk_others_many_analogs.c3d"])
def test_a_layout_found_with_low_confidence_is_refused_unless_asked_for(figure, name):
    """A shoulder study whose clusters give no clear layout (its placement reads the two sides
    unlike), and a skeleton's virtual points (a Y-up lab, as its POINT:Y_SCREEN says), whose joints
    fit no clear layout either. 'auto' refuses, saying why and what decided the sides; 'motion'
    returns the layout."""
    cap = c3d.read(shared_or_skip("c3d", name))
    shown = skeleton.solve(cap, figure, segments="motion")
    found = shown.found
    far = found["misplaced"] > tol.MISPLACED_SHARE * found["judged"]
    assert found["confidence"] == "low"
    with pytest.raises(skeleton.Uncertain) as err:
        skeleton.solve(cap, figure)
    reason = (f"{found['misplaced']} of {found['judged']} segments between two joints lie far from their place in "
              "the figure's standing pose; " if far else "")
    if "none" in found["sides"].split("+"):
        reason += "nothing tells its left from its right, or it lays no limb; "
    if found["unlike"]:
        reason += (f"its placement as {found['unlike']}'s lays the left and right markers unlike, and no set places "
                   "as many alike; ")
    assert str(err.value) == _uncertain(shown, reason)


def test_technical_clusters_on_every_segment_are_laid_where_their_labels_say(figure):
    """89 frames of a subject with a three-marker cluster on the pelvis, trunk, both upper arms,
    forearms, thighs, shanks and feet, sitting with the arms forward, so that the standing
    figure's heights mislead: the size tried, the tree's centre as the trunk and the bones' lengths
    lay each cluster on the segment its labels name (which the motion is not told). The right
    foot turns under SEGMENT_TURN against the shank in these frames and is found with it."""
    cap = c3d.read(shared_or_skip("c3d", "ktk_Sample02_dec_real.c3d"))
    found = discovery.discover(cap, figure)
    words = {"PV": "Hips", "TA": "Chest", "AR": "UpperArm", "FA": "Forearm", "TH": "Thigh", "SK": "Shin",
             "FT": "Foot"}
    expected = {}
    for label in cap.labels:
        word = words[label[1:3]]
        expected[label] = word if word in ("Hips", "Chest") else ("Left" if label[0] == "L" else "Right") + word
    expected.update({label: "RightShin" for label in cap.labels if label.startswith("RFT")})
    laid = {label: seg for seg, labels in found.segments.items() for label in labels}
    assert laid == expected
    assert found.confidence != "low" and not found.left_out


def test_a_person_lying_on_the_floor_is_refused_where_the_lab_axes_say_so(figure, marker_set):
    """A numbered walk turned onto its side (the lab's Y up, +Z along the floor). Where the capture
    says +Z is up (POINT:X_SCREEN/Y_SCREEN), its clusters lie far from their places in the figure's
    standing pose and the layout is refused as uncertain, saying how many. Where it says +Y, it is
    found as the upright take is; where it says nothing, +Z lays it with low confidence and the lab's
    +Y is taken as up instead, saying so."""
    _, cap, _ = subject_take(figure, marker_set, seed=3, frames=3000)
    upright = numbered(cap, 3)
    turn = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])     # lab = turn @ Z-up world
    lying = replace(upright, positions=upright.positions @ turn.T)

    def stating(x, y):
        return replace(lying, parameters={**lying.parameters, "POINT": {**lying.parameters.get("POINT", {}),
                                                                         "X_SCREEN": x, "Y_SCREEN": y}})

    on_floor = stating("+X", "+Z")
    shown = skeleton.solve(on_floor, figure, segments="motion").found
    assert shown["misplaced"] > tol.MISPLACED_SHARE * shown["judged"] and shown["confidence"] == "low"
    with pytest.raises(skeleton.Uncertain) as err:
        skeleton.solve(on_floor, figure)
    assert str(err.value).startswith(
        f"the segments found from the motion are uncertain (confidence low: {shown['misplaced']} of "
        f"{shown['judged']} segments between two joints lie far from their place in the figure's standing pose; ")
    truth = discovery.discover(upright, figure)
    stated = discovery.discover(stating("+X", "+Y"), figure)
    assert stated.segments == truth.segments and stated.up == "+Z"
    guessed = discovery.discover(lying, figure)
    assert guessed.segments == truth.segments and guessed.up == "+Y"
    assert ("; the lab's +Y taken as up (the capture states no POINT:X_SCREEN/Y_SCREEN, and with +Z up the layout "
            "was uncertain)") in guessed.summary()
    assert truth.up == "+Z" and "taken as up" not in truth.summary()


def test_cli_correlate_auto_round_trips_through_solve(tmp_path, figure, marker_set, capsys):
    """`correlate --auto` writes the correlation and its marker set; `solve --correlation` with them
    gives the same centres as the labels-free solve; `--segments labels` refuses numbered labels
    with the exact message; `--auto` takes no marker set."""
    import json

    from core.formats import correlation
    _, cap, _ = subject_take(figure, marker_set, seed=3, frames=2000)
    c3d.write(tmp_path / "numbered.c3d", numbered(cap, 3))
    take = str(tmp_path / "numbered.c3d")
    assert cli.main(["correlate", take, "--auto", "-o", str(tmp_path / "found.txt")]) == 0
    corr = correlation.read(tmp_path / "found.txt")
    assert corr.markerset == "found.markerset.txt" and (tmp_path / "found.markerset.txt").is_file()
    assert all(right is not None for _, right, _ in corr.pairs)
    assert cli.main(["solve", take, "--json", str(tmp_path / "free.json")]) == 0
    assert cli.main(["solve", take, "--correlation", str(tmp_path / "found.txt"), "--json",
                     str(tmp_path / "again.json")]) == 0
    free, again = (json.loads((tmp_path / f"{n}.json").read_text()) for n in ("free", "again"))
    assert free["found"] is not None and again["found"] is None
    for a, b in zip(free["joints"], again["joints"]):
        assert a["name"] == b["name"] and a["solved"] == b["solved"]
        if a["solved"]:
            np.testing.assert_allclose(a["center_in_parent"], b["center_in_parent"], atol=1e-9)
    capsys.readouterr()
    assert cli.main(["solve", take, "--segments", "labels"]) == 2
    labels = numbered(cap, 3).labels
    assert capsys.readouterr().err.splitlines()[-1] == (
        f"error: numbered.c3d: no marker set names its markers (found 41: {', '.join(labels[:40])} and 1 more); "
        f"the bundled sets are {', '.join(markerset.BUNDLED)}. Map the labels in a correlation file: python -m core "
        "correlate CAPTURE.c3d -o corr.txt, edit each 'label = unknown' line, then solve with --correlation "
        "corr.txt (or give --markerset)")
    assert cli.main(["correlate", take, "--auto", "--markerset", "x.txt", "-o", str(tmp_path / "x.txt")]) == 2
    assert capsys.readouterr().err.splitlines()[-1] == (
        "error: correlate: --auto finds the segments from the motion; it takes no --markerset")
    assert not (tmp_path / "x.txt").exists()


def test_pooled_takes_find_their_segments_in_the_longest(figure, marker_set):
    """A one-second still take pooled before a numbered walk: the segments are found in the walk
    and the still take is matched by the same labels."""
    _, cap, _ = subject_take(figure, marker_set, seed=3, frames=2000)
    walk = numbered(cap, 3)
    still = replace(walk, positions=np.repeat(walk.positions[:1], 120, axis=0), residuals=walk.residuals[:120],
                    camera_masks=walk.camera_masks[:120], source="still.c3d")
    pooled = skeleton.solve([still, walk], figure)
    alone = skeleton.solve(walk, figure)
    assert pooled.found["segments"] == alone.found["segments"]
    assert [j.solved for j in pooled.joints] == [j.solved for j in alone.joints]
    assert len(pooled.takes) == 2 and pooled.takes[0].centres.shape[0] == 120


def test_placement_refuses_more_assignments_than_it_scores():
    """A user's set with 30 markers on a segment and eight found ones: 30!/22! ways, not tried."""
    found = np.zeros((10, 8, 3)) + np.arange(8)[None, :, None] * 0.01
    anchors = np.zeros((10, 1, 3))
    assert placement.place_segment(found, anchors, np.random.default_rng(0).normal(size=(30, 3)) * 0.1,
                                   np.zeros((1, 3))) is None


def _knee(flexion_degrees, wobble, seed=0, frames=2000, rate=120.0):
    """(F, 3, 3): a thigh marker 12 cm above a knee marker on the flexion axis (x), and a shin
    marker 12 cm below it (its mates taken by the foot, as a walk's ankle marker is), the shin
    flexing through ``flexion_degrees`` (0: rigid), each marker with its own smooth skin wobble of
    ``wobble`` metres and 1 mm noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(frames) / rate
    angle = np.radians(flexion_degrees) * (0.5 - 0.5 * np.cos(2 * np.pi * t))
    flex = rotvec_to_matrix(angle[:, None] * [1.0, 0.0, 0.0])
    drift = synth.smooth_path(rng, frames, rate, 3, 0.3)
    thigh, knee = np.array([0.04, 0.0, 0.12]), np.zeros(3)
    shin = np.einsum("fij,j->fi", flex, [0.03, 0.0, -0.12])
    points = [np.broadcast_to(thigh, (frames, 3)), np.broadcast_to(knee, (frames, 3)), shin]
    skin = [synth.smooth_path(rng, frames, rate, 3, wobble) + rng.normal(scale=0.001, size=(frames, 3))
            for _ in points]
    return np.stack([p + drift + k for p, k in zip(points, skin)], axis=1) + [0.0, 0.0, 0.5]


def test_a_shin_marker_never_joins_a_thigh_pair_through_the_knee_axis():
    """A knee marker on the flexion axis keeps its distance to the shin; a walk's 60 degrees of
    flexion changes the thigh marker's distance to the shin marker by under SEGMENT_LOOSE, so only
    the turn of the pair's direction against the shin marker's tells the two segments apart."""
    X = _knee(60.0, 0.0)
    s = segmentation.spreads(X)
    assert tol.SEGMENT_TIGHT < s.spread[0, 2] < tol.SEGMENT_LOOSE
    assert s.spread[1, 2] < tol.SEGMENT_TIGHT
    assert segmentation.rigid_clusters(X, s) in ([(1, 2), (0,)], [(0, 1), (2,)])


def test_a_pair_and_a_wobbling_marker_of_one_segment_stay_together():
    """The same markers on one rigid segment, each wobbling 8 mm over the bone on its own (the
    bone-pin studies' thigh markers, as the truth benchmark's 8 mm row), form one cluster."""
    X = _knee(0.0, 0.008)
    assert segmentation.rigid_clusters(X) == [(0, 1, 2)]


def test_arms_that_barely_flex_while_walking_take_the_legs_left(figure, marker_set):
    """In a walk the knees flex 60 degrees one way and both legs agree on their sides; the elbows
    barely flex and the two arms' hinge evidence contradicts itself. The arms then take the body's
    left from the legs: every marker found on a side is on its own."""
    _, cap, _ = subject_take(figure, marker_set, seed=4, frames=3000, motion="gait")
    anon = numbered(cap, 4)
    found = discovery.discover(anon, figure)
    back = dict(zip(anon.labels, cap.labels))
    truth = {m.label: m.segment for m in marker_set.markers}
    sides = {back[label]: seg[:4] for seg, labels in found.segments.items() for label in labels
             if seg.startswith(("Left", "Right"))}
    assert found.sides == "hinges"
    assert len(sides) == sum(seg.startswith(("Left", "Right")) for seg in truth.values())
    assert sides == {label: truth[label][:4] for label in sides}


def test_a_trunk_is_placed_when_its_shoulders_are_poorly_found(figure, marker_set):
    """In a walk the shoulders barely swing and the motion puts their centres poorly; the chest's
    seven markers are placed from its other joints, and each takes its own label."""
    _, cap, _ = subject_take(figure, marker_set, seed=4, frames=3000, motion="gait")
    anon = numbered(cap, 4)
    found = discovery.discover(anon, figure)
    assert found.placed_as.get("Chest") == "cmu41"
    back = dict(zip(anon.labels, cap.labels))
    chest = {back[anon.labels[i]]: m.label for i, m in found.columns.items() if m.segment == "Chest"}
    assert chest == {m.label: m.label for m in marker_set.markers if m.segment == "Chest"}


def test_placement_leaves_out_the_worst_fitted_joints_first():
    """A segment's markers and joints placed with the worst-fitted joint 20 cm off: with every
    joint no assignment fits; without the worst one the true assignment does."""
    rng = np.random.default_rng(2)
    rest = np.array([[0.05, 0.0, 0.1], [-0.04, 0.05, 0.2], [0.0, -0.06, 0.3], [0.03, 0.04, 0.0]])
    joints = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.4], [0.15, 0.0, 0.35]])
    turns = synth.smooth_path(rng, 60, 120.0, 3, np.radians(90))
    R = rotvec_to_matrix(turns)
    world = lambda p: np.einsum("fij,nj->fni", R, p) + [1.0, 0.0, 1.0]      # noqa: E731
    markers, anchors = world(rest), world(joints)
    anchors[:, 2] += [0.2, 0.0, 0.0]
    ends = (anchors, joints, np.array([0.001, 0.001, 0.02]))
    assert placement.place_segment(markers, anchors, rest, joints, 1.0) is None
    perm, rms = placement._without_worst_joints(markers, ends, rest, 1.0)
    assert perm == (0, 1, 2, 3) and rms < 0.001


def test_clusters_too_far_apart_for_a_joint_are_not_fitted(figure, marker_set, monkeypatch):
    """The tree skips the fits of clusters whose markers stay over twice JOINT_REACH apart (a
    joint centre fixed to one keeps its distance to it) and finds the same tree as fitting them
    all."""
    _, cap, _ = subject_take(figure, marker_set, seed=3, frames=1500)
    X = cap.positions
    clusters = segmentation.rigid_clusters(X)
    fits = []
    fit = articulation.fit_joint
    monkeypatch.setattr(articulation, "fit_joint", lambda *a, **k: fits.append(1) or fit(*a, **k))
    pruned = articulation.articulate(X, clusters)
    pruned_fits = len(fits)
    monkeypatch.setattr(articulation, "_gaps", lambda X, clusters: np.zeros((len(clusters),) * 2))
    full = articulation.articulate(X, clusters)
    assert pruned_fits < len(fits) - pruned_fits
    assert [(k.parent, k.child, k.cost) for k in pruned.links] == [(k.parent, k.child, k.cost) for k in full.links]
    assert pruned.trees == full.trees


def test_cluster_gaps_are_the_median_nearest_distance():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(50, 4, 3))
    X[:, 2:] = X[:, :2] + [0.0, 0.0, 1.0]
    X[10, 3] = np.nan
    gap = articulation._gaps(X, [(0, 1), (2, 3)])
    near = np.fmin.reduce(np.linalg.norm(X[:, :2, None] - X[:, None, 2:], axis=-1).reshape(50, -1), axis=1)
    assert gap[0, 1] == gap[1, 0] == pytest.approx(np.median(near))
    assert gap[0, 0] == np.inf


def test_segments_never_framed_give_no_numpy_warning(figure):
    """A capture whose found clusters include ones never seen together with the trunk (duplicated
    labels, markers seen in parts of the take): the mapping's medians over them are NaN, quietly, and
    the capture is refused for its implausible skeleton, not for a warning turned into an error."""
    import warnings
    cap = c3d.read(shared_or_skip("c3d", "ktk_others_duplicate_labels.c3d"))
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        with pytest.raises(skeleton.Implausible):
            skeleton.solve(cap, figure)


def _long_limb(reach_out=0.38, frames=400):
    """A pelvis of three markers turning and walking, a limb of two markers hinged on it whose
    nearest marker stays ``reach_out`` metres from the hinge, and a second body of three markers
    turning on its own two metres away: (positions (F, 8, 3), clusters, a point (F, 3) of the
    hinge axis, the axis (F, 3))."""
    rng = np.random.default_rng(5)
    R = rotvec_to_matrix(synth.smooth_path(rng, frames, 120.0, 3, np.radians(20)))
    t = np.linspace(0, 1, frames)[:, None] * [1.0, 0.0, 0.0] + [0.0, 0.0, 1.0]
    pelvis = np.array([[0.12, 0.05, 0.0], [-0.12, 0.05, 0.0], [0.0, -0.1, 0.05]])
    hinge = np.array([0.09, 0.0, -0.08])
    flex = np.radians(40) * np.sin(np.linspace(0, 8 * np.pi, frames))
    Rl = rotvec_to_matrix(flex[:, None] * [1.0, 0.0, 0.0])
    limb = np.array([[0.03, 0.0, -reach_out], [0.04, 0.02, -reach_out - 0.17]])
    world = lambda Rs, p, o: np.einsum("fij,nj->fni", Rs, p) + o[:, None]          # noqa: E731
    hip = t + np.einsum("fij,j->fi", R, hinge)
    X = np.concatenate([world(R, pelvis, t), world(np.einsum("fij,fjk->fik", R, Rl), limb, hip),
                        world(rotvec_to_matrix(synth.smooth_path(rng, frames, 120.0, 3, np.radians(60))),
                              pelvis, t + [0.0, 2.0, 0.0])], axis=1)
    X += rng.normal(scale=0.0005, size=X.shape)
    return X, [(0, 1, 2), (3, 4), (5, 6, 7)], hip, R[:, :, 0]


def test_a_limb_whose_markers_sit_past_the_usual_reach_still_joins_the_person(monkeypatch):
    """A two-marker limb whose nearest marker stays 0.38 m from its joint, beyond JOINT_REACH: the
    person's tree takes it once nothing nearer joins (JOINT_REACH_LAST), its centre on the true
    hinge axis; without that last reach it is a body of its own. A body two metres away never
    joins."""
    X, clusters, hip, axis = _long_limb()
    art = articulation.articulate(X, clusters)
    assert [(k.parent, k.child) for k in art.links] == [(0, 1)]
    assert art.trees == ((0, 1), (2,))
    off = art.links[0].centre - hip[art.frames]
    off -= np.sum(off * axis[art.frames], axis=1, keepdims=True) * axis[art.frames]
    assert np.sqrt(np.mean(np.sum(off ** 2, axis=1))) < 0.005
    monkeypatch.setattr(tol, "JOINT_REACH_LAST", tol.JOINT_REACH)
    alone = articulation.articulate(X, clusters)
    assert alone.links == () and alone.trees == ((0,), (2,), (1,))


def test_a_layout_placed_unlike_on_its_two_sides_is_uncertain(figure, marker_set, monkeypatch):
    """Where the best set's placement reads the left and right markers unlike (one knee's lateral
    marker read as the other's medial) and no set places as many markers alike, the layout is of low
    confidence, however clear its margin, and says so; each part alone is no part either, so 'auto'
    refuses with the whole layout's reason."""
    _, cap, _ = subject_take(figure, marker_set, seed=4)
    anon = replace(numbered(cap, 4), source="walk.c3d")
    assert discovery.discover(anon, figure).unlike == ""
    monkeypatch.setattr(placement, "mirrored", lambda placed, paired=(): False)
    found = discovery.discover(anon, figure)
    assert found.unlike == "cmu41" and found.margin >= tol.CONFIDENT_MARGIN and found.confidence == "low"
    assert (f"; placed as cmu41's on {len(found.placed_as)} segments (left and right read unlike, and no set "
            "places as many alike)") in found.summary()
    shown = skeleton.solve(anon, figure, segments="motion")
    assert shown.found["unlike"] == "cmu41"
    with pytest.raises(skeleton.Uncertain) as err:
        skeleton.solve(anon, figure)
    assert str(err.value) == _uncertain(shown, "its placement as cmu41's lays the left and right markers unlike, "
                                               "and no set places as many alike; ")


def test_a_chain_whose_sides_nothing_decides_is_uncertain(figure, marker_set):
    """One arm alone (upper arm, forearm, hand: no trunk, no other limb): its chain of three
    clusters lays as well on the pelvis, chest and head, where no limb tells left from right. Such a
    layout is of low confidence, and 'auto' refuses it, saying why, rather than returning the elbow
    as the neck."""
    _, cap, _ = subject_take(figure, marker_set, seed=4, frames=5000)
    arm = without_segments(cap, marker_set, {s.name for s in figure.segments} - {"LeftUpperArm", "LeftForearm",
                                                                                  "LeftHand"}, "arm.c3d")
    anon = replace(numbered(arm, 4), source="arm.c3d")
    shown = skeleton.solve(anon, figure, segments="motion")
    found = shown.found
    assert found["sides"] == "none" and found["margin"] >= tol.CONFIDENT_MARGIN / 4 and found["confidence"] == "low"
    with pytest.raises(skeleton.Uncertain) as err:
        skeleton.solve(anon, figure)
    assert str(err.value) == _uncertain(shown, "nothing tells its left from its right, or it lays no limb; ")
    assert mapping.confidence(5.0, "hinges+none", 0, 2) == "low" and mapping.confidence(5.0, "hinges", 0, 2) == "high"


def test_a_hinge_centre_is_taken_level_with_the_marker_on_its_axis():
    """Along its axis a hinge's fitted centre lies wherever the axis's tilt carried it; taken level
    with the markers nearest the axis (an epicondyle marker outweighing those down the limb), it
    comes back beside them wherever on the axis line it started, and between two markers that
    straddle the joint on the axis."""
    rng = np.random.default_rng(2)
    axis = np.array([0.8, 0.6, 0.0])
    across = np.array([-0.6, 0.8, 0.0])
    joint = np.array([0.1, 0.2, 0.9])
    lateral = joint + 0.045 * axis
    limb = [joint + 0.25 * across - 0.02 * axis, joint - 0.2 * np.array([0.0, 0.0, 1.0]) + 0.03 * axis]
    points = np.array([lateral, *limb])[None] + rng.normal(scale=0.001, size=(40, 3, 3))
    for start in (-0.145, 0.0, 0.09):
        got = placement.level(points, np.tile(joint + start * axis, (40, 1)), np.tile(axis, (40, 1)))
        assert np.abs(got - lateral).max() < 0.004, start
    medial = joint - 0.045 * axis
    both = np.array([lateral, medial, *limb])[None] + np.zeros((1, 4, 3))
    got = placement.level(both, (joint + 0.1 * axis)[None], axis[None])
    assert np.abs(got[0] - joint).max() < 0.002
    unseen = np.full((3, 2, 3), np.nan)
    origin = np.tile(joint, (3, 1))
    assert np.array_equal(placement.level(unseen, origin, np.tile(axis, (3, 1))), origin)


def test_a_forearms_wrist_markers_are_told_apart_when_its_elbow_axis_tilts(figure, marker_set):
    """Seed 6's wide-range take with 8 mm of soft tissue: the tree's elbow lies 145 mm along its
    tilted axis, on the far side of the forearm's markers, which read the two wrist markers
    swapped and moved the wrist's prior 8 mm. Taken level with the elbow marker, every marker is
    placed as its label says and every joint is within 1.2x (+0.5 mm) of the labelled solve."""
    _assert_found_as_labelled(figure, marker_set, seed=6, sta=0.008)
