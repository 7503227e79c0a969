"""Tests of app.physics.readout: readout error combination (thesis 6.3–6.4, VI.E)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from app.physics.budget import ErrorBudget, error_budget
from app.physics.earth import earth_model
from app.physics.loops import ErrorSources, design_loop_gains
from app.physics.readout import (
    READOUT_DEVICE_ERROR_ARCMIN,
    AxisReadoutError,
    readout_error_budget,
    rss,
)

from .strategies import designed_gains, error_sources, latitudes


def _thesis_budget() -> ErrorBudget:
    return error_budget(
        40.0, ErrorSources.from_api_units(), design_loop_gains(earth_model("bott1971"))
    )


def test_thesis_6_3_6_4_assume_the_synchro_bridge() -> None:
    b = _thesis_budget()
    bridge = readout_error_budget(b, "synchro_bridge", mounting_repeatability_arcsec=0.0)
    platform_az = b.azimuth.rss_arcmin
    assert bridge.azimuth.total_arcmin == pytest.approx(
        math.sqrt(platform_az**2 + 6.0**2 + (10 / 60) ** 2), rel=1e-12
    )
    assert round(bridge.azimuth.total_arcmin, 1) == 8.5  # 6.4
    assert round(bridge.level_arcmin, 1) == 6.0  # 6.3
    indicator = readout_error_budget(b, "angle_indicator", mounting_repeatability_arcsec=0.0)
    # DESIGN.md: with the 6′ indicator the azimuth σ grows to ≈ √(6² + 6² + 6²) ≈ 10.4′.
    assert indicator.azimuth.total_arcmin == pytest.approx(rss(6, 6, 6), abs=0.05)
    assert indicator.level_arcmin == pytest.approx(rss(6, 6), abs=0.01)


def test_mounting_changes_totals_negligibly() -> None:
    b = _thesis_budget()
    with_m = readout_error_budget(b)
    without = readout_error_budget(b, mounting_repeatability_arcsec=0.0)
    assert 0 < with_m.azimuth.total_arcmin - without.azimuth.total_arcmin < 0.01
    assert with_m.azimuth.mounting_arcmin == pytest.approx(20 / 60)


@given(
    latitudes,
    error_sources(),
    designed_gains(),
    st.sampled_from(sorted(READOUT_DEVICE_ERROR_ARCMIN)),
)
def test_random_and_fixed_parts_add_up(lat, s, gains, device) -> None:
    r = readout_error_budget(error_budget(lat, s, gains), device)
    for axis in (r.level_north_south, r.level_east_west, r.azimuth):
        assert axis.total_arcmin**2 == pytest.approx(
            axis.random_arcmin**2 + axis.fixed_floor_arcmin**2, rel=1e-9
        )
        assert axis.sigma_of_mean_arcmin(1) == pytest.approx(axis.total_arcmin, rel=1e-9)
        s16, s1000 = axis.sigma_of_mean_arcmin(16), axis.sigma_of_mean_arcmin(1000)
        assert axis.fixed_floor_arcmin <= s1000 <= s16 <= axis.total_arcmin * (1 + 1e-12)
        assert axis.fixed_floor_arcmin >= READOUT_DEVICE_ERROR_ARCMIN[device] * (1 - 1e-12)


def test_sigma_of_mean_against_monte_carlo() -> None:
    """Fixed errors drawn once per site, random ones per platform: σ of the n-platform mean."""
    axis = AxisReadoutError(
        platform_alignment_arcmin=6.0,
        latitude_error_arcmin=0.15,
        pickoff_synchro_arcmin=6.0,
        readout_device_arcmin=6.0,
        mounting_arcmin=1 / 3,
        total_arcmin=rss(6.0, 6.0, 6.0, 1 / 3),
        random_arcmin=math.sqrt(6.0**2 - 0.15**2 + 6.0**2 + (1 / 3) ** 2),
        fixed_floor_arcmin=rss(0.15, 6.0),
    )
    rng = np.random.default_rng(19710601)
    sites, n = 20_000, 9
    fixed = rng.normal(0.0, axis.fixed_floor_arcmin, size=sites)
    random = rng.normal(0.0, axis.random_arcmin, size=(sites, n))
    means = fixed + random.mean(axis=1)
    expected = axis.sigma_of_mean_arcmin(n)
    # Standard error of a sample σ is σ/√(2N): allow 5 of them.
    assert np.std(means, ddof=1) == pytest.approx(expected, rel=5 / math.sqrt(2 * sites))


def test_validation() -> None:
    b = _thesis_budget()
    with pytest.raises(ValueError, match="unknown readout_device 'dial'"):
        readout_error_budget(b, "dial")
    with pytest.raises(ValueError, match="pickoff_synchro_arcmin"):
        readout_error_budget(b, pickoff_synchro_arcmin=-1.0)
    custom = readout_error_budget(b, "custom", readout_device_arcmin=1.0)
    assert custom.azimuth.readout_device_arcmin == 1.0
    z = custom.azimuth
    with pytest.raises(ValueError, match="platforms"):
        z.sigma_of_mean_arcmin(0)


def test_rss() -> None:
    assert rss() == 0.0
    assert rss(3.0, 4.0) == 5.0
    assert rss(-3.0, 4.0) == 5.0
