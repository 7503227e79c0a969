"""Tests of app.stats.averaging against independent computations (stdlib, scipy.stats, MC)."""

from __future__ import annotations

import math
import statistics

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from app.stats.averaging import (
    confidence_curves,
    confidence_half_interval,
    half_interval_with_floor,
    mean_confidence_interval,
    normal_quantile_two_sided,
    platforms_required,
    platforms_required_with_floor,
    running_statistics,
    values_since_last_realignment,
)


@pytest.mark.parametrize("gamma", [0.5, 0.9, 0.95, 0.99, 0.999])
def test_quantile_matches_stdlib(gamma: float) -> None:
    expected = statistics.NormalDist().inv_cdf(0.5 + gamma / 2)
    assert normal_quantile_two_sided(gamma) == pytest.approx(expected, rel=1e-12)


def test_eq_6_6() -> None:
    r = platforms_required(8.5, 8.5, 0.95)
    c = statistics.NormalDist().inv_cdf(0.975)
    assert r.c == pytest.approx(c, rel=1e-12)
    assert r.platforms_exact == pytest.approx(c * c, rel=1e-12)
    assert r.platforms == 4


@settings(max_examples=200, deadline=None)
@given(sigma=st.floats(0.01, 100.0), k=st.floats(0.01, 100.0), gamma=st.floats(0.01, 0.999))
def test_platforms_is_the_smallest_sufficient_count(sigma: float, k: float, gamma: float) -> None:
    r = platforms_required(sigma, k, gamma)
    assert r.platforms >= 1
    assert r.platforms == max(1, math.ceil(r.platforms_exact * (1 - 1e-9)))
    # the half-interval with the returned count meets k (to rounding); one fewer does not
    assert confidence_half_interval(sigma, r.platforms, gamma) <= k * (1 + 1e-9)
    if r.platforms > 1:
        assert confidence_half_interval(sigma, r.platforms - 1, gamma) > k


def test_exact_integer_is_not_rounded_up() -> None:
    c = normal_quantile_two_sided(0.95)
    assert platforms_required(2.0 * 8.5 / c, 8.5, 0.95).platforms == 4


def test_coverage_of_the_normal_interval_by_monte_carlo() -> None:
    rng = np.random.default_rng(11)
    sigma, n, gamma, trials = 8.5, 4, 0.95, 40_000
    k = confidence_half_interval(sigma, n, gamma)
    means = rng.normal(3.0, sigma, (trials, n)).mean(axis=1)
    covered = np.mean(np.abs(means - 3.0) <= k)
    assert abs(covered - gamma) < 5 * math.sqrt(gamma * (1 - gamma) / trials)


def test_half_interval_vectorised_and_validated() -> None:
    ks = confidence_half_interval(8.5, np.array([1, 4, 16, 64]), 0.95)
    assert isinstance(ks, np.ndarray) and ks.shape == (4,)
    np.testing.assert_allclose(ks * np.sqrt([1, 4, 16, 64]), 8.5 * 1.959963984540054, rtol=1e-12)
    grid = confidence_half_interval(8.5, [[1, 2], [3, 4]], 0.9)
    assert isinstance(grid, np.ndarray) and grid.shape == (2, 2)
    assert isinstance(confidence_half_interval(8.5, 4, 0.95), float)
    for bad in (0, -1, 2.5, math.nan):
        with pytest.raises(ValueError, match="platforms"):
            confidence_half_interval(8.5, [1, bad], 0.95)
    for gamma in (0.0, 1.0, -0.1, math.nan):
        with pytest.raises(ValueError, match="confidence"):
            confidence_half_interval(8.5, 1, gamma)


def test_confidence_curves() -> None:
    n = np.array([1, 2, 5, 10, 100, 1000])
    curves = confidence_curves(8.5, n)
    assert curves.half_interval_arcmin.shape == (4, n.size)
    assert curves.confidences == (0.9, 0.95, 0.99, 0.999)
    # decreasing in n along a row, increasing in γ down a column
    assert np.all(np.diff(curves.half_interval_arcmin, axis=1) < 0)
    assert np.all(np.diff(curves.half_interval_arcmin, axis=0) > 0)
    for row, gamma in zip(curves.half_interval_arcmin, curves.confidences, strict=True):
        np.testing.assert_allclose(row, confidence_half_interval(8.5, n, gamma), rtol=1e-14)
    with pytest.raises(ValueError, match="confidences"):
        confidence_curves(8.5, n, confidences=())


# ----------------------------------------------------------------------------- Student t


@settings(max_examples=100, deadline=None)
@given(
    values=st.lists(st.floats(-1e3, 1e3), min_size=2, max_size=40),
    gamma=st.floats(0.5, 0.999),
)
def test_mean_interval_matches_scipy_stats(values: list[float], gamma: float) -> None:
    r = mean_confidence_interval(values, gamma)
    n = len(values)
    assert r.n == n
    assert r.mean == pytest.approx(statistics.fmean(values), abs=1e-9)
    assert r.std == pytest.approx(statistics.stdev(values), rel=1e-9, abs=1e-9)
    assert r.std is not None and r.half_width is not None
    expected = stats.t.ppf(0.5 + gamma / 2, n - 1) * r.std / math.sqrt(n)
    assert r.half_width == pytest.approx(expected, rel=1e-9, abs=1e-12)
    assert r.low is not None and r.high is not None and r.mean is not None
    assert r.low <= r.mean <= r.high


