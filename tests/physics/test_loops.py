"""Tests of app.physics.loops: gain design, Earth-rate errors, state-space models, transfer functions.

The transfer functions are checked against the thesis's closed forms (5.11–5.17, 5.25–5.34,
5.45–5.54), against a direct solve of (sI − A) x = B at complex
frequencies; the Earth-rate errors 5.1–5.10 against exact rotation-matrix geometry.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from app.physics.earth import earth_model
from app.physics.loops import (
    MAX_LATITUDE_DEG,
    ErrorSources,
    LoopGains,
    characteristic_polynomial,
    check_latitude_deg,
    design_loop_gains,
    earth_rate_errors,
    east_west_gyrocompass_model,
    initial_condition_transfer_function,
    initial_states,
    loop_inputs,
    loop_roots,
    north_south_level_model,
    steady_state,
    transfer_function,
)
from app.physics.response import gyro_input_axes, nonlinear_derivative
from app.physics.units import ARCMIN_RAD, ARCSEC_RAD, DEG_PER_H_RAD_S, DEG_RAD

from .strategies import designed_gains, earth_models, general_gains, latitudes

# ---------------------------------------------------------------------------------------------
# Gain design (5.65–5.70)
# ---------------------------------------------------------------------------------------------


@given(designed_gains())
def test_design_places_the_roots(gains: LoopGains) -> None:
    a_lvl = 1.0 / gains.level_time_constant_s
    alpha = 1.0 / gains.gyrocompass_time_constant_s
    ns = characteristic_polynomial(north_south_level_model(gains))
    np.testing.assert_allclose(ns, np.polynomial.polynomial.polyfromroots([-a_lvl] * 2)[::-1])
    ew = characteristic_polynomial(east_west_gyrocompass_model(30.0, gains))
    np.testing.assert_allclose(ew, [1.0, 3 * alpha, 3 * alpha**2, alpha**3], rtol=1e-12, atol=0.0)
    # Eigenvalues of a defective matrix are only ~eps^(1/3) accurate, but cluster at −α.
    ev = np.linalg.eigvals(east_west_gyrocompass_model(-30.0, gains).a)
    np.testing.assert_allclose(ev.real, -alpha, rtol=1e-4)


@given(designed_gains())
def test_loop_roots_are_the_designed_roots(gains: LoopGains) -> None:
    roots = loop_roots(gains)
    alpha = 1.0 / gains.gyrocompass_time_constant_s
    a_lvl = 1.0 / gains.level_time_constant_s
    assert roots.gyrocompass_design_root_per_s == -alpha
    assert roots.level_design_root_per_s == -a_lvl
    assert len(roots.gyrocompass) == 3 and len(roots.level) == 2
    # A triple root is found to ~eps^(1/3); a double one to ~eps^(1/2).
    for z in roots.gyrocompass:
        assert abs(z + alpha) <= 1e-4 * alpha
    for z in roots.level:
        assert abs(z + a_lvl) <= 1e-6 * a_lvl


@given(general_gains())
def test_loop_roots_solve_the_thesis_polynomials(gains: LoopGains) -> None:
    """Each root makes 4.4 / 4.5, written out from the gains, vanish (relative to its terms)."""
    roots = loop_roots(gains)
    w0sq = gains.schuler_frequency_rad_s**2
    om = gains.earth.earth_rate_rad_s
    kre, kbe, kn = gains.k_re, gains.k_be, gains.k_n
    for z in roots.gyrocompass:
        terms = [z**3, kbe * z**2, w0sq * kre * z, w0sq * kre * kn * om]
        assert abs(sum(terms)) <= 1e-8 * max(abs(t) for t in terms)
    for z in roots.level:
        terms = [z**2, gains.k_bn * z, w0sq * gains.k_rn]
        assert abs(sum(terms)) <= 1e-8 * max(abs(t) for t in terms)


@given(earth_models(), st.floats(1.0, 100.0), st.floats(100.0, 5000.0))
def test_design_formulas(em, tau_l: float, tau_g: float) -> None:
    g = design_loop_gains(em, tau_l, tau_g)
    w0 = em.schuler_frequency_rad_s
    assert (1 / tau_l) ** 2 == pytest.approx(w0**2 * g.k_rn, rel=1e-12)  # 5.65
    assert g.k_bn == pytest.approx(2 * w0 * math.sqrt(g.k_rn), rel=1e-12)  # 5.67
    assert g.k_be == pytest.approx(3 / tau_g, rel=1e-12)  # 5.68
    assert w0**2 * g.k_re == pytest.approx(3 / tau_g**2, rel=1e-12)  # 5.69
    assert w0**2 * g.k_re * g.k_n * em.earth_rate_rad_s == pytest.approx(
        tau_g**-3, rel=1e-12
    )  # 5.70
    assert g.level_natural_frequency_rad_s == pytest.approx(1 / tau_l, rel=1e-12)


def test_design_thesis_values_from_first_principles() -> None:
    em = earth_model("bott1971")
    g = design_loop_gains(em)
    assert g.k_rn == pytest.approx(1e-2 / 1.204e-3**2, rel=1e-12)
    assert g.k_n == pytest.approx((1 / 900) / (3 * em.earth_rate_rad_s), rel=1e-12)


@pytest.mark.parametrize("name", ["level_time_constant_s", "gyrocompass_time_constant_s"])
@pytest.mark.parametrize("bad", [0.0, -5.0, math.nan, math.inf])
def test_design_rejects_bad_time_constants(name: str, bad: float) -> None:
    with pytest.raises(ValueError, match=name):
        design_loop_gains(earth_model(), **{name: bad})


def test_loop_gains_validation() -> None:
    g = design_loop_gains(earth_model())
    with pytest.raises(ValueError, match="k_n"):
        dataclasses.replace(g, k_n=0.0)


# ---------------------------------------------------------------------------------------------
# Latitude validation and error sources
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("bad", [85.0001, -90.0, 120.0])
def test_latitude_beyond_85_is_rejected(bad: float) -> None:
    with pytest.raises(ValueError, match=r"latitude_deg.*\[-85, 85\].*sec φ diverges"):
        check_latitude_deg(bad)
    with pytest.raises(ValueError, match="latitude_deg"):
        east_west_gyrocompass_model(bad, design_loop_gains(earth_model()))


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_latitude_must_be_finite(bad: float) -> None:
    with pytest.raises(ValueError, match="latitude_deg must be a finite number"):
        check_latitude_deg(bad)


def test_latitude_limits_are_inclusive() -> None:
    assert check_latitude_deg(MAX_LATITUDE_DEG) == pytest.approx(85 * DEG_RAD)
    assert check_latitude_deg(-MAX_LATITUDE_DEG) == pytest.approx(-85 * DEG_RAD)


def test_from_api_units_defaults() -> None:
    s = ErrorSources.from_api_units()
    assert s.accel_bias_north_m_s2 == pytest.approx(1e-5 * 9.80665)
    assert s.accel_bias_east_m_s2 == pytest.approx(1e-5 * 9.80665)
    for name in ("gyro_drift_north_rad_s", "gyro_drift_east_rad_s", "gyro_drift_azimuth_rad_s"):
        assert getattr(s, name) == pytest.approx(0.02 * math.pi / 180 / 3600)
    assert s.latitude_error_rad == pytest.approx(math.pi / 180 / 60)
    assert s.lambda_a_rad == s.lambda_n_rad == s.lambda_e_rad == pytest.approx(10 * ARCSEC_RAD)
    assert s.initial_azimuth_rad == pytest.approx(math.pi / 180)
    assert s.initial_tilt_north_south_rad == s.initial_tilt_east_west_rad
    assert s.initial_tilt_east_west_rad == pytest.approx(30 * ARCMIN_RAD)
    x0_ns, x0_ew = initial_states(s)
    assert x0_ns.tolist() == [0.0, s.initial_tilt_north_south_rad]
    assert x0_ew.tolist() == [0.0, s.initial_tilt_east_west_rad, s.initial_azimuth_rad]


def test_error_sources_reject_non_finite() -> None:
    with pytest.raises(ValueError, match="gyro_drift_east_rad_s"):
        ErrorSources(gyro_drift_east_rad_s=math.nan)
    assert ErrorSources() == ErrorSources(**{f: 0.0 for f in ErrorSources.__dataclass_fields__})


# ---------------------------------------------------------------------------------------------
# Earth-rate errors (5.1–5.10) against exact geometry
# ---------------------------------------------------------------------------------------------


def _omega_l(om: float, phi: float) -> np.ndarray:
    return om * np.array([math.cos(phi), 0.0, -math.sin(phi)])


def _rotvec(v: tuple[float, float, float]) -> np.ndarray:
    return Rotation.from_rotvec(np.array(v)).as_matrix()


small = st.floats(min_value=-2e-3, max_value=2e-3, allow_nan=False)


@given(latitudes, earth_models(), small, small, small)
def test_lambda_terms_match_rotated_gyro_axes(lat, em, la, ln, le) -> None:
    """Each λ alone turns a pair of gyro axes rigidly: the platform then turns at (R − I)Ω_L."""
    phi = lat * DEG_RAD
    om = em.earth_rate_rad_s
    wl = _omega_l(om, phi)
    d = earth_rate_errors(lat, ErrorSources(lambda_a_rad=la), em)
    exact = (_rotvec((0.0, 0.0, la)) - np.eye(3)) @ wl
    expansion = [d.north_from_lambda_a_rad_s, d.east_from_lambda_a_rad_s, 0.0]
    np.testing.assert_allclose(expansion, exact, rtol=0, atol=om * (abs(la) ** 3 + 1e-15))

    d = earth_rate_errors(lat, ErrorSources(lambda_n_rad=ln), em)
    exact = (_rotvec((-ln, 0.0, 0.0)) - np.eye(3)) @ wl
    expansion = [0.0, d.east_from_lambda_n_rad_s, d.azimuth_from_lambda_n_rad_s]
    np.testing.assert_allclose(expansion, exact, rtol=0, atol=om * (abs(ln) ** 3 + 1e-15))

    d = earth_rate_errors(lat, ErrorSources(lambda_e_rad=le), em)
    exact = (_rotvec((0.0, -le, 0.0)) - np.eye(3)) @ wl
    expansion = [d.north_from_lambda_e_rad_s, 0.0, d.azimuth_from_lambda_e_rad_s]
    np.testing.assert_allclose(expansion, exact, rtol=0, atol=om * (abs(le) ** 3 + 1e-15))


@given(latitudes, earth_models(), small)
def test_latitude_terms_match_exact_compensation(lat, em, dphi) -> None:
    """Compensating for φ + δφ while the Earth turns at Ω_L(φ): error Ω_L(φ + δφ) − Ω_L(φ)."""
    phi = lat * DEG_RAD
    om = em.earth_rate_rad_s
    d = earth_rate_errors(lat, ErrorSources(latitude_error_rad=dphi), em)
    exact = _omega_l(om, phi + dphi) - _omega_l(om, phi)
    expansion = [d.north_from_latitude_error_rad_s, 0.0, d.azimuth_from_latitude_error_rad_s]
    np.testing.assert_allclose(expansion, exact, rtol=0, atol=om * (abs(dphi) ** 3 + 1e-15))


@given(latitudes, earth_models(), small)
def test_initial_azimuth_terms_match_a_turned_platform(lat, em, psi0) -> None:
    """A platform turned by ψ₀ about down, torqued with Ω_L: it turns at Ω_L − Cᵀ Ω_L."""
    phi = lat * DEG_RAD
    om = em.earth_rate_rad_s
    c = _rotvec((0.0, 0.0, psi0))
    rel = _omega_l(om, phi) - c.T @ _omega_l(om, phi)
    d = earth_rate_errors(lat, ErrorSources(initial_azimuth_rad=psi0), em)
    atol = om * (abs(psi0) ** 3 + 1e-15)
    # 5.1 and 5.2 (with the + sign of 5.13/5.20).
    assert d.east_from_initial_azimuth_rad_s == pytest.approx(rel[1], abs=atol)
    assert d.north_from_initial_azimuth_rad_s == pytest.approx(rel[0], abs=atol)
    assert d.north_from_initial_azimuth_rad_s >= 0.0 or math.cos(phi) < 0


def test_thesis_first_order_forms() -> None:
    em = earth_model()
    om = em.earth_rate_rad_s
    phi = 40 * DEG_RAD
    lam = 1e-5
    d = earth_rate_errors(40.0, ErrorSources(lambda_a_rad=lam, lambda_n_rad=lam), em)
    assert d.east_from_lambda_a_rad_s == pytest.approx(lam * om * math.cos(phi))  # 5.5
    assert d.east_from_lambda_n_rad_s == pytest.approx(-lam * om * math.sin(phi))  # 5.6
    assert d.east_rad_s == pytest.approx(d.east_from_lambda_a_rad_s + d.east_from_lambda_n_rad_s)


@given(latitudes, st.floats(-1e-3, 1e-3), st.floats(-1e-3, 1e-3), st.floats(-1e-3, 1e-3))
def test_nonlinear_model_turns_the_platform_at_the_expansion_rates(lat, la, ln, le) -> None:
    """The nonlinear model's gyro axes reproduce 5.5–5.10 to first order in λ."""
    em = earth_model()
    gains = design_loop_gains(em)
    s = ErrorSources(lambda_a_rad=la, lambda_n_rad=ln, lambda_e_rad=le)
    u = gyro_input_axes(s)
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0, rtol=1e-14)
    f = nonlinear_derivative(lat, s, gains)
    y0 = np.concatenate([np.eye(3).ravel(), [0.0, 0.0]])
    dc = f(0.0, y0)[:9].reshape(3, 3)  # = [ω_LP ×] at C = I
    rate = np.array([dc[2, 1], dc[0, 2], dc[1, 0]])
    np.testing.assert_allclose(-(dc + dc.T), 0.0, atol=1e-20)
    d = earth_rate_errors(lat, s, em)
    expansion = [d.north_rad_s, d.east_rad_s, d.azimuth_rad_s]
    lam = max(abs(la), abs(ln), abs(le))
    np.testing.assert_allclose(
        rate, expansion, rtol=0, atol=em.earth_rate_rad_s * (4 * lam**2 + 1e-15)
    )


