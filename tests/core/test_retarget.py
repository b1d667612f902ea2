"""Retargeting a figure onto a solved skeleton, against known answers and second methods."""

import numpy as np
import pytest

from core.errors import CoreError
from core.files import ASSETS
from core.formats import atm
from core.maths import geometry, retarget, rotations
from core.maths.kinematics import forward
from core.maths.rotations import rotvec_to_matrix


@pytest.fixture(scope="module")
def figure():
    return atm.read(ASSETS / "human16.atm")


def _rest(figure, factor=1.0):
    heads = np.array([s.joint.center for s in figure.segments]) * factor
    tails = np.array([heads[s.children[0]] if s.children else heads[s.index] + [0, 0, -0.1 * factor]
                      for s in figure.segments])
    return retarget.Rest(heads, tails, np.broadcast_to(np.eye(3), (len(heads), 3, 3)).copy())


@pytest.mark.parametrize("order", rotations.EULER_ORDERS)
def test_euler_angles_rebuild_their_rotations(order):
    R = rotvec_to_matrix(np.random.default_rng(1).normal(size=(200, 3)))
    values = rotations.euler(R, order)
    assert np.abs(rotations.euler_matrices(values, order) - R).max() < 1e-12
    # one axis alone: the angle lands on its own channel
    x = rotations.euler(rotvec_to_matrix(np.array([[0.3, 0, 0]])), order)
    assert np.allclose(x, [[0.3, 0, 0]])


def test_euler_order_must_be_blenders():
    with pytest.raises(CoreError) as err:
        rotations.euler(np.eye(3)[None], "XXY")
    assert str(err.value) == "rotation order must be one of XYZ, XZY, YXZ, YZX, ZXY, ZYX, got 'XXY'"


def test_subject_proportions_are_measured_and_the_rest_scaled(figure):
    frames = 50
    rng = np.random.default_rng(2)
    rotations = {s.index: rng.normal(scale=0.3, size=(frames, len(s.joint.rotations)))
                 for s in figure.segments if s.joint.rotations}
    small = atm.with_segments(figure, [atm.Segment(s.index, s.name, s.mesh_file, s.mass, s.transforms, s.parent,
                                                   s.children, atm.Joint(s.joint.name, s.joint.center * 0.8,
                                                                         s.joint.dofs))
                                       for s in figure.segments])
    H, _ = forward(small, rotations, np.zeros((frames, 3)))
    rest = _rest(figure)
    scale = retarget.subject_scale(figure, rest, H)
    assert scale.measured[[s.index for s in figure.segments if s.parent is not None]].all()
    assert np.allclose(scale.factors[scale.measured], 0.8)
    new = retarget.scaled_rest(figure, rest, scale)
    assert np.allclose(new.heads - new.heads[0], (rest.heads - rest.heads[0]) * 0.8)
    # a one-child segment's mesh stretches along its bone only
    shin = figure.segment("LeftShin").index
    d = rest.heads[figure.segment("LeftFoot").index] - rest.heads[shin]
    d /= np.linalg.norm(d)
    assert np.allclose(scale.maps[shin], np.eye(3) - 0.2 * np.outer(d, d))
    # unmeasured heads leave their offsets as they are
    use = np.ones(len(figure.segments), bool)
    use[shin] = False
    partial = retarget.subject_scale(figure, rest, H, use)
    assert not partial.measured[shin] and partial.factors[shin] == 1.0


