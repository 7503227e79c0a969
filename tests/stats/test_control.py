"""Tests of app.stats.control: recursions vs closed forms, detectors by Monte Carlo."""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import special

from app.stats.control import (
    cusum,
    cusum_average_run_length,
    ewma,
    realignment_recommendation,
)

SIGMA = 8.5


@settings(max_examples=100, deadline=None)
@given(
    values=st.lists(st.floats(-100, 100), min_size=1, max_size=60),
    k=st.floats(0.0, 2.0),
    target=st.floats(-10, 10),
)
def test_cusum_equals_the_walk_minus_its_running_minimum(
    values: list[float], k: float, target: float
) -> None:
    r = cusum(values, SIGMA, target_arcmin=target, reference_k_sigma=k, decision_h_sigma=1e9)
    u = (np.asarray(values) - target) / SIGMA
    walk_up = np.concatenate([[0.0], np.cumsum(u - k)])
    walk_down = np.concatenate([[0.0], np.cumsum(-u - k)])
    expected_up = walk_up[1:] - np.minimum.accumulate(walk_up)[1:]
    expected_down = walk_down[1:] - np.minimum.accumulate(walk_down)[1:]
    np.testing.assert_allclose(r.upper_sigma, expected_up, atol=1e-9)
    np.testing.assert_allclose(r.lower_sigma, expected_down, atol=1e-9)
    assert r.alarm_index is None


@settings(max_examples=100, deadline=None)
@given(
    values=st.lists(st.floats(-100, 100), min_size=1, max_size=60),
    lam=st.floats(0.01, 1.0),
    target=st.floats(-10, 10),
)
def test_ewma_equals_the_weighted_sum(values: list[float], lam: float, target: float) -> None:
    r = ewma(values, SIGMA, target_arcmin=target, smoothing=lam, limit_width_sigma=1e9)
    x = np.asarray(values)
    for i in range(x.size):
        weights = lam * (1 - lam) ** np.arange(i, -1, -1)
        expected = (1 - lam) ** (i + 1) * target + np.sum(weights * x[: i + 1])
        assert r.statistic_arcmin[i] == pytest.approx(expected, abs=1e-9)
    assert r.alarm_index is None


def test_ewma_limits_are_the_exact_standard_deviation() -> None:
    # Var(w_i) by direct summation of the weights, independent of the closed form.
    lam, width = 0.3, 2.5
    r = ewma(np.zeros(12), SIGMA, smoothing=lam, limit_width_sigma=width)
    for i in range(12):
        weights = lam * (1 - lam) ** np.arange(i + 1)
        sd = SIGMA * math.sqrt(float(np.sum(weights**2)))
        assert r.upper_limit_arcmin[i] == pytest.approx(width * sd, rel=1e-12)
        assert r.lower_limit_arcmin[i] == pytest.approx(-width * sd, rel=1e-12)


def _run_lengths(alarms: npt.NDArray[np.bool_]) -> npt.NDArray[np.int64]:
    first = np.argmax(alarms, axis=1)
    assert np.all(alarms.any(axis=1)), "horizon too short"
    return first + 1


def _cusum_alarms(u: npt.NDArray[np.float64], k: float, h: float) -> npt.NDArray[np.bool_]:
    cp = np.zeros(u.shape[0])
    cm = np.zeros(u.shape[0])
    alarms = np.zeros(u.shape, dtype=bool)
    for i in range(u.shape[1]):
        cp = np.maximum(0.0, cp + u[:, i] - k)
        cm = np.maximum(0.0, cm - u[:, i] - k)
        alarms[:, i] = (cp > h) | (cm > h)
    return alarms


