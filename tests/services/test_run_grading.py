"""The trainer's grade of the procedures that conclude on the table's azimuth: judged on the
interval the run stated, not on the facility's ±30″ (what averaging cannot promise, VI.D)."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import pytest

from app.services.run_grading import _interval_item, _stated_interval


def _run(verdict: str | None, *results: dict[str, Any]) -> Any:
    attempts = [SimpleNamespace(analysis=SimpleNamespace(results=r)) for r in results]
    attempts.append(SimpleNamespace(analysis=None))
    return SimpleNamespace(verdict=verdict, steps=[SimpleNamespace(attempts=attempts)])


def test_the_last_stated_interval_counts() -> None:
    run = _run(
        "pass",
        {"table_azimuth_estimate_arcmin": 2.0, "table_azimuth_half_interval_arcmin": 8.0},
        {"other": 1.0},
        {"table_azimuth_estimate_arcmin": -0.5, "table_azimuth_half_interval_arcmin": 4.2},
    )
    assert _stated_interval(run) == (-0.5, 4.2)
    assert _stated_interval(_run("pass", {"x": 1})) is None


@pytest.mark.parametrize(
    "truth, verdict, inside, agrees",
    [
        (-4.06, "pass", True, True),  # the walkthrough's table: 3.56′ from −0.5′, within 4.2′
        (-5.0, "pass", False, False),  # a false accept: outside what the run promised
        (-5.0, "fail", False, True),
        (3.69, "fail", True, False),  # 4.19′ away: just inside
    ],
)
def test_inside_or_outside_the_promise(
    truth: float, verdict: str, inside: bool, agrees: bool
) -> None:
    item = _interval_item(_run(verdict), truth, (-0.5, 4.2))
    assert (item.verdict_true == "pass") is inside
    assert item.agrees is agrees
    assert "east of north" in item.truth and item.measured.startswith("run said −0.50′ ± 4.20′")
