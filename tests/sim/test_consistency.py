"""Physical consistency of the bench, each against an independent computation (issue §4).

Closed forms of :mod:`app.physics` (error budget 5.18–5.64, Earth-rate errors 5.1–5.10,
readout combination 6.3–6.4) and Monte Carlo; never typed-in digits.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from app.physics.budget import error_budget
from app.physics.earth import earth_model
from app.physics.loops import ErrorSources, design_loop_gains
from app.physics.units import ARCMIN_RAD, ARCSEC_RAD, DEG_PER_H_RAD_S, DEG_RAD
from app.sim import Bench, BenchConfig
from app.sim.expected import table_azimuth_sigma
from app.sim.instruments import DVM, SPIRIT_LEVEL
from app.sim.platform import PLATFORM_MODELS
from app.stats.gauss_markov import (
    slope_average_variance,
    trim_residual_std,
)
from tests.sim.helpers import Driver, in_spec_serial, validate_platform

SPEC = PLATFORM_MODELS["LN-12"]
EARTH = earth_model()
GAINS = design_loop_gains(EARTH)
OMEGA_DEG_PER_H = EARTH.earth_rate_rad_s / DEG_PER_H_RAD_S


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_reversal_recovers_true_bias_within_dvm_resolution(seed: int) -> None:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=seed))
    d("mount_platform", model="LN-12", serial=in_spec_serial(d.bench))
    d("set_mode", mode="manual")
    resolution_g = DVM.resolution_v / SPEC.accel_volts_per_g
    for axis in ("north", "east", "vertical"):
        up = d("read_accelerometer", axis=axis, orientation="up")["volts"]
        down = d("read_accelerometer", axis=axis, orientation="down")["volts"]
        estimate_g = (up + down) / 2.0 / SPEC.accel_volts_per_g  # sum = 2 A_B (VI.A.1)
        true_g = d.bench.truth()["accel_bias_g"][axis]
        assert abs(estimate_g - true_g) <= resolution_g
        assert abs(up - down) / 2.0 / SPEC.accel_volts_per_g == pytest.approx(1.0, abs=1e-3)


def _aligned(seed: int, align_s: float = 4 * 3600.0) -> Driver:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=seed))
    heading = d("read_compass")["heading_deg"]
    d("rotate_barrel", degrees=-((heading + 180.0) % 360.0 - 180.0))
    d("mount_platform", model="LN-12", serial=in_spec_serial(d.bench))
    d("align", duration_s=align_s)
    return d


@pytest.mark.parametrize("seed", [5, 6, 7])
def test_north_drift_run_recovers_true_drift_within_earth_rate_coupling(seed: int) -> None:
    d = _aligned(seed)
    d("navigate")
    truth = d.bench.truth()
    psi = truth["platform"]["attitude_error"]["azimuth_arcmin"] * ARCMIN_RAD
    dphi = truth["latitude_error_arcmin"] * ARCMIN_RAD
    lam = truth["platform"]["gyro_misalignment_arcsec"]["north"]
    la, le = lam["lambda_a"] * ARCSEC_RAD, lam["lambda_e"] * ARCSEC_RAD
    phi = truth["true_latitude_deg"] * DEG_RAD
    c, s = math.cos(phi), math.sin(phi)
    # Bound of the Earth-rate terms the run also measures (5.2, 5.3, 5.7, 5.8), °/h.
    bound = OMEGA_DEG_PER_H * (
        psi**2 / 2 * c
        + dphi**2 / 2 * c
        + abs(dphi) * s
        + la**2 / 2 * c
        + le**2 / 2 * c
        + abs(le) * s
    )
    r = d("drift_run", gyro="north", duration_s=900.0)
    true = truth["gyro_drift_deg_per_h"]["north"]
    # Plus what the chart itself can resolve: noise and threshold steps over the run.
    n = len(r["samples"]["time_s"])
    slope_sigma = 2e-6 * math.sqrt(12.0 / n) / 900.0
    chart = 5 * slope_sigma / (SPEC.accel_volts_per_g) / (DEG_PER_H_RAD_S)
    # Plus the short-term drift's wander: the truth is the drift at the run's start, the
    # slope its parabolic-weighted average over the run (4σ of their difference).
    wander = trim_residual_std(
        SPEC.gyro_short_term_sigma_rad_s[0], SPEC.short_term_drift_correlation_time_s, 900.0, 0.0
    )
    assert wander > 10 * chart * DEG_PER_H_RAD_S  # the wander, not the chart, limits the run
    limit = bound + chart + 4 * wander / DEG_PER_H_RAD_S + 1e-4
    assert abs(r["drift_estimate_deg_per_h"] - true) <= limit


@pytest.fixture
def quiet_gyros(monkeypatch: pytest.MonkeyPatch) -> None:
    """Units without short-term drift: the loops see constant inputs (the closed forms)."""
    quiet = dataclasses.replace(SPEC, gyro_short_term_sigma_rad_s=(0.0, 0.0, 0.0))
    monkeypatch.setitem(PLATFORM_MODELS, "LN-12", quiet)


def _budget_terms(truth: dict, azimuth_rad: float) -> tuple[float, float, float]:
    """Closed-form steady state (5.18–5.64) of the unit's true errors, per-gyro λ."""
    p = truth["platform"]
    g_n = 9.80665
    bias = truth["accel_bias_g"]
    drift = {k: v * DEG_PER_H_RAD_S for k, v in truth["gyro_drift_deg_per_h"].items()}
    lam = {
        k: {kk: vv * ARCSEC_RAD for kk, vv in v.items()}
        for k, v in p["gyro_misalignment_arcsec"].items()
    }
    dphi = truth["latitude_error_arcmin"] * ARCMIN_RAD
    lat = truth["true_latitude_deg"]
    common = {
        "accel_bias_north_m_s2": bias["north"] * g_n,
        "accel_bias_east_m_s2": bias["east"] * g_n,
        "gyro_drift_north_rad_s": drift["north"],
        "gyro_drift_east_rad_s": drift["east"],
        "gyro_drift_azimuth_rad_s": drift["azimuth"],
    }
    north = error_budget(
        lat,
        ErrorSources(
            **common,
            latitude_error_rad=dphi,
            lambda_a_rad=lam["north"]["lambda_a"],
            lambda_e_rad=lam["north"]["lambda_e"],
            initial_azimuth_rad=azimuth_rad,
        ),
        GAINS,
    )
    east = error_budget(
        lat,
        ErrorSources(lambda_a_rad=lam["east"]["lambda_a"], lambda_n_rad=lam["east"]["lambda_n"]),
        GAINS,
    )
    az = error_budget(
        lat,
        ErrorSources(
            **common,
            latitude_error_rad=dphi,
            lambda_e_rad=lam["azimuth"]["lambda_e"],
            lambda_n_rad=lam["azimuth"]["lambda_n"],
        ),
        GAINS,
    )
    theta_n = sum(north.level_north_south.terms_arcsec.values())
    theta_e = sum(az.level_east_west.terms_arcsec.values())
    t_east, t_az = east.azimuth.terms_arcmin, az.azimuth.terms_arcmin
    psi = (
        t_az["east_gyro_drift"]
        + t_az["azimuth_gyro_drift"]
        + t_az["latitude_error"]
        + t_az["interaxis_coupling_azimuth_gyro_lambda_n"]
        + t_az["interaxis_coupling_azimuth_gyro_lambda_e"]
        + t_east["interaxis_coupling_east_gyro_lambda_n"]
        + t_east["interaxis_coupling_east_gyro_lambda_a"]
    )
    return theta_n, theta_e, psi


