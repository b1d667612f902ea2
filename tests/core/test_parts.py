"""A part of the person laid alone from the motion (core.maths.discovery's parts): the pelvis and legs
of a walk whose upper body the motion cannot tell apart, the trunk, head and arms of an upper-body
study; against synthetic subjects with known segments and centres."""

from dataclasses import replace

import numpy as np
import pytest
from fixtures import numbered, subject_take, without_segments

from core import cli
from core.errors import CoreError
from core.formats import c3d, correlation
from core.maths import discovery, mapping, placement, plausibility, skeleton, tracks
from core.model.figure import with_segments
from core.synthetic import scoring

ARMS = {"Chest", "Neck", "Head", "LeftUpperArm", "LeftForearm", "LeftHand", "RightUpperArm", "RightForearm",
        "RightHand"}
LEGS = {"Hips", "LeftThigh", "LeftShin", "LeftFoot", "RightThigh", "RightShin", "RightFoot"}


def test_a_walk_whose_upper_body_is_not_told_apart_solves_its_lower_body(figure, marker_set, tmp_path):
    """A numbered walk with 15 mm of thigh soft tissue whose chest and head markers the motion
    merges into one cluster: the layout lays the legs and arms and leaves that cluster out. It has
    more markers than any cluster laid, so the whole layout has not found the body (low confidence;
    'motion' shows it). Laid alone, the pelvis and legs lay as before with high confidence: 'auto'
    solves them, every marker on its segment and every joint within 1.2x (+0.5 mm) of the labelled
    solve's error from the truth, says why, and sets the rest of the person aside; `correlate --auto`
    writes that lower body."""
    subject, cap, truth = subject_take(figure, marker_set, seed=5, sta=0.015, frames=5000, motion="gait")
    anon = numbered(cap, 5)
    back = dict(zip(anon.labels, cap.labels))
    shown = skeleton.solve(anon, figure, segments="motion")
    found = shown.found
    trunk = {m.label for m in marker_set.markers if m.segment == "Chest"}
    assert trunk <= {back[label] for label in found["left_out"]}
    assert found["unlaid"] > max(len(labels) for labels in found["segments"].values())
    assert found["confidence"] == "low"
    lower = _assert_lower_body(figure, marker_set, subject, cap, truth, anon, "the segments found from the motion "
                               "are uncertain (confidence low)")
    assert skeleton.motion_part([anon], figure) == "lower body"
    found, labels, columns, _ = tracks.found_columns([anon], figure, part=lower.found["part"])
    laid = {label: seg for seg, labels_ in lower.found["segments"].items() for label in labels_}
    assert {labels[k]: m.segment for k, m in columns.items()} == laid
    c3d.write(tmp_path / "walk.c3d", anon)
    assert cli.main(["correlate", str(tmp_path / "walk.c3d"), "--auto", "-o", str(tmp_path / "found.txt")]) == 0
    written = correlation.read(tmp_path / "found.txt")
    assert {left for left, right, _ in written.pairs if right is not None} == set(laid)


def test_a_walk_whose_arms_lay_implausibly_solves_its_lower_body(figure, marker_set):
    """The same with seed 3: the head's markers join the chest's and an upper arm's its forearm's,
    and the wrists come out 122 mm apart (implausible). The legs alone lay and place as before;
    no marker of the rest of the person joins them, though a hand swinging with the other side's
    thigh keeps its distance to that thigh's markers."""
    subject, cap, truth = subject_take(figure, marker_set, seed=3, sta=0.015, frames=5000, motion="gait")
    anon = numbered(cap, 3)
    bad = plausibility.reasons(skeleton.solve(anon, figure, segments="motion"))
    assert "LeftWrist: implausible" in bad
    lower = _assert_lower_body(figure, marker_set, subject, cap, truth, anon,
                               f"the segments found from the motion give an implausible skeleton ({bad})")
    assert not any(w.startswith("marker ") and "moves rigidly with" in w for w in lower.warnings)


