"""Tests of app.stats.thesis: rows are complete and "computed" comes from the library."""

from __future__ import annotations

import math
from typing import Any

import pytest

from app.stats.acceptance import acceptance_probabilities, table_sigma_from_platforms
from app.stats.averaging import platforms_required
from app.stats.thesis import chapter_vii_values

KEYS = {"equation", "quantity", "printed", "computed", "unit", "reason"}


def rows_by(equation: str) -> list[dict[str, Any]]:
    return [r for r in chapter_vii_values() if r["equation"] == equation]


def test_every_row_is_complete() -> None:
    rows = chapter_vii_values()
    assert len(rows) >= 55
    for row in rows:
        assert set(row) == KEYS
        assert isinstance(row["printed"], int | float)
        assert isinstance(row["computed"], float) and math.isfinite(row["computed"])
        assert row["unit"] in {"", "arcmin", "platforms", "%"}
        assert isinstance(row["reason"], str) and row["reason"]
        assert isinstance(row["quantity"], str) and row["quantity"]


def test_coverage_of_the_printed_numbers() -> None:
    equations = {r["equation"] for r in chapter_vii_values()}
    expected = {f"7.{i}" for i in range(13, 29)} | {"6.4", "6.6", "Fig. 19", "Fig. 20"}
    expected |= {"Table III", "Table IV", "Table V", "VIII", "VII.B"}
    assert expected <= equations
    assert len(rows_by("Table V")) == 16
    assert len(rows_by("VIII")) == 4


def test_computed_values_come_from_the_library() -> None:
    rows = chapter_vii_values()
    four = acceptance_probabilities(8.5, 17.0, table_sigma_from_platforms(8.5, 4))
    conclusion = next(r for r in rows if r["quantity"] == "4 platforms, 2σ: P(A|Ḡ)")
    assert conclusion["printed"] == 29.0
    assert conclusion["computed"] == pytest.approx(100 * four.p_accept_given_bad, rel=1e-15)
    fig = next(r for r in rows if r["equation"] == "Fig. 19" and r["printed"] == 780)
    assert fig["computed"] == platforms_required(8.5, 1.0, 0.999).platforms


def test_the_impossible_table_iv_entry_is_flagged() -> None:
    row = next(r for r in rows_by("Table IV") if r["quantity"] == "P1(A,G), 64 platform(s)")
    assert row["printed"] == 0.6996
    assert "impossible" in str(row["reason"])
    assert float(row["computed"]) < acceptance_probabilities(8.5, 8.5, 1.0625).p_accept


def test_printed_and_computed_agree_roughly() -> None:
    # Sanity on the transcription: every printed number is within 25 % of the exact one,
    # except the known slips flagged in the reasons.
    for row in chapter_vii_values():
        printed, computed = float(row["printed"]), float(row["computed"])
        assert abs(printed - computed) <= 0.25 * abs(computed) + 1e-12, row