@pytest.mark.parametrize("seed", [8, 9, 10])
@pytest.mark.usefixtures("quiet_gyros")
def test_gyrocompass_alignment_ends_at_error_budget_steady_state(seed: int) -> None:
    d = _aligned(seed, align_s=8 * 3600.0)
    truth = d.bench.truth()
    att = truth["platform"]["attitude_error"]
    theta_n, theta_e, psi = _budget_terms(truth, att["azimuth_arcmin"] * ARCMIN_RAD)
    assert abs(psi) > 1.0  # an untrimmed unit: minutes of arc of steady-state error
    assert att["azimuth_arcmin"] == pytest.approx(psi, abs=1e-3)
    assert att["level_north_south_arcsec"] == pytest.approx(theta_n, abs=1e-3)
    assert att["level_east_west_arcsec"] == pytest.approx(theta_e, abs=1e-3)


@pytest.mark.usefixtures("quiet_gyros")
def test_east_gyro_test_after_slew_is_insensitive_to_azimuth_error() -> None:
    """Thesis 6.1–6.2: unslewed the east run sees ψ Ω cos φ, slewed only ψ²/2 Ω cos φ."""
    d = Driver(BenchConfig(latitude_deg=40.0, seed=12))
    heading = d("read_compass")["heading_deg"]
    d("rotate_barrel", degrees=-((heading + 180.0) % 360.0 - 180.0) + 1.0)  # ≈ 1° off
    d("mount_platform", model="LN-12", serial=in_spec_serial(d.bench))
    d("align", duration_s=120.0)  # levels (τ = 10 s); ψ barely starts to gyrocompass
    d("navigate")
    t = d.bench.truth()
    psi = t["platform"]["attitude_error"]["azimuth_arcmin"] * ARCMIN_RAD
    assert 0.5 * DEG_RAD < abs(psi) < 3 * DEG_RAD
    true_e = t["gyro_drift_deg_per_h"]["east"]
    true_az = t["gyro_drift_deg_per_h"]["azimuth"]
    phi = t["true_latitude_deg"] * DEG_RAD
    duration = 600.0
    unslewed = d("drift_run", gyro="east", duration_s=duration)["drift_estimate_deg_per_h"]
    # 5.1/6.2 with ψ at the middle of the run (ψ drifts at ε_AZ meanwhile).
    psi_mid = psi + true_az * DEG_PER_H_RAD_S * duration / 2
    expected_coupling = psi_mid * OMEGA_DEG_PER_H * math.cos(phi)
    assert unslewed - true_e == pytest.approx(expected_coupling, rel=0.05)
    d("slew_azimuth", degrees=90)
    t = d.bench.truth()
    psi = t["platform"]["attitude_error"]["azimuth_arcmin"] * ARCMIN_RAD
    lam = t["platform"]["gyro_misalignment_arcsec"]["east"]
    dphi = t["latitude_error_arcmin"] * ARCMIN_RAD
    psi_term = OMEGA_DEG_PER_H * (abs(psi) + 0.01 * DEG_RAD) ** 2 / 2 * math.cos(phi)  # 6.1
    bound = psi_term + OMEGA_DEG_PER_H * (
        abs(dphi) * math.sin(phi)
        + dphi**2 / 2
        + (abs(lam["lambda_n"]) + abs(lam["lambda_a"])) * ARCSEC_RAD  # 5.7–5.8, over-bound
    )
    slewed = d("drift_run", gyro="east", duration_s=duration)["drift_estimate_deg_per_h"]
    assert abs(slewed - t["gyro_drift_deg_per_h"]["east"]) <= bound + 1e-4
    assert abs(expected_coupling) > 30 * psi_term  # 6.2 vs 6.1: two orders of magnitude


