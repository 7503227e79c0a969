"""The Gauss–Markov drift statistics against a Monte Carlo of the process itself.

The reference simulation is independent of :mod:`app.stats.gauss_markov`: the exact AR(1)
recursion of the process on a fine grid (Δt ≪ T), window averages and integrals by the
trapezoid rule. Every tolerance is a multiple of the Monte Carlo's own standard error.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from app.stats.gauss_markov import (
    FOOTNOTE_READINGS,
    FOOTNOTE_WINDOW_S,
    expected_sample_std,
    expected_sample_variance,
    filtered_stationary_covariance,
    footnote_expected_std,
    footnote_process,
    gauss_markov_step,
    run_length_for_resolution,
    slope_average_variance,
    trim_residual_std,
    window_average_covariance,
)

SIGMA = 0.03
CORR = 577.0
DT = 2.0


def _paths(rng: np.random.Generator, paths: int, duration_s: float) -> np.ndarray:
    """Stationary process samples at t = 0, Δt, …: shape (paths, samples)."""
    n = round(duration_s / DT) + 1
    phi = math.exp(-DT / CORR)
    q = SIGMA * math.sqrt(1.0 - phi * phi)
    e = q * rng.standard_normal((paths, n))
    e[:, 0] = SIGMA * rng.standard_normal(paths)
    return signal.lfilter([1.0], [1.0, -phi], e, axis=1)


def _trapezoid_means(x: np.ndarray, per_window: int, windows: int) -> np.ndarray:
    out = np.empty((x.shape[0], windows))
    for k in range(windows):
        seg = x[:, k * per_window : (k + 1) * per_window + 1]
        out[:, k] = (seg[:, 1:] + seg[:, :-1]).mean(axis=1) / 2.0
    return out


@pytest.fixture(scope="module")
def footnote_readings() -> np.ndarray:
    rng = np.random.default_rng(8)
    x = _paths(rng, 3000, FOOTNOTE_WINDOW_S * FOOTNOTE_READINGS)
    return _trapezoid_means(x, int(FOOTNOTE_WINDOW_S / DT), FOOTNOTE_READINGS)


def test_window_average_covariance_matches_monte_carlo(footnote_readings: np.ndarray) -> None:
    c = window_average_covariance(SIGMA, CORR, FOOTNOTE_WINDOW_S, FOOTNOTE_READINGS)
    mc = np.cov(footnote_readings, rowvar=False)
    n = footnote_readings.shape[0]
    for i, j in ((0, 0), (2, 2), (0, 1), (1, 3), (0, 4)):
        se = math.sqrt((c[i, i] * c[j, j] + c[i, j] ** 2) / n)
        assert mc[i, j] == pytest.approx(c[i, j], abs=4 * se)
    assert c[0, 1] > c[0, 2] > c[0, 3] > 0.0  # correlation decays over the hour


def test_expected_sample_std_and_variance_match_monte_carlo(
    footnote_readings: np.ndarray,
) -> None:
    c = window_average_covariance(SIGMA, CORR, FOOTNOTE_WINDOW_S, FOOTNOTE_READINGS)
    s = footnote_readings.std(axis=1, ddof=1)
    n = s.size
    assert float(s.mean()) == pytest.approx(expected_sample_std(c), abs=4 * s.std() / n**0.5)
    s2 = s**2
    assert float(s2.mean()) == pytest.approx(expected_sample_variance(c), abs=4 * s2.std() / n**0.5)
    assert footnote_expected_std(SIGMA, CORR) == pytest.approx(expected_sample_std(c))


def test_footnote_process_is_the_least_variance_process_reading_the_figure() -> None:
    sigma, corr = footnote_process(0.02)
    assert footnote_expected_std(sigma, corr) == pytest.approx(0.02, rel=1e-9)
    for factor in (0.5, 0.8, 1.25, 2.0):  # any other T needs a larger σ for the same reading
        assert footnote_expected_std(sigma, corr * factor) < 0.02
    # the figure scales with σ; T does not depend on it
    assert footnote_process(0.03) == pytest.approx((sigma * 1.5, corr), rel=1e-9)


def test_drift_run_slope_and_aged_trim_match_monte_carlo() -> None:
    rng = np.random.default_rng(9)
    run, later = 600.0, 1800.0
    x = _paths(rng, 4000, run + later)
    n_run = int(run / DT) + 1
    t = np.arange(n_run) * DT
    # θ(t) = ∫ m: the trapezoid integral; the chart's least-squares slope of θ
    theta = np.concatenate(
        [np.zeros((x.shape[0], 1)), np.cumsum((x[:, 1:n_run] + x[:, : n_run - 1]) * DT / 2, 1)],
        axis=1,
    )
    tc = t - t.mean()
    b = theta @ tc / float(tc @ tc)
    n = b.size
    var = slope_average_variance(SIGMA, CORR, run)
    assert float(b.var()) == pytest.approx(var, abs=4 * var * math.sqrt(2.0 / n))
    for age in (0.0, run / 2, run + later):
        resid = x[:, round(age / DT)] - b
        expected = trim_residual_std(SIGMA, CORR, run, age)
        assert float(resid.std()) == pytest.approx(expected, rel=4 * math.sqrt(0.5 / n))
    assert trim_residual_std(SIGMA, CORR, run, run / 2) < trim_residual_std(
        SIGMA, CORR, run, run + later
    )


def test_gauss_markov_step_is_exact_in_distribution() -> None:
    rng = np.random.default_rng(10)
    n = 100_000
    for h in (30.0, 600.0):
        m0 = SIGMA * rng.standard_normal(n)
        r = gauss_markov_step(m0, np.full(n, SIGMA), CORR, h, rng.standard_normal((1, n, 2)))
        end, avg = r.end[0], r.average[0]
        phi = math.exp(-h / CORR)
        var_avg = window_average_covariance(SIGMA, CORR, h, 1)[0, 0]
        cov_avg_m0 = SIGMA**2 * CORR * (1 - phi) / h
        se = SIGMA**2 * math.sqrt(2.0 / n)
        assert float(end.var()) == pytest.approx(SIGMA**2, abs=4 * se)
        assert float(np.mean(end * m0)) == pytest.approx(SIGMA**2 * phi, abs=4 * se)
        assert float(avg.var()) == pytest.approx(var_avg, abs=4 * se)
        assert float(np.mean(avg * m0)) == pytest.approx(cov_avg_m0, abs=4 * se)
        assert float(np.mean(avg * end)) == pytest.approx(cov_avg_m0, abs=4 * se)  # symmetry
    # equal and unequal steps give the same recursion
    z = rng.standard_normal((4, 3, 2))
    a = gauss_markov_step([0.1, 0.0, -0.1], [1.0, 2.0, 3.0], CORR, 50.0, z)
    b = gauss_markov_step([0.1, 0.0, -0.1], [1.0, 2.0, 3.0], CORR, np.full(4, 50.0), z)
    assert np.allclose(a.end, b.end) and np.allclose(a.average, b.average)


@pytest.mark.parametrize(("tau", "corr"), [(1.0, 1.0), (900.0, 577.0), (10.0, 577.0)])
def test_filtered_stationary_covariance_of_a_first_order_lag(tau: float, corr: float) -> None:
    """x' = −x/τ + m: Var x = σ² τ² T / (T + τ) (the double integral of the two exponentials)."""
    p = filtered_stationary_covariance(np.array([[-1.0 / tau]]), np.array([1.0]), 2.0, corr)
    assert p[0, 0] == pytest.approx(4.0 * tau**2 * corr / (corr + tau), rel=1e-10)
    assert p[1, 1] == pytest.approx(4.0, rel=1e-10)