def test_cusum_in_control_arl_by_monte_carlo() -> None:
    k, h = 0.5, 4.0
    arl = cusum_average_run_length(k, h)
    rng = np.random.default_rng(2024)
    u = rng.standard_normal((3000, 2000))
    lengths = _run_lengths(_cusum_alarms(u, k, h))
    se = lengths.std(ddof=1) / math.sqrt(lengths.size)
    assert abs(lengths.mean() - arl) < 4 * se + 0.01 * arl
    # the vectorised reference agrees with the library on a sample path
    one = cusum(u[0, :400] * SIGMA, SIGMA, reference_k_sigma=k, decision_h_sigma=h)
    assert one.alarm_index == int(lengths[0]) - 1 or one.alarm_index is None


def test_cusum_detects_a_two_sigma_step_quickly() -> None:
    k, h = 0.5, 5.0
    arl1 = cusum_average_run_length(k, h, shift_sigma=2.0)
    assert 3.0 < arl1 < 5.0
    rng = np.random.default_rng(99)
    u = rng.standard_normal((20_000, 40)) + 2.0
    lengths = _run_lengths(_cusum_alarms(u, k, h))
    se = lengths.std(ddof=1) / math.sqrt(lengths.size)
    assert abs(lengths.mean() - arl1) < 4 * se + 0.02 * arl1
    assert np.mean(lengths <= 6) > 0.9


def test_cusum_arl_markov_chain_properties() -> None:
    arl0 = cusum_average_run_length(0.5, 5.0)
    assert 440 < arl0 < 490  # literature: ≈ 465 for k = 0.5, h = 5 (two-sided)
    one_sided = cusum_average_run_length(0.5, 5.0, two_sided=False)
    assert one_sided == pytest.approx(2 * arl0, rel=1e-12)
    coarse = cusum_average_run_length(0.5, 5.0, states=100)
    assert coarse == pytest.approx(arl0, rel=0.01)
    assert cusum_average_run_length(0.5, 5.0, 1.0) < arl0
    with pytest.raises(ValueError, match="decision_h_sigma"):
        cusum_average_run_length(0.5, 0.0)


def test_ewma_per_sample_false_alarm_rate_is_exact() -> None:
    lam, width = 0.2, 2.0
    rng = np.random.default_rng(3)
    trials, steps = 20_000, 25
    x = rng.normal(0.0, SIGMA, (trials, steps))
    w = np.zeros(trials)
    beyond = np.zeros((trials, steps), dtype=bool)
    limits = ewma(np.zeros(steps), SIGMA, smoothing=lam, limit_width_sigma=width)
    for i in range(steps):
        w = lam * x[:, i] + (1 - lam) * w
        beyond[:, i] = w > limits.upper_limit_arcmin[i]
    rate = 2 * float(special.ndtr(-width)) / 2  # upper side only
    se = math.sqrt(rate * (1 - rate) / trials)
    for i in (0, 1, 4, 24):
        assert abs(beyond[:, i].mean() - rate) < 5 * se, i


def test_ewma_detects_a_two_sigma_step() -> None:
    rng = np.random.default_rng(8)
    delays = []
    for _ in range(2000):
        values = rng.normal(0.0, SIGMA, 40)
        values[10:] += 2 * SIGMA
        r = ewma(values, SIGMA)
        assert r.alarm_index is not None
        if r.alarm_index >= 10:
            delays.append(r.alarm_index - 10 + 1)
    assert len(delays) > 1900
    assert np.mean(delays) < 5.0


def test_cusum_false_alarms_within_an_epoch_are_rare() -> None:
    rng = np.random.default_rng(12)
    alarms = sum(
        cusum(rng.normal(0.0, SIGMA, 16), SIGMA).alarm_index is not None for _ in range(4000)
    )
    assert alarms / 4000 < 0.05


def test_change_point_estimates() -> None:
    rng = np.random.default_rng(4)
    values = rng.normal(0.0, SIGMA, 30)
    values[12:] += 3 * SIGMA
    c = cusum(values, SIGMA)
    e = ewma(values, SIGMA)
    assert c.alarm_direction == e.alarm_direction == "up"
    assert c.change_index is not None and abs(c.change_index - 12) <= 2
    assert e.change_index is not None and abs(e.change_index - 12) <= 3
    down = cusum(-values, SIGMA)
    assert down.alarm_direction == "down" and down.change_index == c.change_index


