"""The thesis's running-average realignment rule over the results of an epoch (thesis VIII).

Keep a record of the gyrocompass test results on each table; after 16 more platforms
(configurable) readjust the table azimuth by the average misalignment they show — or earlier,
when a shift detector (:mod:`app.stats.control.detectors`) says the table was bumped.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy.typing as npt

from app.stats._validation import (
    check_int_at_least,
    check_open_unit,
    check_positive,
)
from app.stats.averaging import MeanInterval, mean_confidence_interval
from app.stats.control._reasons import count_reason, due_reason, empty_reason, shift_reason
from app.stats.control.detectors import (
    CusumResult,
    Direction,
    EwmaResult,
    _results_array,
    cusum,
    ewma,
)

__all__ = ["Recommendation", "realignment_recommendation"]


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
        reason = shift_reason(name, direction, alarm, n, change, window)
        return build(True, reason, "shift", window, min(alarms))
    if n == 0:
        return build(False, empty_reason(due_after), "none")
    if n >= due_after:
        return build(True, count_reason(n, interval), "count", interval)
    reason = due_reason(n, interval, due_after, until_due, detecting=detector != "none")
    return build(False, reason, "none")