# ---------------------------------------------------------------------------------------------
# Transfer functions
# ---------------------------------------------------------------------------------------------


def _points(scale: float) -> list[complex]:
    return [scale * z for z in (0.3j, 1.0 + 1.0j, 2.0 - 0.5j, 0.1 + 3.0j, 5.0)]


def _close(f, g, points: list[complex], rtol: float = 1e-9) -> None:
    for s in points:
        fs, gs = f(s), g(s)
        assert abs(fs - gs) <= rtol * max(abs(gs), abs(fs), 1e-300), (s, fs, gs)


@settings(max_examples=50)
@given(designed_gains(), latitudes)
def test_north_south_transfer_functions_match_thesis(gains: LoopGains, lat: float) -> None:
    m = north_south_level_model(gains)
    w0 = gains.schuler_frequency_rad_s
    g = gains.earth.gravity_m_s2
    om = gains.earth.earth_rate_rad_s
    a = w0 * math.sqrt(gains.k_rn)
    phi = lat * DEG_RAD
    t_a = transfer_function(m, "accel_bias_east_m_s2", "tilt_north_south_rad")
    t_w = transfer_function(m, "rate_error_north_rad_s", "tilt_north_south_rad")
    t_0 = initial_condition_transfer_function(m, "tilt_north_south_rad", "tilt_north_south_rad")
    pts = _points(a)
    _close(t_a, lambda s: gains.k_rn * (w0**2 / g) / (s + a) ** 2, pts)  # 5.11
    _close(t_w, lambda s: (s + 2 * a) / (s + a) ** 2, pts)  # 5.12
    _close(t_0, lambda s: s * (s + 2 * a) / (s + a) ** 2, pts)  # 5.14
    psi0, dphi, lam = 0.01, 3e-4, 5e-5
    d = earth_rate_errors(
        lat, ErrorSources(initial_azimuth_rad=psi0, latitude_error_rad=dphi), gains.earth
    )
    # 5.13: θ_N3/ψ₀² = Ω cos φ (s + 2a) / (2 (s + a)²).
    _close(
        lambda s: t_w(s) * d.north_from_initial_azimuth_rad_s / psi0**2,
        lambda s: om * math.cos(phi) * (s + 2 * a) / (2 * (s + a) ** 2),
        pts,
    )
    # 5.15: input −(δφ²/2) cos φ − δφ sin φ, transfer function Ω (s + 2a)/(s + a)².
    inp = -(dphi**2) / 2 * math.cos(phi) - dphi * math.sin(phi)
    _close(
        lambda s: t_w(s) * d.north_from_latitude_error_rad_s,
        lambda s: inp * om * (s + 2 * a) / (s + a) ** 2,
        pts,
    )
    d = earth_rate_errors(lat, ErrorSources(lambda_a_rad=lam, lambda_e_rad=lam), gains.earth)
    inp6 = -(lam**2) / 2 * math.cos(phi) + lam * math.sin(phi)  # 5.16
    inp7 = -(lam**2) / 2 * math.cos(phi)  # 5.17
    _close(
        lambda s: t_w(s) * d.north_from_lambda_e_rad_s,
        lambda s: inp6 * om * (s + 2 * a) / (s + a) ** 2,
        pts,
    )
    _close(
        lambda s: t_w(s) * d.north_from_lambda_a_rad_s,
        lambda s: inp7 * om * (s + 2 * a) / (s + a) ** 2,
        pts,
    )


