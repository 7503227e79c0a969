"""Physical consistency of the bench, each against an independent computation (issue §4).

Closed forms of :mod:`app.physics` (error budget 5.18–5.64, Earth-rate errors 5.1–5.10,
readout combination 6.3–6.4) and Monte Carlo; never typed-in digits.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.physics.budget import error_budget
from app.physics.earth import earth_model
from app.physics.loops import ErrorSources, design_loop_gains
from app.physics.readout import readout_error_budget
from app.physics.units import ARCMIN_RAD, ARCSEC_RAD, DEG_PER_H_RAD_S, DEG_RAD
from app.sim import BenchConfig
from app.sim.instruments import DVM, READOUT_DEVICES, SPIRIT_LEVEL
from app.sim.platform import PLATFORM_MODELS
from app.sim.table import TABLE_MODELS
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
    assert abs(r["drift_estimate_deg_per_h"] - true) <= bound + chart + 1e-4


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
def test_gyrocompass_alignment_ends_at_error_budget_steady_state(seed: int) -> None:
    d = _aligned(seed, align_s=8 * 3600.0)
    truth = d.bench.truth()
    att = truth["platform"]["attitude_error"]
    theta_n, theta_e, psi = _budget_terms(truth, att["azimuth_arcmin"] * ARCMIN_RAD)
    assert abs(psi) > 1.0  # an untrimmed unit: minutes of arc of steady-state error
    assert att["azimuth_arcmin"] == pytest.approx(psi, abs=1e-3)
    assert att["level_north_south_arcsec"] == pytest.approx(theta_n, abs=1e-3)
    assert att["level_east_west_arcsec"] == pytest.approx(theta_e, abs=1e-3)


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


def _difference_angle(seed: int, device: str) -> float:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=seed, readout_device=device))
    validate_platform(d, in_spec_serial(d.bench))
    d("set_mode", mode="caged")  # shut down and re-align (thesis VI.B)
    d("align", duration_s=3 * 3600.0)
    d("navigate")
    reading = d("read_synchros")["azimuth_arcmin"]
    return float(reading - d.bench.truth()["table_azimuth_misalignment_arcmin"])


def _predicted_sigma_x_arcmin(device: str) -> float:
    """σ_x from the closed forms: budget 5.55–5.64 + readout 6.3–6.4, spec 1σ values.

    The drifts acting in the re-aligned run are the run's short-term drift minus the previous
    run's, which the trim removed: √2 × the Table II short-term σ.
    """
    st = [x * math.sqrt(2.0) for x in SPEC.gyro_short_term_sigma_rad_s]
    sources = ErrorSources(
        accel_bias_north_m_s2=SPEC.accel_bias_run_sigma_m_s2 * math.sqrt(2.0),
        accel_bias_east_m_s2=SPEC.accel_bias_run_sigma_m_s2 * math.sqrt(2.0),
        gyro_drift_north_rad_s=st[0],
        gyro_drift_east_rad_s=st[1],
        gyro_drift_azimuth_rad_s=st[2],
        latitude_error_rad=ARCMIN_RAD,
        lambda_a_rad=SPEC.gyro_misalignment_sigma_rad,
        lambda_n_rad=SPEC.gyro_misalignment_sigma_rad * math.sqrt(2.0),  # two gyros' λ_n
        lambda_e_rad=SPEC.gyro_misalignment_sigma_rad,
    )
    budget = error_budget(40.0, sources, GAINS)
    mounting_sigma_arcsec = TABLE_MODELS["PI-2"].mounting_repeatability_rad / ARCSEC_RAD / 3**0.5
    readout = readout_error_budget(
        budget,
        device,
        pickoff_synchro_arcmin=SPEC.pickoff_sigma_rad / ARCMIN_RAD,
        readout_device_arcmin=READOUT_DEVICES[device].sigma_rad / ARCMIN_RAD,
        mounting_repeatability_arcsec=mounting_sigma_arcsec,
    )
    return readout.azimuth.total_arcmin


@pytest.mark.parametrize("device", ["synchro_bridge", "angle_indicator"])
def test_table_azimuth_misalignment_spread_emerges_from_the_draws(device: str) -> None:
    """DESIGN §3 "Where σ_x comes from": Monte Carlo over validated units vs closed forms."""
    n = 300
    e = np.array([_difference_angle(50_000 + i, device) for i in range(n)])
    predicted = _predicted_sigma_x_arcmin(device)
    sigma = float(e.std(ddof=1))
    assert sigma == pytest.approx(predicted, rel=4.0 / math.sqrt(2 * n))
    assert abs(float(e.mean())) < 4.0 * predicted / math.sqrt(n)