@pytest.mark.parametrize("seed", [21, 22, 23])
def test_spirit_level_reversal_recovers_base_tilt(seed: int) -> None:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=seed))
    r = {az: d("read_spirit_level", azimuth_deg=az)["divisions"] for az in (0, 180, 90, 270)}
    div = SPIRIT_LEVEL.division_rad
    along_0 = (r[0] - r[180]) / 2.0 * div  # rise along the platen's 0° line
    along_90 = (r[90] - r[270]) / 2.0 * div
    truth = d.bench.truth()
    h = truth["table_azimuth_misalignment_arcmin"] * ARCMIN_RAD
    # rise(h) = θ_E cos h − θ_N sin h (table.screw_tilt_rad); solve the 2×2 system.
    a = np.array([[-math.sin(h), math.cos(h)], [-math.cos(h), -math.sin(h)]])
    theta_n, theta_e = np.linalg.solve(a, [along_0, along_90]) / ARCSEC_RAD
    tol = 2.0 * SPIRIT_LEVEL.resolution_div * 5.0 + 4 * SPIRIT_LEVEL.noise_sigma_div * 5.0
    lev = truth["table_level_error_arcsec"]
    assert theta_n == pytest.approx(lev["north_south"], abs=tol)
    assert theta_e == pytest.approx(lev["east_west"], abs=tol)
    vial = (r[0] + r[180] + r[90] + r[270]) / 4.0
    assert vial == pytest.approx(truth["spirit_level_vial_zero_div"], abs=0.3)


def _validated(seed: int, device: str) -> Driver:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=seed, readout_device=device))
    validate_platform(d, in_spec_serial(d.bench))
    return d


def _final_difference_angle(d: Driver, *, shut_down: bool) -> float:
    """Re-align (after a shut-down, thesis VI.B, or without one), navigate, read azimuth."""
    if shut_down:
        d("set_mode", mode="caged")  # shut down and re-align (thesis VI.B)
    d("align", duration_s=3 * 3600.0)
    d("navigate")
    reading = d("read_synchros")["azimuth_arcmin"]
    return float(reading - d.bench.truth()["table_azimuth_misalignment_arcmin"])


MC_BENCHES = 300
"""Validated benches of the σ_x Monte Carlo (per readout device)."""