@settings(max_examples=50)
@given(general_gains(), latitudes)
def test_east_west_transfer_functions_match_thesis(gains: LoopGains, lat: float) -> None:
    """5.25–5.34 and 5.45–5.54 hold for any gains (not only the three-equal-roots design)."""
    m = east_west_gyrocompass_model(lat, gains)
    w0sq = gains.schuler_frequency_rad_s**2
    g = gains.earth.gravity_m_s2
    r = gains.earth.earth_radius_m
    om = gains.earth.earth_rate_rad_s
    kre, kbe, kn = gains.k_re, gains.k_be, gains.k_n
    cphi = math.cos(lat * DEG_RAD)
    sec = 1.0 / cphi

    def rho(s: complex) -> complex:
        return s**3 + kbe * s**2 + w0sq * kre * s + w0sq * kre * kn * om

    def tf(inp: str, out: str):
        return transfer_function(m, inp, out)

    def ic(state: str, out: str):
        return initial_condition_transfer_function(m, state, out)

    th, ps = "tilt_east_west_rad", "azimuth_rad"
    a_n, w_e, w_az = "accel_bias_north_m_s2", "rate_error_east_rad_s", "rate_error_azimuth_rad_s"
    pts = _points(kbe)
    # 5.25 (sign: see the loops module docstring) and 5.26–5.31.
    _close(tf(a_n, th), lambda s: -(kre / g) * w0sq * (s + kn * om) / rho(s), pts)
    _close(tf(w_e, th), lambda s: s * (s + kbe) / rho(s), pts)  # 5.26, 5.28, 5.29
    _close(ic(th, th), lambda s: s**2 * (s + kbe) / rho(s), pts)  # 5.27
    _close(ic(ps, th), lambda s: s * (s + kbe) * om * cphi / rho(s), pts)  # 5.30
    _close(tf(w_az, th), lambda s: om * cphi * (s + kbe) / rho(s), pts)  # 5.31–5.34
    # 5.45–5.54.
    _close(ic(ps, ps), lambda s: s * (s**2 + kbe * s + w0sq * kre) / rho(s), pts)  # 5.45
    _close(ic(th, ps), lambda s: -s * w0sq * kre * kn * sec / rho(s), pts)  # 5.46
    _close(tf(w_e, ps), lambda s: -w0sq * kre * kn * sec / rho(s), pts)  # 5.47, 5.52, 5.53
    _close(tf(w_az, ps), lambda s: (s**2 + kbe * s + w0sq * kre) / rho(s), pts)  # 5.48, 5.50
    _close(tf(a_n, ps), lambda s: -s * (kre / r) * kn * sec / rho(s), pts)  # 5.49 (sign)
    np.testing.assert_allclose(
        characteristic_polynomial(m), [1.0, kbe, w0sq * kre, w0sq * kre * kn * om], rtol=1e-12
    )


