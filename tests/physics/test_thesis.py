"""Tests of app.physics.thesis: the thesis-vs-computed table is complete and consistent."""

from __future__ import annotations

import math
import re

import pytest

from app.physics import thesis

KINDS = {"agrees", "rounding", "constant", "arithmetic slip", "convention"}


def test_rows_are_well_formed() -> None:
    rows = thesis.thesis_values()
    for r in rows:
        assert set(r) == {"equation", "quantity", "printed", "computed", "unit", "kind", "reason"}
        assert r["kind"] in KINDS
        assert math.isfinite(r["computed"]) and r["printed"] > 0
        assert r["unit"] in {"1", "1/s", "rad/s", "min", "arcsec", "arcmin", "deg/h"}
        assert len(r["reason"]) > 10


def test_every_printed_equation_of_v_d_and_vi_is_listed() -> None:
    eqs = {r["equation"] for r in thesis.thesis_values()}
    expected = {f"5.{k}" for k in range(66, 92)} | {"6.1", "6.2", "6.3", "6.4"}
    assert expected <= eqs


def test_computed_column_against_the_equations_written_out() -> None:
    """The computed column, checked against the thesis's equations evaluated by hand here:
    bott1971 constants (ω₀ = 1.204e-3 rad/s as printed, Ω = 15.04 °/h), τ = 10 s and 900 s,
    φ = 40°, ε = 0.02 °/h."""
    w0 = 1.204e-3
    omega = math.radians(15.04) / 3600.0
    alpha = 1.0 / 900.0
    eps = math.radians(0.02) / 3600.0
    phi = math.radians(40.0)
    arcmin = math.radians(1.0 / 60.0)
    rows = {r["equation"]: r for r in thesis.chapter_v_values()}
    assert rows["5.66"]["computed"] == pytest.approx((1 / 10.0) ** 2 / w0**2, rel=1e-12)
    assert rows["5.70"]["computed"] == pytest.approx(
        alpha / (3 * omega), rel=1e-12
    )  # α³/(ω₀²K_RE Ω)
    east = -eps / (omega * math.cos(phi)) / arcmin  # 5.57: ψ = −ε_E sec φ/Ω
    assert rows["5.82"]["computed"] == pytest.approx(east, rel=1e-12)
    azimuth = 3 * eps / alpha / arcmin  # 5.58: ψ = ε_AZ/(K_N Ω) = 3 ε_AZ/α
    assert abs(rows["5.83"]["computed"]) == pytest.approx(azimuth, rel=1e-12)
    assert rows["5.91"]["computed"] == pytest.approx(math.hypot(east, azimuth), rel=1e-12)


def test_classification_is_honest() -> None:
    """Rounding rows agree within 2 %; slips and conventions are genuinely different."""
    for r in thesis.thesis_values():
        rel = abs(r["computed"]) / r["printed"] - 1.0
        if r["kind"] in {"agrees", "rounding"}:
            assert abs(rel) < 0.02, r
        elif r["kind"] == "arithmetic slip":
            assert abs(rel) > 0.01, r
        elif r["kind"] == "convention":
            assert r["computed"] < 0 < r["printed"], r


@pytest.mark.parametrize("eq", ["5.76", "5.81", "5.86", "5.87", "5.88"])
def test_decimal_slips_are_factors_of_ten(eq: str) -> None:
    r = next(r for r in thesis.chapter_v_values() if r["equation"] == eq)
    assert abs(r["computed"]) / r["printed"] == pytest.approx(10.0, rel=0.05)
    assert re.search("10× too small", r["reason"])