def _both_procedures(seed: int, device: str) -> tuple[float, float]:
    """One validated unit, forked: (thesis: shut down and re-aligned, re-aligned without)."""
    d = _validated(seed, device)
    fork = Driver(d.config)
    fork.bench = Bench.from_snapshot(d.config, d.bench.to_snapshot())
    fork.sequence = d.sequence
    return _final_difference_angle(d, shut_down=True), _final_difference_angle(
        fork, shut_down=False
    )


_DIFFERENCE_ANGLES: dict[str, np.ndarray] = {}


def difference_angles(device: str) -> np.ndarray:
    """The (thesis, skipped) difference angles of MC_BENCHES validated units on ``device``,
    drawn once per process (each device's tests share an xdist worker: :data:`ON_SYNCHRO`)."""
    if device not in _DIFFERENCE_ANGLES:
        if device == "synchro_bridge":
            pairs = [_both_procedures(50_000 + i, device) for i in range(MC_BENCHES)]
        else:  # only the thesis procedure is compared on the angle indicator
            pairs = [
                (_final_difference_angle(_validated(50_000 + i, device), shut_down=True), math.nan)
                for i in range(MC_BENCHES)
            ]
        _DIFFERENCE_ANGLES[device] = np.array(pairs)
    return _DIFFERENCE_ANGLES[device]


def _predicted_sigma_x_arcmin(device: str) -> float:
    """σ_x from the drift model's statistics, the budget 5.55–5.64 and the readout 6.3–6.4.

    :func:`app.sim.expected.table_azimuth_sigma`: the final run's fresh short-term drift
    process through the gyrocompass loop, the trims' residual (the last 600 s drift run's
    wander), the other sources at their spec 1σ, pickoff, device and mounting.
    """
    return table_azimuth_sigma(device, drift_run_s=600.0).total_arcmin


#: The tests of each device's :func:`difference_angles` on one pytest-xdist worker, so each
#: Monte Carlo (the suite's largest) is drawn once, and the two devices' on two workers at once.
ON_SYNCHRO = pytest.mark.xdist_group("sigma_x_synchro_bridge")
ON_INDICATOR = pytest.mark.xdist_group("sigma_x_angle_indicator")


@pytest.mark.parametrize(
    "device",
    [
        pytest.param("synchro_bridge", marks=ON_SYNCHRO),
        pytest.param("angle_indicator", marks=ON_INDICATOR),
    ],
)
def test_table_azimuth_misalignment_spread_emerges_from_the_draws(device: str) -> None:
    """DESIGN §3 "Where σ_x comes from": Monte Carlo over validated units vs closed forms."""
    e = difference_angles(device)[:, 0]
    n = e.size
    predicted = _predicted_sigma_x_arcmin(device)
    sigma = float(e.std(ddof=1))
    assert sigma == pytest.approx(predicted, rel=4.0 / math.sqrt(2 * n))
    assert abs(float(e.mean())) < 4.0 * predicted / math.sqrt(n)


@ON_SYNCHRO
def test_skipping_the_shut_down_is_not_more_accurate_than_the_thesis_procedure() -> None:
    """VI.B: "shut down and re-aligned"; skipping it must not make the table more accurate.

    Each validated unit is forked: one copy shut down and re-aligned (the thesis), the other
    re-aligned in the run it was trimmed in. The trims are hours old by the final alignment,
    aged to the stationary spread either way (:func:`app.stats.gauss_markov.trim_residual_std`),
    so both read the same σ_x; the test is one-sided on the paired difference of the squared
    difference angles, with its Monte Carlo standard error, and the skipped procedure's σ_x
    is also the closed form's.
    """
    t, k = difference_angles("synchro_bridge").T
    n = t.size
    diff = k**2 - t**2
    se = float(diff.std(ddof=1)) / math.sqrt(n)
    assert float(diff.mean()) > -4.0 * se
    predicted = _predicted_sigma_x_arcmin("synchro_bridge")
    assert float(k.std(ddof=1)) == pytest.approx(predicted, rel=4.0 / math.sqrt(2 * n))
    # and the trims have aged: 3 h after the last drift run, m(a) − b has its stationary spread
    corr = SPEC.short_term_drift_correlation_time_s
    sigma = SPEC.gyro_short_term_sigma_rad_s[1]
    aged = trim_residual_std(sigma, corr, 600.0, 600.0 + 3 * 3600.0)
    stationary = math.sqrt(sigma**2 + slope_average_variance(sigma, corr, 600.0))
    assert aged == pytest.approx(stationary, rel=1e-6)