@settings(max_examples=40)
@given(general_gains(), latitudes)
def test_transfer_functions_match_direct_solve(gains: LoopGains, lat: float) -> None:
    """Every channel's transfer function equals e_iᵀ (sI − A)⁻¹ b_j solved at points."""
    for m in (north_south_level_model(gains), east_west_gyrocompass_model(lat, gains)):
        n = m.a.shape[0]
        for j, inp in enumerate(m.input_names):
            for i, out in enumerate(m.state_names):
                tf = transfer_function(m, inp, out)
                assert tf.num.size <= n and tf.den.size == n + 1
                for s in _points(0.01):
                    direct = np.linalg.solve(s * np.eye(n) - m.a, m.b[:, j])[i]
                    assert abs(tf(s) - direct) <= 1e-9 * max(abs(direct), 1e-300)
            for i, out in enumerate(m.state_names):
                ic = initial_condition_transfer_function(m, m.state_names[j], out)
                for s in _points(0.01):
                    direct = s * np.linalg.solve(s * np.eye(n) - m.a, np.eye(n)[:, j])[i]
                    assert abs(ic(s) - direct) <= 1e-9 * max(abs(direct), 1e-300)


@given(general_gains(), latitudes)
def test_dc_gain_is_steady_state(gains: LoopGains, lat: float) -> None:
    m = east_west_gyrocompass_model(lat, gains)
    for j, inp in enumerate(m.input_names):
        u = np.zeros(3)
        u[j] = 1.0
        x = steady_state(m, u)
        for i, out in enumerate(m.state_names):
            assert transfer_function(m, inp, out).dc_gain() == pytest.approx(
                x[i], rel=1e-9, abs=1e-9 * np.max(np.abs(x))
            )
        # Initial conditions never leave a steady error (5.21, 5.37, 5.55, 5.56).
        assert (
            initial_condition_transfer_function(m, m.state_names[j], "azimuth_rad").dc_gain() == 0
        )


