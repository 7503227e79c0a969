"""The incremental shift detector and the decision from sums agree with the whole-series
functions (app/stats/control/), whatever the chunking."""

from __future__ import annotations

import numpy as np
import pytest

from app.stats.averaging import mean_confidence_interval, mean_interval_from_sums
from app.stats.control import (
    advance_shift_detector,
    realignment_decision,
    realignment_recommendation,
    shift_detector_start,
)


def _series(rng: np.random.Generator, n: int, shift_at: int | None, step: float) -> np.ndarray:
    x = rng.normal(0.0, 8.5, n)
    if shift_at is not None:
        x[shift_at:] += step
    return x


@pytest.mark.parametrize("detector", ["cusum", "ewma", "both", "none"])
@pytest.mark.parametrize("case", range(12))
def test_state_matches_whole_series(detector: str, case: int) -> None:
    rng = np.random.default_rng(100 + case)
    n = int(rng.integers(0, 60))
    shift_at = int(rng.integers(0, max(n, 1))) if case % 2 else None
    x = _series(rng, n, shift_at, float(rng.choice([-25.0, 20.0, 12.0])))
    every = int(rng.integers(1, 40))
    state = shift_detector_start(8.5, detector=detector)  # type: ignore[arg-type]
    cuts = sorted(rng.integers(0, n + 1, size=3).tolist())
    for lo, hi in zip([0, *cuts], [*cuts, n], strict=True):
        state = advance_shift_detector(state, x[lo:hi])
    assert state.n == n
    expected = realignment_recommendation(x, 8.5, every, detector=detector)  # type: ignore[arg-type]
    interval = mean_interval_from_sums(n, float(x.sum()), float((x * x).sum()))
    decision = realignment_decision(interval, state, every)
    assert state.alarm_index == expected.alarm_index
    assert state.change_index == expected.change_index
    assert state.alarm_direction == expected.shift_direction
    assert decision.recommended == expected.recommended
    assert decision.trigger == expected.trigger
    assert decision.reason == expected.reason
    if expected.readjust_by_arcmin is None:
        assert decision.readjust_by_arcmin is None
    else:
        assert decision.readjust_by_arcmin == pytest.approx(expected.readjust_by_arcmin)
    if expected.cusum is not None and n:
        assert state.cusum_upper_sigma == pytest.approx(expected.cusum.upper_sigma[-1])
        assert state.cusum_lower_sigma == pytest.approx(expected.cusum.lower_sigma[-1])
    if expected.ewma is not None and n:
        assert state.ewma_arcmin == pytest.approx(expected.ewma.statistic_arcmin[-1])
        half = expected.ewma.upper_limit_arcmin[-1]  # target 0
        assert state.ewma_limit_half_width_arcmin() == pytest.approx(half)


def test_interval_from_sums_matches_values() -> None:
    rng = np.random.default_rng(7)
    x = rng.normal(3.0, 8.5, 25)
    a = mean_interval_from_sums(25, float(x.sum()), float((x * x).sum()))
    b = mean_confidence_interval(x)
    assert a.mean == pytest.approx(b.mean)
    assert a.std == pytest.approx(b.std)
    assert a.half_width == pytest.approx(b.half_width)
    assert mean_interval_from_sums(0, 0.0, 0.0).mean is None
    assert mean_interval_from_sums(1, 2.0, 4.0).half_width is None


def test_offset_rule_and_its_tolerance() -> None:
    x = [5.0, 6.0, 4.0, 5.5, 4.5]
    state = advance_shift_detector(shift_detector_start(8.5), x)
    interval = mean_confidence_interval(x)
    assert realignment_decision(interval, state, offset_tolerance_arcmin=1.0).trigger == "offset"
    assert realignment_decision(interval, state, offset_tolerance_arcmin=10.0).trigger == "none"
    assert realignment_decision(interval, state).trigger == "none"
    with pytest.raises(ValueError, match="offset_tolerance_arcmin"):
        realignment_decision(interval, state, offset_tolerance_arcmin=-1.0)
    with pytest.raises(ValueError, match="state has seen"):
        realignment_decision(mean_confidence_interval(x[:2]), state)
