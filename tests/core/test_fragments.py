"""One marker in pieces under one label (core.model.fragments): joined where the pieces are never
seen in one frame, kept apart where they are; the solve of a take whose marker the file splits is
the solve of the whole take."""

from dataclasses import replace

import numpy as np
import pytest
from conftest import shared_or_skip

from core.errors import CoreError
from core.formats import c3d, correlation
from core.maths import skeleton, tracks
from core.model import fragments
from core.model.capture import Capture
from core.model.correlation import Correlation
from core.synthetic import subjects


def _capture(labels, spans, frames=30):
    """Markers seen over frames ``spans`` [(start, stop), ...] each (a list of spans per marker),
    moving on a line that tells the frames apart; residual and camera mask per marker and frame."""
    positions = np.full((frames, len(labels), 3), np.nan)
    residuals = np.full((frames, len(labels)), np.nan)
    masks = np.zeros((frames, len(labels)), np.uint8)
    t = np.arange(frames) / 100.0
    for k, marker_spans in enumerate(spans):
        for a, b in marker_spans:
            positions[a:b, k] = np.stack([t[a:b], np.full(b - a, 0.1 * k), np.ones(b - a)], axis=1)
            residuals[a:b, k] = 0.001 * (k + 1)
            masks[a:b, k] = k + 1
    parameters = {"POINT": {"LABELS": tuple(labels), "DESCRIPTIONS": tuple(f"about {lbl}" for lbl in labels),
                            "USED": len(labels)}}
    return Capture(labels=tuple(labels), positions=positions, residuals=residuals, camera_masks=masks,
                   rate=100.0, parameters=parameters, source="/lab/pieces.c3d")


def test_pieces_never_seen_together_join_under_the_first_label():
    labels = ["A", "B", "A#2", "C#3", "A#4", "B#5"]
    spans = [[(0, 8)], [(0, 30)], [(10, 15)], [(0, 30)], [(20, 30)], [(5, 12)]]
    cap = _capture(labels, spans)
    before = cap.positions.copy()
    joined, notes = fragments.join(cap)
    assert notes == ("pieces.c3d: 'A' is one marker in 3 pieces the file names alike, never seen in one frame "
                     "(A#2, A#4): joined",)
    assert joined.labels == ("A", "B", "C#3", "B#5")          # B#5 is seen with B; C#3 has no bare C
    a = joined.marker("A")
    seen = np.isfinite(a).all(axis=1)
    assert np.array_equal(np.flatnonzero(seen), np.r_[0:8, 10:15, 20:30])
    for k, (x, y) in zip((0, 2, 4), ((0, 8), (10, 15), (20, 30))):
        assert np.array_equal(a[x:y], before[x:y, k])         # every sample where it was, none lost
        assert np.array_equal(joined.residuals[x:y, 0], cap.residuals[x:y, k])
        assert np.array_equal(joined.camera_masks[x:y, 0], cap.camera_masks[x:y, k])
    assert np.array_equal(joined.marker("B#5"), cap.marker("B#5"), equal_nan=True)
    assert joined.point_descriptions == ("about A", "about B", "about C#3", "about B#5")
    assert joined.parameters["POINT"]["USED"] == 4
    assert np.array_equal(cap.positions, before, equal_nan=True) and cap.n_markers == 6   # the input is untouched


def test_a_piece_overlapping_the_joined_ones_stays_a_marker_of_its_own():
    cap = _capture(["A", "A#1", "A#2"], [[(0, 10)], [(5, 15)], [(20, 30)]])
    joined, notes = fragments.join(cap)
    assert joined.labels == ("A", "A#1")
    assert notes == ("pieces.c3d: 'A' is one marker in 2 pieces the file names alike, never seen in one frame "
                     "(A#2): joined",)
    assert np.count_nonzero(np.isfinite(joined.marker("A")).all(axis=1)) == 20


def test_nothing_to_join_returns_the_same_capture():
    cap = _capture(["A", "B", "A#2"], [[(0, 10)], [(0, 30)], [(5, 20)]])
    assert fragments.join(cap) == (cap, ())
    joined, _ = fragments.join(_capture(["A", "A#1"], [[(0, 10)], [(12, 20)]]))
    assert fragments.join(joined) == (joined, ())


def test_a_piece_never_seen_is_dropped_with_the_others():
    cap = _capture(["A", "A#1", "A#2"], [[(0, 10)], [], [(12, 20)]])
    joined, notes = fragments.join(cap)
    assert joined.labels == ("A",)
    assert notes == ("pieces.c3d: 'A' is one marker in 3 pieces the file names alike, never seen in one frame "
                     "(A#2, A#1): joined",)


def _split(cap, label, at):
    """The take with ``label``'s track cut at frame ``at``: the rest as a namesake appended, as a
    C3D reader names a second point with that label."""
    k = cap.labels.index(label)
    positions = np.concatenate([cap.positions, cap.positions[:, k:k + 1]], axis=1)
    positions[at:, k] = np.nan
    positions[:at, -1] = np.nan
    return replace(cap, positions=positions, labels=cap.labels + (f"{label}#{cap.n_markers}",),
                   residuals=np.concatenate([cap.residuals, cap.residuals[:, k:k + 1]], axis=1),
                   camera_masks=np.concatenate([cap.camera_masks, cap.camera_masks[:, k:k + 1]], axis=1))


