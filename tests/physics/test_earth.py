"""Tests of app.physics.earth: presets, overrides, validation."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from app.physics.earth import BOTT1971_SCHULER_FREQUENCY_RAD_S, PRESETS, EarthModel, earth_model
from app.physics.units import DEG_PER_H_RAD_S


def test_wgs84_preset() -> None:
    em = earth_model()
    assert em.preset == "wgs84"
    assert em.earth_rate_rad_s == 7.292115e-5
    assert em.gravity_m_s2 == 9.80665
    assert em.earth_radius_m == 6_371_000.0
    assert em.schuler_frequency_rad_s == pytest.approx(math.sqrt(9.80665 / 6.371e6), rel=1e-15)
    # The thesis's "84.4 minutes" is the real Schuler period.
    assert round(em.schuler_period_min, 1) == 84.4


def test_bott1971_reproduces_the_printed_omega0() -> None:
    em = earth_model("bott1971")
    assert em.schuler_frequency_rad_s == pytest.approx(1.204e-3, rel=1e-15)
    assert BOTT1971_SCHULER_FREQUENCY_RAD_S == 1.204e-3
    assert em.earth_rate_rad_s == pytest.approx(15.04 * DEG_PER_H_RAD_S, rel=1e-15)
    # ... and that value is inconsistent with 84.4 min (digit transposition 1.240 -> 1.204).
    assert em.schuler_period_min == pytest.approx(2 * math.pi / 1.204e-3 / 60, rel=1e-12)
    assert 2 * math.pi / (84.4 * 60) == pytest.approx(1.240e-3, rel=1e-3)


def test_overrides_keep_the_preset_name() -> None:
    em = earth_model("bott1971", earth_rate_rad_s=7.3e-5, gravity_m_s2=9.8, earth_radius_m=6.4e6)
    assert (em.preset, em.earth_rate_rad_s, em.gravity_m_s2, em.earth_radius_m) == (
        "bott1971",
        7.3e-5,
        9.8,
        6.4e6,
    )
    assert em.schuler_period_s == pytest.approx(2 * math.pi * math.sqrt(6.4e6 / 9.8))


@given(
    st.floats(1e-6, 1e-3),
    st.floats(1.0, 30.0),
    st.floats(1e6, 1e8),
)
def test_schuler_properties(rate: float, g: float, r: float) -> None:
    em = earth_model(earth_rate_rad_s=rate, gravity_m_s2=g, earth_radius_m=r)
    assert em.schuler_frequency_rad_s**2 == pytest.approx(g / r, rel=1e-12)
    assert em.schuler_period_s * em.schuler_frequency_rad_s == pytest.approx(2 * math.pi)


def test_unknown_preset() -> None:
    with pytest.raises(ValueError, match=r"unknown earth preset 'grs80'.*'wgs84'.*'bott1971'"):
        earth_model("grs80")


@pytest.mark.parametrize("name", ["earth_rate_rad_s", "gravity_m_s2", "earth_radius_m"])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_non_positive_overrides(name: str, bad: float) -> None:
    with pytest.raises(ValueError, match=name):
        earth_model("wgs84", **{name: bad})


def test_presets_are_frozen() -> None:
    with pytest.raises(AttributeError):
        PRESETS["wgs84"].gravity_m_s2 = 1.0  # type: ignore[misc]
    assert isinstance(PRESETS["bott1971"], EarthModel)