def test_a_lower_body_is_placed_alike_on_its_two_sides(figure, marker_set):
    """Seed 6: placed with every set at once, the legs alone fit Shogun's set best, its right knee's
    lateral marker read as the medial one (two markers and two joints keep every distance either
    way) and the left's as lateral. Of the sets that alone place as many markers alike on both
    sides, the least misfit places them; every marker on its segment."""
    _, cap, _ = subject_take(figure, marker_set, seed=6, sta=0.015, frames=5000, motion="gait")
    anon = numbered(cap, 6)
    back = dict(zip(anon.labels, cap.labels))
    found = discovery.discover(anon, figure, part="lower body")
    assert set(found.placed_as.values()) == {"optitrack_conventional"}
    legs = {figure.segments[k].name for k in discovery.part_segments(figure, "lower body")}
    laid = {back[label]: seg for seg, labels in found.segments.items() for label in labels}
    assert laid == {m.label: m.segment for m in marker_set.markers if m.segment in legs}
    knees = {m.segment: m.label for m in found.markerset.markers if m.segment.endswith("Thigh")
             and m.position is not None and "Knee" in m.label}
    assert knees == {"LeftThigh": "LKneeOut", "RightThigh": "RKneeOut"}


def test_a_lower_body_no_set_places_alike_is_refused(figure, marker_set, monkeypatch):
    """Where no set places the legs' two sides alike, there is no lower body, said so."""
    _, cap, _ = subject_take(figure, marker_set, seed=4)
    monkeypatch.setattr(placement, "mirrored", lambda placed, paired=(): False)
    with pytest.raises(discovery.NoPerson) as err:
        discovery.discover(replace(numbered(cap, 4), source="walk.c3d"), figure, part="lower body")
    assert str(err.value) == ("walk.c3d: no lower body found: its placement as cmu41's lays the left and right "
                              "markers unlike, and no set places as many alike")


def _assert_lower_body(figure, marker_set, subject, cap, truth, anon, why):
    """The numbered take's 'auto' solve is its lower body alone, every marker on its segment, the
    rest set aside, every joint within 1.2x (+0.5 mm) of the labelled solve's error; returned."""
    back = dict(zip(anon.labels, cap.labels))
    lower = skeleton.solve(anon, figure)
    legs = {figure.segments[k].name for k in discovery.part_segments(figure, "lower body")}
    assert legs == {"Hips", "LeftThigh", "LeftShin", "LeftFoot", "RightThigh", "RightShin", "RightFoot"}
    laid = {back[label]: seg for seg, labels in lower.found["segments"].items() for label in labels}
    assert laid == {m.label: m.segment for m in marker_set.markers if m.segment in legs}
    assert {back[label] for label in lower.found["set_aside"]} == {m.label for m in marker_set.markers
                                                                   if m.segment not in legs}
    assert lower.found["part"] == "lower body" and lower.found["confidence"] == "high"
    assert lower.warnings[0] == (
        f"{why}: the lower body alone was laid and solved (its layout the same without the rest, confidence high); "
        f"{len(lower.found['set_aside'])} markers of the rest of the person set aside")
    a = scoring.score(skeleton.solve(cap, figure), truth, subject.figure)
    b = scoring.score(lower, truth, subject.figure)
    kept = {j.name for j in lower.joints if j.solved and j.kind != "fixed"}
    assert kept == {"LeftHip", "LeftKnee", "LeftAnkle", "RightHip", "RightKnee", "RightAnkle"}
    aside = [j for j in lower.joints if not j.solved and j.segment not in legs]
    assert {j.name for j in aside} == {"Waist", "UpperNeck", "LeftShoulder", "LeftElbow", "LeftWrist",
                                       "RightShoulder", "RightElbow", "RightWrist"}
    assert {j.warnings for j in aside} == {("not solved: only the lower body was laid from the motion; the rest of "
                                            "the person's markers are set aside",)}
    for name in kept:
        assert b[name].error <= 1.2 * a[name].error + 0.0005, name
    reasons = discovery.discover(anon, figure, part="lower body").reasons()
    assert {reasons[label] for label in lower.found["set_aside"]} == {"set aside: only the lower body was laid"}
    return lower


