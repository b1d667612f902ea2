"""Taylor expansions, motion files and joint-angle tables."""

import numpy as np
import pytest

from core.errors import CoreError, FormatError
from core.formats import motion
from core.maths import taylor


def test_polynomials_are_recovered_exactly():
    t = np.arange(0, 1.5, 1 / 100)
    v = 3.0 - 20.0 * (t - 0.4) + 7.0 * (t - 0.4) ** 2 + 2.5 * (t - 0.4) ** 3
    exp, res = taylor.fit_window(t, v, 0.2, 0.6, order=3)
    assert res < 1e-9 and exp.origin == pytest.approx(0.4)
    assert np.allclose(exp.coefficients, [3.0, -20.0, 14.0, 15.0])   # theta, theta', theta'', theta'''
    assert np.allclose(exp(t), v)


def test_windows_cover_the_take_and_predict():
    t = np.arange(0, 3, 1 / 120)
    v = 40 * np.sin(1.3 * t)
    reports = taylor.windows(t, v, 0.5, order=3)
    assert reports[0].expansion.start == 0 and reports[-1].expansion.end == pytest.approx(t[-1])
    assert all(r.residual < 0.05 for r in reports)
    assert all(np.isfinite(r.prediction) for r in reports[:-1]) and np.isnan(reports[-1].prediction)
    low = taylor.windows(t, v, 0.5, order=1)
    assert np.mean([r.residual for r in low]) > np.mean([r.residual for r in reports])


def test_taylor_errors():
    t = np.arange(10) / 10
    with pytest.raises(CoreError, match="holds 2 valid samples"):
        taylor.fit_window(t, t, 0.0, 0.15, order=3)
    with pytest.raises(CoreError, match="end after start"):
        taylor.fit_window(t, t, 0.5, 0.5)
    with pytest.raises(CoreError, match="order"):
        taylor.fit_window(t, t, 0, 1, order=11)


def test_motion_round_trip(tmp_path):
    exps = [taylor.Expansion(5, 0, 1.25, 1.0, 1.5, 3, np.array([12.0, 35.1, -80.2, 140.0])),
            taylor.Expansion(2, 1, 0.25, 0.0, 0.5, 1, np.array([1.0, 2.0]))]
    motion.write(tmp_path / "m.txt", "walk01", "human16", exps)
    name, fig, back = motion.read(tmp_path / "m.txt")
    assert (name, fig) == ("walk01", "human16") and len(back) == 2
    for a, b in zip(exps, back):
        assert (a.segment, a.dof, a.origin, a.start, a.end, a.order) == (b.segment, b.dof, b.origin, b.start,
                                                                           b.end, b.order)
        assert np.array_equal(a.coefficients, b.coefficients)


FORMATS_EXAMPLE = """MOTION walk01
FIGURE human16
EXPANSIONS 1
EXPANSION 5 0                  # segment index, freedom index
  ORIGIN 1.25 FROM 1.00 TO 1.50   # seconds
  ORDER 3
  COEFFICIENTS 12.0 35.1 -80.2 140.0   # theta(t0), theta'(t0), ...
ENDEXPANSION
ENDMOTION
"""


@pytest.mark.parametrize("change,match", [
    (("EXPANSIONS 1", "EXPANSIONS 2"), "EXPANSION, got 'ENDMOTION'"),
    (("ORDER 3", "ORDER 4"), "a coefficient"),
    (("FROM 1.00", "FROM 1.30"), "line 5: FROM < TO with ORIGIN inside"),
    (("12.0", "twelve"), "line 7: a coefficient as a number, got 'twelve'"),
    (("ENDMOTION", "ENDMOTION extra"), "ENDMOTION last"),
    (("EXPANSIONS 1", "EXPANSIONS 99999999"), "an expansion count the file can hold"),
])
def test_motion_errors(tmp_path, change, match):
    (tmp_path / "m.txt").write_text(FORMATS_EXAMPLE.replace(*change))
    with pytest.raises(FormatError, match=match):
        motion.read(tmp_path / "m.txt")


