"""One source for the PI-2 geometry, the spec limits and the readout devices (issue 7 §4)."""

from __future__ import annotations

import dataclasses
import math

import pytest

from app.physics.units import ARCMIN_RAD, ARCSEC_RAD, DEG_PER_H_RAD_S, STANDARD_GRAVITY_M_S2
from app.sim.instruments import DEFAULT_READOUT_DEVICE, READOUT_DEVICES, READOUT_LABELS
from app.sim.limits import SPEC_LIMITS, TABLE_I, TABLE_II
from app.sim.platform import PLATFORM_MODELS
from app.sim.table import PI2_GEOMETRY, TABLE_MODELS, screw_tilt_rad
from app.stats.gauss_markov import footnote_expected_std


def test_leveling_screws_stand_inside_the_pi2_base() -> None:
    """Thesis III.A: 17 in wide × 12⅝ in deep; the 0° line (screw 1) along the depth."""
    half_depth, half_width = 12.625 * 0.0254 / 2, 17.0 * 0.0254 / 2
    r = PI2_GEOMETRY.screw_radius_m
    for deg in (0.0, 120.0, 240.0):
        north, east = r * math.cos(math.radians(deg)), r * math.sin(math.radians(deg))
        assert abs(north) < half_depth and abs(east) < half_width
    assert TABLE_MODELS["PI-2"].geometry is PI2_GEOMETRY
    with pytest.raises(ValueError, match=r"leveling screw 1 .* outside"):
        dataclasses.replace(PI2_GEOMETRY, screw_radius_m=0.25)


def test_screw_tilt_is_the_plane_through_the_screw_tops() -> None:
    g = PI2_GEOMETRY
    r, pitch = g.screw_radius_m, g.screw_pitch_m_per_turn
    theta_n, theta_e = screw_tilt_rad((1.0, 0.0, 0.0))
    # screw 1 at north rises one lead; 2 and 3 sit 1.5 r south of it: a rise toward north
    assert theta_e == pytest.approx(pitch / (1.5 * r), rel=1e-9)  # small-angle slope
    assert theta_n == pytest.approx(0.0, abs=1e-15)
    # screws 2 (east of south) up, 3 (west) down: the plate rises toward east → θ_N < 0
    theta_n, theta_e = screw_tilt_rad((0.0, 1.0, -1.0))
    east_spacing = 2 * r * math.sin(math.radians(120.0))
    assert theta_n == pytest.approx(-2 * pitch / east_spacing, rel=1e-6)
    assert theta_e == pytest.approx(0.0, abs=1e-15)
    assert screw_tilt_rad((2.0, 2.0, 2.0)) == pytest.approx((0.0, 0.0), abs=1e-15)
    # the range covers several σ of the 1′ installation tilt
    lim = TABLE_MODELS["PI-2"].screw_range_turns
    assert screw_tilt_rad((lim, 0.0, 0.0))[1] > 10 * ARCMIN_RAD


def test_spec_limits_are_the_thesis_tables_and_feed_the_spec_sheet() -> None:
    assert SPEC_LIMITS["accel_bias_g"].value == 1e-5  # Table I zero stability
    assert SPEC_LIMITS["gyro_drift_level_deg_per_h"].value == 0.02  # Table II
    assert SPEC_LIMITS["gyro_drift_azimuth_deg_per_h"].value == 0.03
    assert SPEC_LIMITS["table_level_arcsec"].value == 30.0  # thesis II
    assert SPEC_LIMITS["table_azimuth_spec_arcmin"].value == 0.5
    assert SPEC_LIMITS["table_azimuth_floor_arcmin"].value == 1.0
    value, unit, source = SPEC_LIMITS["accel_bias_g"]
    assert value == TABLE_I["zero_stability_g"].value
    assert (unit, "Table I" in source) == ("g", True)
    spec = PLATFORM_MODELS["LN-12"]
    g = STANDARD_GRAVITY_M_S2
    assert spec.accel_bias_sigma_m_s2 / g == pytest.approx(TABLE_I["zero_stability_g"].value)
    assert spec.accel_threshold_m_s2 / g == pytest.approx(2e-7)
    assert spec.accel_volts_per_g == pytest.approx(4.9475)  # 4.9475 mA/g into 1 kΩ
    # The short-term drift process reads Table II's figures in its footnote's measurement.
    level, _, azimuth = (
        footnote_expected_std(x / DEG_PER_H_RAD_S, spec.short_term_drift_correlation_time_s)
        for x in spec.gyro_short_term_sigma_rad_s
    )
    assert level == pytest.approx(TABLE_II["short_term_drift_level_deg_per_h"].value)
    assert azimuth == pytest.approx(TABLE_II["short_term_drift_azimuth_deg_per_h"].value)
    assert spec.pickoff_sigma_rad == pytest.approx(6.0 * ARCMIN_RAD)  # VI.C


def test_every_readout_device_has_a_label_stating_its_accuracy() -> None:
    assert set(READOUT_LABELS) == set(READOUT_DEVICES)
    assert next(iter(READOUT_LABELS)) == DEFAULT_READOUT_DEVICE
    bridge, indicator = READOUT_DEVICES["synchro_bridge"], READOUT_DEVICES["angle_indicator"]
    assert bridge.sigma_rad == pytest.approx(10.0 * ARCSEC_RAD)
    assert "(10″)" in READOUT_LABELS["synchro_bridge"]
    assert indicator.sigma_rad == pytest.approx(6.0 * ARCMIN_RAD)
    assert "(6′)" in READOUT_LABELS["angle_indicator"]