def test_unknown_names() -> None:
    m = north_south_level_model(design_loop_gains(earth_model()))
    with pytest.raises(ValueError, match=r"unknown input 'x'.*accel_bias_east_m_s2"):
        transfer_function(m, "x", "tilt_north_south_rad")
    with pytest.raises(ValueError, match="unknown state 'y'"):
        transfer_function(m, "accel_bias_east_m_s2", "y")
    with pytest.raises(ValueError, match="shape"):
        steady_state(m, [1.0, 2.0, 3.0])


def test_loop_inputs_compose_drifts_and_earth_rate_errors() -> None:
    em = earth_model()
    s = ErrorSources.from_api_units()
    d = earth_rate_errors(40.0, s, em)
    u = loop_inputs(40.0, s, em)
    assert u.north_south[1] == pytest.approx(s.gyro_drift_north_rad_s + d.north_rad_s)
    assert u.east_west[1] == pytest.approx(s.gyro_drift_east_rad_s + d.east_rad_s)
    assert u.east_west[2] == pytest.approx(s.gyro_drift_azimuth_rad_s + d.azimuth_rad_s)
    # 0.02 °/h drift dominates the Earth-rate errors at the thesis values.
    assert abs(d.north_rad_s) < 0.2 * 0.02 * DEG_PER_H_RAD_S