def test_pose_channels_rebuild_the_wanted_pose(figure):
    rest = _rest(figure).homogeneous()
    frames, S = 40, len(figure.segments)
    rng = np.random.default_rng(3)
    posed = np.zeros((frames, S, 4, 4))
    posed[..., :3, :3] = rotvec_to_matrix(rng.normal(scale=0.5, size=(frames, S, 3)))
    posed[..., :3, 3] = rest[:, :3, 3] + rng.normal(scale=0.01, size=(frames, S, 3))
    posed[..., 3, 3] = 1.0
    parents = [s.parent for s in figure.segments]
    order = [s.index for s in figure.preorder()]
    for modes in (["QUATERNION"] * S, ["YZX"] * S, ["AXIS_ANGLE"] * S):
        out = retarget.pose_channels(rest, posed, parents, modes, order=order)
        world = {}
        for s in order:       # forward kinematics from the channels, as Blender composes them
            ch = out[s]
            basis = np.zeros((frames, 4, 4))
            if modes[s] == "YZX":
                basis[:, :3, :3] = rotations.euler_matrices(ch["rotation"], "YZX")
            else:
                q = ch["rotation"]
                if modes[s] == "AXIS_ANGLE":
                    q = np.column_stack([np.cos(q[:, 0] / 2), np.sin(q[:, 0] / 2)[:, None] * q[:, 1:]])
                basis[:, :3, :3] = rotations.quaternions_to_matrices(q)
            basis[:, :3, 3] = ch["location"]
            basis[:, 3, 3] = 1
            p = parents[s]
            ref = rest[s] if p is None else world[p] @ np.linalg.inv(rest[p]) @ rest[s]
            world[s] = ref @ basis
        got = np.stack([world[s] for s in range(S)], axis=1)
        assert np.abs(got[..., :3, 3] - posed[..., :3, 3]).max() < 2e-6, modes[0]
        assert np.abs(got[..., :3, :3] - posed[..., :3, :3]).max() < 2e-5, modes[0]


def test_clamping_holds_channels_within_limits_and_counts_what_it_moved():
    rest = np.eye(4)[None]
    angles = np.linspace(-1.0, 1.0, 21)
    posed = np.zeros((21, 1, 4, 4))
    posed[:, 0, :3, :3] = rotvec_to_matrix(np.column_stack([angles, np.zeros(21), np.full(21, 0.2)]))
    posed[:, 0, 3, 3] = 1
    limits = [((-0.5, 0.5), None, None)]
    keep = retarget.pose_channels(rest, posed, [None], ["XYZ"], limits=limits)[0]
    assert keep["outside"][:, 0].sum() == int((np.abs(angles) > 0.5 + 1e-4).sum()) == 10
    clamp = retarget.pose_channels(rest, posed, [None], ["XYZ"], limits=limits, clamp=True,
                                   locks=[(None, None, 0.0)])[0]
    assert np.abs(clamp["rotation"][:, 0]).max() <= 0.5 + 1e-7 and (clamp["rotation"][:, 2] == 0).all()
    with pytest.raises(CoreError) as err:
        retarget.pose_channels(np.stack([rest[0]] * 2), np.repeat(posed, 2, axis=1), [1, None], ["XYZ"] * 2)
    assert str(err.value) == "bone 0's parent 1 comes after it in the order"


def test_a_bone_without_data_is_bridged_for_its_children():
    """Through a gap the bone moves from its pose before to its pose after; its child, whose data
    never stop, keeps its own world pose against the bridged parent."""
    rest = np.stack([np.eye(4), np.eye(4)])
    rest[1, 2, 3] = 1.0
    posed = np.tile(rest, (5, 1, 1, 1))
    posed[:, 0, 0, 3] = np.arange(5) * 0.1
    posed[:, 1, 0, 3] = np.arange(5) * 0.1
    posed[2:4, 0] = np.nan
    out = retarget.pose_channels(rest, posed, [None, 0], ["XYZ", "XYZ"])
    assert out[0]["valid"].tolist() == [True, True, False, False, True] and out[0]["keyed"].all()
    assert np.allclose(out[0]["location"][:, 0], [0, 0.1, 0.2, 0.3, 0.4])
    assert np.allclose(out[1]["location"][:, 0], 0.0, atol=1e-7)


