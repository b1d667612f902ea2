import numpy as np
import pytest

from core.errors import CoreError
from core.formats import axes


def test_z_up_lab_is_identity():
    assert np.array_equal(axes.screen_matrix("+X", "+Z"), np.eye(3))


def test_y_up_lab_turns_y_into_z():
    R = axes.screen_matrix("+X", "+Y")
    assert np.allclose(R @ [0, 1, 0], [0, 0, 1])
    assert np.allclose(R @ [0, 0, 1], [0, -1, 0])
    assert np.isclose(np.linalg.det(R), 1.0)


@pytest.mark.parametrize("xs", ["+X", "-X", "+Y", "-Y", "+Z", "-Z"])
@pytest.mark.parametrize("ys", ["+X", "-X", "+Y", "-Y", "+Z", "-Z"])
def test_every_screen_pair_is_a_rotation(xs, ys):
    if xs[1] == ys[1]:
        with pytest.raises(CoreError, match="same axis"):
            axes.screen_matrix(xs, ys)
        return
    R = axes.screen_matrix(xs, ys)
    assert np.allclose(R @ R.T, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)
    assert np.allclose(R @ axes.axis_vector(xs), [1, 0, 0])
    assert np.allclose(R @ axes.axis_vector(ys), [0, 0, 1])


def test_capture_matrix_defaults_and_bad_values():
    assert np.array_equal(axes.capture_matrix({})[0], np.eye(3))
    matrix, note = axes.capture_matrix({"POINT": {"X_SCREEN": "+Q", "Y_SCREEN": "+Z"}})
    assert np.array_equal(matrix, np.eye(3)) and "ignored" in note


def test_orientation_problems():
    from conftest import ROOT

    from core.formats import atm, markerset
    from core.synthetic import synth
    fig = atm.read(ROOT / "assets" / "human16.atm")
    cap, _ = synth.figure_capture(fig, markerset.read(ROOT / "assets" / "cmu41.txt"), frames=60, seed=2)
    standing = cap.positions
    assert axes.orientation_problem(standing) is None
    below = axes.orientation_problem(standing * [1, 1, -1])
    assert below.startswith("upside down: most markers lie below the floor (median height -")
    assert axes.orientation_problem(standing[..., [2, 1, 0]]) == (
        "to lie on its side: the markers spread wider across the floor than upward in most frames")
    assert axes.orientation_problem(np.full((5, 3, 3), np.nan)) is None