def test_formats_example_reads(tmp_path):
    (tmp_path / "m.txt").write_text(FORMATS_EXAMPLE)
    _, _, (e,) = motion.read(tmp_path / "m.txt")
    assert e.segment == 5 and np.allclose(e.coefficients, [12.0, 35.1, -80.2, 140.0])


def test_angle_csv_round_trip(tmp_path):
    t = np.arange(5) / 120
    table = np.array([[1.0, np.nan], [2, 3], [4, 5], [6, 7], [8, 9.5]])
    motion.write_angles_csv(tmp_path / "a.csv", t, ["Hips:0", "Hips:1"], table)
    tt, cols, back = motion.read_angles_csv(tmp_path / "a.csv")
    assert cols == ["Hips:0", "Hips:1"] and np.allclose(tt, t, atol=1e-6)
    assert np.allclose(back, table, equal_nan=True)


def test_windows_inside_gaps_are_skipped_and_counted():
    t = np.arange(0, 3, 1 / 120)
    v = 40 * np.sin(1.3 * t)
    v[110:250] = np.nan                         # 0.92-2.08 s: the windows from 1.0 to 2.0 s are empty
    skipped = []
    reports = taylor.windows(t, v, 0.5, order=3, skipped=skipped)
    middle = (t[109] + t[250]) / 2              # a gap that long breaks the windows across its middle
    assert skipped == [(1.0, pytest.approx(middle)), (pytest.approx(middle), 2.0)]
    assert [round(r.expansion.start, 2) for r in reports] == [0.0, 0.5, 2.0, 2.5]
    assert all(r.residual < 0.05 for r in reports)


def _bezier(p0, p1, p2, p3, s):
    """Points (N, 2) of the cubic Bezier with control points (2,) at parameters s (N,)."""
    s = s[:, None]
    return (1 - s) ** 3 * p0 + 3 * (1 - s) ** 2 * s * p1 + 3 * (1 - s) * s ** 2 * p2 + s ** 3 * p3


@pytest.mark.parametrize("order", [0, 1, 2, 3])
def test_a_cubic_window_is_one_exact_bezier_segment(order):
    rng = np.random.default_rng(order)
    exp = taylor.Expansion(2, 1, 3.1, 3.0, 3.5, order, rng.normal(scale=[10, 50, 300, 2000][:order + 1]))
    frames = np.arange(361, 421)                 # t = (f - 1) / 120 from 3.0 s
    co, left, right = taylor.bezier_keys(exp, frames, fps=120.0, frame_at_zero=1.0)
    assert co[:, 0].tolist() == [361.0, 420.0]
    points = _bezier(co[0], right[0], left[1], co[1], np.linspace(0, 1, 101))
    assert np.allclose(np.diff(points[:, 0]), 59 / 100)        # time is linear in the parameter
    assert np.abs(points[:, 1] - exp((points[:, 0] - 1) / 120.0)).max() < 1e-9


def test_a_higher_order_window_keys_every_frame_with_value_and_slope():
    exp = taylor.Expansion(0, 0, 1.0, 0.9, 1.1, 5, np.array([5.0, -20.0, 300.0, 1e3, -4e4, 2e5]))
    frames = np.arange(109, 133)
    co, left, right = taylor.bezier_keys(exp, frames, fps=120.0, frame_at_zero=1.0)
    assert np.array_equal(co[:, 0], frames) and np.allclose(co[:, 1], exp((frames - 1) / 120.0))
    slope = exp.derivative((frames - 1) / 120.0, 1) / 120.0
    assert np.allclose((right[:, 1] - co[:, 1]) * 3, slope) and np.allclose((co[:, 1] - left[:, 1]) * 3, slope)
    mid = _bezier(co[3], right[3], left[4], co[4], np.array([0.5]))[0]
    assert abs(mid[1] - exp(np.array([(mid[0] - 1) / 120.0]))[0]) < 1e-6


def test_consecutive_windows_share_their_edge_and_the_later_owns_it():
    a = taylor.Expansion(0, 0, 0.25, 0.0, 0.5, 3, np.zeros(4))
    b = taylor.Expansion(0, 0, 0.75, 0.5, 1.0, 3, np.zeros(4))
    other = taylor.Expansion(0, 1, 0.25, 0.0, 0.5, 3, np.zeros(4))
    owned = taylor.owned_frames([a, b, other], fps=120.0, frame_at_zero=1.0)
    assert (owned[0][0], owned[0][-1]) == (1, 60) and (owned[1][0], owned[1][-1]) == (61, 121)
    assert (owned[2][0], owned[2][-1]) == (1, 61)


