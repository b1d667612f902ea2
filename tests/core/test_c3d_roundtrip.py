"""Round trips through core.formats.c3d.write in every layout the reader handles."""

import os

import numpy as np
import pytest
from fixtures import sample_capture

from core.errors import CoreError
from core.formats import c3d, c3d_params

LAYOUTS = [(p, s) for p in ("intel", "dec", "mips") for s in ("float", "integer")]


def _step(cap, storage):
    """Largest rounding error of a stored coordinate, metres."""
    if storage == "float":
        return 1e-6 * np.nanmax(np.abs(cap.positions))
    return np.nanmax(np.abs(cap.positions)) / c3d.INT16_RANGE / 2 * 1.01


@pytest.mark.parametrize("processor,storage", LAYOUTS)
def test_round_trip_every_layout(tmp_path, processor, storage):
    cap = sample_capture()
    path = tmp_path / "t.c3d"
    c3d.write(path, cap, processor=processor, storage=storage)
    back = c3d.read(path)
    assert back.processor == processor
    assert back.labels == cap.labels
    assert back.rate == cap.rate and back.first_frame == cap.first_frame
    assert np.array_equal(np.isnan(back.positions), np.isnan(cap.positions))
    assert np.nanmax(np.abs(back.positions - cap.positions)) <= _step(cap, storage)
    res_step = 0.1e-3 if storage == "float" else _step(cap, storage) * 2
    assert np.nanmax(np.abs(back.residuals - cap.residuals)) <= res_step / 2 * 1.01
    assert np.array_equal(back.camera_masks, cap.camera_masks)
    a_step = np.abs(cap.analog).max() / c3d.INT16_RANGE if storage == "integer" else 1e-6
    assert np.abs(back.analog - cap.analog).max() <= a_step
    assert back.analog_labels == cap.analog_labels and back.analog_units == cap.analog_units
    assert back.analog_rate == cap.analog_rate
    assert [(e.label, e.context) for e in back.events] == [(e.label, e.context) for e in cap.events]
    assert np.allclose([e.time for e in back.events], [e.time for e in cap.events], atol=1e-5)
    assert back.warnings == ()


def test_unsigned_analog(tmp_path):
    cap = sample_capture()
    c3d.write(tmp_path / "u.c3d", cap, storage="integer", analog_format="unsigned")
    back = c3d.read(tmp_path / "u.c3d")
    assert back.parameters["ANALOG"]["FORMAT"] == "UNSIGNED"
    assert np.abs(back.analog - cap.analog).max() <= np.abs(cap.analog).max() / c3d.INT16_RANGE


def test_header_events_only(tmp_path):
    cap = sample_capture()
    c3d.write(tmp_path / "h.c3d", cap, parameter_events=False)
    back = c3d.read(tmp_path / "h.c3d")
    assert "EVENT" not in back.parameters
    assert [e.label for e in back.events] == ["Foot", "Foot"]  # the header holds 4 characters
    assert np.allclose([e.time for e in back.events], [0.05, 75.25], atol=1e-5)


@pytest.mark.parametrize("unit,factor", [("mm", 1e-3), ("cm", 1e-2), ("m", 1.0), ("in", 0.0254),
                                         ("ft", 0.3048)])
def test_units(tmp_path, unit, factor):
    cap = sample_capture(channels=0)
    c3d.write(tmp_path / "u.c3d", cap, units=unit)
    back = c3d.read(tmp_path / "u.c3d")
    assert back.source_units == unit
    assert np.allclose(back.positions, cap.positions, atol=1e-6, equal_nan=True)
    forced = c3d.read(tmp_path / "u.c3d", units="m")
    assert np.allclose(forced.positions * factor, cap.positions, atol=1e-6, equal_nan=True)


def test_missing_units_are_guessed(tmp_path):
    cap = sample_capture(channels=0)
    c3d.write(tmp_path / "mm.c3d", cap, extra_parameters={"POINT": {"UNITS": ""}})
    back = c3d.read(tmp_path / "mm.c3d")
    assert back.source_units == "mm (assumed)"
    assert any("POINT:UNITS" in w for w in back.warnings)
    assert np.allclose(back.positions, cap.positions, atol=1e-6, equal_nan=True)


def test_rate_override_and_multiplier(tmp_path):
    cap = sample_capture()
    c3d.write(tmp_path / "r.c3d", cap)
    assert c3d.read(tmp_path / "r.c3d", rate=60.0).rate == 60.0
    doubled = c3d.read(tmp_path / "r.c3d", rate_scale=2.0)
    assert doubled.rate == 240.0 and doubled.analog_rate == 960.0
    assert doubled.events[0].time == pytest.approx(0.05, abs=1e-6)