def test_the_lower_body_alone_needs_its_pelvis_and_both_legs(figure, marker_set):
    """A take without the right leg's markers lays no cluster on the right thigh and shin: no lower
    body, said so; a part the discovery does not know is refused."""
    _, cap, _ = subject_take(figure, marker_set, seed=4)
    one_leg = without_segments(cap, marker_set, ("RightThigh", "RightShin", "RightFoot"), "one_leg.c3d")
    with pytest.raises(discovery.NoPerson) as err:
        discovery.discover(one_leg, figure, part="lower body")
    assert str(err.value) == "one_leg.c3d: no lower body found: the motion lays no cluster on RightShin, RightThigh"
    with pytest.raises(CoreError) as err:
        discovery.discover(one_leg, figure, part="arms")
    assert str(err.value) == "part must be '', 'lower body' or 'upper body', not 'arms'"
    with pytest.raises(CoreError) as err:
        discovery.part_segments(figure, "arms")
    assert str(err.value) == "part must be 'lower body' or 'upper body', not 'arms'"


def test_legs_that_lay_otherwise_alone_are_no_lower_body(figure, marker_set, monkeypatch):
    """Where the pelvis and legs laid without the rest of the person go elsewhere than in the whole
    layout, neither layout is trusted for them: no lower body, said so."""
    _, cap, _ = subject_take(figure, marker_set, seed=4)
    whole = mapping.onto_figure
    calls = []

    def swapped(positions, art, fig, labels):
        found = whole(positions, art, fig, labels)
        calls.append(found)
        if len(calls) == 1:
            return found
        mirror = {name: mapping.mirror(name) for name in found.segments.values()}
        return replace(found, segments={c: mirror[name] for c, name in found.segments.items()})

    monkeypatch.setattr(mapping, "onto_figure", swapped)
    with pytest.raises(discovery.NoPerson) as err:
        discovery.discover(replace(cap, source="walk.c3d"), figure, part="lower body")
    assert str(err.value) == ("walk.c3d: no lower body found: without the rest of the person its clusters lay "
                              "otherwise")
    assert len(calls) == 2


def _upper(figure, marker_set, seed, motion, sta=0.0):
    """(subject, labelled take, truth, numbered take) of the chest, head and arms alone."""
    subject, cap, truth = subject_take(figure, marker_set, seed=seed, sta=sta, frames=5000, motion=motion)
    upper = without_segments(cap, marker_set, LEGS, "upper.c3d")
    return subject, upper, truth, numbered(upper, seed)


@pytest.mark.parametrize("seed, motion", [(3, "gait"), (4, "random")])
def test_an_upper_body_study_solves_its_trunk_head_and_arms(figure, marker_set, seed, motion):
    """A numbered take of the chest, head and arms alone (no pelvis or leg markers, as in a seated
    upper-body study): the whole figure lays the head's cluster on the pelvis nearly as well as on
    the head (low confidence, or an implausible skeleton). Laid on the trunk, head and arms alone,
    where the arms' mirror image is the same layout, every marker lies on its segment with
    confidence: 'auto' solves it, says why, sets nothing aside, and keeps every joint within 1.2x
    (+0.5 mm) of the labelled solve's error from the truth; the pelvis's and legs' joints are
    unsolved for want of markers."""
    subject, upper, truth, anon = _upper(figure, marker_set, seed, motion)
    whole = skeleton.solve(anon, figure, segments="motion")
    assert whole.found["confidence"] == "low"
    assert {figure.segments[k].name for k in discovery.part_segments(figure, "upper body")} == ARMS
    solved = skeleton.solve(anon, figure)
    back = dict(zip(anon.labels, upper.labels))
    laid = {back[label]: seg for seg, labels in solved.found["segments"].items() for label in labels}
    assert laid == {m.label: m.segment for m in marker_set.markers if m.segment in ARMS}
    assert solved.found["part"] == "upper body" and solved.found["set_aside"] == []
    assert solved.found["confidence"] in ("high", "medium")
    bad = plausibility.reasons(whole)
    why = (f"give an implausible skeleton ({bad})" if bad else "are uncertain (confidence low)")
    assert solved.warnings[0] == (
        f"the segments found from the motion {why}: the upper body alone was laid and "
        f"solved (its layout the same without the rest, confidence {solved.found['confidence']})")
    a = scoring.score(skeleton.solve(upper, figure), truth, subject.figure)
    b = scoring.score(solved, truth, subject.figure)
    kept = {j.name for j in solved.joints if j.solved and j.kind != "fixed"}
    assert kept == {"UpperNeck", "LeftShoulder", "LeftElbow", "LeftWrist", "RightShoulder", "RightElbow",
                    "RightWrist"}
    for name in kept:
        assert b[name].error <= 1.2 * a[name].error + 0.0005, name
    unsolved = {j.name: j.warnings for j in solved.joints if not j.solved}
    assert set(unsolved) == {"Waist", "LeftHip", "LeftKnee", "LeftAnkle", "RightHip", "RightKnee", "RightAnkle"}
    assert unsolved["Waist"] == ("not solved: the frame of 'Hips' is never available",)
    assert skeleton.motion_part([anon], figure) == "upper body"


