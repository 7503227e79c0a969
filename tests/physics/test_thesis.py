"""Tests of app.physics.thesis: the thesis-vs-computed table is complete and consistent."""

from __future__ import annotations

import math
import re

import pytest

from app.physics import thesis
from app.physics.budget import error_budget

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


def test_computed_column_comes_from_the_library() -> None:
    _, gains, sources = thesis.thesis_inputs()
    b = error_budget(thesis.THESIS_LATITUDE_DEG, sources, gains)
    rows = {r["equation"]: r for r in thesis.chapter_v_values()}
    assert rows["5.66"]["computed"] == gains.k_rn
    assert rows["5.70"]["computed"] == gains.k_n
    assert rows["5.82"]["computed"] == b.azimuth.terms_arcmin["east_gyro_drift"]
    assert rows["5.91"]["computed"] == b.azimuth.rss_bias_and_drift_arcmin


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
