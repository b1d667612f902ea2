"""Conformance: every real C3D file in ../shared/data/c3d against oracle_c3d.json."""

import re

import numpy as np
import pytest
from conftest import SHARED, shared_or_skip

from core import units
from core.formats import c3d
from core.model import points

C3D_DIR = SHARED / "c3d"
FILES = sorted(p.name for p in C3D_DIR.glob("*.c3d")) if C3D_DIR.is_dir() else []
# Oracle xyz agree within abs 0.001 + rel 1e-05 in the file's units (oracle conventions).
ABS, REL = 1e-3, 1e-5


def _needs_files():
    if not FILES:
        pytest.skip(f"no C3D files at {C3D_DIR}: the ../shared data folder is absent")


@pytest.fixture(params=FILES or ["none"])
def case(request, c3d_oracle):
    _needs_files()
    name = request.param
    entry = c3d_oracle["files"][name]
    return name, entry, c3d.read(C3D_DIR / name)


def test_every_shared_file_has_an_oracle(c3d_oracle):
    _needs_files()
    assert set(FILES) <= set(c3d_oracle["files"])


def test_counts_rates_and_processor(case):
    name, entry, cap = case
    o = entry["oracle"]
    assert cap.processor == o["processor"].lower()
    assert cap.n_markers == o["point_count"]
    assert cap.n_frames == o["frame_count"]
    if o["first_frame"] is not None:
        assert cap.first_frame == o["first_frame"]
    else:  # the header stores 0, which C3D's 1-based numbering does not allow
        assert entry["resolution"]["first_frame_header"] == 0 and cap.first_frame == 1
    rate = o["point_rate"] if o["point_rate"] is not None else o["point_rate_pyc3d"]
    assert cap.rate == pytest.approx(rate, rel=1e-6)
    channels = o["analog_channels"]
    assert (cap.analog.shape[1] if cap.analog.size else 0) == channels
    arate = o.get("analog_rate") if o.get("analog_rate") is not None else o.get("analog_rate_pyc3d")
    if channels:
        assert cap.analog_rate == pytest.approx(arate, rel=1e-6)
        assert cap.analog.shape[0] == cap.n_frames * round(arate / rate)


def test_labels(case):
    name, entry, cap = case
    raw = entry["oracle"]["point_labels"]
    stripped = [re.sub(r"#\d+$", "", s) if s not in raw else s for s in cap.labels]
    assert stripped == [s.strip() for s in raw]
    assert len(set(cap.labels)) == len(cap.labels)
    assert all(cap.labels)


def _factor(cap):
    return units.metres_per(cap.source_units.split()[0])


@pytest.mark.parametrize("which", ["first", "middle"])
def test_positions_and_validity(case, which):
    name, entry, cap = case
    o = entry["oracle"]
    points = o.get(f"points_{which}_frame")
    if not points:
        assert cap.n_markers == 0
        return
    frame = o[f"{which}_frame_index"]
    got = cap.positions[frame] / _factor(cap)
    kinds = cap.point_kinds
    for k, p in enumerate(points):
        if p["xyz"] is None or (kinds[k] == "marker" and p["xyz"] == [0.0, 0.0, 0.0]):
            assert np.isnan(got[k]).all(), (p["label"], got[k])   # (0, 0, 0) markers are gaps
        else:
            want = np.array(p["xyz"])
            assert np.allclose(got[k], want, atol=ABS, rtol=REL), (p["label"], got[k], want)


def test_positions_are_metres(case):
    """Physical bound on the markers, independent of how the unit was decided: a lab is under
    20 m across. Model outputs stored as points (angles, moments ...) are not positions."""
    name, entry, cap = case
    markers = cap.positions[:, cap.marker_indices]
    finite = markers[np.isfinite(markers)]
    if finite.size:
        assert np.abs(finite).max() < 20.0
        spread = np.nanmax(markers, axis=(0, 1)) - np.nanmin(markers, axis=(0, 1))
        assert spread.max() > 0.05


def test_quantities_listed_in_the_point_group_are_not_markers(case):
    """Every label the file lists in POINT:ANGLES/FORCES/MOMENTS/POWERS has that kind."""
    name, entry, cap = case
    point = cap.parameters.get("POINT", {})
    kinds = dict(zip(cap.labels, cap.point_kinds))
    for group, kind in points.QUANTITY_PARAMETERS.items():
        listed = point.get(group, ())
        for label in (listed,) if isinstance(listed, str) else listed:
            if label.strip() in kinds:
                assert kinds[label.strip()] == kind, (label, group)


