"""Anatomical priors against the lab pipeline's own output, and their closed-form combination."""

import numpy as np
import pytest
from conftest import shared_or_skip

from core.formats import c3d, markerset
from core.maths import anatomy


def _lab(cap, label):
    return cap.positions[:, cap.labels.index(label)]


def _median_distance(a, b):
    return float(np.nanmedian(np.linalg.norm(a - b, axis=1)))


@pytest.fixture(scope="module")
def bp06():
    """A Vicon Nexus Plug-in Gait walk whose PROCESSING holds the subject's measurements."""
    cap = c3d.read(shared_or_skip("c3d", "tsal_FMC_MH0222_BP06.c3d"))
    found = markerset.detect(cap.labels, cap.point_kinds)
    return cap, {m.label: cap.positions[:, i] for i, m in found.mapping.items()}


def test_davis_hip_is_plug_in_gaits(bp06):
    """Nexus computed ?FEP (the hip centre) with the same regression and measurements."""
    cap, world = bp06
    for side in "LR":
        hip = anatomy.davis_hip(world, side, cap.parameters)
        assert _median_distance(hip, _lab(cap, f"{side}FEP")) < 0.001, side


def test_davis_hip_takes_the_sacrum_by_its_label(bp06):
    """The same sacrum under another label (Helen Hayes' VSAC) gives the same hip; without it
    under either name there is none."""
    cap, world = bp06
    sacrum = world["SACR"] if "SACR" in world else (world["LPSI"] + world["RPSI"]) / 2
    renamed = {k: v for k, v in world.items() if k not in ("SACR", "LPSI", "RPSI")} | {"VSAC": sacrum}
    for side in "LR":
        want = anatomy.davis_hip(world, side, cap.parameters)
        assert np.array_equal(anatomy.davis_hip(renamed, side, cap.parameters, "VSAC"), want, equal_nan=True)
        assert anatomy.davis_hip(renamed, side, cap.parameters) is None


def test_chord_with_the_static_offsets_is_plug_in_gaits_knee(bp06):
    """From the lab's own hip centre, the chord with the knee width and the thigh rotation offset
    lands on the lab's knee centre ?FEO; without the offset it misses by more."""
    cap, world = bp06
    radius = anatomy.DEFAULT_MARKER_DIAMETER / 2
    for side, sign in (("L", 1), ("R", -1)):
        hip, knee = _lab(cap, f"{side}FEP"), _lab(cap, f"{side}FEO")
        delta = anatomy.processing(cap.parameters, f"{side}KNEEWIDTH") / 2 + radius
        angle = sign * anatomy.rotation_parameter(cap.parameters, f"{side}THIGHROTATION")
        wand = anatomy.turn_about(world[f"{side}THI"], hip, world[f"{side}KNE"], angle)
        turned = _median_distance(anatomy.chord(hip, wand, world[f"{side}KNE"], delta), knee)
        plain = _median_distance(anatomy.chord(hip, world[f"{side}THI"], world[f"{side}KNE"], delta), knee)
        assert turned < 0.006 and turned < plain, (side, turned, plain)


def test_processing_values():
    params = {"PROCESSING": {"LKNEEWIDTH": np.array([107.0]), "MARKERDIAMETER": np.array([0.014]),
                             "RKNEEWIDTH": np.array([0.0]), "LTHIGHROTATION": np.array([-0.1])}}
    assert anatomy.processing(params, "LKneeWidth") == pytest.approx(0.107)
    assert anatomy.processing(params, "MarkerDiameter") == pytest.approx(0.014)   # metres already
    assert anatomy.processing(params, "RKneeWidth") is None                       # not measured
    assert anatomy.processing(params, "LAnkleWidth") is None
    assert anatomy.rotation_parameter(params, "LThighRotation") == pytest.approx(-0.1)
    assert anatomy.rotation_parameter(params, "RThighRotation") == 0.0


def test_combine_follows_the_data_where_it_measures_and_anatomy_elsewhere():
    axis = np.array([0.6, 0.8, 0.0])
    P = np.eye(3) - np.outer(axis, axis)
    data, prior = np.array([0.01, 0.02, 0.03]), np.array([0.05, -0.04, 0.0])
    c, cov, share = anatomy.combine(data, 1e-8 * P, prior, 0.015 ** 2 * np.eye(3))
    assert (c - prior) @ axis == pytest.approx(0.0, abs=1e-12)                 # along the axis: anatomy
    assert np.linalg.norm(P @ (c - data)) < 0.001                             # across it: the data
    assert 0.6 < share < 0.67
    same, cov2, one = anatomy.combine(data, 1e-6 * np.eye(3), None)
    assert same is data and one == 1.0
    _, loose, little = anatomy.combine(data, 1.0 * np.eye(3), prior, 0.015 ** 2 * np.eye(3))
    assert little < 0.001 and np.allclose(loose, np.eye(3) * 0.015 ** 2, rtol=1e-3)