def test_many_labels_and_long_takes(tmp_path):
    rng = np.random.default_rng(1)
    wide = c3d.Capture(labels=[f"P{i}" for i in range(300)], positions=rng.normal(size=(2, 300, 3)))
    c3d.write(tmp_path / "wide.c3d", wide)
    back = c3d.read(tmp_path / "wide.c3d")
    assert back.labels == wide.labels and "LABELS2" in back.parameters["POINT"]
    long = c3d.Capture(labels=["A"], positions=rng.normal(size=(70000, 1, 3)), rate=1000.0)
    c3d.write(tmp_path / "long.c3d", long)
    back = c3d.read(tmp_path / "long.c3d")
    assert back.n_frames == 70000
    assert np.allclose(back.positions, long.positions, atol=1e-6)


def test_duplicate_and_empty_labels(tmp_path):
    cap = c3d.Capture(labels=["A", "A", "", "B"], positions=np.zeros((3, 4, 3)))
    c3d.write(tmp_path / "d.c3d", cap)
    back = c3d.read(tmp_path / "d.c3d")
    assert back.labels == ("A", "A#1", "unnamed#2", "B")
    assert any("renamed" in w for w in back.warnings)


def test_fewer_frames_than_claimed(tmp_path):
    cap = sample_capture(channels=0, frames=40)
    path = tmp_path / "t.c3d"
    c3d.write(path, cap)
    data = path.read_bytes()
    frame_bytes = 4 * 4 * cap.n_markers
    start = (c3d.read(path).parameters["POINT"]["DATA_START"] - 1) * 512
    path.write_bytes(data[:start + 25 * frame_bytes + 7])
    back = c3d.read(path)
    assert back.n_frames == 25
    assert np.allclose(back.positions, cap.positions[:25], equal_nan=True, atol=1e-6)
    assert any("claims 40 frames but holds 25" in w for w in back.warnings)


def test_data_start_parameter_wins_over_header(tmp_path):
    cap = sample_capture(channels=0)
    path = tmp_path / "t.c3d"
    c3d.write(path, cap)
    data = bytearray(path.read_bytes())
    data[16:18] = (2).to_bytes(2, "little")  # header word 9 now points into the parameters
    path.write_bytes(bytes(data))
    back = c3d.read(path)
    assert any("POINT:DATA_START" in w for w in back.warnings)
    assert np.allclose(back.positions, cap.positions, equal_nan=True, atol=1e-6)


def test_residual_limit():
    cap = sample_capture(channels=0)
    limited = cap.with_residual_limit(0.001)
    over = cap.residuals > 0.001
    assert over.any()
    assert np.isnan(limited.positions[over]).all()
    keep = cap.valid & ~over
    assert np.array_equal(limited.positions[keep], cap.positions[keep])


def test_write_is_atomic(tmp_path, monkeypatch):
    path = tmp_path / "keep.c3d"
    path.write_bytes(b"old contents")

    def boom(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(os, "fsync", boom)
    with pytest.raises(CoreError) as info:           # an OS error is a WriteError naming the path
        c3d.write(path, sample_capture())
    assert str(info.value) == f"{path}: cannot write: disk full"
    assert path.read_bytes() == b"old contents"
    assert [p.name for p in tmp_path.iterdir()] == ["keep.c3d"]


def test_write_rejects_what_c3d_cannot_hold(tmp_path):
    with pytest.raises(CoreError, match="Latin-1"):
        c3d.write(tmp_path / "x.c3d", c3d.Capture(labels=["Ω"], positions=np.zeros((1, 1, 3))))
    with pytest.raises(CoreError, match="processor"):
        c3d.write(tmp_path / "x.c3d", sample_capture(), processor="vax")
    with pytest.raises(CoreError, match="at least one frame"):
        c3d.write(tmp_path / "x.c3d", c3d.Capture(labels=["A"], positions=np.zeros((0, 1, 3))))
    assert not list(tmp_path.iterdir())


def test_capture_validates_shapes():
    with pytest.raises(CoreError, match="shape"):
        c3d.Capture(labels=["A"], positions=np.zeros((3, 1, 2)))
    with pytest.raises(CoreError, match="labels"):
        c3d.Capture(labels=["A", "B"], positions=np.zeros((3, 1, 3)))
    with pytest.raises(CoreError, match="rate"):
        c3d.Capture(labels=["A"], positions=np.zeros((3, 1, 3)), rate=0.0)


def test_parameter_encoding_round_trip():
    from core.formats.binary import Processor
    params = {"G": {"S": "text", "T": ("ab", "c"), "I": 7, "F": 2.5,
                    "A": np.arange(6, dtype=np.int64).reshape(2, 3), "B": np.array([1.5, -2.0])}}
    for name in ("intel", "dec", "mips"):
        proc = Processor(name)
        body = c3d_params.encode(params, proc)
        buf = bytes([1, 0x50, 1, 84]) + body + bytes(512)
        back, warnings = c3d_params.parse("mem", buf, 0, proc)
        assert warnings == []
        g = back["G"]
        assert g["S"] == "text" and g["T"] == ("ab", "c") and g["I"] == 7 and g["F"] == 2.5
        assert np.array_equal(g["A"], params["G"]["A"]) and np.array_equal(g["B"], params["G"]["B"])
