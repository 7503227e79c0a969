"""Shared hypothesis strategies and helpers for the physics tests."""

from __future__ import annotations

from hypothesis import strategies as st

from app.physics.earth import EarthModel, earth_model
from app.physics.loops import ErrorSources, LoopGains, design_loop_gains
from app.physics.units import ARCMIN_RAD, ARCSEC_RAD, DEG_PER_H_RAD_S, DEG_RAD

# Both hemispheres, up to the ±85° limit.
latitudes = st.floats(min_value=-85.0, max_value=85.0, allow_nan=False)


def _signed(max_abs: float) -> st.SearchStrategy[float]:
    return st.floats(min_value=-max_abs, max_value=max_abs, allow_nan=False)


@st.composite
def earth_models(draw: st.DrawFn) -> EarthModel:
    preset = draw(st.sampled_from(["wgs84", "bott1971"]))
    if draw(st.booleans()):
        return earth_model(preset)
    return earth_model(
        preset,
        earth_rate_rad_s=draw(st.floats(5e-5, 1e-4)),
        gravity_m_s2=draw(st.floats(9.7, 9.9)),
        earth_radius_m=draw(st.floats(6.3e6, 6.8e6)),
    )


@st.composite
def designed_gains(draw: st.DrawFn) -> LoopGains:
    return design_loop_gains(
        draw(earth_models()),
        level_time_constant_s=draw(st.floats(2.0, 60.0)),
        gyrocompass_time_constant_s=draw(st.floats(200.0, 3000.0)),
    )


@st.composite
def general_gains(draw: st.DrawFn) -> LoopGains:
    """Designed gains perturbed off the design (not critically damped, distinct roots)."""
    g = draw(designed_gains())
    f = st.floats(0.5, 2.0)
    return LoopGains(
        k_rn=g.k_rn * draw(f),
        k_bn=g.k_bn * draw(f),
        k_re=g.k_re * draw(f),
        k_be=g.k_be * draw(f),
        k_n=g.k_n * draw(f),
        earth=g.earth,
    )


@st.composite
def error_sources(draw: st.DrawFn) -> ErrorSources:
    return ErrorSources(
        accel_bias_north_m_s2=draw(_signed(1e-3 * 9.80665)),
        accel_bias_east_m_s2=draw(_signed(1e-3 * 9.80665)),
        gyro_drift_north_rad_s=draw(_signed(1.0 * DEG_PER_H_RAD_S)),
        gyro_drift_east_rad_s=draw(_signed(1.0 * DEG_PER_H_RAD_S)),
        gyro_drift_azimuth_rad_s=draw(_signed(1.0 * DEG_PER_H_RAD_S)),
        latitude_error_rad=draw(_signed(30.0 * ARCMIN_RAD)),
        lambda_a_rad=draw(_signed(60.0 * ARCSEC_RAD)),
        lambda_n_rad=draw(_signed(60.0 * ARCSEC_RAD)),
        lambda_e_rad=draw(_signed(60.0 * ARCSEC_RAD)),
        initial_tilt_north_south_rad=draw(_signed(60.0 * ARCMIN_RAD)),
        initial_tilt_east_west_rad=draw(_signed(60.0 * ARCMIN_RAD)),
        initial_azimuth_rad=draw(_signed(5.0 * DEG_RAD)),
    )