def test_a_take_whose_marker_the_file_splits_solves_as_the_whole_take(figure, marker_set):
    subject = subjects.make_subject(figure, marker_set, seed=5, proportions=0.05)
    cap, _ = subjects.subject_capture(subject, frames=1500, seed=5, gaps=0.02)
    cap = replace(cap, source="/lab/split.c3d")
    whole = skeleton.solve(cap, figure, marker_set)
    split = skeleton.solve(_split(cap, "LKNE", 700), figure, marker_set)
    assert ("split.c3d: 'LKNE' is one marker in 2 pieces the file names alike, never seen in one frame "
            "(LKNE#41): joined") in split.warnings
    assert np.array_equal(split.takes[0].centres, whole.takes[0].centres, equal_nan=True)
    assert [j.std_error for j in split.joints] == [j.std_error for j in whole.joints]


def test_the_segments_found_from_the_motion_take_the_joined_marker(figure, marker_set):
    subject = subjects.make_subject(figure, marker_set, seed=3, proportions=0.05, placement=0.01)
    cap, _ = subjects.subject_capture(subject, frames=3000, seed=3, gaps=0.02)
    order = np.random.default_rng(3).permutation(cap.n_markers)
    numbered = replace(cap, labels=tuple(f"M{order[i] + 1:02d}" for i in range(cap.n_markers)), source="numbered.c3d")
    knee = numbered.labels[cap.labels.index("LKNE")]
    found, labels, columns, notes = tracks.found_columns([_split(numbered, knee, 1400)], figure)
    assert notes[0] == (f"numbered.c3d: {knee!r} is one marker in 2 pieces the file names alike, never seen in one "
                        f"frame ({knee}#41): joined")
    assert f"{knee}#41" not in labels
    assert knee in found.segments["LeftThigh"]


def test_a_file_with_markers_in_pieces_keeps_every_sample():
    cap = c3d.read(shared_or_skip("c3d", "ktk_others_duplicate_labels.c3d"))
    joined, notes = fragments.join(cap)
    assert len(notes) == 12 and joined.n_markers == cap.n_markers - 26
    pieces = [i for i, lbl in enumerate(cap.labels) if lbl.split("#")[0] == "CLAVD"]
    assert [cap.labels[i] for i in pieces] == ["CLAVD", "CLAVD#19", "CLAVD#20", "CLAVD#23"]
    counts = np.isfinite(cap.positions[:, pieces]).all(axis=2).sum(axis=0)
    assert np.isfinite(joined.marker("CLAVD")).all(axis=1).sum() == counts.sum() == 566
    assert cap.valid.sum() == joined.valid.sum()              # nothing lost over the whole file


def _correlation(cap, **rights):
    """Every label to the marker of its own name, except ``rights`` {label: marker label or None}."""
    pairs = tuple((lbl, rights.get(lbl.replace("#", "_"), lbl if "#" not in lbl else None), "") for lbl in cap.labels)
    return Correlation(cap.n_markers, "cmu41.txt", pairs, "corr.txt")


def test_a_correlation_may_name_any_piece_of_a_joined_marker(figure, marker_set):
    subject = subjects.make_subject(figure, marker_set, seed=5, proportions=0.05)
    cap, _ = subjects.subject_capture(subject, frames=1500, seed=5, gaps=0.02)
    whole = skeleton.solve(cap, figure, marker_set)
    split = _split(cap, "LKNE", 700)
    for rights in ({"LKNE": None, "LKNE_41": "LKNE"}, {"LKNE_41": "LKNE"}):
        solved = skeleton.solve(split, figure, marker_set, _correlation(split, **rights))
        assert np.array_equal(solved.takes[0].centres, whole.takes[0].centres, equal_nan=True), rights


def test_pieces_a_correlation_maps_to_two_markers_stay_apart():
    cap = _capture(["A", "B", "A#2"], [[(0, 10)], [(0, 30)], [(12, 20)]])
    corr = Correlation(3, "set.txt", (("A", "A", ""), ("B", None, ""), ("A#2", "B", "")), "corr.txt")
    assert correlation.pieces_apart(corr) == {"A#2"}
    joined, notes = fragments.join(cap, correlation.pieces_apart(corr))
    assert joined is cap and notes == ()
    same = Correlation(3, "set.txt", (("A", "A", ""), ("B", None, ""), ("A#2", "A", "")), "corr.txt")
    assert correlation.pieces_apart(same) == set()


def test_a_correlation_that_maps_one_joined_marker_twice_is_refused(marker_set):
    labels = ("LKNE", "LKNE#1")
    corr = Correlation(1, "cmu41.txt", (("LKNE", "LKNE", ""), ("LKNE#1", "LTHI", "")), "corr.txt")
    with pytest.raises(CoreError) as err:
        correlation.resolve(corr, labels[:1], marker_set)
    assert str(err.value) == ("corr.txt: 'LKNE' maps to 'LKNE' and to 'LTHI'; a capture marker takes one "
                              "marker-set label")
