"""Tests of the packed splines and tables (acausal.simulate.splines)."""

from __future__ import annotations

import sys
from pathlib import Path

import numba
import numpy as np
import pytest
from scipy.interpolate import CubicSpline

REPOSITORY = Path(__file__).resolve().parents[1]
if str(REPOSITORY) not in sys.path:
    sys.path.insert(0, str(REPOSITORY))

from acausal.simulate.splines import (  # noqa: E402
    KIND_CUBIC_SPLINE,
    pack_spline,
    pack_table,
    pack_tables,
    spline_value,
    table_value,
)


@numba.njit(cache=True)
def evaluate_spline(tab, offset, times, order):
    result = np.empty(times.shape[0])
    for k in range(times.shape[0]):
        result[k] = spline_value(tab, offset, times[k], order)
    return result


@numba.njit(cache=True)
def evaluate_table(tab, offset, points, order):
    result = np.empty(points.shape[0])
    for k in range(points.shape[0]):
        result[k] = table_value(tab, offset, points[k], order)
    return result


def road_samples(count=200, seed=3):
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.5e-3, 1.5e-3, count))  # irregular, about 1 kHz
    values = np.cumsum(rng.normal(0.0, 1e-3, count))  # a random road profile in m
    return times, values


@pytest.mark.parametrize("order", [0, 1, 2, 3])
def test_spline_matches_scipy_with_derivatives(order):
    times, values = road_samples()
    reference = CubicSpline(times, values, bc_type="not-a-knot")
    tab, offsets = pack_tables([pack_table([0.0, 1.0], [0.0, 1.0]), pack_spline(times, values)])
    rng = np.random.default_rng(order)
    points = np.concatenate([rng.uniform(times[0], times[-1], 2000), times])
    got = evaluate_spline(tab, offsets[1], points, order)
    expected = reference(points, order)
    scale = np.abs(expected).max()
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-11 * scale)


def test_spline_is_c2_and_interpolates():
    times, values = road_samples(50)
    tab, offsets = pack_tables([pack_spline(times, values)])
    np.testing.assert_allclose(evaluate_spline(tab, 0, times, 0), values, rtol=0, atol=1e-15)
    inner = times[1:-1]
    for order in (0, 1, 2):
        left = evaluate_spline(tab, 0, inner * (1 - 1e-13), order)
        right = evaluate_spline(tab, 0, inner * (1 + 1e-13), order)
        scale = np.abs(evaluate_spline(tab, 0, times, order)).max()
        assert np.abs(left - right).max() < 1e-6 * scale


def test_spline_holds_end_values_outside_the_data():
    times = np.array([1.0, 2.0, 3.5, 4.0])
    values = np.array([0.3, -1.0, 2.0, 5.0])
    tab = pack_spline(times, values)
    before = np.array([-10.0, 0.0, 1.0 - 1e-12])
    after = np.array([4.0 + 1e-12, 7.0, 1e9])
    np.testing.assert_array_equal(evaluate_spline(tab, 0, before, 0), 0.3)
    np.testing.assert_array_equal(evaluate_spline(tab, 0, after, 0), 5.0)
    for order in (1, 2, 3, 4):
        np.testing.assert_array_equal(evaluate_spline(tab, 0, before, order), 0.0)
        np.testing.assert_array_equal(evaluate_spline(tab, 0, after, order), 0.0)
    # At the end points themselves the spline (and its derivatives) is evaluated.
    reference = CubicSpline(times, values)
    assert spline_value(tab, 0, 4.0, 1) == pytest.approx(reference(4.0, 1))
    assert spline_value(tab, 0, 1.0, 0) == pytest.approx(0.3)


def test_spline_orders_beyond_three_are_zero():
    times, values = road_samples(20)
    tab = pack_spline(times, values)
    points = np.linspace(times[0], times[-1], 50)
    np.testing.assert_array_equal(evaluate_spline(tab, 0, points, 4), 0.0)
    np.testing.assert_array_equal(evaluate_spline(tab, 0, points, 9), 0.0)


def test_two_and_three_samples():
    tab = pack_spline([0.0, 2.0], [1.0, 5.0])  # a straight line
    assert spline_value(tab, 0, 0.5, 0) == pytest.approx(2.0)
    assert spline_value(tab, 0, 0.5, 1) == pytest.approx(2.0)
    assert spline_value(tab, 0, 0.5, 2) == pytest.approx(0.0, abs=1e-12)
    tab = pack_spline([0.0, 1.0, 2.0], [0.0, 1.0, 4.0])  # the parabola t^2
    assert spline_value(tab, 0, 1.5, 0) == pytest.approx(2.25)
    assert spline_value(tab, 0, 1.5, 2) == pytest.approx(2.0)


def test_table_matches_numpy_interp():
    x_points = np.array([-2.0, -0.5, 0.0, 1.0, 3.0])
    y_points = np.array([4.0, 0.25, 0.0, 1.0, 9.0])
    tab, offsets = pack_tables(
        [pack_spline([0.0, 1.0], [0.0, 1.0]), pack_table(x_points, y_points)]
    )
    points = np.linspace(-4.0, 5.0, 1001)
    values = evaluate_table(tab, offsets[1], points, 0)
    np.testing.assert_allclose(values, np.interp(points, x_points, y_points), rtol=1e-14)
    slopes = evaluate_table(tab, offsets[1], points, 1)
    inside = (points >= x_points[0]) & (points <= x_points[-1])
    interval = np.clip(np.searchsorted(x_points, points[inside], side="right") - 1, 0, 3)
    expected = np.diff(y_points)[interval] / np.diff(x_points)[interval]
    np.testing.assert_allclose(slopes[inside], expected, rtol=1e-14)
    np.testing.assert_array_equal(slopes[~inside], 0.0)
    np.testing.assert_array_equal(evaluate_table(tab, offsets[1], points, 2), 0.0)


def test_wrong_kind_gives_nan():
    tab, offsets = pack_tables([pack_spline([0.0, 1.0], [0.0, 1.0]), pack_table([0, 1], [0, 1])])
    assert tab[offsets[0]] == KIND_CUBIC_SPLINE
    assert np.isnan(table_value(tab, offsets[0], 0.5, 0))
    assert np.isnan(spline_value(tab, offsets[1], 0.5, 0))


def test_pack_tables_layout():
    first = pack_spline([0.0, 1.0, 2.0], [0.0, 1.0, 0.0])
    second = pack_table([0.0, 1.0], [2.0, 3.0])
    tab, offsets = pack_tables([first, second])
    assert tab.dtype == np.float64 and tab.flags.c_contiguous
    assert offsets.dtype == np.int64
    assert list(offsets) == [0, first.size]
    assert tab.size == first.size + second.size
    empty, no_offsets = pack_tables([])
    assert empty.size == 0 and no_offsets.size == 0


@pytest.mark.parametrize(
    "times, values, message",
    [
        ([0.0], [1.0], "at least 2"),
        ([0.0, 1.0], [1.0], "one value per point"),
        ([0.0, 1.0, 1.0], [1.0, 2.0, 3.0], "increase strictly"),
        ([0.0, np.nan], [1.0, 2.0], "NaN"),
    ],
)
def test_bad_samples_are_rejected(times, values, message):
    with pytest.raises(ValueError, match=message):
        pack_spline(times, values)
    with pytest.raises(ValueError, match=message):
        pack_table(times, values)
