"""The short-term drift test: Table II's footnote measurement against Table II (VII.A.3).

:func:`short_term_drift_test` judges the standard deviation of 5 consecutive drift readings
against Table II's short-term drift (a gyro that is unstable), with the distribution of that
figure for a gyro exactly at Table II: a weighted sum of chi-squares, whose survival function
:func:`quadratic_form_sf` computes by Imhof's (1961) integral.

Examples
--------
>>> r = short_term_drift_test([0.02, 0.02, 0.02, 0.02, 0.02], 0.02)
>>> r.std_deg_per_h, r.p_value, r.verdict
(0.0, 1.0, 'pass')
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import integrate, optimize

from app.stats._validation import check_finite, check_open_unit, check_positive
from app.stats.gauss_markov import (
    FOOTNOTE_WINDOW_S,
    footnote_process,
    window_average_covariance,
)
from app.stats.platform_tests._common import Verdict, to_verdict

__all__ = [
    "TWO_SIGMA_ONE_SIDED",
    "ShortTermDriftResult",
    "quadratic_form_sf",
    "short_term_drift_test",
]

#: One-sided tail of the thesis's 2σ acceptance criterion, 1 − Φ(2): the default false-reject
#: probability of :func:`short_term_drift_test` for a gyro exactly at Table II.
TWO_SIGMA_ONE_SIDED: float = 0.5 * math.erfc(2.0 / math.sqrt(2.0))


@dataclass(frozen=True)
class ShortTermDriftResult:
    """Table II's footnote measurement of a gyro's short-term drift (VII.A.3).

    Parameters
    ----------
    readings_deg_per_h : tuple of float
        The consecutive drift readings, °/h.
    mean_deg_per_h : float
        Their mean, °/h (the gyro's residual drift; it does not enter the figure).
    std_deg_per_h : float
        Their sample standard deviation (n − 1 divisor), °/h: the footnote's figure.
    limit_deg_per_h : float
        Table II's short-term drift, °/h.
    exceeds_table_ii : bool
        ``std_deg_per_h`` > ``limit_deg_per_h``: the figure compared with Table II's at face
        value (a gyro exactly at Table II does so about half the time: Table II's figure is
        the *expected* reading, :func:`app.stats.gauss_markov.footnote_process`).
    critical_std_deg_per_h : float
        The figure a gyro exactly at Table II exceeds with probability ``false_reject``, °/h.
    p_value : float
        Probability that a gyro exactly at Table II reads at least ``std_deg_per_h``.
    false_reject : float
        The false-reject probability the verdict allows a gyro at Table II.
    verdict : {"pass", "fail"}
        ``std_deg_per_h ≤ critical_std_deg_per_h``.
    """

    readings_deg_per_h: tuple[float, ...]
    mean_deg_per_h: float
    std_deg_per_h: float
    limit_deg_per_h: float
    exceeds_table_ii: bool
    critical_std_deg_per_h: float
    p_value: float
    false_reject: float
    verdict: Verdict


def quadratic_form_sf(weights: Sequence[float] | np.ndarray, x: float) -> float:
    """P(Σ λ_i z_i² > x) for independent standard normals z_i (Imhof 1961, central case).

    P = 1/2 + (1/π) ∫₀^∞ sin θ(u) / (u ρ(u)) du with θ(u) = ½ Σ arctan(λ_i u) − ½ x u and
    ρ(u) = Π (1 + λ_i² u²)^{1/4}; the weights are scaled by their largest first.

    Parameters
    ----------
    weights : sequence of float
        The λ_i (≥ 0, at least one > 0).
    x : float
        The threshold.

    Returns
    -------
    float
        The survival probability, in [0, 1].

    Raises
    ------
    ValueError
        A negative or non-finite weight, no positive weight, or a non-finite ``x``.

    Examples
    --------
    Equal unit weights give the chi-square distribution: for 2 degrees of freedom e^{−x/2}.

    >>> round(quadratic_form_sf([1.0, 1.0], 3.0), 6), round(math.exp(-1.5), 6)
    (0.22313, 0.22313)
    """
    lam = np.asarray(weights, dtype=np.float64).reshape(-1)
    if lam.size == 0 or not np.all(np.isfinite(lam)) or np.any(lam < 0.0):
        raise ValueError("weights must be finite and >= 0")
    top = float(lam.max())
    if top <= 0.0:
        raise ValueError("weights must hold at least one weight > 0")
    q = check_finite("x", x)
    if q <= 0.0:
        return 1.0
    r, y = lam[lam > 0.0] / top, q / top

    def phase(u: float) -> float:
        return 0.5 * float(np.arctan(r * u).sum())

    def amplitude(u: float) -> float:
        return 1.0 / (u * float(np.prod((1.0 + (r * u) ** 2) ** 0.25)))

    def integrand(u: float) -> float:
        if u < 1e-12:
            return 0.5 * (float(r.sum()) - y)  # the limit of sin θ / (u ρ) at u → 0
        return math.sin(phase(u) - 0.5 * y * u) * amplitude(u)

    # Head: a few periods of the oscillation; tail: sin(a − yu/2) = sin a cos(yu/2) −
    # cos a sin(yu/2) as two Fourier integrals (QUADPACK's QAWF), the phase a(u) settling.
    edge = 8.0 * math.pi / y + 10.0
    head, _ = integrate.quad(integrand, 0.0, edge, limit=400)
    tail_c, _ = integrate.quad(
        lambda u: math.sin(phase(u)) * amplitude(u), edge, math.inf, weight="cos", wvar=0.5 * y
    )
    tail_s, _ = integrate.quad(
        lambda u: math.cos(phase(u)) * amplitude(u), edge, math.inf, weight="sin", wvar=0.5 * y
    )
    tail = tail_c - tail_s
    return min(1.0, max(0.0, 0.5 + (head + tail) / math.pi))


@functools.lru_cache(maxsize=64)
def _footnote_at_spec(
    limit: float, window_s: float, n: int, alpha: float
) -> tuple[tuple[float, ...], float]:
    """The weights λ_i of s² and the critical s for a gyro exactly at Table II (cached: a
    shop's limits are few)."""
    sigma, corr = footnote_process(limit, window_s, n)
    cov = window_average_covariance(sigma, corr, window_s, n)
    m = np.eye(n) - 1.0 / n
    lam = np.linalg.eigvalsh(m @ cov @ m / (n - 1))
    lam = lam[lam > 1e-12 * float(lam.max())]
    # The critical s²: bracket it from the mean Σλ upward, then solve sf = α.
    hi = float(lam.sum())
    while quadratic_form_sf(lam, hi) > alpha:
        hi *= 2.0
    crit_sq = float(optimize.brentq(lambda q: quadratic_form_sf(lam, q) - alpha, 0.0, hi))
    return tuple(float(v) for v in lam), math.sqrt(crit_sq)


def short_term_drift_test(
    readings_deg_per_h: Sequence[float],
    limit_deg_per_h: float,
    window_s: float = FOOTNOTE_WINDOW_S,
    false_reject: float = TWO_SIGMA_ONE_SIDED,
) -> ShortTermDriftResult:
    """Short-term drift of a gyro: Table II's footnote measurement against Table II (VII.A.3).

    Table II's footnote: "Drift (short term) is based on the standard deviation of 5
    consecutive 1° of arc drift readings during a total elapsed time of approximately 1 hour";
    Table II gives 0.02 °/h (level gyros) and 0.03 °/h (azimuth gyro). The figure is the
    sample standard deviation s (n − 1 divisor) of the readings, each the angle drifted over
    one reading divided by its duration (the average drift rate over the reading).

    Table II's figure is what such a measurement reads *on average* for a gyro at spec; one
    measurement of five readings scatters about it (about half of the gyros exactly at Table
    II read more). The verdict therefore takes the short-term drift as the least-variance
    first-order Gauss–Markov process that reads Table II's figure on average
    (:func:`app.stats.gauss_markov.footnote_process`), for which s² = Σ λ_i z_i² with λ_i the
    eigenvalues of M C M / (n − 1) (C the covariance of the window averages,
    :func:`app.stats.gauss_markov.window_average_covariance`, M = I − 11ᵀ/n), and fails a gyro
    whose figure a gyro at Table II exceeds with probability at most ``false_reject``
    (:func:`quadratic_form_sf`).

    Parameters
    ----------
    readings_deg_per_h : sequence of float
        The consecutive drift readings, °/h (at least 2; the footnote's 5).
    limit_deg_per_h : float
        Table II's short-term drift of the gyro, °/h (> 0).
    window_s : float, optional
        Length of one reading, s (default 12 min: 1 h over 5 readings).
    false_reject : float, optional
        False-reject probability allowed a gyro exactly at Table II, in (0, 1) (default
        1 − Φ(2) ≈ 0.023, the one-sided tail of the thesis's 2σ acceptance criterion).

    Returns
    -------
    ShortTermDriftResult
        The figure, its comparison with Table II and the verdict.

    Raises
    ------
    ValueError
        Fewer than 2 readings, a non-finite reading, a non-positive limit or window, or a
        ``false_reject`` outside (0, 1).

    Examples
    --------
    >>> r = short_term_drift_test([0.010, 0.030, 0.015, 0.040, 0.020], 0.02)
    >>> round(r.std_deg_per_h, 4), r.exceeds_table_ii, r.verdict
    (0.012, False, 'pass')
    >>> r = short_term_drift_test([0.01, 0.12, -0.05, 0.15, 0.0], 0.02)
    >>> round(r.std_deg_per_h, 4), r.verdict
    (0.085, 'fail')
    """
    values = [check_finite(f"readings_deg_per_h[{i}]", v) for i, v in enumerate(readings_deg_per_h)]
    n = len(values)
    if n < 2:
        raise ValueError(f"readings_deg_per_h must hold at least 2 readings, got {n}")
    limit = check_positive("limit_deg_per_h", limit_deg_per_h)
    window = check_positive("window_s", window_s)
    alpha = check_open_unit("false_reject", false_reject)
    x = np.asarray(values)
    std = float(x.std(ddof=1))
    lam, crit = _footnote_at_spec(limit, window, n, alpha)
    return ShortTermDriftResult(
        readings_deg_per_h=tuple(values),
        mean_deg_per_h=float(x.mean()),
        std_deg_per_h=std,
        limit_deg_per_h=limit,
        exceeds_table_ii=std > limit,
        critical_std_deg_per_h=crit,
        p_value=quadratic_form_sf(np.array(lam), std * std),
        false_reject=alpha,
        verdict=to_verdict(std <= crit),
    )
