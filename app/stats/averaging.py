"""Averaging several platform alignments: platforms required and confidence intervals.

Thesis VI.D: with n independent platform alignments of per-platform standard deviation σ, the
mean locates the table misalignment within ±k with confidence γ when ``n = (cσ/k)²`` (eq 6.5),
c being the two-sided standard-normal quantile (1.96 for 95 %, eq 6.6). Figures 19 (azimuth,
σ = 8.5′) and 20 (level, σ = 6′) plot the half-interval ``k = cσ/√n`` against n for several γ.

Beyond the thesis:

* when σ is estimated from the logbook data, the interval of the mean uses Student's t with
  n − 1 degrees of freedom (:func:`mean_confidence_interval`);
* errors fixed for a site and its equipment (latitude setting, readout device; thesis VI.E) do
  not average out: :func:`half_interval_with_floor` shows the floor ``c σ_fixed``;
* running statistics for the logbook epoch since the last realignment (thesis VIII).

All angles are in arc minutes unless the name says otherwise.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import special

from app.stats._validation import (
    check_int_at_least,
    check_nonnegative,
    check_open_unit,
    check_positive,
)

__all__ = [
    "ConfidenceCurves",
    "HalfIntervalWithFloor",
    "MeanInterval",
    "PlatformsRequired",
    "RunningStatistics",
    "confidence_curves",
    "confidence_half_interval",
    "half_interval_with_floor",
    "mean_confidence_interval",
    "mean_interval_from_sums",
    "normal_quantile_two_sided",
    "platforms_required",
    "platforms_required_with_floor",
    "running_statistics",
    "values_since_last_realignment",
]

_CEIL_SLACK = 1e-9
"""Relative slack so that e.g. (cσ/k)² = 4.000000000001 from rounding still gives 4."""


@dataclass(frozen=True)
class PlatformsRequired:
    """Number of platform alignments to average (eq 6.5).

    Attributes
    ----------
    platforms : int
        ``ceil(platforms_exact)``, at least 1.
    platforms_exact : float
        ``(cσ/k)²`` (eq 6.5), or ``σ_r² / ((k/c)² − σ_f²)`` with a fixed floor.
    c : float
        Two-sided standard-normal quantile for the confidence γ.
    """

    platforms: int
    platforms_exact: float
    c: float


@dataclass(frozen=True)
class MeanInterval:
    """Student-t confidence interval of a mean with σ estimated from the data.

    Values are in the units of the data. ``std`` and ``half_width`` are ``None`` when
    n < 2 (no spread can be estimated from one value); ``mean`` is ``None`` when n = 0. ``None``
    rather than ``inf`` keeps the result JSON-representable.

    Attributes
    ----------
    n : int
        Number of values.
    mean : float or None
        Sample mean.
    std : float or None
        Sample standard deviation (ddof = 1).
    half_width : float or None
        ``t_{(1+γ)/2, n−1} · std / √n``.
    confidence : float
        γ, two-sided.
    """

    n: int
    mean: float | None
    std: float | None
    half_width: float | None
    confidence: float

    @property
    def low(self) -> float | None:
        """Lower end ``mean − half_width`` (None if undefined)."""
        if self.mean is None or self.half_width is None:
            return None
        return self.mean - self.half_width

    @property
    def high(self) -> float | None:
        """Upper end ``mean + half_width`` (None if undefined)."""
        if self.mean is None or self.half_width is None:
            return None
        return self.mean + self.half_width


@dataclass(frozen=True)
class ConfidenceCurves:
    """Half-interval versus number of platforms for several confidence levels (Figs 19–20).

    Attributes
    ----------
    platforms : numpy.ndarray
        n values, shape (m,).
    confidences : tuple of float
        γ values, length c.
    c : tuple of float
        The matching two-sided quantiles.
    half_interval_arcmin : numpy.ndarray
        ``c_j σ / √n_i``, shape (c, m): one row per confidence level.
    """

    platforms: npt.NDArray[np.int64]
    confidences: tuple[float, ...]
    c: tuple[float, ...]
    half_interval_arcmin: npt.NDArray[np.float64]


@dataclass(frozen=True)
class HalfIntervalWithFloor:
    """Half-interval of the table alignment when part of the error is fixed (thesis VI.E).

    Attributes
    ----------
    platforms : numpy.ndarray
        n values.
    half_interval_arcmin : numpy.ndarray
        ``c √(σ_r²/n + σ_f²)``.
    random_half_interval_arcmin : numpy.ndarray
        ``c σ_r / √n``, the part that averages out.
    floor_arcmin : float
        ``c σ_f``, the limit as n → ∞.
    c : float
        Two-sided quantile.
    """

    platforms: npt.NDArray[np.int64]
    half_interval_arcmin: npt.NDArray[np.float64]
    random_half_interval_arcmin: npt.NDArray[np.float64]
    floor_arcmin: float
    c: float


@dataclass(frozen=True)
class RunningStatistics:
    """Cumulative statistics after each result of an epoch (for the running-average plot).

    Element i describes the first i + 1 results. Where a quantity is undefined (the spread of
    a single value) the array holds NaN.

    Attributes
    ----------
    n : numpy.ndarray
        1, 2, …, N.
    mean_arcmin : numpy.ndarray
        Running mean.
    std_arcmin : numpy.ndarray
        Running sample standard deviation (ddof = 1); NaN at n = 1.
    half_width_arcmin : numpy.ndarray
        Running Student-t half-width at ``confidence``; NaN at n = 1.
    confidence : float
        γ.
    """

    n: npt.NDArray[np.int64]
    mean_arcmin: npt.NDArray[np.float64]
    std_arcmin: npt.NDArray[np.float64]
    half_width_arcmin: npt.NDArray[np.float64]
    confidence: float


def normal_quantile_two_sided(confidence: float) -> float:
    """Two-sided standard-normal quantile c with P(|N(0, 1)| ≤ c) = γ (the c of eq 6.5).

    Parameters
    ----------
    confidence : float
        γ, 0 < γ < 1.

    Returns
    -------
    float
        ``Φ⁻¹((1 + γ)/2)``.

    Examples
    --------
    >>> round(normal_quantile_two_sided(0.95), 4)
    1.96
    """
    gamma = check_open_unit("confidence", confidence)
    return float(special.ndtri(0.5 + 0.5 * gamma))


def _ceil_platforms(exact: float) -> int:
    return max(1, math.ceil(exact * (1.0 - _CEIL_SLACK)))


def platforms_required(
    platform_sigma_arcmin: float, half_interval_arcmin: float, confidence: float
) -> PlatformsRequired:
    """Platforms to average for the mean to lie within ±k of the truth with confidence γ (6.5).

    σ is taken from the specification (not estimated), hence the normal quantile.

    Parameters
    ----------
    platform_sigma_arcmin : float
        σ > 0, 1σ alignment error of one platform (8.5′ azimuth, 6′ level; eq 6.3–6.4).
    half_interval_arcmin : float
        k > 0, the half-width of the confidence interval.
    confidence : float
        γ, two-sided, 0 < γ < 1.

    Returns
    -------
    PlatformsRequired
        ``platforms`` (rounded up, ≥ 1), ``platforms_exact = (cσ/k)²`` and ``c``.

    Examples
    --------
    Eq 6.6, 95 % within ±8.5′:

    >>> r = platforms_required(8.5, 8.5, 0.95)
    >>> r.platforms, round(r.platforms_exact, 2), round(r.c, 2)
    (4, 3.84, 1.96)
    """
    sigma = check_positive("platform_sigma_arcmin", platform_sigma_arcmin)
    k = check_positive("half_interval_arcmin", half_interval_arcmin)
    c = normal_quantile_two_sided(confidence)
    exact = (c * sigma / k) ** 2
    return PlatformsRequired(platforms=_ceil_platforms(exact), platforms_exact=exact, c=c)


def _platform_counts(platforms: int | Sequence[int] | npt.ArrayLike) -> npt.NDArray[np.int64]:
    n = np.atleast_1d(np.asarray(platforms))
    if n.size == 0:
        return np.zeros(0, dtype=np.int64)
    if not np.issubdtype(n.dtype, np.number) or np.issubdtype(n.dtype, np.complexfloating):
        raise ValueError("platforms must be integers >= 1")
    if not np.all(np.isfinite(n)) or np.any(n != np.floor(n)) or np.any(n < 1):
        raise ValueError("platforms must be integers >= 1")
    return n.astype(np.int64)


def confidence_half_interval(
    platform_sigma_arcmin: float, platforms: int | npt.ArrayLike, confidence: float
) -> float | npt.NDArray[np.float64]:
    """Half-interval ``k = cσ/√n`` of the mean of n alignments (eq 6.5 solved for k).

    Parameters
    ----------
    platform_sigma_arcmin : float
        σ > 0.
    platforms : int or array_like of int
        n ≥ 1 (scalar or array).
    confidence : float
        γ, two-sided, 0 < γ < 1.

    Returns
    -------
    float or numpy.ndarray
        k in arc minutes; a float for scalar n, an array of the same shape otherwise.

    Examples
    --------
    >>> round(confidence_half_interval(8.5, 4, 0.95), 3)
    8.33
    >>> confidence_half_interval(8.5, [1, 4, 16], 0.95).round(2)
    array([16.66,  8.33,  4.16])
    """
    sigma = check_positive("platform_sigma_arcmin", platform_sigma_arcmin)
    c = normal_quantile_two_sided(confidence)
    scalar = np.ndim(platforms) == 0
    n = _platform_counts(platforms)
    k = c * sigma / np.sqrt(n)
    if scalar:
        return float(k[0])
    return np.asarray(k, dtype=float).reshape(np.shape(platforms))


def confidence_curves(
    platform_sigma_arcmin: float,
    platforms: npt.ArrayLike,
    confidences: Sequence[float] = (0.90, 0.95, 0.99, 0.999),
) -> ConfidenceCurves:
    """Curves of Figures 19 (σ = 8.5′) and 20 (σ = 6′): half-interval against n per γ.

    Parameters
    ----------
    platform_sigma_arcmin : float
        σ > 0.
    platforms : array_like of int
        n values (≥ 1), e.g. ``numpy.unique(numpy.geomspace(1, 1000, 60).round())``.
    confidences : sequence of float, optional
        γ values, each in (0, 1). Default 90, 95, 99 and 99.9 %.

    Returns
    -------
    ConfidenceCurves
        One row of ``c σ / √n`` per confidence level.

    Examples
    --------
    >>> curves = confidence_curves(8.5, [1, 780], confidences=(0.90, 0.999))
    >>> curves.half_interval_arcmin.round(2)
    array([[13.98,  0.5 ],
           [27.97,  1.  ]])
    """
    sigma = check_positive("platform_sigma_arcmin", platform_sigma_arcmin)
    n = _platform_counts(platforms)
    if len(confidences) == 0:
        raise ValueError("confidences must not be empty")
    cs = tuple(normal_quantile_two_sided(g) for g in confidences)
    k = np.outer(np.asarray(cs), sigma / np.sqrt(n))
    return ConfidenceCurves(
        platforms=n,
        confidences=tuple(float(g) for g in confidences),
        c=cs,
        half_interval_arcmin=k,
    )


def half_interval_with_floor(
    sigma_random_arcmin: float,
    sigma_fixed_arcmin: float,
    platforms: int | npt.ArrayLike,
    confidence: float,
) -> HalfIntervalWithFloor:
    """Half-interval when part of each alignment's error is common to all platforms (VI.E).

    The mean of n alignments has error ``mean(random) + fixed``; its standard deviation is
    ``√(σ_r²/n + σ_f²)``, so the half-interval ``c √(σ_r²/n + σ_f²)`` never drops below the
    floor ``c σ_f`` however many platforms are averaged. Here σ_f describes the spread of the
    fixed error over sites and equipment; at one site it is one unknown constant.

    Parameters
    ----------
    sigma_random_arcmin : float
        σ_r > 0, the per-platform part that averages out (e.g. the 6′ gyro pickoff synchro).
    sigma_fixed_arcmin : float
        σ_f ≥ 0, the part fixed for the site and equipment (latitude-setting error, readout
        device, e.g. a 6′ precision angle indicator or a 10″ synchro bridge).
    platforms : int or array_like of int
        n ≥ 1.
    confidence : float
        γ, two-sided.

    Returns
    -------
    HalfIntervalWithFloor
        Total, random-only and floor half-intervals.

    Examples
    --------
    >>> r = half_interval_with_floor(6.0, 6.0, [1, 4, 16], 0.95)
    >>> r.half_interval_arcmin.round(2), round(r.floor_arcmin, 2)
    (array([16.63, 13.15, 12.12]), 11.76)
    """
    sigma_r = check_positive("sigma_random_arcmin", sigma_random_arcmin)
    sigma_f = check_nonnegative("sigma_fixed_arcmin", sigma_fixed_arcmin)
    c = normal_quantile_two_sided(confidence)
    n = _platform_counts(platforms)
    random_part = c * sigma_r / np.sqrt(n)
    floor = c * sigma_f
    total = np.hypot(random_part, floor)
    return HalfIntervalWithFloor(
        platforms=n,
        half_interval_arcmin=np.asarray(total, dtype=float),
        random_half_interval_arcmin=np.asarray(random_part, dtype=float),
        floor_arcmin=float(floor),
        c=c,
    )


def platforms_required_with_floor(
    sigma_random_arcmin: float,
    sigma_fixed_arcmin: float,
    half_interval_arcmin: float,
    confidence: float,
) -> PlatformsRequired:
    """Eq 6.5 with a fixed floor: ``n = σ_r² / ((k/c)² − σ_f²)``.

    Parameters
    ----------
    sigma_random_arcmin : float
        σ_r > 0, per-platform random error.
    sigma_fixed_arcmin : float
        σ_f ≥ 0, error common to all platforms at the site.
    half_interval_arcmin : float
        k > 0, wanted half-width.
    confidence : float
        γ, two-sided.

    Returns
    -------
    PlatformsRequired
        As :func:`platforms_required` (identical when σ_f = 0).

    Raises
    ------
    ValueError
        If ``k ≤ c σ_f``: no number of platforms reaches the wanted interval; the message
        gives the floor.

    Examples
    --------
    >>> platforms_required_with_floor(6.0, 1.0, 4.0, 0.95).platforms
    12
    """
    sigma_r = check_positive("sigma_random_arcmin", sigma_random_arcmin)
    sigma_f = check_nonnegative("sigma_fixed_arcmin", sigma_fixed_arcmin)
    k = check_positive("half_interval_arcmin", half_interval_arcmin)
    c = normal_quantile_two_sided(confidence)
    budget = (k / c) ** 2 - sigma_f**2
    if budget <= 0.0:
        raise ValueError(
            f"half_interval_arcmin must exceed the fixed-error floor c·σ_fixed = "
            f"{c * sigma_f:.3g}′ at {100 * float(confidence):g} % confidence; got {k:g}′"
        )
    exact = sigma_r**2 / budget
    return PlatformsRequired(platforms=_ceil_platforms(exact), platforms_exact=exact, c=c)


def _values_array(values: npt.ArrayLike) -> npt.NDArray[np.float64]:
    try:
        x = np.asarray(values, dtype=float).ravel()
    except (TypeError, ValueError) as exc:
        raise ValueError("values must be real numbers") from exc
    if not np.all(np.isfinite(x)):
        raise ValueError("values must all be finite")
    return x


def _t_quantile(confidence: float, dof: int) -> float:
    return float(special.stdtrit(dof, 0.5 + 0.5 * confidence))


def mean_confidence_interval(values: npt.ArrayLike, confidence: float = 0.95) -> MeanInterval:
    """Mean and Student-t confidence interval with σ estimated from the data.

    ``half_width = t_{(1+γ)/2, n−1} s / √n`` with the sample standard deviation s (ddof = 1).
    For σ known from the specification use :func:`confidence_half_interval` (normal, eq 6.5).

    Parameters
    ----------
    values : array_like of float
        The results, e.g. gyrocompass azimuth differences in arc minutes (finite).
    confidence : float, optional
        γ, two-sided, default 0.95.

    Returns
    -------
    MeanInterval
        ``n``, ``mean``, ``std``, ``half_width``, ``confidence``; ``std`` and ``half_width``
        are None for n < 2 and ``mean`` is None for n = 0.

    Examples
    --------
    >>> r = mean_confidence_interval([-3.0, 1.0, -5.0, -2.0])
    >>> r.n, r.mean, round(r.std, 3), round(r.half_width, 3)
    (4, -2.25, 2.5, 3.978)
    >>> mean_confidence_interval([2.0]).half_width is None
    True
    """
    gamma = check_open_unit("confidence", confidence)
    x = _values_array(values)
    n = int(x.size)
    if n == 0:
        return MeanInterval(n=0, mean=None, std=None, half_width=None, confidence=gamma)
    mean = float(np.mean(x))
    if n == 1:
        return MeanInterval(n=1, mean=mean, std=None, half_width=None, confidence=gamma)
    std = float(np.std(x, ddof=1))
    half = _t_quantile(gamma, n - 1) * std / math.sqrt(n)
    return MeanInterval(n=n, mean=mean, std=std, half_width=half, confidence=gamma)


def mean_interval_from_sums(
    n: int, total: float, total_sq: float, confidence: float = 0.95
) -> MeanInterval:
    """The Student-t interval of :func:`mean_confidence_interval` from the sums of the values.

    The logbook's running average is aggregated in the database (``COUNT``, ``SUM(x)``,
    ``SUM(x²)`` of an epoch, thesis VIII); this turns those sums into the same interval:
    ``s² = (Σx² − (Σx)²/n)/(n − 1)`` (clamped at 0 against rounding),
    ``half_width = t_{(1+γ)/2, n−1} s/√n``.

    Parameters
    ----------
    n : int
        Number of values, ≥ 0.
    total : float
        Σx.
    total_sq : float
        Σx².
    confidence : float, optional
        γ, two-sided, default 0.95.

    Returns
    -------
    MeanInterval
        As :func:`mean_confidence_interval` of the values.

    Examples
    --------
    >>> r = mean_interval_from_sums(4, -9.0, 39.0)
    >>> r.mean, round(r.std, 3), round(r.half_width, 3)
    (-2.25, 2.5, 3.978)
    """
    gamma = check_open_unit("confidence", confidence)
    count = check_int_at_least("n", n, 0)
    if not (math.isfinite(total) and math.isfinite(total_sq)):
        raise ValueError("total and total_sq must be finite")
    if count == 0:
        return MeanInterval(n=0, mean=None, std=None, half_width=None, confidence=gamma)
    mean = total / count
    if count == 1:
        return MeanInterval(n=1, mean=mean, std=None, half_width=None, confidence=gamma)
    variance = max(total_sq - total * total / count, 0.0) / (count - 1)
    std = math.sqrt(variance)
    half = _t_quantile(gamma, count - 1) * std / math.sqrt(count)
    return MeanInterval(n=count, mean=mean, std=std, half_width=half, confidence=gamma)


def running_statistics(values_arcmin: npt.ArrayLike, confidence: float = 0.95) -> RunningStatistics:
    """Running mean, standard deviation and Student-t half-width after each result.

    Uses Welford's recurrences (numerically stable for long epochs). Element i equals
    :func:`mean_confidence_interval` of the first i + 1 values.

    Parameters
    ----------
    values_arcmin : array_like of float
        Results of one epoch, oldest first.
    confidence : float, optional
        γ for the half-width, default 0.95.

    Returns
    -------
    RunningStatistics
        Arrays of length N (NaN spread at n = 1).

    Examples
    --------
    >>> r = running_statistics([1.0, 3.0, 2.0])
    >>> r.mean_arcmin.tolist(), r.std_arcmin.round(3).tolist()[1:]
    ([1.0, 2.0, 2.0], [1.414, 1.0])
    """
    gamma = check_open_unit("confidence", confidence)
    x = _values_array(values_arcmin)
    count = x.size
    means = np.empty(count)
    m2 = np.empty(count)
    mean = 0.0
    acc = 0.0
    for i, value in enumerate(x):
        delta = value - mean
        mean += delta / (i + 1)
        acc += delta * (value - mean)
        means[i] = mean
        m2[i] = acc
    n = np.arange(1, count + 1, dtype=np.int64)
    std = np.full(count, np.nan)
    half = np.full(count, np.nan)
    if count > 1:
        dof = n[1:] - 1
        std[1:] = np.sqrt(np.maximum(m2[1:], 0.0) / dof)
        half[1:] = special.stdtrit(dof, 0.5 + 0.5 * gamma) * std[1:] / np.sqrt(n[1:])
    return RunningStatistics(
        n=n, mean_arcmin=means, std_arcmin=std, half_width_arcmin=half, confidence=gamma
    )


def values_since_last_realignment(
    values_arcmin: npt.ArrayLike, realignment_after: Sequence[int]
) -> npt.NDArray[np.float64]:
    """The results of the current epoch: those recorded after the last realignment (VIII).

    Parameters
    ----------
    values_arcmin : array_like of float
        Every result on the table, oldest first.
    realignment_after : sequence of int
        For each realignment, how many results had been recorded before it (0 … N).

    Returns
    -------
    numpy.ndarray
        ``values[max(realignment_after):]``, or all values when there was no realignment.

    Examples
    --------
    >>> values_since_last_realignment([5.0, 6.0, 1.0, -1.0], [2]).tolist()
    [1.0, -1.0]
    """
    x = _values_array(values_arcmin)
    start = 0
    for position in realignment_after:
        p = check_int_at_least("realignment_after", position, 0)
        if p > x.size:
            raise ValueError(
                f"realignment_after must be <= the number of results ({x.size}), got {p}"
            )
        start = max(start, p)
    return x[start:]