def test_plug_in_gait_outputs_are_not_markers():
    """Sample23 stores moments up to 61,500 N mm as points; its markers are a lab's positions.
    Its bone outputs (?FEP, ?FEO, ?TIO, PELO ...) are model points, its skin markers markers."""
    cap = c3d.read(shared_or_skip("c3d", "c3dio_Sample23_Vicon_analysis.c3d"))
    kinds = dict(zip(cap.labels, cap.point_kinds))
    raw = np.abs(cap.positions[:, cap.labels.index("LHipMoment")]) / _factor(cap)
    assert np.nanmax(raw) > 20000 and kinds["LHipMoment"] == "moment"
    assert {kinds[k] for k in ("LFEP", "LFEO", "LTIO", "PELO", "RFEP", "LFOO")} == {"model"}
    assert {kinds[k] for k in ("LHipAngles", "RAbsAnkleAngle")} == {"angle"}
    assert {kinds[k] for k in ("LASI", "RASI", "SACR", "LKNE", "LTIB", "LANK", "LTOE", "C7", "LSHO")} == {"marker"}
    assert len(cap.marker_indices) == 19


def test_zero_marker_samples_are_gaps():
    """Sample23 writes its markers' gaps as (0, 0, 0) with a valid residual: they read as gaps,
    with a warning giving the count; the stored zeros are there with zero_gaps=False."""
    path = shared_or_skip("c3d", "c3dio_Sample23_Vicon_analysis.c3d")
    cap, stored = c3d.read(path), c3d.read(path, zero_gaps=False)
    zero = (stored.positions == 0).all(axis=2)[:, cap.marker_indices]
    assert zero.sum() > 3000          # 27% of its marker samples
    assert f"{zero.sum()} marker samples stored as (0, 0, 0) read as gaps" in cap.warnings
    assert np.isnan(cap.positions[:, cap.marker_indices][zero]).all()
    assert np.isfinite(cap.positions[:, cap.marker_indices][~zero]).all()


def test_invalid_counts(case):
    name, entry, cap = case
    o = entry["oracle"]
    counts = o.get("invalid_counts")
    if counts is None:
        assert cap.n_markers == 0
        return
    nan_counts = o.get("nan_counts_with_nonneg_residual", {})
    stored = c3d.read(C3D_DIR / name, zero_gaps=False)
    zero = stored.valid & (stored.positions == 0).all(axis=2) & (np.array(cap.point_kinds) == "marker")
    assert (cap.valid == stored.valid & ~zero).all()
    for label, count in counts.items():
        k = cap.labels.index(label)
        mine = int((~cap.valid[:, k]).sum()) - int(zero[:, k].sum())
        if "pyc3d" in entry["sources_used"]:
            assert mine == count + nan_counts.get(label, 0), label
        else:
            assert mine >= count, label
    assert np.isnan(cap.residuals[~cap.valid]).all()
    assert (cap.residuals[cap.valid] >= 0).all()
    assert (cap.camera_masks[~cap.valid] == 0).all()


def test_cross_variant_consistency(c3d_oracle):
    _needs_files()
    for group in c3d_oracle["cross_variant_consistency"].values():
        caps = [c3d.read(shared_or_skip("c3d", f)) for f in group["files"]]
        ref = caps[0]
        # The variants were written separately: they agree exactly at the oracle's frames and
        # within one integer step (|POINT:SCALE| in metres) elsewhere.
        step = max(abs(float(c.parameters["POINT"]["SCALE"])) * _factor(c) for c in caps)
        checked = [0, ref.n_frames // 2]
        for cap in caps[1:]:
            assert cap.labels == ref.labels
            assert np.array_equal(np.isnan(cap.positions), np.isnan(ref.positions))
            assert np.allclose(cap.positions[checked], ref.positions[checked], atol=1e-6,
                               rtol=0, equal_nan=True)
            assert np.nanmax(np.abs(cap.positions - ref.positions)) <= step * 1.001
            assert np.allclose(cap.analog, ref.analog, atol=1e-6)
            # dec_int's header lists 8 of the 9 events the others hold: one is a prefix.
            mine, theirs = ([(e.label, round(e.time, 4)) for e in c.events] for c in (cap, ref))
            n = min(len(mine), len(theirs))
            assert n >= 3 and mine[:n] == theirs[:n]


def test_truncated_file_reads_what_it_holds():
    cap = c3d.read(shared_or_skip("c3d", "ezc3dtf_Optotrak.c3d"))
    assert cap.n_frames == 29
    assert any("claims 1149 frames but holds 29" in w for w in cap.warnings)


def test_events_from_parameters():
    cap = c3d.read(shared_or_skip("c3d", "ioanim_sample00_Vicon_pyCGM2_CGM24_Walking01.c3d"))
    assert len(cap.events) == 18
    assert {e.context for e in cap.events} <= {"Left", "Right", "General"}
    start, end = cap.times[0], cap.times[-1]
    assert all(start - 1.0 <= e.time <= end + 1.0 for e in cap.events)


def test_first_frame_zero_is_taken_as_one():
    cap = c3d.read(shared_or_skip("c3d", "ezc3dtf_read_NOTworking2.c3d"))
    assert cap.first_frame == 1
    assert any("first frame number is 0" in w for w in cap.warnings)
