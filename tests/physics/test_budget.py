"""Tests of app.physics.budget: the closed forms equal the state-space steady state."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

from app.physics.budget import BIAS_AND_DRIFT_TERMS, TERM_EQUATIONS, ErrorBudget, error_budget
from app.physics.earth import earth_model
from app.physics.loops import (
    ErrorSources,
    LoopGains,
    design_loop_gains,
    earth_rate_errors,
    east_west_gyrocompass_model,
    loop_inputs,
    north_south_level_model,
    steady_state,
)
from app.physics.units import ARCMIN_RAD, ARCSEC_RAD, DEG_RAD

from .strategies import designed_gains, error_sources, general_gains, latitudes

SOURCE_FIELDS = [f.name for f in dataclasses.fields(ErrorSources)]


def _state_space(lat: float, sources: ErrorSources, gains: LoopGains) -> tuple[float, float, float]:
    """(θ_N arcsec, θ_E arcsec, ψ arcmin) from a direct solve of A x + B u = 0."""
    u = loop_inputs(lat, sources, gains.earth)
    x_ns = steady_state(north_south_level_model(gains), u.north_south)
    x_ew = steady_state(east_west_gyrocompass_model(lat, gains), u.east_west)
    return x_ns[1] / ARCSEC_RAD, x_ew[1] / ARCSEC_RAD, x_ew[2] / ARCMIN_RAD


def _sums(b: ErrorBudget) -> tuple[float, float, float]:
    return (
        math.fsum(b.level_north_south.terms_arcsec.values()),
        math.fsum(b.level_east_west.terms_arcsec.values()),
        math.fsum(b.azimuth.terms_arcmin.values()),
    )


def _scale(b: ErrorBudget) -> tuple[float, float, float]:
    return (
        max(map(abs, b.level_north_south.terms_arcsec.values()), default=0.0),
        max(map(abs, b.level_east_west.terms_arcsec.values()), default=0.0),
        max(map(abs, b.azimuth.terms_arcmin.values()), default=0.0),
    )


def _assert_close(closed, ss, scale, rtol=1e-9) -> None:
    """Compare in radians against the largest term of any axis (the solve mixes scales)."""
    units = (ARCSEC_RAD, ARCSEC_RAD, ARCMIN_RAD)
    big = max(k * u for k, u in zip(scale, units, strict=True))
    for c, s, u in zip(closed, ss, units, strict=True):
        assert abs(c - s) * u <= rtol * big + 1e-300, (closed, ss)


@settings(max_examples=150)
@given(latitudes, error_sources(), st.one_of(designed_gains(), general_gains()))
def test_closed_form_equals_state_space_steady_state(lat, sources, gains) -> None:
    b = error_budget(lat, sources, gains)
    _assert_close(_sums(b), _state_space(lat, sources, gains), _scale(b))


@settings(max_examples=60)
@given(latitudes, error_sources(), general_gains(), st.sampled_from(SOURCE_FIELDS))
def test_each_source_alone(lat, sources, gains, name) -> None:
    """One source at a time: its closed-form terms add up to the state-space steady state."""
    single = ErrorSources(**{name: getattr(sources, name)})
    b = error_budget(lat, single, gains)
    ss = _state_space(lat, single, gains)
    _assert_close(_sums(b), ss, tuple(max(k, abs(s)) for k, s in zip(_scale(b), ss, strict=True)))
    if name.startswith("initial_tilt"):
        assert _sums(b) == (0.0, 0.0, 0.0)  # 5.21, 5.37, 5.56


@settings(max_examples=60)
@given(latitudes, st.floats(-3e-4, 3e-4), general_gains())
def test_lambda_n_split_between_east_and_azimuth_gyro(lat, ln, gains) -> None:
    """5.62 (east gyro path) and 5.60 / 5.42 (azimuth gyro path), separately."""
    d = earth_rate_errors(lat, ErrorSources(lambda_n_rad=ln), gains.earth)
    m = east_west_gyrocompass_model(lat, gains)
    via_east = steady_state(m, [0.0, d.east_from_lambda_n_rad_s, 0.0])
    via_az = steady_state(m, [0.0, 0.0, d.azimuth_from_lambda_n_rad_s])
    b = error_budget(lat, ErrorSources(lambda_n_rad=ln), gains)
    az, ew = b.azimuth.terms_arcmin, b.level_east_west.terms_arcsec
    assert az["interaxis_coupling_east_gyro_lambda_n"] == pytest.approx(
        via_east[2] / ARCMIN_RAD, rel=1e-9, abs=1e-300
    )
    assert az["interaxis_coupling_azimuth_gyro_lambda_n"] == pytest.approx(
        via_az[2] / ARCMIN_RAD, rel=1e-9, abs=1e-300
    )
    assert ew["interaxis_coupling_azimuth_gyro_lambda_n"] == pytest.approx(
        via_az[1] / ARCSEC_RAD, rel=1e-9, abs=1e-300
    )
    assert abs(via_east[1]) <= 1e-9 * abs(via_east[2]) + 1e-300  # 5.39


def _flow(a: np.ndarray, bu: np.ndarray, x0: np.ndarray, t: float) -> np.ndarray:
    """x(t) of ẋ = A x + B u from x0, exactly: the augmented matrix exponential (Van Loan).

    exp(t [[A, Bu], [0, 0]]) [x0; 1] = [x(t); 1] (Padé with scaling and squaring, no linear
    solve of A x + B u = 0). The gyrocompass loop has a triple (defective) pole at −1/τ, which
    made a Radau integration at rtol 1e-12 take seconds per latitude; this is exact.
    """
    n = a.shape[0]
    m = np.zeros((n + 1, n + 1))
    m[:n, :n], m[:n, n] = a, bu
    return (expm(m * t) @ np.append(x0, 1.0))[:n]


@pytest.mark.parametrize("lat", [-63.0, -12.5, 0.0, 40.0, 84.0])
def test_steady_state_is_the_end_of_the_response(lat: float) -> None:
    """Independent of the linear solve: ẋ = A x + B u from the initial errors for 60 τ."""
    gains = design_loop_gains(earth_model(), 10.0, 300.0)
    sources = ErrorSources.from_api_units(initial_azimuth_error_deg=2.0, initial_tilt_arcmin=10.0)
    b = error_budget(lat, sources, gains)
    u = loop_inputs(lat, sources, gains.earth)
    m = east_west_gyrocompass_model(lat, gains)
    x0 = np.array([0.0, sources.initial_tilt_east_west_rad, sources.initial_azimuth_rad])
    x = _flow(m.a, u.east_west, x0, 18000.0)
    assert x[2] / ARCMIN_RAD == pytest.approx(_sums(b)[2], rel=1e-6)
    assert x[1] / ARCSEC_RAD == pytest.approx(_sums(b)[1], rel=1e-6)
    mn = north_south_level_model(gains)
    x = _flow(mn.a, u.north_south, np.array([0.0, sources.initial_tilt_north_south_rad]), 1000.0)
    assert x[1] / ARCSEC_RAD == pytest.approx(_sums(b)[0], rel=1e-6)


@settings(max_examples=60)
@given(latitudes, error_sources(), designed_gains())
def test_thesis_printed_closed_forms_for_the_design(lat, s, gains) -> None:
    """With the thesis design the terms are the closed forms exactly as printed (or as noted)."""
    b = error_budget(lat, s, gains)
    ns, ew, az = (
        b.level_north_south.terms_arcsec,
        b.level_east_west.terms_arcsec,
        b.azimuth.terms_arcmin,
    )
    phi = lat * DEG_RAD
    c, sn = math.cos(phi), math.sin(phi)
    om = gains.earth.earth_rate_rad_s
    g = gains.earth.gravity_m_s2
    w0 = gains.schuler_frequency_rad_s
    wn = w0 * math.sqrt(gains.k_rn)
    ge = gains.k_be * c / (w0**2 * gains.k_re * gains.k_n)
    la, ln, le, dphi = s.lambda_a_rad, s.lambda_n_rad, s.lambda_e_rad, s.latitude_error_rad
    psi0 = s.initial_azimuth_rad
    sec, asec, amin = 1 / c, ARCSEC_RAD, ARCMIN_RAD

    def eq(actual: float, expected_rad: float, unit: float) -> None:
        assert actual == pytest.approx(expected_rad / unit, rel=1e-9, abs=1e-15)

    eq(ns["accel_bias"], s.accel_bias_east_m_s2 / g, asec)  # 5.18
    eq(ns["gyro_drift"], 2 * s.gyro_drift_north_rad_s / wn, asec)  # 5.19
    eq(ns["initial_azimuth"], psi0**2 * om * c / wn, asec)  # 5.20
    eq(ns["latitude_error"], -2 * om * (dphi**2 / 2 * c + dphi * sn) / wn, asec)  # 5.22
    eq(
        ns["interaxis_coupling_north_gyro_lambda_e"],
        2 * om * (-(le**2) / 2 * c + le * sn) / wn,
        asec,
    )
    eq(ns["interaxis_coupling_north_gyro_lambda_a"], -om * la**2 * c / wn, asec)  # 5.24
    eq(ew["accel_bias"], -s.accel_bias_north_m_s2 / g, asec)  # 5.35, sign convention
    eq(ew["azimuth_gyro_drift"], s.gyro_drift_azimuth_rad_s * ge, asec)  # 5.41
    eq(ew["interaxis_coupling_azimuth_gyro_lambda_n"], ln**2 / 2 * om * sn * ge, asec)  # 5.42*
    eq(ew["latitude_error"], (dphi**2 / 2 * sn - dphi * c) * om * ge, asec)  # 5.43
    eq(ew["interaxis_coupling_azimuth_gyro_lambda_e"], (le**2 / 2 * sn + le * c) * om * ge, asec)
    eq(az["east_gyro_drift"], -s.gyro_drift_east_rad_s * sec / om, amin)  # 5.57
    eq(az["azimuth_gyro_drift"], s.gyro_drift_azimuth_rad_s / (gains.k_n * om), amin)  # 5.58
    eq(az["interaxis_coupling_azimuth_gyro_lambda_n"], ln**2 / 2 * sn / gains.k_n, amin)  # 5.60
    eq(az["latitude_error"], (dphi**2 / 2 * sn - dphi * c) / gains.k_n, amin)  # 5.61
    eq(az["interaxis_coupling_east_gyro_lambda_n"], ln * math.tan(phi), amin)  # 5.62
    eq(az["interaxis_coupling_east_gyro_lambda_a"], -la, amin)  # 5.63, sign noted
    eq(az["interaxis_coupling_azimuth_gyro_lambda_e"], (le**2 / 2 * sn + le * c) / gains.k_n, amin)
    # With the design gains, 5.41/5.58 reduce to 3ε_AZ Ω cos φ τ² and 3ε_AZ τ.
    tau = gains.gyrocompass_time_constant_s
    eq(ew["azimuth_gyro_drift"], 3 * s.gyro_drift_azimuth_rad_s * om * c * tau**2, asec)
    eq(az["azimuth_gyro_drift"], 3 * s.gyro_drift_azimuth_rad_s * tau, amin)


@given(latitudes, error_sources(), general_gains())
def test_rss_and_structure(lat, s, gains) -> None:
    b = error_budget(lat, s, gains)
    levels = (
        ("level_north_south", b.level_north_south),
        ("level_east_west", b.level_east_west),
    )
    for axis, lvl in levels:
        terms = lvl.terms_arcsec
        assert set(terms) == set(TERM_EQUATIONS[axis])
        assert lvl.rss_arcsec == pytest.approx(math.hypot(*terms.values()), rel=1e-12)
        sel = math.hypot(*(terms[k] for k in BIAS_AND_DRIFT_TERMS[axis]))
        assert lvl.rss_bias_and_drift_arcsec == pytest.approx(sel, rel=1e-12)
        assert all(math.isfinite(v) for v in terms.values())
    terms = b.azimuth.terms_arcmin
    assert set(terms) == set(TERM_EQUATIONS["azimuth"])
    assert b.azimuth.rss_arcmin == pytest.approx(math.hypot(*terms.values()), rel=1e-12)
    sel = math.hypot(*(terms[k] for k in BIAS_AND_DRIFT_TERMS["azimuth"]))
    assert b.azimuth.rss_bias_and_drift_arcmin == pytest.approx(sel, rel=1e-12)


def test_required_keys_and_derived_values() -> None:
    b = error_budget(40.0, ErrorSources.from_api_units(), design_loop_gains(earth_model()))
    ns, ew, az = b.level_north_south, b.level_east_west, b.azimuth
    assert {"accel_bias", "gyro_drift", "latitude_error"} <= set(ns.terms_arcsec)
    assert {"accel_bias", "azimuth_gyro_drift", "latitude_error"} <= set(ew.terms_arcsec)
    assert {"east_gyro_drift", "azimuth_gyro_drift", "latitude_error"} <= set(az.terms_arcmin)
    for lvl in (ns, ew):
        terms = list(lvl.terms_arcsec.values())
        assert lvl.steady_state_arcsec == pytest.approx(sum(terms), rel=1e-12, abs=1e-15)
        shares = lvl.variance_percent
        assert sum(shares.values()) == pytest.approx(100.0, rel=1e-12)
        for key, value in lvl.terms_arcsec.items():
            assert shares[key] == pytest.approx(100 * value**2 / lvl.rss_arcsec**2, rel=1e-9)
    assert az.steady_state_arcmin == pytest.approx(sum(az.terms_arcmin.values()), rel=1e-12)
    east = az.terms_arcmin["east_gyro_drift"]
    assert az.variance_percent["east_gyro_drift"] == pytest.approx(
        100 * east**2 / az.rss_arcmin**2, rel=1e-9
    )
    empty = error_budget(40.0, ErrorSources(), design_loop_gains(earth_model()))
    assert set(empty.azimuth.variance_percent.values()) == {0.0}


@settings(max_examples=40)
@given(latitudes, error_sources(), designed_gains(), st.floats(-10.0, 10.0))
def test_first_order_terms_scale_linearly(lat, s, gains, k) -> None:
    """Biases and drifts enter linearly: scaling them scales their terms."""
    scaled = dataclasses.replace(
        s,
        accel_bias_north_m_s2=k * s.accel_bias_north_m_s2,
        accel_bias_east_m_s2=k * s.accel_bias_east_m_s2,
        gyro_drift_north_rad_s=k * s.gyro_drift_north_rad_s,
        gyro_drift_east_rad_s=k * s.gyro_drift_east_rad_s,
        gyro_drift_azimuth_rad_s=k * s.gyro_drift_azimuth_rad_s,
    )
    b, bk = error_budget(lat, s, gains), error_budget(lat, scaled, gains)
    for key in ("accel_bias", "gyro_drift"):
        assert bk.level_north_south.terms_arcsec[key] == pytest.approx(
            k * b.level_north_south.terms_arcsec[key], rel=1e-12, abs=1e-300
        )
    for key in ("east_gyro_drift", "azimuth_gyro_drift"):
        assert bk.azimuth.terms_arcmin[key] == pytest.approx(
            k * b.azimuth.terms_arcmin[key], rel=1e-12, abs=1e-300
        )


@pytest.mark.parametrize("bad", [85.5, -85.01, 90.0, math.nan])
def test_latitude_validation(bad: float) -> None:
    with pytest.raises(ValueError, match="latitude_deg"):
        error_budget(bad, ErrorSources(), design_loop_gains(earth_model()))


def test_budget_is_finite_at_the_limit() -> None:
    b = error_budget(-85.0, ErrorSources.from_api_units(), design_loop_gains(earth_model()))
    assert math.isfinite(b.azimuth.rss_arcmin)
    # sec 85° ≈ 11.5: the east-drift azimuth error grows with sec φ.
    b40 = error_budget(40.0, ErrorSources.from_api_units(), design_loop_gains(earth_model()))
    ratio = b.azimuth.terms_arcmin["east_gyro_drift"] / b40.azimuth.terms_arcmin["east_gyro_drift"]
    assert ratio == pytest.approx(math.cos(40 * DEG_RAD) / math.cos(85 * DEG_RAD))