@pytest.mark.parametrize("n", [2, 3, 5, 16])
def test_student_interval_coverage_by_monte_carlo(n: int) -> None:
    rng = np.random.default_rng(100 + n)
    trials, gamma = 20_000, 0.95
    data = rng.normal(-2.0, 8.5, (trials, n))
    covered = 0
    for row in data:
        r = mean_confidence_interval(row, gamma)
        assert r.low is not None and r.high is not None
        covered += r.low <= -2.0 <= r.high
    assert abs(covered / trials - gamma) < 5 * math.sqrt(gamma * (1 - gamma) / trials)


def test_mean_interval_small_samples() -> None:
    empty = mean_confidence_interval([])
    assert (empty.n, empty.mean, empty.std, empty.half_width) == (0, None, None, None)
    assert empty.low is None and empty.high is None
    one = mean_confidence_interval([2.5], 0.9)
    assert (one.n, one.mean, one.std, one.half_width, one.confidence) == (1, 2.5, None, None, 0.9)
    with pytest.raises(ValueError, match="finite"):
        mean_confidence_interval([1.0, math.inf])
    with pytest.raises(ValueError, match="real"):
        mean_confidence_interval(["a", "b"])


@settings(max_examples=60, deadline=None)
@given(values=st.lists(st.floats(-500, 500), min_size=1, max_size=30))
def test_running_statistics_equal_prefix_intervals(values: list[float]) -> None:
    r = running_statistics(values)
    assert r.n.tolist() == list(range(1, len(values) + 1))
    assert math.isnan(r.std_arcmin[0]) and math.isnan(r.half_width_arcmin[0])
    for i in range(len(values)):
        prefix = mean_confidence_interval(values[: i + 1])
        assert r.mean_arcmin[i] == pytest.approx(prefix.mean, abs=1e-9)
        if i >= 1:
            assert r.std_arcmin[i] == pytest.approx(prefix.std, rel=1e-7, abs=1e-7)
            assert r.half_width_arcmin[i] == pytest.approx(prefix.half_width, rel=1e-7, abs=1e-7)


def test_running_statistics_empty_and_stable() -> None:
    assert running_statistics([]).n.size == 0
    big = 1e9 + np.array([1.0, 2.0, 3.0])
    r = running_statistics(big)
    assert r.std_arcmin[-1] == pytest.approx(1.0, rel=1e-9)


def test_values_since_last_realignment() -> None:
    values = [5.0, 6.0, 1.0, -1.0, 0.5]
    assert values_since_last_realignment(values, []).tolist() == values
    assert values_since_last_realignment(values, [2, 4]).tolist() == [0.5]
    assert values_since_last_realignment(values, [4, 2]).tolist() == [0.5]
    assert values_since_last_realignment(values, [5]).size == 0
    with pytest.raises(ValueError, match="realignment_after"):
        values_since_last_realignment(values, [6])
    with pytest.raises(ValueError, match="realignment_after"):
        values_since_last_realignment(values, [-1])


# ----------------------------------------------------------------------------- fixed floor


def test_floor_by_monte_carlo() -> None:
    rng = np.random.default_rng(5)
    sr, sf, n, gamma, trials = 6.0, 6.0, 4, 0.95, 40_000
    fixed = rng.normal(0.0, sf, trials)  # one site / readout device per trial
    table_error = fixed + rng.normal(0.0, sr, (trials, n)).mean(axis=1)
    k = float(half_interval_with_floor(sr, sf, n, gamma).half_interval_arcmin[0])
    covered = np.mean(np.abs(table_error) <= k)
    assert abs(covered - gamma) < 5 * math.sqrt(gamma * (1 - gamma) / trials)


def test_floor_limits() -> None:
    r = half_interval_with_floor(6.0, 1.0, [1, 10, 10_000, 10**12], 0.95)
    c = normal_quantile_two_sided(0.95)
    assert r.floor_arcmin == pytest.approx(c * 1.0)
    assert r.half_interval_arcmin[-1] == pytest.approx(r.floor_arcmin, rel=1e-9)
    assert np.all(r.half_interval_arcmin >= r.floor_arcmin)
    assert np.all(r.half_interval_arcmin >= r.random_half_interval_arcmin)
    no_floor = half_interval_with_floor(8.5, 0.0, [1, 4], 0.95)
    np.testing.assert_allclose(
        no_floor.half_interval_arcmin, confidence_half_interval(8.5, [1, 4], 0.95), rtol=1e-14
    )


def test_platforms_required_with_floor() -> None:
    plain = platforms_required(8.5, 3.0, 0.95)
    assert platforms_required_with_floor(8.5, 0.0, 3.0, 0.95) == plain
    r = platforms_required_with_floor(6.0, 1.0, 4.0, 0.95)
    k = half_interval_with_floor(6.0, 1.0, [r.platforms - 1, r.platforms], 0.95)
    assert k.half_interval_arcmin[1] <= 4.0 < k.half_interval_arcmin[0]
    with pytest.raises(ValueError, match="floor"):
        platforms_required_with_floor(6.0, 3.0, 5.0, 0.95)


@pytest.mark.parametrize(
    ("args", "name"),
    [
        ((0.0, 1.0, 0.95), "platform_sigma_arcmin"),
        ((8.5, 0.0, 0.95), "half_interval_arcmin"),
        ((8.5, 1.0, 1.0), "confidence"),
        ((8.5, math.inf, 0.95), "half_interval_arcmin"),
    ],
)
def test_platforms_required_invalid(args: tuple[float, float, float], name: str) -> None:
    with pytest.raises(ValueError, match=name):
        platforms_required(*args)
