"""Drift-run slope fit (thesis VI.A.2) against scipy/numpy and a Monte Carlo of its error."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from app.physics.units import DEG_PER_H_RAD_S
from app.stats import DriftFit, fit_drift


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_fit_matches_linregress_and_polyfit_covariance(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 400))
    t = np.sort(rng.uniform(0.0, 900.0, n))
    v = 3e-3 - 4e-7 * t + rng.normal(0.0, 2e-6, n) + 1e-11 * (t - 450.0) ** 2
    k = float(rng.choice([-4.9475, 57.29578]))
    fit = fit_drift(t, v, scale_v_per_rad=k)
    ref = stats.linregress(t, v)
    assert fit.slope_v_per_s == pytest.approx(ref.slope, rel=1e-10)
    assert fit.intercept_v == pytest.approx(ref.intercept, rel=1e-9, abs=1e-15)
    assert fit.slope_std_error_v_per_s == pytest.approx(ref.stderr, rel=1e-8)
    coeffs, cov = np.polyfit(t, v, 1, cov=True)
    assert fit.slope_v_per_s == pytest.approx(coeffs[0], rel=1e-9)
    assert fit.slope_std_error_v_per_s == pytest.approx(math.sqrt(cov[0, 0]), rel=1e-8)
    resid = v - np.polyval(coeffs, t)
    assert fit.residual_sigma_v == pytest.approx(math.sqrt(resid @ resid / (n - 2)), rel=1e-8)
    assert fit.samples == n
    # the system scale factor: volts per radian → rad/s → °/h (1 °/h = π/180/3600 rad/s)
    per_h = math.pi / 180.0 / 3600.0
    assert pytest.approx(per_h, rel=1e-15) == DEG_PER_H_RAD_S
    assert fit.drift_rad_s == pytest.approx(ref.slope / k, rel=1e-10)
    assert fit.drift_deg_per_h == pytest.approx(ref.slope / k / per_h, rel=1e-10)
    assert fit.drift_std_error_rad_s == pytest.approx(ref.stderr / abs(k), rel=1e-8)
    assert fit.drift_std_error_deg_per_h == pytest.approx(ref.stderr / abs(k) / per_h, rel=1e-8)
    assert fit.drift_std_error_deg_per_h > 0.0


def test_standard_error_matches_the_scatter_of_slopes_monte_carlo() -> None:
    rng = np.random.default_rng(2026)
    runs, n, sigma, true_slope, k = 3000, 40, 2e-6, 1.5e-8, -4.9475
    t = np.linspace(0.0, 600.0, n)
    fits = [fit_drift(t, true_slope * t + rng.normal(0.0, sigma, n), k) for _ in range(runs)]
    slopes = np.array([f.slope_v_per_s for f in fits])
    errors = np.array([f.slope_std_error_v_per_s for f in fits])
    scatter = float(slopes.std(ddof=1))
    # unbiased slope; the scatter equals σ/√S_tt and the RMS standard error equals it too
    assert abs(float(slopes.mean()) - true_slope) < 4 * scatter / math.sqrt(runs)
    expected = sigma / math.sqrt(float(((t - t.mean()) ** 2).sum()))
    assert scatter == pytest.approx(expected, rel=4 / math.sqrt(2 * runs))
    assert math.sqrt(float((errors**2).mean())) == pytest.approx(
        scatter, rel=4 / math.sqrt(2 * runs)
    )
    # and slope ± t(0.975, n−2)·SE covers the true slope 95 % of the time
    q = stats.t.ppf(0.975, n - 2)
    covered = float(np.mean(np.abs(slopes - true_slope) <= q * errors))
    assert covered == pytest.approx(0.95, abs=4 * math.sqrt(0.95 * 0.05 / runs))


def test_a_perfect_line_has_zero_error_and_the_result_is_frozen() -> None:
    fit = fit_drift([0.0, 10.0, 20.0], [1.0, 1.5, 2.0], scale_v_per_rad=0.5)
    assert fit.slope_v_per_s == pytest.approx(0.05)
    assert fit.slope_std_error_v_per_s == pytest.approx(0.0, abs=1e-15)
    assert fit.drift_rad_s == pytest.approx(0.1)
    assert isinstance(fit, DriftFit)
    with pytest.raises(AttributeError):
        fit.slope_v_per_s = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("t", "v", "k", "match"),
    [
        ([0.0, 1.0], [0.0, 1.0], 1.0, "at least 3 samples"),
        ([0.0, 1.0, 2.0], [0.0, 1.0], 1.0, "equal length"),
        ([1.0, 1.0, 1.0], [0.0, 1.0, 2.0], 1.0, "all equal"),
        ([0.0, 1.0, 2.0], [0.0, float("nan"), 2.0], 1.0, "finite"),
        ([0.0, 1.0, 2.0], [0.0, 1.0, 2.0], 0.0, "nonzero"),
        ([0.0, 1.0, 2.0], [0.0, 1.0, 2.0], float("inf"), "scale_v_per_rad must be finite"),
    ],
)
def test_bad_input_is_refused(t: list[float], v: list[float], k: float, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        fit_drift(t, v, scale_v_per_rad=k)