def test_windows_halve_where_the_expansion_misses_by_more_than_the_tolerance():
    """A path with a sharp turn at 0.8 s: fixed 0.5 s cubic windows miss it by over a degree; with a
    0.5 degree tolerance the windows around the turn halve until each misses by less, the others
    stay whole, and the windows still tile the take."""
    t = np.arange(0, 2.0, 1 / 120)
    v = 30 * np.abs(t - 0.8) + 5 * np.sin(3 * t)
    fixed = taylor.windows(t, v, 0.5, order=3)
    adapted = taylor.windows(t, v, 0.5, order=3, tolerance=0.5)
    assert max(r.worst for r in fixed) > 1.0
    assert max(r.worst for r in adapted) <= 0.5 or any(
        ((t >= r.expansion.start) & (t <= r.expansion.end)).sum() < 16 for r in adapted if r.worst > 0.5)
    assert [r.expansion.start for r in adapted][0] == 0.0 and adapted[-1].expansion.end == t[-1]
    assert all(a.expansion.end == b.expansion.start for a, b in zip(adapted, adapted[1:]))
    whole = [r for r in adapted if r.expansion.end - r.expansion.start == pytest.approx(0.5)]
    assert len(whole) >= 2 and len(adapted) > len(fixed)
    for r in adapted:
        inside = (t >= r.expansion.start) & (t <= r.expansion.end)
        assert r.worst == pytest.approx(float(np.abs(r.expansion(t[inside]) - v[inside]).max()))


def test_windows_break_where_a_channel_jumps_and_nowhere_a_joint_can_turn():
    """An Euler channel through gimbal lock steps 150 degrees between two frames: a window edge goes
    between them, so each side is one exact cubic; a channel turning at 2,000 deg/s (faster than
    any joint but a pitcher's elbow) is followed, not broken."""
    t = np.arange(0, 2.0, 1 / 120)
    step = t > 1.13
    v = 0.5 * t ** 3 - 2 * t + 150.0 * step - 3.0 * step * t ** 2
    breaks = taylor.breaks(t, v, t[0], t[-1])
    assert breaks == [pytest.approx((t[~step][-1] + t[step][0]) / 2)]
    reports = taylor.windows(t, v, 0.5, order=3)
    assert all(not (r.expansion.start < breaks[0] < r.expansion.end) for r in reports)
    assert any(r.expansion.end == breaks[0] for r in reports) and any(r.expansion.start == breaks[0] for r in reports)
    assert all(a.expansion.end == b.expansion.start for a, b in zip(reports, reports[1:]))
    assert min(r.expansion.end - r.expansion.start for r in reports) >= 0.5 / 4
    assert max(r.worst for r in reports) < 1e-6
    fast = 2000.0 * t - 400 * t ** 2
    assert taylor.breaks(t, fast, t[0], t[-1]) == []


def test_no_window_spans_a_long_gap():
    """Values missing for 0.6 s between two motions no cubic joins: an edge goes across the gap, so
    each side is fitted alone (exactly); a gap shorter than MAX_FILL_SECONDS is fitted across."""
    from core import tolerances as tol
    t = np.arange(0, 2.0, 1 / 120)
    v = np.where(t < 1.0, 10 * t, 80 - 40 * t + 5 * t ** 2)
    gappy = np.where((t > 0.7) & (t < 1.3), np.nan, v)
    edge = taylor.breaks(t, gappy, t[0], t[-1])
    assert len(edge) == 1 and 0.7 < edge[0] < 1.3
    reports = taylor.windows(t, gappy, 0.5, order=3)
    assert all(not (r.expansion.start < edge[0] < r.expansion.end) for r in reports)
    assert max(r.worst for r in reports) < 1e-6
    short = np.where((t > 0.95) & (t < 0.95 + tol.MAX_FILL_SECONDS / 2), np.nan, v)
    assert taylor.breaks(t, short, t[0], t[-1]) == []
