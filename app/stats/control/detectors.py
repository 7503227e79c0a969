"""The two shift detectors on gyrocompass results, over a whole series (thesis VIII, DESIGN §4).

* the tabular two-sided CUSUM (Page 1954; reference value k and decision interval h in σ units),
  with the Brook–Evans Markov-chain average run length (:func:`cusum_average_run_length`);
* the EWMA chart (Roberts 1959) with the exact time-varying limits
  ``target ± L σ √(λ/(2−λ) (1 − (1−λ)^{2i}))``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt
from scipy import special

from app.stats._validation import (
    check_finite,
    check_int_at_least,
    check_positive,
)

__all__ = ["CusumResult", "Direction", "EwmaResult", "cusum", "cusum_average_run_length", "ewma"]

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