LEFT_ARM = {"LeftUpperArm", "LeftForearm", "LeftHand"}


@pytest.mark.parametrize("seed, sta", [(3, 0.0), (5, 0.008)])
def test_a_one_arm_study_solves_its_trunk_head_and_arm(figure, marker_set, seed, sta):
    """A numbered wide-range take of the chest, head and right arm alone (a one-arm study): the
    head's cluster was laid as the missing arm's upper arm nearly as well as on the head (its
    forearm and hand missing costing as much as the whole arm). An arm left unmarked is left whole:
    'auto' lays the trunk, head and arm, every marker on its segment, and keeps every joint within
    1.2x (+0.5 mm) of the labelled solve's error from the truth."""
    subject, cap, truth = subject_take(figure, marker_set, seed=seed, sta=sta, frames=5000, motion="random")
    study = without_segments(cap, marker_set, LEGS | LEFT_ARM, "arm.c3d")
    anon = numbered(study, seed)
    solved = skeleton.solve(anon, figure)
    back = dict(zip(anon.labels, study.labels))
    laid = {back[label]: seg for seg, labels in solved.found["segments"].items() for label in labels}
    assert laid == {m.label: m.segment for m in marker_set.markers if m.segment in ARMS - LEFT_ARM}
    assert solved.found["part"] == "upper body" and solved.found["confidence"] in ("high", "medium")
    a = scoring.score(skeleton.solve(study, figure), truth, subject.figure)
    b = scoring.score(solved, truth, subject.figure)
    kept = {j.name for j in solved.joints if j.solved and j.kind != "fixed"}
    assert kept == {"UpperNeck", "RightShoulder", "RightElbow", "RightWrist"}
    for name in kept:
        assert b[name].error <= 1.2 * a[name].error + 0.0005, name


def test_a_part_whose_limbs_no_set_places_is_refused(figure, marker_set):
    """The same study walking with 8 mm of soft tissue: its arm barely moves, so no set places the
    upper arm's and forearm's markers and their joints would be the motion's alone (the wrist was
    returned 124 mm from the labelled solve's 17). The upper body is refused, saying which segments
    no set places, and so is the take."""
    _, cap, _ = subject_take(figure, marker_set, seed=3, sta=0.008, frames=5000, motion="gait")
    study = numbered(without_segments(cap, marker_set, LEGS | LEFT_ARM, "arm.c3d"), 3)
    with pytest.raises(discovery.NoPerson) as err:
        discovery.discover(study, figure, part="upper body")
    assert str(err.value) == ("numbered.c3d: no upper body found: no set places the markers of its RightUpperArm, "
                              "RightForearm, which its joints' anatomy hangs on")
    with pytest.raises(CoreError):
        skeleton.solve(study, figure)