def test_detector_validation() -> None:
    with pytest.raises(ValueError, match="platform_sigma_arcmin"):
        cusum([1.0], 0.0)
    with pytest.raises(ValueError, match="reference_k_sigma"):
        cusum([1.0], 1.0, reference_k_sigma=-1)
    with pytest.raises(ValueError, match="smoothing"):
        ewma([1.0], 1.0, smoothing=1.5)
    with pytest.raises(ValueError, match="results_arcmin"):
        ewma([1.0, math.nan], 1.0)
    assert cusum([], 1.0).alarm_index is None
    assert ewma([], 1.0).statistic_arcmin.size == 0


# ------------------------------------------------------------------------ recommendation


def test_recommendation_after_every_n() -> None:
    rng = np.random.default_rng(21)
    values = rng.normal(-3.0, 2.0, 16)
    r = realignment_recommendation(values, SIGMA)
    assert r.recommended and r.trigger == "count"
    assert r.readjust_by_arcmin == pytest.approx(values.mean())
    assert r.results_until_due == 0
    assert r.reason.startswith("16 results since the last realignment; mean −")
    assert (
        "(95 %)" in r.reason and "turn the table 3.0′ east (clockwise seen from above)" in r.reason
    )
    early = realignment_recommendation(values[:9], SIGMA)
    assert not early.recommended and early.trigger == "none"
    assert early.results_until_due == 7 and "(7 more)" in early.reason
    assert "no shift detected" in early.reason
    custom = realignment_recommendation(values[:9], SIGMA, every_n=9)
    assert custom.recommended and custom.trigger == "count"


def test_recommendation_on_a_bumped_table() -> None:
    rng = np.random.default_rng(22)
    values = rng.normal(0.0, SIGMA, 10)
    values[5:] += 25.0
    detectors: tuple[Literal["cusum", "ewma", "both"], ...] = ("cusum", "ewma", "both")
    for detector in detectors:
        r = realignment_recommendation(values, SIGMA, detector=detector)
        assert r.recommended and r.trigger == "shift", detector
        assert r.change_index is not None and r.alarm_index is not None
        assert r.shift_direction == "up"
        assert r.readjust_by_arcmin == pytest.approx(values[r.change_index :].mean())
        turn = f"turn the table {abs(r.readjust_by_arcmin):.1f}′ west (counterclockwise seen from above)"
        assert "Shift detected" in r.reason and turn in r.reason  # upward: the table went east
    quiet = realignment_recommendation(values, SIGMA, detector="none")
    assert not quiet.recommended and quiet.cusum is None and quiet.ewma is None


def test_recommendation_small_epochs() -> None:
    empty = realignment_recommendation([], SIGMA)
    assert not empty.recommended and empty.n == 0 and empty.interval.mean is None
    assert "No results since the last realignment" in empty.reason
    one = realignment_recommendation([3.0], SIGMA)
    assert not one.recommended and "one result" in one.reason
    with pytest.raises(ValueError, match="every_n"):
        realignment_recommendation([1.0], SIGMA, every_n=0)
    with pytest.raises(ValueError, match="detector"):
        realignment_recommendation([1.0], SIGMA, detector="shewhart")  # type: ignore[arg-type]


@settings(max_examples=100, deadline=None)
@given(values=st.lists(st.floats(-60, 60), max_size=40), every_n=st.integers(1, 30))
def test_recommendation_is_consistent(values: list[float], every_n: int) -> None:
    r = realignment_recommendation(values, SIGMA, every_n=every_n, detector="both")
    assert r.n == len(values)
    assert r.recommended == (r.trigger != "none")
    assert (r.readjust_by_arcmin is None) == (not r.recommended)
    if len(values) >= every_n:
        assert r.recommended
    assert r.reason and "nan" not in r.reason.lower()
