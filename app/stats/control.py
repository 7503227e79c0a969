"""Shift detection on gyrocompass results and the running-average realignment rule.

Thesis VIII: keep a record of the gyrocompass test results on each table; after 16 more
platforms (configurable) readjust the table azimuth by the average misalignment they show. Each
result is ``Z = X + Y``: the platform's own error X ~ N(0, σx²) plus the table's residual
misalignment Y, constant within an epoch. Between realignments the results should therefore
scatter with σx about a steady mean; a table that was bumped shows a step in that mean.

Two classical detectors standardize the results by the platform σ (taken from the spec):

* the tabular two-sided CUSUM (Page 1954; reference value k and decision interval h in σ units),
  with the Brook–Evans Markov-chain average run length (:func:`cusum_average_run_length`);
* the EWMA chart (Roberts 1959) with the exact time-varying limits
  ``target ± L σ √(λ/(2−λ) (1 − (1−λ)^{2i}))``.

:func:`realignment_recommendation` combines the count rule of the thesis with the detectors and
returns a sentence a technician can act on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt
from scipy import special

from app.stats._validation import (
    check_finite,
    check_int_at_least,
    check_open_unit,
    check_positive,
)
from app.stats.averaging import MeanInterval, mean_confidence_interval, mean_interval_from_sums

__all__ = [
    "CusumResult",
    "EwmaResult",
    "RealignmentDecision",
    "Recommendation",
    "ShiftDetectorState",
    "WindowSums",
    "advance_shift_detector",
    "cusum",
    "cusum_average_run_length",
    "ewma",
    "realignment_decision",
    "realignment_recommendation",
    "shift_detector_start",
]

Direction = Literal["up", "down"]


@dataclass(frozen=True)
class CusumResult:
    """Tabular two-sided CUSUM of standardized results.

    Attributes
    ----------
    upper_sigma : numpy.ndarray
        ``C⁺_i = max(0, C⁺_{i−1} + u_i − k)``, with ``u_i = (z_i − target)/σ``.
    lower_sigma : numpy.ndarray
        ``C⁻_i = max(0, C⁻_{i−1} − u_i − k)`` (positive for a downward shift).
    reference_k_sigma : float
        k, in σ units.
    decision_h_sigma : float
        h, in σ units: the chart signals when ``C⁺`` or ``C⁻`` exceeds h.
    alarm_index : int or None
        0-based index of the first result at which the chart signals.
    alarm_direction : {"up", "down"} or None
        Which side signalled.
    change_index : int or None
        Estimated first result after the shift: one past the last index, before the alarm,
        at which the signalling sum was zero.
    """

    upper_sigma: npt.NDArray[np.float64]
    lower_sigma: npt.NDArray[np.float64]
    reference_k_sigma: float
    decision_h_sigma: float
    alarm_index: int | None
    alarm_direction: Direction | None
    change_index: int | None


@dataclass(frozen=True)
class EwmaResult:
    """EWMA chart with exact time-varying limits.

    Attributes
    ----------
    statistic_arcmin : numpy.ndarray
        ``w_i = λ z_i + (1 − λ) w_{i−1}``, ``w_0 = target``.
    lower_limit_arcmin : numpy.ndarray
        ``target − L σ √(λ/(2−λ) (1 − (1−λ)^{2i}))``, i = 1, 2, ….
    upper_limit_arcmin : numpy.ndarray
        The matching upper limit.
    smoothing : float
        λ.
    limit_width_sigma : float
        L.
    alarm_index : int or None
        0-based index of the first result outside the limits.
    alarm_direction : {"up", "down"} or None
        Which limit was crossed.
    change_index : int or None
        Estimated first result after the shift: one past the last index, before the alarm, at
        which the statistic was on the other side of the target.
    """

    statistic_arcmin: npt.NDArray[np.float64]
    lower_limit_arcmin: npt.NDArray[np.float64]
    upper_limit_arcmin: npt.NDArray[np.float64]
    smoothing: float
    limit_width_sigma: float
    alarm_index: int | None
    alarm_direction: Direction | None
    change_index: int | None


@dataclass(frozen=True)
class Recommendation:
    """Whether to readjust the table azimuth now, and why (thesis VIII).

    Attributes
    ----------
    recommended : bool
        True when a readjustment by ``readjust_by_arcmin`` is recommended now.
    reason : str
        Plain sentence(s) for the technician.
    trigger : {"count", "shift", "none"}
        What triggered the recommendation (``"none"`` when none is made).
    n : int
        Results since the last realignment.
    interval : MeanInterval
        Student-t interval of the mean of all results since the last realignment.
    readjust_by_arcmin : float or None
        The mean to remove by the readjustment: of all results of the epoch (count trigger) or
        of the results since the estimated shift (shift trigger); None when not recommended.
    readjust_interval : MeanInterval or None
        The interval of the results that ``readjust_by_arcmin`` is the mean of.
    results_until_due : int
        How many more results until the count rule falls due (0 when due).
    alarm_index : int or None
        Index (0-based, within the epoch) of the first shift alarm.
    change_index : int or None
        Estimated first result after the shift.
    shift_direction : {"up", "down"} or None
        Direction of the detected shift.
    detector : str
        The detector(s) used: ``"cusum"``, ``"ewma"``, ``"both"`` or ``"none"``.
    cusum : CusumResult or None
        The CUSUM chart, when computed.
    ewma : EwmaResult or None
        The EWMA chart, when computed.
    """

    recommended: bool
    reason: str
    trigger: Literal["count", "shift", "none"]
    n: int
    interval: MeanInterval
    readjust_by_arcmin: float | None
    readjust_interval: MeanInterval | None
    results_until_due: int
    alarm_index: int | None
    change_index: int | None
    shift_direction: Direction | None
    detector: str
    cusum: CusumResult | None
    ewma: EwmaResult | None


def _results_array(results_arcmin: npt.ArrayLike) -> npt.NDArray[np.float64]:
    try:
        x = np.asarray(results_arcmin, dtype=float).ravel()
    except (TypeError, ValueError) as exc:
        raise ValueError("results_arcmin must be real numbers") from exc
    if not np.all(np.isfinite(x)):
        raise ValueError("results_arcmin must all be finite")
    return x


def _last_zero_before(values: npt.NDArray[np.float64], alarm: int) -> int:
    zeros = np.flatnonzero(values[:alarm] <= 0.0)
    return int(zeros[-1]) + 1 if zeros.size else 0


def cusum(
    results_arcmin: npt.ArrayLike,
    platform_sigma_arcmin: float,
    *,
    target_arcmin: float = 0.0,
    reference_k_sigma: float = 0.5,
    decision_h_sigma: float = 5.0,
) -> CusumResult:
    """Tabular two-sided CUSUM of gyrocompass results (shift detection, DESIGN §4).

    With ``u_i = (z_i − target)/σ``: ``C⁺_i = max(0, C⁺_{i−1} + u_i − k)``,
    ``C⁻_i = max(0, C⁻_{i−1} − u_i − k)``, ``C⁺_0 = C⁻_0 = 0``; signal when either exceeds h.
    The defaults k = 0.5, h = 5 are tuned to a 1σ shift; in control (results N(target, σ²))
    the average run length is about 465 results, and a 2σ step is signalled after about 4.

    Parameters
    ----------
    results_arcmin : array_like of float
        Results since the last realignment, oldest first.
    platform_sigma_arcmin : float
        σ > 0 of one result about the table's mean (the platform σx, 8.5′ in the thesis).
    target_arcmin : float, optional
        In-control mean, default 0 (the table is taken as aligned after a realignment).
    reference_k_sigma : float, optional
        k ≥ 0 in σ units, default 0.5 (half the shift to be detected fastest).
    decision_h_sigma : float, optional
        h > 0 in σ units, default 5.

    Returns
    -------
    CusumResult
        Both sums per result, the first alarm and the estimated start of the shift.

    Examples
    --------
    >>> r = cusum([1.0, -2.0, 20.0, 18.0, 25.0], 8.5)
    >>> r.alarm_index, r.alarm_direction, r.change_index
    (4, 'up', 2)
    """
    x = _results_array(results_arcmin)
    sigma = check_positive("platform_sigma_arcmin", platform_sigma_arcmin)
    target = check_finite("target_arcmin", target_arcmin)
    k = check_finite("reference_k_sigma", reference_k_sigma)
    if k < 0.0:
        raise ValueError(f"reference_k_sigma must be >= 0, got {k!r}")
    h = check_positive("decision_h_sigma", decision_h_sigma)
    u = (x - target) / sigma
    upper = np.empty(x.size)
    lower = np.empty(x.size)
    cp = cm = 0.0
    alarm: int | None = None
    direction: Direction | None = None
    for i, ui in enumerate(u):
        cp = max(0.0, cp + ui - k)
        cm = max(0.0, cm - ui - k)
        upper[i] = cp
        lower[i] = cm
        if alarm is None and (cp > h or cm > h):
            alarm = i
            direction = "up" if cp - h >= cm - h else "down"
    change: int | None = None
    if alarm is not None:
        change = _last_zero_before(upper if direction == "up" else lower, alarm)
    return CusumResult(
        upper_sigma=upper,
        lower_sigma=lower,
        reference_k_sigma=k,
        decision_h_sigma=h,
        alarm_index=alarm,
        alarm_direction=direction,
        change_index=change,
    )


def cusum_average_run_length(
    reference_k_sigma: float = 0.5,
    decision_h_sigma: float = 5.0,
    shift_sigma: float = 0.0,
    *,
    two_sided: bool = True,
    states: int = 400,
) -> float:
    """Average run length of the tabular CUSUM by the Brook–Evans Markov chain.

    The one-sided sum on [0, h] is discretized into ``states`` cells of width
    ``w = 2h/(2m − 1)`` (cell 0 is the atom at 0); the ARL from a zero start is the first
    element of ``(I − R)⁻¹ 1``. The two-sided ARL combines the two one-sided ones by
    ``1/ARL = 1/ARL⁺ + 1/ARL⁻`` (Lucas and Crosier 1982), accurate for k ≥ 0.5-ish designs.

    Parameters
    ----------
    reference_k_sigma : float, optional
        k ≥ 0, default 0.5.
    decision_h_sigma : float, optional
        h > 0, default 5.
    shift_sigma : float, optional
        True mean shift δ of the standardized results, default 0 (in control).
    two_sided : bool, optional
        Two-sided chart (default) or the upper one alone.
    states : int, optional
        Number of Markov states (≥ 10), default 400.

    Returns
    -------
    float
        Expected number of results up to and including the first signal.

    Examples
    --------
    >>> round(cusum_average_run_length(0.5, 5.0))
    465
    >>> round(cusum_average_run_length(0.5, 5.0, 2.0), 1)
    4.0
    """
    k = check_finite("reference_k_sigma", reference_k_sigma)
    if k < 0.0:
        raise ValueError(f"reference_k_sigma must be >= 0, got {k!r}")
    h = check_positive("decision_h_sigma", decision_h_sigma)
    delta = check_finite("shift_sigma", shift_sigma)
    m = check_int_at_least("states", states, 10)

    def one_sided(mean: float) -> float:
        w = 2.0 * h / (2 * m - 1)
        i = np.arange(m)[:, None]
        j = np.arange(m)[None, :]
        centre = (j - i) * w + k - mean
        r = special.ndtr(centre + 0.5 * w) - special.ndtr(centre - 0.5 * w)
        r[:, 0] = special.ndtr(-np.arange(m) * w + 0.5 * w + k - mean)
        arl = np.linalg.solve(np.eye(m) - r, np.ones(m))
        return float(arl[0])

    up = one_sided(delta)
    if not two_sided:
        return up
    down = one_sided(-delta)
    return 1.0 / (1.0 / up + 1.0 / down)


def ewma(
    results_arcmin: npt.ArrayLike,
    platform_sigma_arcmin: float,
    *,
    target_arcmin: float = 0.0,
    smoothing: float = 0.2,
    limit_width_sigma: float = 3.0,
) -> EwmaResult:
    """EWMA chart of gyrocompass results with exact time-varying limits (DESIGN §4).

    ``w_i = λ z_i + (1 − λ) w_{i−1}``, ``w_0 = target``; in control ``Var w_i =
    σ² λ/(2−λ) (1 − (1−λ)^{2i})`` exactly, so each limit ``target ± L √Var w_i`` is crossed
    with probability ``2Q(L)`` at every i (0.27 % for L = 3).

    Parameters
    ----------
    results_arcmin : array_like of float
        Results since the last realignment, oldest first.
    platform_sigma_arcmin : float
        σ > 0 of one result.
    target_arcmin : float, optional
        In-control mean, default 0.
    smoothing : float, optional
        λ, 0 < λ ≤ 1, default 0.2 (λ = 1 is a Shewhart chart).
    limit_width_sigma : float, optional
        L > 0, default 3.

    Returns
    -------
    EwmaResult
        Statistic and limits per result, the first alarm and the estimated start of the shift.

    Examples
    --------
    >>> r = ewma([1.0, -2.0, 20.0, 18.0, 25.0], 8.5)
    >>> r.alarm_index, r.alarm_direction
    (4, 'up')
    """
    x = _results_array(results_arcmin)
    sigma = check_positive("platform_sigma_arcmin", platform_sigma_arcmin)
    target = check_finite("target_arcmin", target_arcmin)
    lam = check_positive("smoothing", smoothing)
    if lam > 1.0:
        raise ValueError(f"smoothing must satisfy 0 < smoothing <= 1, got {lam!r}")
    width = check_positive("limit_width_sigma", limit_width_sigma)
    stat = np.empty(x.size)
    w = target
    for index, value in enumerate(x):
        w = lam * value + (1.0 - lam) * w
        stat[index] = w
    steps = np.arange(1, x.size + 1)
    half = width * sigma * np.sqrt(lam / (2.0 - lam) * (1.0 - (1.0 - lam) ** (2 * steps)))
    upper = target + half
    lower = target - half
    outside = np.flatnonzero((stat > upper) | (stat < lower))
    alarm: int | None = int(outside[0]) if outside.size else None
    direction: Direction | None = None
    change: int | None = None
    if alarm is not None:
        direction = "up" if stat[alarm] > upper[alarm] else "down"
        other_side = stat[:alarm] <= target if direction == "up" else stat[:alarm] >= target
        crossings = np.flatnonzero(other_side)
        change = int(crossings[-1]) + 1 if crossings.size else 0
    return EwmaResult(
        statistic_arcmin=stat,
        lower_limit_arcmin=lower,
        upper_limit_arcmin=upper,
        smoothing=lam,
        limit_width_sigma=width,
        alarm_index=alarm,
        alarm_direction=direction,
        change_index=change,
    )


def _signed(value: float) -> str:
    """``+3.2′ east of north`` / ``−3.2′ west of north`` (a true minus sign): the results' sense,
    the table's 0° line east of the platforms' north."""
    text = f"{value:+.1f}′".replace("-", "−")
    if text in ("+0.0′", "−0.0′"):
        return "0.0′ (on north)"
    return f"{text} {'east' if value > 0 else 'west'} of north"


def _turn(mean: float) -> str:
    """What to do to the barrel for a mean misalignment: the turn that takes it out."""
    if abs(mean) < 0.05:
        return "the table is on north: no turn"
    way = (
        "west (counterclockwise seen from above)"
        if mean > 0
        else "east (clockwise seen from above)"
    )
    return f"turn the table {abs(mean):.1f}′ {way}"


def _mean_text(interval: MeanInterval) -> str:
    assert interval.mean is not None
    if interval.half_width is None:
        return f"mean {_signed(interval.mean)} (one result, no interval yet)"
    return (
        f"mean {_signed(interval.mean)} ± {interval.half_width:.1f}′ "
        f"({100 * interval.confidence:g} %)"
    )


def _plural(n: int) -> str:
    return f"{n} result" if n == 1 else f"{n} results"


def realignment_recommendation(
    results_arcmin_since_epoch: npt.ArrayLike,
    platform_sigma_arcmin: float,
    every_n: int = 16,
    *,
    confidence: float = 0.95,
    detector: Literal["cusum", "ewma", "both", "none"] = "cusum",
    target_arcmin: float = 0.0,
    reference_k_sigma: float = 0.5,
    decision_h_sigma: float = 5.0,
    smoothing: float = 0.2,
    limit_width_sigma: float = 3.0,
) -> Recommendation:
    """Recommend readjusting the table azimuth by the running mean (thesis VIII).

    The thesis readjusts after 16 more platforms by the mean of their gyrocompass results. This
    recommends that when ``every_n`` results have accumulated since the last realignment, or
    earlier when the shift detector signals (a bumped table): then the readjustment is by the
    mean of the results since the estimated start of the shift. The mean's interval uses
    Student's t (σ estimated from the results).

    Parameters
    ----------
    results_arcmin_since_epoch : array_like of float
        Gyrocompass azimuth differences since the last realignment, oldest first.
    platform_sigma_arcmin : float
        σx > 0 of one result (8.5′).
    every_n : int, optional
        Count rule, ≥ 1; default 16 (thesis VIII).
    confidence : float, optional
        γ for the intervals in the reason, default 0.95.
    detector : {"cusum", "ewma", "both", "none"}, optional
        Shift detector(s); with "both" the earlier alarm is used. Default "cusum".
    target_arcmin : float, optional
        In-control mean of the results, default 0.
    reference_k_sigma : float, optional
        CUSUM k, default 0.5.
    decision_h_sigma : float, optional
        CUSUM h, default 5.
    smoothing : float, optional
        EWMA λ, default 0.2.
    limit_width_sigma : float, optional
        EWMA L, default 3.

    Returns
    -------
    Recommendation
        ``recommended``, a ``reason`` sentence, the trigger, the amount to readjust by and the
        charts.

    Examples
    --------
    >>> values = [-3.0, 4.5, -9.0, 2.0, -6.5, 1.0, -4.0, -8.0,
    ...           3.0, -2.5, -7.0, 0.5, -5.0, -1.5, -6.0, -9.5]
    >>> r = realignment_recommendation(values, 8.5)
    >>> r.recommended, r.trigger
    (True, 'count')
    >>> r.reason
    '16 results since the last realignment; mean −3.2′ west of north ± 2.4′ (95 %). Readjust: turn the table 3.2′ east (clockwise seen from above) to take out the mean; this starts a new epoch.'
    """
    x = _results_array(results_arcmin_since_epoch)
    sigma = check_positive("platform_sigma_arcmin", platform_sigma_arcmin)
    due_after = check_int_at_least("every_n", every_n, 1)
    gamma = check_open_unit("confidence", confidence)
    if detector not in ("cusum", "ewma", "both", "none"):
        raise ValueError(f"detector must be 'cusum', 'ewma', 'both' or 'none', got {detector!r}")
    n = int(x.size)
    interval = mean_confidence_interval(x, gamma)
    until_due = max(due_after - n, 0)

    chart_c = (
        cusum(
            x,
            sigma,
            target_arcmin=target_arcmin,
            reference_k_sigma=reference_k_sigma,
            decision_h_sigma=decision_h_sigma,
        )
        if detector in ("cusum", "both")
        else None
    )
    chart_e = (
        ewma(
            x,
            sigma,
            target_arcmin=target_arcmin,
            smoothing=smoothing,
            limit_width_sigma=limit_width_sigma,
        )
        if detector in ("ewma", "both")
        else None
    )
    alarms: list[tuple[int, str, int, Direction]] = []
    if chart_c is not None and chart_c.alarm_index is not None:
        assert chart_c.change_index is not None and chart_c.alarm_direction is not None
        alarms.append((chart_c.alarm_index, "CUSUM", chart_c.change_index, chart_c.alarm_direction))
    if chart_e is not None and chart_e.alarm_index is not None:
        assert chart_e.change_index is not None and chart_e.alarm_direction is not None
        alarms.append((chart_e.alarm_index, "EWMA", chart_e.change_index, chart_e.alarm_direction))

    def build(
        recommended: bool,
        reason: str,
        trigger: Literal["count", "shift", "none"],
        window: MeanInterval | None = None,
        alarm: tuple[int, str, int, Direction] | None = None,
    ) -> Recommendation:
        return Recommendation(
            recommended=recommended,
            reason=reason,
            trigger=trigger,
            n=n,
            interval=interval,
            readjust_by_arcmin=None if window is None else window.mean,
            readjust_interval=window,
            results_until_due=until_due,
            alarm_index=None if alarm is None else alarm[0],
            change_index=None if alarm is None else alarm[2],
            shift_direction=None if alarm is None else alarm[3],
            detector=detector,
            cusum=chart_c,
            ewma=chart_e,
        )

    if alarms:
        alarm, name, change, direction = min(alarms)
        window = mean_confidence_interval(x[change:], gamma)
        assert window.mean is not None
        word = "upward" if direction == "up" else "downward"
        reason = (
            f"Shift detected ({name}, {word}) at result {alarm + 1} of {n} since the last "
            f"realignment; it probably began at result {change + 1}. "
            f"{_plural(window.n)} since then: {_mean_text(window)}. "
            f"Check the table and the platform mounting, then {_turn(window.mean)} "
            "to take out the mean since then."
        )
        return build(True, reason, "shift", window, min(alarms))
    if n == 0:
        reason = (
            f"No results since the last realignment; readjustment due after {_plural(due_after)}."
        )
        return build(False, reason, "none")
    assert interval.mean is not None
    if n >= due_after:
        reason = (
            f"{_plural(n)} since the last realignment; {_mean_text(interval)}. "
            f"Readjust: {_turn(interval.mean)} to take out the mean; this starts a new epoch."
        )
        return build(True, reason, "count", interval)
    no_shift = "" if detector == "none" else "; no shift detected"
    reason = (
        f"{_plural(n)} since the last realignment; {_mean_text(interval)}{no_shift}. "
        f"Readjustment due after {_plural(due_after)} ({until_due} more)."
    )
    return build(False, reason, "none")


# --- incremental form: the detectors' state, advanced one result at a time -------------------


@dataclass(frozen=True)
class WindowSums:
    """Count, Σx and Σx² of the results from ``start`` (0-based) to the latest one."""

    start: int
    count: int
    total: float
    total_sq: float

    def add(self, value: float) -> WindowSums:
        return WindowSums(
            self.start, self.count + 1, self.total + value, self.total_sq + value * value
        )


def _restart(at: int) -> WindowSums:
    return WindowSums(at, 0, 0.0, 0.0)


@dataclass(frozen=True)
class ShiftDetectorState:
    """Everything the shift detectors need to go on from result ``n`` (thesis VIII, DESIGN §4).

    Both recursions are first order — ``C⁺_i`` and ``C⁻_i`` depend on ``C_{i−1}`` and ``z_i``,
    ``w_i`` on ``w_{i−1}`` and ``z_i`` — and the estimated start of a shift is the last reset
    before the alarm, so a few numbers per detector carry the whole history: an epoch of any
    length is summarised in O(1) and each new result costs O(1) (:func:`advance_shift_detector`).
    The results agree exactly with :func:`cusum`, :func:`ewma` and
    :func:`realignment_recommendation` of the whole series.

    Attributes
    ----------
    detector : {"cusum", "ewma", "both", "none"}
        Which detectors signal.
    platform_sigma_arcmin, target_arcmin, reference_k_sigma, decision_h_sigma, smoothing, \
