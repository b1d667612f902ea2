"""Malformed C3D input: always a FormatError naming the file and the byte, never a crash or hang."""

import numpy as np
import pytest
from fixtures import sample_capture

from core.errors import CoreError, FormatError
from core.formats import c3d


@pytest.fixture
def good(tmp_path):
    path = tmp_path / "good.c3d"
    c3d.write(path, sample_capture())
    return path, path.read_bytes()


def _read(tmp_path, data):
    path = tmp_path / "bad.c3d"
    path.write_bytes(bytes(data))
    return c3d.read(path)


def test_missing_file(tmp_path):
    with pytest.raises(CoreError, match="cannot read"):
        c3d.read(tmp_path / "nope.c3d")


def test_too_short(tmp_path):
    with pytest.raises(FormatError, match=r"bad\.c3d: byte 0: a 512-byte C3D header; the file has 100"):
        _read(tmp_path, bytes(100))


def test_wrong_magic(tmp_path, good):
    data = bytearray(good[1])
    data[1] = 0x51
    with pytest.raises(FormatError, match="byte 1: the C3D key 0x50"):
        _read(tmp_path, data)


def test_parameter_block_past_end(tmp_path, good):
    data = bytearray(good[1])
    data[0] = 200
    with pytest.raises(FormatError, match="parameter block number"):
        _read(tmp_path, data)


def test_bad_processor(tmp_path, good):
    data = bytearray(good[1])
    data[512 + 3] = 99
    with pytest.raises(FormatError, match="byte 515: processor type 84"):
        _read(tmp_path, data)


def test_data_block_past_end(tmp_path, good):
    cap = c3d.read(good[0])
    data = bytearray(good[1])
    start = cap.parameters["POINT"]["DATA_START"]
    data[16:18] = (start + 500).to_bytes(2, "little")
    # also point POINT:DATA_START past the end: find its value in the parameter bytes
    needle = b"DATA_START"
    at = data.index(needle) + len(needle) + 2 + 2  # offset field, type, ndims (0 dims)
    data[at:at + 2] = (start + 500).to_bytes(2, "little")
    with pytest.raises(FormatError, match="data block inside the file"):
        _read(tmp_path, data)


def test_parameter_chain_loop(tmp_path, good):
    data = bytearray(good[1])
    at = 512 + 4 + 2 + len("POINT")  # offset field of the first (group) record
    data[at:at + 2] = (-2 & 0xFFFF).to_bytes(2, "little")
    with pytest.raises(FormatError, match="would loop"):
        _read(tmp_path, data)


def test_parameter_value_past_end(tmp_path):
    head = bytearray(512)
    head[0], head[1] = 2, 0x50
    params = bytes([1, 0x50, 1, 84]) + bytes([5, 0xFF]) + b"POINT" + (3).to_bytes(2, "little") + b"\0"
    params += bytes([4, 1]) + b"LABS" + (50).to_bytes(2, "little") + bytes([0xFF, 2, 200, 200])
    with pytest.raises(FormatError, match="value of 'LABS' needs 40000 bytes"):
        _read(tmp_path, head + params)


def test_absurd_point_count_is_bounded_by_the_file(tmp_path, good):
    data = bytearray(good[1])
    data[2:4] = (65000).to_bytes(2, "little")
    at = data.index(b"USED") + 4 + 2 + 2
    data[at:at + 2] = (65000).to_bytes(2, "little")
    with pytest.raises(FormatError, match="before the first is complete"):
        _read(tmp_path, data)


def test_every_truncation_ends_cleanly(tmp_path, good):
    data = good[1]
    full = _read(tmp_path, data)
    cuts = sorted(set(range(0, len(data), 97)) | {511, 512, 513, 1023, 1024, 1025, len(data) - 1})
    for cut in cuts:
        try:
            cap = _read(tmp_path, data[:cut])
        except FormatError as exc:
            assert "bad.c3d" in str(exc) and ("byte" in str(exc) or "POINT" in str(exc))
        else:
            # what a truncated file yields is the whole file's first frames, nothing made up
            assert cap.n_frames <= 40
            np.testing.assert_array_equal(cap.positions, full.positions[:cap.n_frames])


def test_bit_flips_in_header_and_parameters(tmp_path, good):
    rng = np.random.default_rng(3)
    data = good[1]
    for _ in range(300):
        mutated = bytearray(data)
        for pos in rng.integers(0, 1536, rng.integers(1, 4)):
            mutated[pos] ^= 1 << int(rng.integers(0, 8))
        try:
            _read(tmp_path, mutated)
        except CoreError as exc:
            assert "bad.c3d" in str(exc)