def test_the_upper_body_of_a_whole_person_sets_the_pelvis_and_legs_aside(figure, marker_set):
    """Asked for the upper body of a whole numbered take, the discovery lays the chest, head and
    arms, every marker on its segment, and sets exactly the pelvis's and legs' markers aside."""
    _, cap, _ = subject_take(figure, marker_set, seed=4, frames=3000)
    anon = numbered(cap, 4)
    back = dict(zip(anon.labels, cap.labels))
    found = discovery.discover(anon, figure, part="upper body")
    laid = {back[label]: seg for seg, labels in found.segments.items() for label in labels}
    assert laid == {m.label: m.segment for m in marker_set.markers if m.segment in ARMS}
    assert {back[label] for label in found.set_aside} == {m.label for m in marker_set.markers if m.segment in LEGS}
    assert set(found.reasons().values()) == {"set aside: only the upper body was laid"}


def test_the_upper_body_alone_needs_a_trunk(figure, marker_set, monkeypatch):
    """A figure of the pelvis and legs has no upper body, and a layout of the upper body that lays
    no cluster on the chest is none: each said so."""
    _, cap, _ = subject_take(figure, marker_set, seed=4)
    with pytest.raises(discovery.NoPerson) as err:
        discovery.discover(replace(cap, source="walk.c3d"), _legs_only(figure), part="upper body")
    assert str(err.value) == "walk.c3d: no upper body found: figure 'human16' has no segment above its pelvis"
    whole = mapping.onto_figure

    def chestless(positions, art, fig, labels, within=None):
        found = whole(positions, art, fig, labels, within)
        if within is None:
            return found
        return replace(found, segments={c: name for c, name in found.segments.items() if name != "Chest"})

    monkeypatch.setattr(mapping, "onto_figure", chestless)
    with pytest.raises(discovery.NoPerson) as err:
        discovery.discover(replace(cap, source="walk.c3d"), figure, part="upper body")
    assert str(err.value) == "walk.c3d: no upper body found: the motion lays no cluster on Chest"


def _legs_only(figure):
    keep = sorted(discovery.part_segments(figure, "lower body"))
    new = {old: k for k, old in enumerate(keep)}
    return with_segments(figure, [replace(figure.segments[old], index=new[old],
                                          parent=new.get(figure.segments[old].parent),
                                          children=tuple(new[c] for c in figure.segments[old].children if c in new))
                                  for old in keep])


def test_an_upper_body_that_lays_otherwise_cut_or_unlike_on_its_sides_is_refused(figure, marker_set, monkeypatch):
    """Where the upper body's clusters lay otherwise once the clusters it leaves out are cut away,
    or no set places its two sides alike, there is no upper body, said so."""
    _, upper, _, anon = _upper(figure, marker_set, 4, "random")
    whole = mapping.onto_figure
    calls = []

    def swapped(positions, art, fig, labels, within=None):
        found = whole(positions, art, fig, labels, within)
        if within is None:
            return found
        calls.append(within)
        if len(calls) == 1:
            return found
        return replace(found, segments={c: mapping.mirror(name) for c, name in found.segments.items()})

    monkeypatch.setattr(mapping, "onto_figure", swapped)
    with pytest.raises(discovery.NoPerson) as err:
        discovery.discover(replace(anon, source="upper.c3d"), figure, part="upper body")
    assert str(err.value) == ("upper.c3d: no upper body found: without the clusters it leaves out its clusters lay "
                              "otherwise")
    assert calls == [discovery.part_segments(figure, "upper body")] * 2
    monkeypatch.setattr(mapping, "onto_figure", whole)
    monkeypatch.setattr(placement, "mirrored", lambda placed, paired=(): False)
    with pytest.raises(discovery.NoPerson) as err:
        discovery.discover(replace(anon, source="upper.c3d"), figure, part="upper body")
    assert str(err.value) == ("upper.c3d: no upper body found: its placement as cmu41's lays the left and right "
                              "markers unlike, and no set places as many alike")