def test_a_gap_turns_at_an_even_rate_and_the_ends_hold():
    """The second method: a turn about one fixed axis is the angle moved in proportion to time; a
    slerp from 10 to 90 degrees over eight frames puts frame k at 10 + 10 k degrees, whatever the
    axis, and the location on the straight line; before the first and after the last data the
    nearest pose holds."""
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    frames = 14
    angles = np.radians(np.arange(frames) * 10.0)
    basis = np.tile(np.eye(4), (frames, 1, 1))
    basis[:, :3, :3] = rotvec_to_matrix(angles[:, None] * axis)
    basis[:, :3, 3] = np.arange(frames)[:, None] * np.array([0.01, -0.02, 0.03])
    valid = np.ones(frames, bool)
    valid[[0, 2, 3, 4, 5, 6, 7, 8, 12, 13]] = False
    got = retarget.bridged(np.where(valid[:, None, None], basis, np.nan), valid)
    inside = np.arange(1, 10)
    assert np.allclose(got[inside], basis[inside], atol=1e-12)
    assert np.allclose(got[0], basis[1]) and np.allclose(got[12], basis[11]) and np.allclose(got[13], basis[11])
    turn = [np.degrees(np.arccos(np.clip((np.trace(got[k, :3, :3].T @ got[k + 1, :3, :3]) - 1) / 2, -1, 1)))
            for k in range(1, 9)]
    assert np.allclose(turn, 10.0, atol=1e-9)


def test_a_gap_across_a_half_turn_takes_the_shorter_way():
    """Quaternions q and -q are one rotation: from 0 to 170 degrees and from 0 to 190 degrees the
    bridge turns 170 degrees one way and 170 the other (the motion's own turn), never 190."""
    for end, step in ((170.0, 170.0 / 3), (190.0, -170.0 / 3)):
        basis = np.tile(np.eye(4), (4, 1, 1))
        basis[3, :3, :3] = rotvec_to_matrix(np.array([0.0, 0.0, np.radians(end)]))
        valid = np.array([True, False, False, True])
        got = retarget.bridged(basis, valid)
        expected = rotvec_to_matrix(np.array([[0.0, 0.0, np.radians(step * k)] for k in (1, 2)]))
        assert np.allclose(got[1:3, :3, :3], expected, atol=1e-12)


def test_the_most_rest_like_frame_and_its_turn(figure):
    frames = 30
    rng = np.random.default_rng(4)
    rotations = {s.index: rng.normal(scale=0.4, size=(frames, len(s.joint.rotations)))
                 for s in figure.segments if s.joint.rotations}
    rotations[0][:] = 0
    for values in rotations.values():
        values[17] = 0.0
    H, _ = forward(figure, rotations, np.zeros((frames, 3)))
    turn = rotvec_to_matrix(np.array([0, 0, 0.7]))
    H = H @ turn.T
    t0, R = retarget.rest_like_frame(figure, _rest(figure), H)
    assert t0 == 17 and np.allclose(R, turn.T, atol=1e-9)


def test_calibration_must_be_known(figure):
    with pytest.raises(CoreError) as err:
        retarget.calibration_rotations(figure, None, None, None, calibration="T-POSE")
    assert str(err.value) == "calibration must be 'REFERENCE' or 'FIGURE', got 'T-POSE'"


def test_mapped_mass_properties_match_the_mapped_solid():
    rng = np.random.default_rng(5)
    v = rng.normal(size=(40, 3))
    from scipy.spatial import Delaunay
    tets = Delaunay(v).simplices
    props = geometry.tet_mass_properties(v, tets, mass=3.0)
    M = np.array([[1.1, 0.2, 0.0], [0.0, 0.8, 0.1], [0.0, 0.0, 1.3]])
    origin, new = np.array([0.1, 0.2, 0.3]), np.array([-1.0, 0.5, 2.0])
    want = geometry.tet_mass_properties(new + (v - origin) @ M.T, tets, mass=3.0)
    got = props.mapped(M, origin, new)
    assert got.volume == pytest.approx(want.volume, rel=1e-12) and got.mass == pytest.approx(3.0, rel=1e-12)
    assert np.allclose(got.centre, want.centre, atol=1e-12)
    assert np.allclose(got.inertia, want.inertia, atol=1e-12)