limit_width_sigma : float
        The charts' parameters (see :func:`cusum`, :func:`ewma`).
    n : int
        Results seen.
    cusum_upper_sigma, cusum_lower_sigma : float
        ``C⁺_n``, ``C⁻_n`` in σ units.
    ewma_arcmin : float
        ``w_n``.
    cusum_up, cusum_down, ewma_up, ewma_down : WindowSums
        For each side, the results since its last reset (the shift's start if it signals).
    alarm_index : int or None
        First alarm (0-based) of the signalling detectors (the earlier, CUSUM on a tie).
    alarm_detector : {"CUSUM", "EWMA"} or None
        Which chart signalled first.
    alarm_direction : {"up", "down"} or None
        Its side.
    change_index : int or None
        Estimated first result after the shift.
    window : WindowSums or None
        The results from ``change_index`` on (grows with every later result).
    """

    detector: str
    platform_sigma_arcmin: float
    target_arcmin: float
    reference_k_sigma: float
    decision_h_sigma: float
    smoothing: float
    limit_width_sigma: float
    n: int
    cusum_upper_sigma: float
    cusum_lower_sigma: float
    ewma_arcmin: float
    cusum_up: WindowSums
    cusum_down: WindowSums
    ewma_up: WindowSums
    ewma_down: WindowSums
    alarm_index: int | None
    alarm_detector: str | None
    alarm_direction: Direction | None
    change_index: int | None
    window: WindowSums | None

    def ewma_limit_half_width_arcmin(self, i: int | None = None) -> float:
        """``L σ √(λ/(2−λ) (1 − (1−λ)^{2i}))`` at result i (1-based; default the latest)."""
        step = self.n if i is None else i
        lam = self.smoothing
        return float(
            self.limit_width_sigma
            * self.platform_sigma_arcmin
            * np.sqrt(lam / (2.0 - lam) * (1.0 - (1.0 - lam) ** (2 * max(step, 0))))
        )


def shift_detector_start(
    platform_sigma_arcmin: float,
    *,
    detector: Literal["cusum", "ewma", "both", "none"] = "cusum",
    target_arcmin: float = 0.0,
    reference_k_sigma: float = 0.5,
    decision_h_sigma: float = 5.0,
    smoothing: float = 0.2,
    limit_width_sigma: float = 3.0,
) -> ShiftDetectorState:
    """The detectors' state at the start of an epoch (no results yet).

    Parameters
    ----------
    platform_sigma_arcmin : float
        σx > 0 of one result.
    detector : {"cusum", "ewma", "both", "none"}, optional
        Which detectors signal, default "cusum".
    target_arcmin : float, optional
        In-control mean, default 0.
    reference_k_sigma : float, optional
        CUSUM k ≥ 0, default 0.5.
    decision_h_sigma : float, optional
        CUSUM h > 0, default 5.
    smoothing : float, optional
        EWMA λ, 0 < λ ≤ 1, default 0.2.
    limit_width_sigma : float, optional
        EWMA L > 0, default 3.

    Returns
    -------
    ShiftDetectorState
        ``n = 0``, both sums 0, ``w_0 = target``.

    Examples
    --------
    >>> shift_detector_start(8.5).n
    0
    """
    sigma = check_positive("platform_sigma_arcmin", platform_sigma_arcmin)
    target = check_finite("target_arcmin", target_arcmin)
    k = check_finite("reference_k_sigma", reference_k_sigma)
    if k < 0.0:
        raise ValueError(f"reference_k_sigma must be >= 0, got {k!r}")
    h = check_positive("decision_h_sigma", decision_h_sigma)
    lam = check_positive("smoothing", smoothing)
    if lam > 1.0:
        raise ValueError(f"smoothing must satisfy 0 < smoothing <= 1, got {lam!r}")
    width = check_positive("limit_width_sigma", limit_width_sigma)
    if detector not in ("cusum", "ewma", "both", "none"):
        raise ValueError(f"detector must be 'cusum', 'ewma', 'both' or 'none', got {detector!r}")
    empty = _restart(0)
    return ShiftDetectorState(
        detector=detector,
        platform_sigma_arcmin=sigma,
        target_arcmin=target,
        reference_k_sigma=k,
        decision_h_sigma=h,
        smoothing=lam,
        limit_width_sigma=width,
        n=0,
        cusum_upper_sigma=0.0,
        cusum_lower_sigma=0.0,
        ewma_arcmin=target,
        cusum_up=empty,
        cusum_down=empty,
        ewma_up=empty,
        ewma_down=empty,
        alarm_index=None,
        alarm_detector=None,
        alarm_direction=None,
        change_index=None,
        window=None,
    )


def advance_shift_detector(
    state: ShiftDetectorState, results_arcmin: npt.ArrayLike
) -> ShiftDetectorState:
    """Feed the next results, oldest first, to the detectors (the recursions of :func:`cusum`
    and :func:`ewma`, thesis VIII).

    Parameters
    ----------
    state : ShiftDetectorState
        From :func:`shift_detector_start` or an earlier call.
    results_arcmin : array_like of float
        The results that follow the ``state.n`` already seen (finite).

    Returns
    -------
    ShiftDetectorState
        The state after them; the first alarm, once set, stays.

    Examples
    --------
    >>> s = advance_shift_detector(shift_detector_start(8.5), [1.0, -2.0, 20.0])
    >>> s = advance_shift_detector(s, [18.0, 25.0])
    >>> s.alarm_index, s.alarm_direction, s.change_index
    (4, 'up', 2)
    """
    x = _results_array(results_arcmin)
    sigma = state.platform_sigma_arcmin
    target = state.target_arcmin
    k = state.reference_k_sigma
    h = state.decision_h_sigma
    lam = state.smoothing
    use_c = state.detector in ("cusum", "both")
    use_e = state.detector in ("ewma", "both")
    keep = 1.0 - lam
    base = state.limit_width_sigma * sigma * math.sqrt(lam / (2.0 - lam))
    cp, cm, w = state.cusum_upper_sigma, state.cusum_lower_sigma, state.ewma_arcmin
    c_up, c_down, e_up, e_down = state.cusum_up, state.cusum_down, state.ewma_up, state.ewma_down
    alarm, name, direction = state.alarm_index, state.alarm_detector, state.alarm_direction
    change, window = state.change_index, state.window
    i = state.n
    for value in x.tolist():
        u = (value - target) / sigma
        cp = max(0.0, cp + u - k)
        cm = max(0.0, cm - u - k)
        w = lam * value + keep * w
        if window is not None:
            window = window.add(value)
        else:
            # A side's window restarts after each result at which its statistic is back at
            # (or across) the target: _last_zero_before and ewma's change_index.
            c_up = _restart(i + 1) if cp <= 0.0 else c_up.add(value)
            c_down = _restart(i + 1) if cm <= 0.0 else c_down.add(value)
            e_up = _restart(i + 1) if w <= target else e_up.add(value)
            e_down = _restart(i + 1) if w >= target else e_down.add(value)
            if use_c and (cp > h or cm > h):
                name, direction = "CUSUM", ("up" if cp - h >= cm - h else "down")
                window = c_up if direction == "up" else c_down
            elif use_e:
                half = base * math.sqrt(1.0 - keep ** (2 * (i + 1)))
                if w > target + half or w < target - half:
                    name, direction = "EWMA", ("up" if w > target + half else "down")
                    window = e_up if direction == "up" else e_down
            if window is not None:
                alarm, change = i, window.start
                if window.start > i:  # reset at the alarm itself cannot happen (C > h > 0)
                    window = _restart(i)  # pragma: no cover
        i += 1
    return ShiftDetectorState(
        detector=state.detector,
        platform_sigma_arcmin=sigma,
        target_arcmin=target,
        reference_k_sigma=k,
        decision_h_sigma=h,
        smoothing=lam,
        limit_width_sigma=state.limit_width_sigma,
        n=i,
        cusum_upper_sigma=cp,
        cusum_lower_sigma=cm,
        ewma_arcmin=w,
        cusum_up=c_up,
        cusum_down=c_down,
        ewma_up=e_up,
        ewma_down=e_down,
        alarm_index=alarm,
        alarm_detector=name,
        alarm_direction=direction,
        change_index=change,
        window=window,
    )


@dataclass(frozen=True)
class RealignmentDecision:
    """Whether to readjust the table azimuth now, and why (thesis VIII), from an epoch's sums
    and the detectors' state.

    Attributes
    ----------
    recommended : bool
        True when a readjustment by ``readjust_by_arcmin`` is recommended now.
    reason : str
        Plain sentence(s) for the technician.
    trigger : {"shift", "count", "offset", "none"}
        The rule that fired (checked in that order).
    interval : MeanInterval
        Student-t interval of the epoch's mean.
    readjust_by_arcmin : float or None
        The mean to remove (of the epoch, or of the results since the shift).
    readjust_interval : MeanInterval or None
        The interval of the results ``readjust_by_arcmin`` is the mean of.
    results_until_due : int
        Results still to come before the count rule falls due.
    """

    recommended: bool
    reason: str
    trigger: Literal["shift", "count", "offset", "none"]
    interval: MeanInterval
    readjust_by_arcmin: float | None
    readjust_interval: MeanInterval | None
    results_until_due: int


def realignment_decision(
    interval: MeanInterval,
    state: ShiftDetectorState,
    every_n: int = 16,
    *,
    offset_tolerance_arcmin: float | None = None,
) -> RealignmentDecision:
    """The rule of :func:`realignment_recommendation` on an epoch summarised by its interval and
    the detectors' state, plus an optional offset rule (thesis VIII, DESIGN §4).

    In order: a shift alarm; ``every_n`` results since the realignment (the thesis's 16); the
    Student-t interval of the mean excluding zero by more than ``offset_tolerance_arcmin``.
    With no tolerance the decision and its reason are those of
    :func:`realignment_recommendation` of the same results.

    Parameters
    ----------
    interval : MeanInterval
        The epoch's interval (e.g. :func:`~app.stats.averaging.mean_interval_from_sums`).
    state : ShiftDetectorState
        The detectors after the same results.
    every_n : int, optional
        Count rule, ≥ 1, default 16.
    offset_tolerance_arcmin : float or None, optional
        ≥ 0: recommend when ``|mean| − half_width`` exceeds it; None (default) disables.

    Returns
    -------
    RealignmentDecision
        The decision, its reason and the amount.

    Examples
    --------
    >>> from app.stats.averaging import mean_confidence_interval
    >>> values = [5.0, 6.0, 4.0, 5.5]
    >>> s = advance_shift_detector(shift_detector_start(8.5), values)
    >>> d = realignment_decision(mean_confidence_interval(values), s, offset_tolerance_arcmin=1.0)
    >>> d.trigger, round(d.readjust_by_arcmin, 2)
    ('offset', 5.12)
    """
    due_after = check_int_at_least("every_n", every_n, 1)
    if state.n != interval.n:
        raise ValueError(f"the state has seen {state.n} results, the interval {interval.n}")
    tolerance = None
    if offset_tolerance_arcmin is not None:
        tolerance = check_finite("offset_tolerance_arcmin", offset_tolerance_arcmin)
        if tolerance < 0.0:
            raise ValueError(f"offset_tolerance_arcmin must be >= 0, got {tolerance!r}")
    n = interval.n
    until_due = max(due_after - n, 0)
    gamma = interval.confidence

    def build(
        recommended: bool,
        reason: str,
        trigger: Literal["shift", "count", "offset", "none"],
        window: MeanInterval | None = None,
    ) -> RealignmentDecision:
        return RealignmentDecision(
            recommended=recommended,
            reason=reason,
            trigger=trigger,
            interval=interval,
            readjust_by_arcmin=None if window is None else window.mean,
            readjust_interval=window,
            results_until_due=until_due,
        )

    if state.window is not None and state.alarm_index is not None:
        assert state.change_index is not None
        sums = state.window
        window = mean_interval_from_sums(sums.count, sums.total, sums.total_sq, gamma)
        assert window.mean is not None
        word = "upward" if state.alarm_direction == "up" else "downward"
        reason = (
            f"Shift detected ({state.alarm_detector}, {word}) at result {state.alarm_index + 1} "
            f"of {n} since the last realignment; it probably began at result "
            f"{state.change_index + 1}. {_plural(window.n)} since then: {_mean_text(window)}. "
            f"Check the table and the platform mounting, then {_turn(window.mean)} "
            "to take out the mean since then."
        )
        return build(True, reason, "shift", window)
    if n == 0:
        reason = (
            f"No results since the last realignment; readjustment due after {_plural(due_after)}."
        )
        return build(False, reason, "none")
    assert interval.mean is not None
    if n >= due_after:
        reason = (
            f"{_plural(n)} since the last realignment; {_mean_text(interval)}. "
            f"Readjust: {_turn(interval.mean)} to take out the mean; this starts a new epoch."
        )
        return build(True, reason, "count", interval)
    if tolerance is not None and interval.half_width is not None:
        margin = abs(interval.mean) - interval.half_width
        if margin > tolerance:
            reason = (
                f"{_plural(n)} since the last realignment; {_mean_text(interval)}: the "
                f"interval excludes zero by {margin:.1f}′, more than the {tolerance:g}′ "
                f"tolerance. Readjust: {_turn(interval.mean)} to take out the mean; this starts "
                "a new epoch."
            )
            return build(True, reason, "offset", interval)
    no_shift = "" if state.detector == "none" else "; no shift detected"
    reason = (
        f"{_plural(n)} since the last realignment; {_mean_text(interval)}{no_shift}. "
        f"Readjustment due after {_plural(due_after)} ({until_due} more)."
    )
    return build(False, reason, "none")
