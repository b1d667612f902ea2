"""A short deterministic slice of the mutation fuzzer (tools/fuzz.py runs it for longer)."""

import tracemalloc

import numpy as np
import pytest
from fuzzing import check_one, run

from core.errors import FormatError
from core.formats import c3d, medit


@pytest.mark.parametrize("seed", [0, 1])
def test_mutated_inputs_end_in_success_or_a_core_error(tmp_path, seed):
    tried, failures = run(tmp_path, budget_inputs=400, seed=seed)
    assert tried == 400
    assert failures == {}, "\n".join(problem for problem, _ in failures.values())


def test_counts_are_checked_before_allocating(tmp_path):
    path = tmp_path / "big.c3d"
    cap = c3d.Capture(labels=["A"], positions=np.zeros((2, 1, 3)))
    c3d.write(path, cap, extra_parameters={"POINT": {"LONG_FRAMES": 1e12, "USED": 1}})
    data = bytearray(path.read_bytes())
    data[2:4] = (1).to_bytes(2, "little")
    path.write_bytes(bytes(data))
    tracemalloc.start()
    back = c3d.read(path)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert back.n_frames == 32 and peak < 2_000_000   # what the padded 512-byte block holds
    mesh = tmp_path / "m.mesh"
    mesh.write_text("MeshVersionFormatted 1\nDimension 3\nVertices 4000000000\n0 0 0 0\n")
    tracemalloc.start()
    with pytest.raises(FormatError, match="records of 4 numbers need 16000000000"):
        medit.read(mesh)
    assert tracemalloc.get_traced_memory()[1] < 1_000_000
    tracemalloc.stop()


def test_the_checker_reports_foreign_exceptions(tmp_path):
    """The harness itself can fail: an input that breaks a reader is reported."""
    import fuzzing
    original = fuzzing.READERS["motion"]
    fuzzing.READERS["motion"] = lambda path: [][1]
    try:
        problem = check_one("motion", tmp_path / "x.txt", b"MOTION", tmp_path)
    finally:
        fuzzing.READERS["motion"] = original
    assert problem.startswith("motion: IndexError")