def test_a_bone_with_a_solved_head_but_no_turn_keeps_the_head_and_bridges_the_turn():
    """Two frames with the child's head known but its rotation not (its segment's frame left out):
    its location there puts the head exactly where the data does, and its turn is the bridge's."""
    rest = np.stack([np.eye(4), np.eye(4)])
    rest[1, 2, 3] = 1.0
    frames = 6
    posed = np.tile(rest, (frames, 1, 1, 1))
    turn = rotvec_to_matrix(np.radians(np.arange(frames) * 12.0)[:, None] * np.array([1.0, 0.0, 0.0]))
    posed[:, 1, :3, :3] = turn
    wobble = 0.01 + 0.004 * np.arange(frames) ** 2       # not a straight line: no bridge guesses it
    posed[:, 1, :3, 3] = np.column_stack([np.zeros(frames), wobble, np.ones(frames)])
    posed[2:4, 1, :3, :3] = np.nan
    out = retarget.pose_channels(rest, posed, [None, 0], ["XYZ", "XYZ"])
    assert out[1]["valid"].tolist() == [True, True, False, False, True, True]
    assert np.allclose(out[1]["location"][:, 1], wobble, atol=1e-7)
    assert np.allclose(np.degrees(out[1]["rotation"][:, 0]), 12.0 * np.arange(frames), atol=1e-4)


def test_an_upper_body_study_is_carried_by_its_chest(figure):
    """A take of the chest, head and arms alone (no pelvis or leg markers): the chest's head is the
    figure's waist carried by the chest's own marker frame (on the true waist, the take being the
    figure's own), and the unmarked pelvis is posed as it stands at rest to the chest, which then
    turns nowhere of its own."""
    from dataclasses import replace

    from core.formats import markerset
    from core.maths import skeleton
    from core.synthetic import synth

    ms = markerset.read(ASSETS / "cmu41.txt")
    cap, truth = synth.figure_capture(figure, ms, frames=1200, seed=3)
    legs = {"Hips", "LeftThigh", "LeftShin", "LeftFoot", "RightThigh", "RightShin", "RightFoot"}
    segment = {m.label: m.segment for m in ms.markers}
    keep = [k for k, label in enumerate(cap.labels) if segment[label] not in legs]
    upper = replace(cap, labels=tuple(cap.labels[k] for k in keep), positions=cap.positions[:, keep],
                    residuals=cap.residuals[:, keep], camera_masks=cap.camera_masks[:, keep])
    solution = skeleton.solve(upper, figure, ms, segments="labels")
    hips, chest = figure.segment("Hips").index, figure.segment("Chest").index
    assert not solution.joint("Waist").solved
    H = retarget.heads(figure, solution)
    assert np.isnan(H[:, hips]).all()
    waist = np.linalg.norm(H[:, chest] - truth["centres"][:, chest], axis=1)
    assert np.nanmax(waist) < 0.005 and np.isfinite(waist).mean() > 0.95
    rest = _rest(figure)
    rest = retarget.Rest(rest.heads, rest.tails, rotvec_to_matrix(np.random.default_rng(4).normal(size=(16, 3))))
    Q = retarget.calibration_rotations(figure, solution, rest, H)
    out = retarget.targets(figure, solution, rest, H, Q)
    posed = np.isfinite(out[:, chest]).all(axis=(1, 2))
    assert posed.mean() > 0.95 and np.isfinite(out[posed, hips]).all()
    local = np.einsum("fji,fjk->fik", out[posed, hips, :3, :3], out[posed, chest, :3, :3])
    assert np.abs(local - rest.matrices[hips].T @ rest.matrices[chest]).max() < 1e-9
    carried = out[posed, hips, :3, 3] + np.einsum("fij,j->fi", out[posed, hips, :3, :3],
                                                   rest.matrices[hips].T @ (rest.heads[chest] - rest.heads[hips]))
    assert np.abs(carried - out[posed, chest, :3, 3]).max() < 1e-9
