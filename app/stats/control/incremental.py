"""The shift detectors' state advanced one result at a time, and the realignment decision on an
epoch summarised by its sums (thesis VIII, DESIGN §4): what the logbook uses, so that a request
costs O(new results), equal to the whole-series functions on the same results
(``tests/stats/test_shift_state.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from app.stats._validation import (
    check_finite,
    check_int_at_least,
    check_positive,
)
from app.stats.averaging import MeanInterval, mean_interval_from_sums
from app.stats.control._reasons import (
    count_reason,
    due_reason,
    empty_reason,
    offset_reason,
    shift_reason,
)
from app.stats.control.detectors import Direction, _results_array

__all__ = [
    "RealignmentDecision",
    "ShiftDetectorState",
    "WindowSums",
    "advance_shift_detector",
    "realignment_decision",
    "shift_detector_start",
]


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
        reason = shift_reason(
            str(state.alarm_detector),
            state.alarm_direction,
            state.alarm_index,
            n,
            state.change_index,
            window,
        )
        return build(True, reason, "shift", window)
    if n == 0:
        return build(False, empty_reason(due_after), "none")
    assert interval.mean is not None
    if n >= due_after:
        return build(True, count_reason(n, interval), "count", interval)
    if tolerance is not None and interval.half_width is not None:
        margin = abs(interval.mean) - interval.half_width
        if margin > tolerance:
            return build(True, offset_reason(n, interval, margin, tolerance), "offset", interval)
    reason = due_reason(n, interval, due_after, until_due, detecting=state.detector != "none")
    return build(False, reason, "none")
