"""Tests of app.physics.units: conversions and angle formatting."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from app.physics import units as u

finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False)


def test_constants_are_consistent() -> None:
    assert math.isclose(u.DEG_RAD, math.radians(1.0), rel_tol=1e-15)
    assert math.isclose(u.ARCMIN_RAD * 60, u.DEG_RAD, rel_tol=1e-15)
    assert math.isclose(u.ARCSEC_RAD * 3600, u.DEG_RAD, rel_tol=1e-15)
    # 1 °/h is one arc second per second.
    assert math.isclose(u.DEG_PER_H_RAD_S, u.ARCSEC_RAD, rel_tol=1e-15)
    assert u.STANDARD_GRAVITY_M_S2 == 9.80665


@given(finite)
def test_round_trips(x: float) -> None:
    assert u.rad_to_deg(u.deg_to_rad(x)) == pytest.approx(x, rel=1e-12, abs=1e-12)
    assert u.rad_to_arcmin(u.arcmin_to_rad(x)) == pytest.approx(x, rel=1e-12, abs=1e-12)
    assert u.rad_to_arcsec(u.arcsec_to_rad(x)) == pytest.approx(x, rel=1e-12, abs=1e-12)
    assert u.rad_s_to_deg_per_h(u.deg_per_h_to_rad_s(x)) == pytest.approx(x, rel=1e-12, abs=1e-12)
    assert u.m_s2_to_g(u.g_to_m_s2(x)) == pytest.approx(x, rel=1e-12, abs=1e-12)


def test_converters_accept_arrays() -> None:
    x = np.array([0.0, 1.0, -2.0])
    np.testing.assert_allclose(u.deg_to_rad(x), np.radians(x), rtol=1e-15)
    np.testing.assert_allclose(u.rad_to_arcsec(u.arcsec_to_rad(x)), x, rtol=1e-14)


def test_known_values() -> None:
    assert u.rad_to_arcsec(1e-5) == pytest.approx(2.0626480624709636, rel=1e-14)
    assert u.rad_s_to_deg_per_h(7.292115e-5) == pytest.approx(15.041068, rel=1e-7)
    assert u.g_to_m_s2(1e-5) == pytest.approx(9.80665e-5, rel=1e-15)


@pytest.mark.parametrize(
    ("angle_deg", "expected"),
    [
        (30.02, "30°01.2′"),
        (30.0, "30°00.0′"),
        (60 + 2 / 60, "60°02.0′"),
        (0.0, "0°00.0′"),
        (-0.5, "-0°30.0′"),
        (59.99999, "60°00.0′"),  # rounding carries into the degrees
        (-1e-9, "0°00.0′"),  # no negative zero
        (359.5, "359°30.0′"),
    ],
)
def test_format_dms(angle_deg: float, expected: str) -> None:
    assert u.format_dms(angle_deg) == expected


def test_format_dms_decimals() -> None:
    assert u.format_dms(30.02, minute_decimals=0) == "30°01′"
    assert u.format_dms(30.02, minute_decimals=2) == "30°01.20′"
    with pytest.raises(ValueError, match="minute_decimals"):
        u.format_dms(1.0, minute_decimals=-1)
    with pytest.raises(ValueError, match="angle_deg"):
        u.format_dms(math.nan)


_DMS = re.compile(r"^(-?)(\d+)°(\d\d)\.(\d)′$")


@given(st.floats(min_value=-720, max_value=720, allow_nan=False))
def test_format_dms_parses_back(angle_deg: float) -> None:
    text = u.format_dms(angle_deg)
    m = _DMS.match(text)
    assert m is not None, text
    minutes = int(m.group(3)) + int(m.group(4)) / 10
    assert minutes < 60
    value = (int(m.group(2)) + minutes / 60) * (-1 if m.group(1) else 1)
    assert abs(value - angle_deg) <= 0.05 / 60 + 1e-9


@given(st.floats(min_value=-720, max_value=720, allow_nan=False))
def test_format_dms_seconds_parses_back(angle_deg: float) -> None:
    text = u.format_dms_seconds(angle_deg)
    m = re.match(r"^(-?)(\d+)°(\d\d)′(\d\d)\.(\d)″$", text)
    assert m is not None, text
    assert int(m.group(3)) < 60
    assert int(m.group(4)) < 60
    value = int(m.group(2)) + int(m.group(3)) / 60 + (int(m.group(4)) + int(m.group(5)) / 10) / 3600
    value *= -1 if m.group(1) else 1
    assert abs(value - angle_deg) <= 0.05 / 3600 + 1e-9


def test_format_arc_units() -> None:
    assert u.format_arcmin(8.4853) == "8.5′"
    assert u.format_arcsec(2.0626) == "2.06″"
    assert u.format_dms_seconds(30.02) == "30°01′12.0″"
    with pytest.raises(ValueError):
        u.format_arcsec(math.inf)
