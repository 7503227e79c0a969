"""The VII.A acceptance-test analyses against independent computations (scipy rotations,
exact Gauss–Hermite moments) and the thesis's own numbers (arcsin(0.5003) = 30° 1.2′)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from scipy.stats import chi2

from app.physics.units import ARCMIN_RAD, DEG_PER_H_RAD_S, DEG_RAD
from app.stats.gauss_markov import footnote_process, window_average_covariance
from app.stats.platform_tests import (
    AccelReading,
    SynchroPoint,
    accel_scale_factor_test,
    expected_gimbal_angles_deg,
    expected_specific_force_g,
    gyro_drift_test,
    quadratic_form_sf,
    short_term_drift_test,
    synchro_linearity_test,
    synchro_null_test,
)

OMEGA = 7.292115e-5

LEVEL = {"wander_std_error_deg_per_h": 0.0, "table_tilt_deg": 0.0}
"""A level table and no wander: the Earth-rate terms alone."""


def _table(tilt_deg: float, az_deg: float) -> Rotation:
    """Case → world (NED) for the documented table: tilt −T about east, then A about down."""
    return Rotation.from_rotvec([0.0, -tilt_deg * DEG_RAD, 0.0]) * Rotation.from_rotvec(
        [0.0, 0.0, az_deg * DEG_RAD]
    )


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_expected_readings_are_gravity_rotated_into_the_case(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for tilt, az in zip(rng.uniform(0, 90, 20), rng.uniform(-360, 360, 20), strict=True):
        # each accelerometer reads its input axis · up (case north, case east, case up)
        axes = _table(tilt, az).apply([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])
        direct = axes @ np.array([0.0, 0.0, -1.0])
        assert expected_specific_force_g(tilt, az) == pytest.approx(direct, abs=1e-14)
        yaw, pitch, roll = _table(tilt, az).as_euler("ZYX", degrees=True)
        got = expected_gimbal_angles_deg(tilt, az)
        assert got == pytest.approx((yaw, roll, pitch), abs=1e-9)


def test_thesis_expected_values_and_tolerance_angle() -> None:
    n, _, v = expected_specific_force_g(30.0, 0.0)
    assert n == pytest.approx(-math.sin(30 * DEG_RAD)) and v == pytest.approx(
        math.sin(60 * DEG_RAD)
    )
    # VII.A.2: a reading off by the 0.0003 g limit is what a level error of arcsin(0.5003) − 30°
    # (printed 30° 1.2′) does; the analysis fails a reading taken 1.3′ off and passes 1.1′.
    limit = 3e-4
    step = (math.degrees(math.asin(0.5 + limit)) - 30.0) * 60.0
    assert round(step, 1) == 1.2
    for off_arcmin, verdict in ((1.1, "pass"), (1.3, "fail")):
        reading = -math.sin((30.0 + off_arcmin / 60.0) * DEG_RAD)
        r = accel_scale_factor_test([AccelReading("north", 30.0, 0.0, reading)], limit)
        assert r.readings[0].verdict == verdict
        assert r.axes[0].scale_factor_error is None  # one input: no slope


@pytest.mark.parametrize("seed", [4, 5])
def test_scale_factor_and_bias_recovered_from_noiseless_readings(seed: int) -> None:
    rng = np.random.default_rng(seed)
    k = rng.normal(0, 4e-4, 3)
    b = rng.normal(0, 1e-5, 3)
    readings = []
    for tilt in (30.0, 60.0):
        for az in (0.0, 90.0, 180.0, 270.0):
            f = expected_specific_force_g(tilt, az)
            readings += [
                AccelReading(a, tilt, az, (1 + k[i]) * (f[i] + b[i]))
                for i, a in enumerate(("north", "east", "vertical"))
            ]
    r = accel_scale_factor_test(readings, 3e-4)
    for i, axis in enumerate(r.axes):
        assert axis.scale_factor_error == pytest.approx(k[i], abs=1e-12)
        assert axis.bias_g == pytest.approx(b[i], abs=1e-12)
        assert axis.readings == 8
        worst = max(abs(x.deviation_g) for x in r.readings if x.axis == axis.axis)
        assert axis.max_abs_deviation_g == worst
        ok = worst <= 3e-4 and abs(k[i]) <= 3e-4
        assert axis.verdict == ("pass" if ok else "fail")


def test_scale_factor_verdict_catches_what_the_30_degree_readings_alone_pass() -> None:
    """k = 4e-4: ±0.5 g readings are off by 2e-4 g (< 3e-4) but k × 1 g is not."""
    k = 4e-4
    rs = [AccelReading("north", 30.0, a, (1 + k) * s * 0.5) for a, s in ((0.0, -1), (180.0, 1))]
    r = accel_scale_factor_test(rs, 3e-4)
    assert all(x.verdict == "pass" for x in r.readings)
    assert r.axes[0].scale_factor_error_g == pytest.approx(k)
    assert r.axes[0].verdict == "fail" and r.verdict == "fail"


def test_scale_factor_test_rejects_bad_input() -> None:
    with pytest.raises(ValueError, match="at least one"):
        accel_scale_factor_test([], 3e-4)
    with pytest.raises(ValueError, match=r"readings\[0\]\.axis"):
        accel_scale_factor_test([AccelReading("up", 30.0, 0.0, 0.5)], 3e-4)
    with pytest.raises(ValueError, match="limit_g"):
        accel_scale_factor_test([AccelReading("north", 30.0, 0.0, 0.5)], 0.0)


def test_synchro_null_wraps_and_judges_each_channel() -> None:
    r = synchro_null_test(21600.0 - 3.0, -12.0, 12.5, 17.0, 12.0)
    assert [c.errors_arcmin[0] for c in r.channels] == pytest.approx([-3.0, -12.0, 12.5])
    assert [c.verdict for c in r.channels] == ["pass", "pass", "fail"]
    assert [c.limit_arcmin for c in r.channels] == [17.0, 12.0, 12.0]
    with pytest.raises(ValueError, match="level_limit_arcmin"):
        synchro_null_test(0.0, 0.0, 0.0, 17.0, -1.0)


def test_synchro_linearity_against_a_rotated_case() -> None:
    """Readings made by scipy for a case carrying a 3′ offset and 1′ first harmonic."""
    pts = []
    for tilt, az in (
        (0.0, 0.0),
        (0.0, 90.0),
        (0.0, 180.0),
        (0.0, 270.0),
        (30.0, 0.0),
        (30.0, 90.0),
    ):
        yaw, pitch, roll = _table(tilt, az).as_euler("ZYX", degrees=True)
        err = 3.0 + math.sin(math.radians(yaw))
        pts.append(SynchroPoint(tilt, az, yaw * 60.0 + err, roll * 60.0, pitch * 60.0 - 0.5))
    r = synchro_linearity_test(pts, 17.0, 12.0)
    az, ns, ew = r.channels
    expected = [
        3.0 + math.sin(math.radians(_table(t, a).as_euler("ZYX", degrees=True)[0]))
        for t, a in ((0, 0), (0, 90), (0, 180), (0, 270), (30, 0), (30, 90))
    ]
    assert az.errors_arcmin == pytest.approx(expected, abs=1e-9)
    assert az.spread_arcmin == pytest.approx(2.0, abs=1e-9)
    assert ns.max_abs_error_arcmin == pytest.approx(0.0, abs=1e-9)
    assert ew.errors_arcmin == pytest.approx([-0.5] * 6, abs=1e-9)
    assert r.verdict == "pass"
    assert synchro_linearity_test(pts, 3.5, 12.0).verdict == "fail"


def test_drift_test_earth_rate_terms_match_the_physics() -> None:
    """6.1–6.2 as app.physics.loops evaluates them (its + sign of 5.2)."""
    from app.physics.earth import earth_model
    from app.physics.loops import ErrorSources, earth_rate_errors

    lat, psi_arcmin = 40.0, 25.0
    e = earth_rate_errors(
        lat, ErrorSources(initial_azimuth_rad=psi_arcmin * ARCMIN_RAD), earth_model()
    )
    # table at 0°, pickoff −ψ: the platform is ψ east of north
    east = gyro_drift_test("east", 0.0, 0.0, 0.0, 0.0, -psi_arcmin, None, lat, 0.02, 8.5, **LEVEL)
    north = gyro_drift_test("north", 0.0, 0.0, 0.0, 0.0, -psi_arcmin, None, lat, 0.02, 8.5, **LEVEL)
    slewed = gyro_drift_test(
        "east", 0.0, 0.0, 90.0, 0.0, -5400.0 - psi_arcmin, None, lat, 0.02, 8.5, **LEVEL
    )
    az = gyro_drift_test("azimuth", 0.01, 0.0, 0.0, 0.0, -psi_arcmin, None, lat, 0.03, 8.5, **LEVEL)
    assert east.heading_error_arcmin == pytest.approx(psi_arcmin)
    assert slewed.heading_error_arcmin == pytest.approx(psi_arcmin)
    assert east.earth_rate_deg_per_h * DEG_PER_H_RAD_S == pytest.approx(
        e.east_from_initial_azimuth_rad_s
    )
    assert north.earth_rate_deg_per_h * DEG_PER_H_RAD_S == pytest.approx(
        e.north_from_initial_azimuth_rad_s
    )
    assert slewed.earth_rate_deg_per_h == pytest.approx(-north.earth_rate_deg_per_h)
    assert az.earth_rate_deg_per_h == 0.0 and az.drift_deg_per_h == 0.01
    # 6.2: one degree of azimuth error gives ψ Ω cos φ into the east gyro
    one = gyro_drift_test("east", 0.0, 0.0, 0.0, 0.0, -60.0, None, lat, 0.02, 8.5, **LEVEL)
    assert one.earth_rate_deg_per_h == pytest.approx(
        DEG_RAD * OMEGA * math.cos(lat * DEG_RAD) / DEG_PER_H_RAD_S
    )


@pytest.mark.parametrize("psi_arcmin", [0.0, 10.0, 60.0])
def test_drift_test_uncertainty_is_the_exact_sd_of_the_quadratic_term(psi_arcmin: float) -> None:
    """Gauss–Hermite quadrature (exact for a quartic) of (ψ + e)²/2, e ~ N(0, σ²)."""
    sigma_arcmin, lat = 8.5, 40.0
    r = gyro_drift_test(
        "north", 0.0, 0.0, 0.0, 0.0, -psi_arcmin, None, lat, 0.02, sigma_arcmin, **LEVEL
    )
    x, w = np.polynomial.hermite_e.hermegauss(8)
    w = w / w.sum()
    psi, sigma = psi_arcmin * ARCMIN_RAD, sigma_arcmin * ARCMIN_RAD
    vals = 0.5 * (psi + sigma * x) ** 2 * OMEGA * math.cos(lat * DEG_RAD) / DEG_PER_H_RAD_S
    sd = math.sqrt(float(w @ vals**2) - float(w @ vals) ** 2)
    assert r.earth_rate_uncertainty_deg_per_h == pytest.approx(sd, rel=1e-9)
    assert r.drift_std_error_deg_per_h == pytest.approx(sd, rel=1e-9)


def test_drift_test_averages_the_pickoff_and_judges() -> None:
    r = gyro_drift_test("north", -0.015, 0.002, 0.0, 0.0, 21599.0, 1.0, 40.0, 0.02, 8.5, **LEVEL)
    assert r.heading_error_arcmin == pytest.approx(0.0, abs=1e-9)  # −1′ and +1′ across the wrap
    assert r.verdict == "pass" and r.earth_rate_negligible and r.note == ""
    east = gyro_drift_test("east", 0.0, 0.0, 0.0, 0.0, -10.0, None, 40.0, 0.02, 8.5, **LEVEL)
    assert "slew the platform 90°" in east.note
    far = gyro_drift_test("north", 0.0, 0.0, 0.0, 0.0, -300.0, None, 40.0, 0.02, 8.5, **LEVEL)
    assert not far.earth_rate_negligible and "align the table in azimuth" in far.note
    assert "300′" in far.note
    assert gyro_drift_test(
        "north", 0.025, 0.0, 0.0, 0.0, 0.0, None, 40.0, 0.02, 8.5, **LEVEL
    ).verdict == ("fail")
    with pytest.raises(ValueError, match="north gyro"):
        gyro_drift_test("north", 0.0, 0.0, 90.0, 0.0, 0.0, None, 40.0, 0.02, 8.5, **LEVEL)
    with pytest.raises(ValueError, match="gyro must be"):
        gyro_drift_test("up", 0.0, 0.0, 0.0, 0.0, 0.0, None, 40.0, 0.02, 8.5, **LEVEL)
    with pytest.raises(ValueError, match="slewed_deg must be 0 or 90"):
        gyro_drift_test("east", 0.0, 0.0, 45.0, 0.0, 0.0, None, 40.0, 0.02, 8.5, **LEVEL)


# -- short-term drift: Table II's footnote measurement -------------------------------------------


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_short_term_drift_figure_is_the_sample_standard_deviation(seed: int) -> None:
    """Table II footnote: the standard deviation of 5 consecutive readings (n − 1 divisor)."""
    readings = np.random.default_rng(seed).normal(0.01, 0.03, 5)
    r = short_term_drift_test(list(readings), 0.02)
    mean = sum(readings) / 5
    direct = math.sqrt(sum((x - mean) ** 2 for x in readings) / 4)
    assert r.std_deg_per_h == pytest.approx(direct, rel=1e-12)
    assert r.mean_deg_per_h == pytest.approx(mean, rel=1e-12)
    assert r.exceeds_table_ii is (direct > 0.02)
    assert r.verdict == ("pass" if direct <= r.critical_std_deg_per_h else "fail")
    assert r.readings_deg_per_h == tuple(readings)


@pytest.mark.parametrize("k", [1, 2, 3, 4, 5])
@pytest.mark.parametrize("x", [0.05, 0.7, 2.0, 6.0, 20.0])
def test_quadratic_form_with_equal_weights_is_chi_square(k: int, x: float) -> None:
    assert quadratic_form_sf([2.5] * k, 2.5 * x) == pytest.approx(chi2.sf(x, k), abs=1e-8)


def test_quadratic_form_with_unequal_weights_against_a_seeded_monte_carlo() -> None:
    lam = np.array([1.0, 0.35, 0.08, 0.01])
    n = 200_000
    q = (np.random.default_rng(5).standard_normal((n, lam.size)) ** 2) @ lam
    for x in (0.1, 0.6, 1.5, 4.0, 8.0):
        p = float(np.mean(q > x))
        se = math.sqrt(p * (1 - p) / n)
        assert quadratic_form_sf(lam, x) == pytest.approx(p, abs=4 * se + 1e-12), x


def test_a_gyro_at_table_ii_is_rejected_at_the_stated_rate() -> None:
    """Readings drawn as window averages of the Gauss–Markov process that reads Table II on
    average (multivariate normal, its covariance in closed form): the share beyond the
    critical figure is ``false_reject``, and about half read more than Table II itself."""
    limit, window, n_readings = 0.02, 720.0, 5
    sigma, corr = footnote_process(limit, window, n_readings)
    cov = window_average_covariance(sigma, corr, window, n_readings)
    draws = np.random.default_rng(11).multivariate_normal(np.full(5, 0.1), cov, size=100_000)
    s = draws.std(axis=1, ddof=1)
    r = short_term_drift_test([0.0, 0.01, 0.0, 0.01, 0.0], limit, window, false_reject=0.05)
    beyond = float(np.mean(s > r.critical_std_deg_per_h))
    se = math.sqrt(0.05 * 0.95 / s.size)
    assert beyond == pytest.approx(0.05, abs=4 * se)
    at_limit = short_term_drift_test([0.0, limit * math.sqrt(5), 0.0, 0.0, 0.0], limit)
    assert at_limit.std_deg_per_h == pytest.approx(limit)
    p = float(np.mean(s >= limit))
    assert at_limit.p_value == pytest.approx(p, abs=4 * math.sqrt(p * (1 - p) / s.size))
    assert 0.4 < p < 0.6  # Table II's figure is the expected reading, not a bound


def test_an_unstable_gyro_fails_and_a_stable_one_passes() -> None:
    steady = short_term_drift_test([0.010, 0.015, 0.012, 0.009, 0.014], 0.02)
    wild = short_term_drift_test([0.10, -0.05, 0.12, 0.0, -0.08], 0.02)
    assert steady.verdict == "pass" and not steady.exceeds_table_ii
    assert wild.verdict == "fail" and wild.exceeds_table_ii and wild.p_value < wild.false_reject


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"readings_deg_per_h": [0.01]}, "readings_deg_per_h"),
        ({"readings_deg_per_h": [0.01, math.nan]}, "readings_deg_per_h[1]"),
        ({"limit_deg_per_h": 0.0}, "limit_deg_per_h"),
        ({"window_s": -1.0}, "window_s"),
        ({"false_reject": 1.0}, "false_reject"),
    ],
)
def test_short_term_drift_test_names_the_bad_argument(kwargs: dict, field: str) -> None:
    args = {"readings_deg_per_h": [0.01, 0.02, 0.0], "limit_deg_per_h": 0.02, **kwargs}
    with pytest.raises(ValueError, match=re.escape(field)):
        short_term_drift_test(**args)