def test_bad_arguments_name_the_field() -> None:
    with pytest.raises(ValueError, match="correlation_time_s"):
        window_average_covariance(1.0, 0.0, 1.0, 2)
    with pytest.raises(ValueError, match="cov"):
        expected_sample_std([[1.0]])
    with pytest.raises(ValueError, match="footnote_std"):
        footnote_process(-1.0)
    with pytest.raises(ValueError, match="normals"):
        gauss_markov_step([0.0], [1.0], 1.0, 1.0, np.zeros((2, 2, 2)))


def test_run_length_for_resolution_is_where_the_slope_spread_reaches_it() -> None:
    run = run_length_for_resolution(SIGMA, CORR, SIGMA / 4)
    assert run is not None
    assert math.sqrt(slope_average_variance(SIGMA, CORR, run)) == pytest.approx(SIGMA / 4)
    assert math.sqrt(slope_average_variance(SIGMA, CORR, 0.9 * run)) > SIGMA / 4
    assert run_length_for_resolution(SIGMA, CORR, SIGMA) == 0.0
    assert run_length_for_resolution(SIGMA, CORR, SIGMA / 1000, max_run_s=3600.0) is None
    # long against T the spread falls as 1/√L: twice finer needs four times longer
    long = run_length_for_resolution(SIGMA, CORR, SIGMA / 8, max_run_s=2e5)
    assert long is not None and long / run == pytest.approx(4.0, rel=0.1)
