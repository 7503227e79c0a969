"""Tests of app.physics.units: conversions and angle formatting."""

from __future__ import annotations

import math
import re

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