def test_a_layout_lies_within_whole_subtrees_of_the_figure(figure, marker_set):
    """The part of the figure a layout may use holds whole subtrees: the chest without its arms is
    refused, said so."""
    _, cap, _ = subject_take(figure, marker_set, seed=4, frames=600)
    with pytest.raises(CoreError) as err:
        mapping.onto_figure(cap.positions, None, figure, cap.labels, within={figure.segment("Chest").index})
    assert str(err.value) == ("within must hold whole subtrees of the figure: Chest without all its children")


def test_a_part_is_laid_from_the_whole_layout_found_once(figure, marker_set, monkeypatch):
    """The whole layout is found once per capture and figure: the parts laid after it (as 'auto'
    does) lay from the same clusters and tree, and give what a fresh discovery gives; another
    figure finds its own."""
    from core.maths import segmentation

    _, cap, _ = subject_take(figure, marker_set, seed=4)
    anon = numbered(cap, 4)
    calls = []
    spreads = segmentation.spreads
    monkeypatch.setattr(segmentation, "spreads", lambda P, frames=None: calls.append(1) or spreads(P, frames))
    whole = discovery.discover(anon, figure)
    upper = discovery.discover(anon, figure, part="upper body")
    assert len(calls) == 1
    fresh = discovery.discover(replace(anon), figure, part="upper body")
    assert len(calls) == 2 and fresh.segments == upper.segments and fresh.set_aside == upper.set_aside
    assert discovery.discover(anon, with_segments(figure, figure.segments)).segments == whole.segments
    assert len(calls) == 3


def test_a_part_without_a_cluster_to_frame_its_trunk_is_none(figure, marker_set):
    """A take whose chest, head and forearms keep two markers each: the whole person is framed by
    the pelvis, but the upper body alone has no cluster of three markers for its trunk's frame;
    so said, and the whole take still solves."""
    _, cap, _ = subject_take(figure, marker_set, seed=4)
    thin = {"T10", "CLAV", "RBAC", "LSHO", "RSHO", "LBHD", "RBHD", "LFRM", "RFRM"}
    keep = [k for k, label in enumerate(cap.labels) if label not in thin]
    cap = replace(cap, labels=tuple(cap.labels[k] for k in keep), positions=cap.positions[:, keep],
                  residuals=cap.residuals[:, keep], camera_masks=cap.camera_masks[:, keep], source="thin.c3d")
    with pytest.raises(discovery.NoPerson) as err:
        discovery.discover(cap, figure, part="upper body")
    assert str(err.value) == "thin.c3d: no upper body found: no cluster of three or more markers frames the trunk"
    assert discovery.discover(cap, figure).segments
    whole = discovery._whole(cap, figure, "thin.c3d")
    art = whole.art
    pairs = replace(art, trees=(tuple(c for c in art.trees[0] if len(art.clusters[c]) < 3),) + art.trees[1:])
    with pytest.raises(CoreError) as err:
        mapping.onto_figure(whole.P, pairs, figure, whole.labels)
    assert str(err.value) == "no cluster of three or more markers frames the trunk"


def test_any_subset_of_a_takes_markers_ends_in_a_result_or_a_clear_refusal(figure, marker_set):
    """Twenty random subsets of a take's markers, labelled and numbered: each solves or is refused
    with a CoreError naming why, never another exception (the whole layout and each part alone are
    tried on trees that may frame nothing)."""
    _, cap, _ = subject_take(figure, marker_set, seed=4, frames=1500)
    rng = np.random.default_rng(11)
    outcomes = []
    for t in range(20):
        keep = sorted(rng.choice(cap.n_markers, size=int(rng.integers(4, cap.n_markers)), replace=False))
        sub = replace(cap, labels=tuple(cap.labels[k] for k in keep), positions=cap.positions[:, keep],
                      residuals=cap.residuals[:, keep], camera_masks=cap.camera_masks[:, keep], source="subset.c3d")
        try:
            skeleton.solve(numbered(sub, t) if t % 2 else sub, figure)
            outcomes.append("solved")
        except CoreError as exc:
            assert str(exc), keep
            outcomes.append("refused")
    assert "solved" in outcomes and "refused" in outcomes
