"""Tests of app.physics.response: exact linear responses and the nonlinear model."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from app.physics.budget import error_budget
from app.physics.earth import earth_model
from app.physics.loops import (
    ErrorSources,
    LoopGains,
    design_loop_gains,
    east_west_gyrocompass_model,
    initial_states,
    loop_inputs,
    north_south_level_model,
)
from app.physics.response import (
    MAX_RESPONSE_SAMPLES,
    alignment_response,
    compare_rough_alignment,
    constant_input_response,
    power_orbit,
    time_grid,
)
from app.physics.units import ARCMIN_RAD, ARCSEC_RAD, DEG_PER_H_RAD_S, DEG_RAD

from .strategies import designed_gains, error_sources, general_gains, latitudes

# ---------------------------------------------------------------------------------------------
# Time grid
# ---------------------------------------------------------------------------------------------


def test_grid_first_and_last_sample() -> None:
    t = time_grid(7200.0, 1.0)
    assert t.size == 7201 and t[0] == 0.0 and t[-1] == 7200.0
    t = time_grid(10.0, 3.0)
    assert t.tolist() == [0.0, 3.0, 6.0, 9.0, 10.0]
    t = time_grid(1.0, 0.1)  # 1.0 / 0.1 is not exactly 10 in binary
    assert t.size == 11 and t[-1] == 1.0
    t = time_grid(100_000.0, 0.99999)  # a remainder far below 1e-9 of the duration
    assert t[-1] == 100_000.0 and np.max(np.diff(t)) <= 0.99999 * (1 + 1e-9)


@given(st.floats(1.0, 1e5), st.floats(0.01, 1e3))
def test_grid_property(duration: float, dt: float) -> None:
    if dt > duration or duration / dt > MAX_RESPONSE_SAMPLES - 2:
        return
    t = time_grid(duration, dt)
    assert t[0] == 0.0 and t[-1] == duration
    assert np.all(np.diff(t) > 0)
    assert np.all(np.diff(t) <= dt * (1 + 1e-9))


@pytest.mark.parametrize(
    ("duration", "dt", "match"),
    [
        (0.0, 1.0, "duration_s"),
        (-1.0, 1.0, "duration_s"),
        (10.0, 0.0, "sample_interval_s"),
        (10.0, math.nan, "sample_interval_s"),
        (10.0, 20.0, "must not exceed"),
        (200_000.0, 1.0, "at most 200000"),
    ],
)
def test_grid_validation(duration: float, dt: float, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        time_grid(duration, dt)


def test_sample_limit_is_inclusive() -> None:
    assert time_grid(199_999.0, 1.0).size == MAX_RESPONSE_SAMPLES


# ---------------------------------------------------------------------------------------------
# Exact linear propagation
# ---------------------------------------------------------------------------------------------


@given(st.integers(1, 70), st.integers(1, 4))
def test_power_orbit_equals_repeated_products(n: int, d: int) -> None:
    """Doubling gives the same orbit as multiplying by Φ one step at a time."""
    rng = np.random.default_rng(n * 10 + d)
    phi = np.eye(d) + 0.05 * rng.normal(size=(d, d))
    z = rng.normal(size=d)
    orbit = power_orbit(phi, z, n)
    assert orbit.shape == (n, d)
    for k in range(n):
        np.testing.assert_allclose(orbit[k], z, rtol=1e-11, atol=1e-13)
        z = phi @ z
    with pytest.raises(ValueError, match="n_samples"):
        power_orbit(phi, z, 0)


@given(st.integers(1, 3000), st.floats(0.01, 2.0), st.floats(-0.5, -0.01))
def test_constant_input_response_against_expm_per_sample(n: int, dt: float, lam: float) -> None:
    """A defective (Jordan block) matrix: compare with e^(A t_k) evaluated sample by sample."""
    a = np.array([[lam, 1.0, 0.0], [0.0, lam, 1.0], [0.0, 0.0, lam]])
    b = np.array([0.3, -0.2, 1.0])
    x0 = np.array([1.0, 2.0, -1.0])
    x = constant_input_response(a, b, x0, dt, n)
    xss = -np.linalg.solve(a, b)
    nilpotent = a - lam * np.eye(3)
    for k in sorted({0, min(1, n - 1), n // 3, n // 2, n - 1}):
        # x(t) = x_ss + e^(At)(x0 − x_ss); x_ss ~ 1/λ³ is large, so allow its rounding.
        # e^(At) of the Jordan block λI + N in closed form: e^(λt) (I + N t + N² t²/2).
        t = k * dt
        exp_at = math.exp(lam * t) * (np.eye(3) + nilpotent * t + nilpotent @ nilpotent * t**2 / 2)
        ref = xss + exp_at @ (x0 - xss)
        np.testing.assert_allclose(x[k], ref, rtol=0, atol=1e-12 * max(1.0, np.max(np.abs(xss))))
        # The augmented exponential evaluated once at t_k (no doubling).
        m = np.zeros((4, 4))
        m[:3, :3], m[:3, 3] = a, b
        ref2 = (expm(m * (k * dt)) @ np.append(x0, 1.0))[:3]
        np.testing.assert_allclose(x[k], ref2, rtol=0, atol=1e-11 * max(1.0, np.max(np.abs(ref2))))


def _ivp(a: np.ndarray, bu: np.ndarray, x0: np.ndarray, t: np.ndarray) -> np.ndarray:
    sol = solve_ivp(
        lambda _t, x: a @ x + bu,
        (0.0, t[-1]),
        x0,
        method="DOP853",
        t_eval=t,
        rtol=1e-12,
        atol=1e-18,
    )
    assert sol.success
    return sol.y.T


@settings(max_examples=25, deadline=None)
@given(latitudes, error_sources(), st.one_of(designed_gains(), general_gains()))
def test_linear_response_matches_numerical_integration(lat, sources, gains) -> None:
    duration, dt = 2500.0, 7.3
    r = alignment_response(lat, sources, gains, duration, dt)
    u = loop_inputs(lat, sources, gains.earth)
    x0_ns, x0_ew = initial_states(sources)
    ns = _ivp(north_south_level_model(gains).a, u.north_south, x0_ns, r.time_s)
    ew = _ivp(east_west_gyrocompass_model(lat, gains).a, u.east_west, x0_ew, r.time_s)
    for got, ref, unit in (
        (r.level_north_south_arcsec, ns[:, 1], ARCSEC_RAD),
        (r.level_east_west_arcsec, ew[:, 1], ARCSEC_RAD),
        (r.azimuth_arcmin, ew[:, 2], ARCMIN_RAD),
    ):
        scale = max(np.max(np.abs(ref)), 1e-300)
        # the reference's own error floor: DOP853 at atol 1e-18 accumulates to ~1e-16 rad
        # over the run, which is all there is when the inputs are near zero (lat 0, tiny
        # sources); 1e-14 rad is 2e-9″
        np.testing.assert_allclose(got * unit, ref, rtol=0, atol=1e-8 * scale + 1e-14)


@settings(max_examples=30, deadline=None)
@given(latitudes, designed_gains(), st.floats(-0.1, 0.1), st.floats(-0.01, 0.01))
def test_linear_response_matches_thesis_closed_forms(lat, gains, psi0, theta0) -> None:
    """ψ from ψ₀ is the inverse transform of 4.6; θ_N from θ₀ of 4.4 with critical damping."""
    s = ErrorSources(initial_azimuth_rad=psi0, initial_tilt_north_south_rad=theta0)
    alpha = 1.0 / gains.gyrocompass_time_constant_s
    a = 1.0 / gains.level_time_constant_s
    r = alignment_response(lat, s, gains, 10.0 / alpha, 1.0 / (10 * alpha))
    t = r.time_s
    psi = psi0 * np.exp(-alpha * t) * (1 + alpha * t + (alpha * t) ** 2 / 2)  # 4.6
    np.testing.assert_allclose(
        r.azimuth_arcmin * ARCMIN_RAD, psi, rtol=0, atol=1e-11 * abs(psi0) + 1e-300
    )
    # θ_E from ψ₀ (5.30): ψ₀ Ω cos φ (s + 3α)/(s + α)³ ↔ ψ₀ Ω cos φ e^(−αt)(t + α t²).
    om_c = gains.earth.earth_rate_rad_s * math.cos(lat * DEG_RAD)
    th_e = psi0 * om_c * np.exp(-alpha * t) * (t + alpha * t**2)
    np.testing.assert_allclose(
        r.level_east_west_arcsec * ARCSEC_RAD,
        th_e,
        rtol=0,
        atol=1e-10 * np.max(np.abs(th_e)) + 1e-300,
    )
    # θ_N: the ψ₀² Earth-rate term (5.2/5.13) plus θ₀ e^(−at)(1 + at) (4.4, 5.14).
    w = 0.5 * psi0**2 * om_c
    th_n = theta0 * np.exp(-a * t) * (1 + a * t) + w * (2 / a - (2 / a + t) * np.exp(-a * t))
    np.testing.assert_allclose(
        r.level_north_south_arcsec * ARCSEC_RAD,
        th_n,
        rtol=0,
        atol=1e-10 * np.max(np.abs(th_n)) + 1e-300,
    )


@settings(max_examples=25, deadline=None)
@given(latitudes, error_sources(), designed_gains())
def test_linear_response_settles_at_the_error_budget(lat, sources, gains) -> None:
    tau = gains.gyrocompass_time_constant_s
    r = alignment_response(lat, sources, gains, 60 * tau, tau / 10)
    b = error_budget(lat, sources, gains)
    ns = math.fsum(b.level_north_south.terms_arcsec.values())
    ew = math.fsum(b.level_east_west.terms_arcsec.values())
    az = math.fsum(b.azimuth.terms_arcmin.values())
    big = max(abs(ns) * ARCSEC_RAD, abs(ew) * ARCSEC_RAD, abs(az) * ARCMIN_RAD, 1e-300)
    assert abs(r.level_north_south_arcsec[-1] - ns) * ARCSEC_RAD <= 1e-8 * big
    assert abs(r.level_east_west_arcsec[-1] - ew) * ARCSEC_RAD <= 1e-8 * big
    assert abs(r.azimuth_arcmin[-1] - az) * ARCMIN_RAD <= 1e-8 * big


@settings(max_examples=25, deadline=None)
@given(st.floats(0.0, 85.0), error_sources(), designed_gains())
def test_hemispheres_mirror(lat, sources, gains) -> None:
    """Without latitude error and λ (the sin φ inputs), the response depends on cos φ only."""
    s = dataclasses.replace(sources, latitude_error_rad=0.0, lambda_n_rad=0.0, lambda_e_rad=0.0)
    north = alignment_response(lat, s, gains, 1800.0, 30.0)
    south = alignment_response(-lat, s, gains, 1800.0, 30.0)
    np.testing.assert_allclose(south.azimuth_arcmin, north.azimuth_arcmin, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(
        south.level_east_west_arcsec, north.level_east_west_arcsec, rtol=1e-12, atol=1e-15
    )


def test_response_shapes_and_off_grid_end() -> None:
    gains = design_loop_gains(earth_model())
    s = ErrorSources.from_api_units()
    r = alignment_response(40.0, s, gains, 1000.0, 3.0)
    assert r.time_s[-1] == 1000.0 and r.time_s.size == 335
    assert r.level_north_south_arcsec.shape == r.level_east_west_arcsec.shape == r.time_s.shape
    ref = alignment_response(40.0, s, gains, 1000.0, 1.0)
    assert r.azimuth_arcmin[-1] == pytest.approx(ref.azimuth_arcmin[-1], rel=1e-10)
    assert r.azimuth_arcmin[0] == pytest.approx(60.0)  # ψ₀ = 1°
    assert r.level_east_west_arcsec[0] == pytest.approx(1800.0)  # 30′


def test_full_size_linear_response() -> None:
    gains = design_loop_gains(earth_model())
    r = alignment_response(40.0, ErrorSources.from_api_units(), gains, 18000.0, 0.1)
    assert r.time_s.size == 180_001
    assert np.all(np.isfinite(r.azimuth_arcmin))


def test_bad_model_and_latitude() -> None:
    gains = design_loop_gains(earth_model())
    with pytest.raises(ValueError, match="model must be"):
        alignment_response(40.0, ErrorSources(), gains, 10.0, 1.0, model="quadratic")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="latitude_deg"):
        alignment_response(86.0, ErrorSources(), gains, 10.0, 1.0)


# ---------------------------------------------------------------------------------------------
# Nonlinear model
# ---------------------------------------------------------------------------------------------


def _full_linearisation(
    lat: float, s: ErrorSources, gains: LoopGains
) -> tuple[np.ndarray, np.ndarray]:
    """Small-angle model *with* the Ω × φ cross-coupling the thesis drops (first order).

    x = (v_ns, v_ew, θ_N, θ_E, ψ). Written out independently of app.physics.loops.
    """
    em = gains.earth
    g, r, om = em.gravity_m_s2, em.earth_radius_m, em.earth_rate_rad_s
    phi = lat * DEG_RAD
    c, sn = math.cos(phi), math.sin(phi)
    c_set = math.cos(phi + s.latitude_error_rad)
    a = np.zeros((5, 5))
    a[0, 0], a[0, 2] = -gains.k_bn, -g
    a[1, 1], a[1, 3] = -gains.k_be, g
    a[2, 0], a[2, 3] = gains.k_rn / r, -om * sn
    a[3, 1], a[3, 2], a[3, 4] = -gains.k_re / r, om * sn, om * c
    a[4, 1], a[4, 3] = -gains.k_re * gains.k_n / (r * c_set), -om * c
    dphi, la, ln, le = s.latitude_error_rad, s.lambda_a_rad, s.lambda_n_rad, s.lambda_e_rad
    b = np.array(
        [
            s.accel_bias_east_m_s2,
            s.accel_bias_north_m_s2,
            s.gyro_drift_north_rad_s - dphi * om * sn + le * om * sn,
            s.gyro_drift_east_rad_s + la * om * c - ln * om * sn,
            s.gyro_drift_azimuth_rad_s - dphi * om * c + le * om * c,
        ]
    )
    return a, b


@settings(max_examples=8, deadline=None)
@given(
    st.floats(-80.0, 80.0),
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
)
def test_nonlinear_small_angle_limit(lat, k1, k2, k3, k4) -> None:
    """With small errors the nonlinear model follows the full first-order linearisation."""
    gains = design_loop_gains(earth_model(), 10.0, 600.0)
    s = ErrorSources(
        accel_bias_north_m_s2=k1 * 1e-5 * 9.80665,
        accel_bias_east_m_s2=k2 * 1e-5 * 9.80665,
        gyro_drift_north_rad_s=k3 * 0.02 * DEG_PER_H_RAD_S,
        gyro_drift_east_rad_s=k4 * 0.02 * DEG_PER_H_RAD_S,
        gyro_drift_azimuth_rad_s=k1 * 0.02 * DEG_PER_H_RAD_S,
        latitude_error_rad=k2 * ARCMIN_RAD,
        lambda_a_rad=k3 * 10 * ARCSEC_RAD,
        lambda_n_rad=k4 * 10 * ARCSEC_RAD,
        lambda_e_rad=k1 * 10 * ARCSEC_RAD,
        initial_tilt_north_south_rad=k2 * ARCMIN_RAD,
        initial_tilt_east_west_rad=k3 * ARCMIN_RAD,
        initial_azimuth_rad=k4 * 3 * ARCMIN_RAD,
    )
    r = alignment_response(lat, s, gains, 6000.0, 20.0, model="nonlinear")
    a, b = _full_linearisation(lat, s, gains)
    x0 = np.array(
        [
            0.0,
            0.0,
            s.initial_tilt_north_south_rad,
            s.initial_tilt_east_west_rad,
            s.initial_azimuth_rad,
        ]
    )
    x = _ivp(a, b, x0, r.time_s)
    for got, ref in (
        (r.level_north_south_arcsec * ARCSEC_RAD, x[:, 2]),
        (r.level_east_west_arcsec * ARCSEC_RAD, x[:, 3]),
        (r.azimuth_arcmin * ARCMIN_RAD, x[:, 4]),
    ):
        scale = np.max(np.abs(x[:, 2:]))
        # Floor: the integrator's own error on angles read off direction cosines of size 1
        # (rtol 1e-10 per step): ~1e-9 rad (0.0002″), reached when every source is ~0.
        np.testing.assert_allclose(got, ref, rtol=0, atol=2e-3 * scale + 1e-9)


def test_error_free_nonlinear_platform_stays_aligned() -> None:
    gains = design_loop_gains(earth_model())
    r = alignment_response(33.0, ErrorSources(), gains, 3600.0, 60.0, model="nonlinear")
    assert np.max(np.abs(r.azimuth_arcmin)) < 1e-9
    assert np.max(np.abs(r.level_north_south_arcsec)) < 1e-9


def test_nonlinear_end_state_near_budget_for_thesis_values() -> None:
    """Both hemispheres: end state within the cross-coupling the thesis neglects."""
    gains = design_loop_gains(earth_model())
    s = dataclasses.replace(ErrorSources.from_api_units(), initial_azimuth_rad=0.0)
    for lat in (-40.0, 40.0):
        r = alignment_response(lat, s, gains, 20000.0, 100.0, model="nonlinear")
        b = error_budget(lat, s, gains)
        az = math.fsum(b.azimuth.terms_arcmin.values())
        ns = math.fsum(b.level_north_south.terms_arcsec.values())
        # Cross-coupling shifts ψ by about −θ_N tan φ (θ_N ≈ 2.4″): well under 0.1′.
        expected_shift = -ns * math.tan(lat * DEG_RAD) / 60.0
        assert r.azimuth_arcmin[-1] == pytest.approx(az + expected_shift, abs=0.01)
        assert r.level_north_south_arcsec[-1] == pytest.approx(ns, abs=0.05)


def test_compare_rough_alignment_shows_the_constant_psi0_assumption() -> None:
    """The thesis holds δω_N = (ψ₀²/2) Ω cos φ constant (5.2/5.20); it really vanishes."""
    gains = design_loop_gains(earth_model())
    s = ErrorSources.from_api_units()
    rows = compare_rough_alignment(40.0, s, gains, (1.0, 5.0, 10.0), 14400.0, 20.0)
    assert [c.initial_azimuth_deg for c in rows] == [1.0, 5.0, 10.0]
    om_c_tau = gains.earth.earth_rate_rad_s * math.cos(40 * DEG_RAD) * 10.0
    for c in rows:
        psi0 = c.initial_azimuth_deg * DEG_RAD
        artefact = -(psi0**2) * om_c_tau / ARCSEC_RAD
        assert c.final_difference.level_north_south_arcsec == pytest.approx(artefact, abs=0.05)
        assert abs(c.final_difference.azimuth_arcmin) < 0.1
        assert c.settling_time_linear_s is not None and c.settling_time_nonlinear_s is not None
        assert c.max_azimuth_difference_arcmin >= abs(c.final_difference.azimuth_arcmin)
    # Larger rough-alignment errors depart more during the transient.
    assert rows[2].max_azimuth_difference_arcmin > rows[0].max_azimuth_difference_arcmin


def test_compare_rough_alignment_validation() -> None:
    gains = design_loop_gains(earth_model())
    with pytest.raises(ValueError, match="initial azimuth"):
        compare_rough_alignment(40.0, ErrorSources(), gains, (95.0,))
    with pytest.raises(ValueError, match="settle_tolerance_arcmin"):
        compare_rough_alignment(40.0, ErrorSources(), gains, (1.0,), settle_tolerance_arcmin=0.0)


def test_nonlinear_full_size() -> None:
    gains = design_loop_gains(earth_model())
    r = alignment_response(
        40.0, ErrorSources.from_api_units(), gains, 18000.0, 0.1, model="nonlinear"
    )
    assert r.time_s.size == 180_001 and np.all(np.isfinite(r.azimuth_arcmin))
