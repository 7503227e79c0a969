"""Acceptance-test decision risks with an imperfectly aligned tilt table (thesis VII.B).

A platform under test has a true gyrocompass azimuth error ``X ~ N(0, σx²)``; the tilt table it
is tested on has an azimuth misalignment ``Y ~ N(0, σy²)``, independent of ``X``; the test sees
``Z = X + Y`` (eq 7.5), ``σz² = σx² + σy²`` (eq 7.7). The platform *is good* when ``|X| ≤ a``
(eq 7.4) and *is accepted* when ``|Z| ≤ a − g`` (eq 7.8 with an optional guardband ``g``, which
is beyond the thesis and follows measurement decision-risk practice).

The joint probability ``P(A, G)`` is a rectangle probability of the bivariate normal ``(X, Z)``
(eq 7.9–7.11). The thesis evaluated it by a midpoint sum with a printed normal table (eq 7.12);
here it is evaluated in closed form with Owen's T function (:func:`scipy.special.owens_t`),
exact to a few units of 1e-16 absolute. With ``U = X/σx``, ``V = Z/σz``, ``ρ = σx/σz``::

    P(|U| ≤ h, |V| ≤ k) = 1 − 2 [T(h, (k − ρh)/(h√(1−ρ²))) + T(h, (k + ρh)/(h√(1−ρ²)))
                              + T(k, (h − ρk)/(k√(1−ρ²))) + T(k, (h + ρk)/(k√(1−ρ²)))]

which follows from Owen's (1956) bivariate-normal formula by the symmetry of the rectangle.
Conditional probabilities whose conditioning event is very rare (``P(G)`` or ``1 − P(G)`` below
1e-6) are integrated directly in scaled form so that they stay accurate.

**These probabilities are averages over tables**: ``Y`` is random because the table's alignment
is one draw from the alignment procedure. For one particular table whose offset has been
estimated from its logbook, use :func:`acceptance_given_table_offset`, which conditions on the
estimate (``Y ~ N(offset, offset_sigma²)``).

All angles are in arc minutes; the probabilities depend only on ratios of the angles.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy import integrate, optimize, special

from app.stats._validation import (
    check_finite,
    check_int_at_least,
    check_nonnegative,
    check_open_unit,
    check_positive,
)

__all__ = [
    "AcceptanceCurve",
    "AcceptanceResult",
    "GuardbandSolution",
    "acceptance_curve",
    "acceptance_given_table_offset",
    "acceptance_probabilities",
    "guardband_for_false_accept",
    "p_accept_and_good_midpoint",
    "table_sigma_from_platforms",
]

_SQRT2 = math.sqrt(2.0)
_LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)
_RARE = 1e-6
"""Below this probability of the conditioning event, conditionals are integrated directly."""
_NEGLIGIBLE_SIGMA_RATIO = 1e-16
"""σy/σx below which P(A, G) equals its perfect-table value to within 1e-16."""


@dataclass(frozen=True)
class AcceptanceResult:
    """Decision risks of the gyrocompass acceptance test (thesis eq 7.1–7.11).

    Unless ``table_offset_arcmin`` is set by :func:`acceptance_given_table_offset`, every
    probability is an average over tables aligned with the same procedure.

    Attributes
    ----------
    platform_sigma_arcmin : float
        σx, standard deviation of the platform error X.
    acceptance_limit_arcmin : float
        a, the specification: a platform is good when ``|X| ≤ a``.
    table_sigma_arcmin : float
        σy, standard deviation of the table error Y (about ``table_offset_arcmin``).
    total_sigma_arcmin : float
        σz = √(σx² + σy²) (eq 7.7), the spread of the test reading Z about its mean.
    guardband_arcmin : float
        g, the guardband used; the test accepts when ``|Z| ≤ a − g``.
    test_limit_arcmin : float
        ``max(a − g, 0)``, the limit actually applied to the reading.
    table_offset_arcmin : float
        Mean of Y: 0 for the average over tables, the estimate for one table.
    p_good : float
        P(G) = P(|X| ≤ a) (eq 7.4).
    p_bad : float
        P(Ḡ) = 1 − P(G), computed without cancellation.
    p_accept : float
        P(A) = P(|Z| ≤ a − g) (eq 7.8).
    p_accept_and_good : float
        P(A, G) (eq 7.9–7.11), exact.
    p_accept_given_good : float
        P(A | G) = P(A, G) / P(G) (eq 7.1).
    p_accept_given_bad : float
        P(A | Ḡ) = (P(A) − P(A, G)) / (1 − P(G)) (eq 7.3).
    false_accept : float
        P(A, Ḡ) = P(A) − P(A, G): a bad platform is accepted (consumer's risk).
    false_reject : float
        P(Ā, G) = P(G) − P(A, G): a good platform is rejected (producer's risk).
    """

    platform_sigma_arcmin: float
    acceptance_limit_arcmin: float
    table_sigma_arcmin: float
    total_sigma_arcmin: float
    guardband_arcmin: float
    test_limit_arcmin: float
    table_offset_arcmin: float
    p_good: float
    p_bad: float
    p_accept: float
    p_accept_and_good: float
    p_accept_given_good: float
    p_accept_given_bad: float
    false_accept: float
    false_reject: float


@dataclass(frozen=True)
class GuardbandSolution:
    """Result of :func:`guardband_for_false_accept`.

    Attributes
    ----------
    guardband_arcmin : float
        The smallest guardband g meeting the target (0 when no guardband is needed; the
        largest allowed guardband when the target cannot be met).
    status : {"zero_suffices", "solved", "unattainable"}
        ``"zero_suffices"``: the risk without a guardband already meets the target;
        ``"solved"``: ``guardband_arcmin`` is the root; ``"unattainable"``: even the largest
        allowed guardband leaves the risk above the target.
    risk : {"joint", "given_bad"}
        Which risk was targeted: the joint false accept P(A, Ḡ) or the conditional P(A | Ḡ).
    target : float
        The target value of that risk.
    achieved : float
        The risk at ``guardband_arcmin``.
    message : str
        One sentence for the technician saying what happened.
    acceptance : AcceptanceResult
        The full risk set at ``guardband_arcmin``.
    """

    guardband_arcmin: float
    status: Literal["zero_suffices", "solved", "unattainable"]
    risk: Literal["joint", "given_bad"]
    target: float
    achieved: float
    message: str
    acceptance: AcceptanceResult


def table_sigma_from_platforms(platform_sigma_arcmin: float, platforms_averaged: int) -> float:
    """Table alignment standard deviation after averaging n platforms (eq 7.13–7.16).

    Parameters
    ----------
    platform_sigma_arcmin : float
        σx, the 1σ alignment error of one platform, arc minutes (> 0).
    platforms_averaged : int
        n ≥ 1, the number of independent platform alignments averaged.

    Returns
    -------
    float
        σy = σx / √n, arc minutes.

    Examples
    --------
    >>> table_sigma_from_platforms(8.5, 4)
    4.25
    """
    sigma = check_positive("platform_sigma_arcmin", platform_sigma_arcmin)
    n = check_int_at_least("platforms_averaged", platforms_averaged, 1)
    return sigma / math.sqrt(n)


# --------------------------------------------------------------------------------------------
# numerical kernels (dimensionless unless stated)


def _q(x: float) -> float:
    """Upper tail of the standard normal, Q(x) = 1 − Φ(x), accurate in the tail."""
    return float(special.ndtr(-x))


def _interval(lo: float, hi: float) -> float:
    """P(lo ≤ N(0, 1) ≤ hi), computed on the side that avoids cancellation."""
    if hi <= lo:
        return 0.0
    if lo >= 0.0:
        value = 0.5 * (math.erfc(lo / _SQRT2) - math.erfc(hi / _SQRT2))
    elif hi <= 0.0:
        value = 0.5 * (math.erfc(-hi / _SQRT2) - math.erfc(-lo / _SQRT2))
    else:
        value = 0.5 * (math.erf(hi / _SQRT2) - math.erf(lo / _SQRT2))
    return min(max(value, 0.0), 1.0)


def _owens_t_sum(h: np.ndarray, a: np.ndarray) -> float:
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        return float(np.sum(special.owens_t(h, a)))


def _joint_centered(a: float, sx: float, sy: float, b: float) -> float:
    """P(|X| ≤ a, |X + Y| ≤ b), X ~ N(0, sx²), Y ~ N(0, sy²), 0 < b ≤ a, sy > 0 (eq 7.11)."""
    s = sy / sx
    h = a / sx
    k = b / (sx * math.hypot(1.0, s))
    a_over_b = a / b
    g_over_a = (a - b) / a
    g_over_b = (a - b) / b
    with np.errstate(over="ignore", divide="ignore"):
        inv_s = np.float64(1.0) / np.float64(s)
        args = np.array(
            [
                -g_over_a * inv_s,
                (2.0 - g_over_a) * inv_s,
                a_over_b * s + g_over_b * inv_s,
                a_over_b * s + (a_over_b + 1.0) * inv_s,
            ]
        )
    hs = np.array([h, h, k, k])
    return 1.0 - 2.0 * _owens_t_sum(hs, args)


def _phi2(x: float, w: float, sx: float, tau: float) -> float:
    """P(X ≤ x, X + E ≤ w) for X ~ N(0, sx²), E ~ N(0, tau²) independent, tau > 0.

    Owen's (1956) formula Φ₂(h, k; ρ) = ½Φ(h) + ½Φ(k) − T(h, α_h) − T(k, α_k) − β, with the
    arguments α written in the original variables so that nothing cancels.
    """
    sw = math.hypot(sx, tau)
    h = x / sx
    k = w / sw
    ratio = sx / tau
    if x == 0.0 and w == 0.0:
        return 0.25 + math.asin(sx / sw) / (2.0 * math.pi)
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        if x == 0.0:
            t_h = math.copysign(0.25, w)
        else:
            t_h = float(special.owens_t(h, np.float64((w - x) / x) * ratio))
        if w == 0.0:
            t_k = math.copysign(0.25, x)
        else:
            t_k = float(
                special.owens_t(k, np.float64((x - w) / w) * ratio + np.float64(x / w) / ratio)
            )
    same_sign = (x > 0.0 and w > 0.0) or (x < 0.0 and w < 0.0)
    beta = 0.0 if same_sign or ((x == 0.0 or w == 0.0) and x + w >= 0.0) else 0.5
    return 0.5 * float(special.ndtr(h)) + 0.5 * float(special.ndtr(k)) - t_h - t_k - beta


def _joint_offset(a: float, sx: float, mu: float, tau: float, b: float) -> float:
    """P(|X| ≤ a, |X + Y| ≤ b) for Y ~ N(mu, tau²), tau ≥ 0, b > 0."""
    if tau == 0.0:
        lo = max(-a, -b - mu)
        hi = min(a, b - mu)
        return _interval(lo / sx, hi / sx)
    w_lo, w_hi = -b - mu, b - mu
    value = (
        _phi2(a, w_hi, sx, tau)
        - _phi2(-a, w_hi, sx, tau)
        - _phi2(a, w_lo, sx, tau)
        + _phi2(-a, w_lo, sx, tau)
    )
    return max(value, 0.0)


def _accept_weight(kappa: np.ndarray, sx: float, mu: float, tau: float, b: float) -> np.ndarray:
    """P(|σx κ + Y| ≤ b) for each standardized platform error κ (the bracket of eq 7.11)."""
    x = sx * kappa
    if tau == 0.0:
        return ((x + mu >= -b) & (x + mu <= b)).astype(float)
    with np.errstate(over="ignore"):
        lo = (-b - mu - x) / tau / _SQRT2
        hi = (b - mu - x) / tau / _SQRT2
    # Evaluate on the side of the distribution that avoids cancellation.
    upper = special.erfc(lo) - special.erfc(hi)
    lower = special.erfc(-hi) - special.erfc(-lo)
    middle = special.erf(hi) - special.erf(lo)
    value = np.where(lo >= 0.0, upper, np.where(hi <= 0.0, lower, middle))
    return np.asarray(np.clip(0.5 * value, 0.0, 1.0), dtype=float)


def _transitions(sx: float, mu: float, tau: float, b: float) -> list[float]:
    """Standardized platform errors κ around which the acceptance weight changes (quad breaks).

    The weight steps from 0 to 1 over a few ``tau/sx`` around each edge of the acceptance band,
    so the break points bracket each edge at 0, ±2 and ±8 of those widths.
    """
    width = tau / sx
    return [(e - mu) / sx + d * width for e in (-b, b) for d in (-8.0, -2.0, 0.0, 2.0, 8.0)]


def _conditional_given_good(a: float, sx: float, mu: float, tau: float, b: float) -> float:
    """P(A | G) by direct quadrature, for a very small P(G)."""
    h = a / sx
    p_good = math.erf(h / _SQRT2)

    def integrand(kappa: float) -> float:
        weight = _accept_weight(np.array([kappa]), sx, mu, tau, b)[0]
        return float(math.exp(-0.5 * kappa * kappa - _LOG_SQRT_2PI) * weight)

    points = sorted({p for p in _transitions(sx, mu, tau, b) if -h < p < h})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        value, _ = integrate.quad(
            integrand, -h, h, points=points or None, epsabs=0.0, epsrel=1e-12, limit=200
        )
    return min(max(value / p_good, 0.0), 1.0)


def _conditional_given_bad(a: float, sx: float, mu: float, tau: float, b: float) -> float:
    """P(A | Ḡ) by direct quadrature over both tails, for a very small 1 − P(G).

    Each tail κ > h is written κ = h + t/c with its weight φ(κ)/Q(h) evaluated in log form, so
    the result stays accurate even when 1 − P(G) underflows.
    """
    h = a / sx
    c = max(h, 1.0)
    # φ(h)/Q(h) = √(2/π) / erfcx(h/√2), the reciprocal Mills ratio, stable for every h ≥ 0.
    log_phi_h_over_q = 0.5 * math.log(2.0 / math.pi) - math.log(float(special.erfcx(h / _SQRT2)))
    t_max = 60.0 * c / h if h > 0 else 60.0
    total = 0.0
    for sign in (1.0, -1.0):

        def integrand(t: float, sign: float = sign) -> float:
            dk = t / c
            log_w = log_phi_h_over_q - dk * (h + 0.5 * dk)
            kappa = sign * (h + dk)
            weight = _accept_weight(np.array([kappa]), sx, mu, tau, b)[0]
            return float(math.exp(log_w) * weight / c)

        points = [c * (sign * p - h) for p in _transitions(sx, mu, tau, b)]
        points = sorted({p for p in points if 0.0 < p < t_max})
        with warnings.catch_warnings():
            # Extreme ratios (a/σx ≳ 1e8) cannot reach epsrel; the estimate is still right.
            warnings.simplefilter("ignore", integrate.IntegrationWarning)
            value, _ = integrate.quad(
                integrand,
                0.0,
                t_max,
                points=points or None,
                epsabs=1e-300,
                epsrel=1e-12,
                limit=200,
            )
        total += value
    return min(max(0.5 * total, 0.0), 1.0)


def _risk_set(
    sx: float, a: float, sy: float, g: float, mu: float
) -> tuple[float, float, float, float, float, float]:
    """(p_good, p_bad, p_accept, joint, given_good, given_bad) for validated inputs."""
    b = max(a - g, 0.0)
    h = a / sx
    p_good = math.erf(h / _SQRT2)
    p_bad = math.erfc(h / _SQRT2)
    if b <= 0.0:
        return p_good, p_bad, 0.0, 0.0, 0.0, 0.0
    sz = math.hypot(sx, sy)
    p_accept = _interval((-b - mu) / sz, (b - mu) / sz)
    if sy <= _NEGLIGIBLE_SIGMA_RATIO * sx:
        sy = 0.0  # the table is perfect to within rounding of the result
    if mu == 0.0 and sy > 0.0:
        joint = _joint_centered(a, sx, sy, b)
    else:
        joint = _joint_offset(a, sx, mu, sy, b)
    joint = min(max(joint, p_good + p_accept - 1.0, 0.0), p_good, p_accept)
    if p_good < _RARE:
        given_good = _conditional_given_good(a, sx, mu, sy, b)
        joint = given_good * p_good
    else:
        given_good = joint / p_good
    if p_bad < _RARE:
        given_bad = _conditional_given_bad(a, sx, mu, sy, b)
        joint = max(p_accept - given_bad * p_bad, 0.0)
    else:
        given_bad = (p_accept - joint) / p_bad
    return (
        p_good,
        p_bad,
        p_accept,
        joint,
        min(max(given_good, 0.0), 1.0),
        min(max(given_bad, 0.0), 1.0),
    )


def _result(sx: float, a: float, sy: float, g: float, mu: float) -> AcceptanceResult:
    p_good, p_bad, p_accept, joint, given_good, given_bad = _risk_set(sx, a, sy, g, mu)
    return AcceptanceResult(
        platform_sigma_arcmin=sx,
        acceptance_limit_arcmin=a,
        table_sigma_arcmin=sy,
        total_sigma_arcmin=math.hypot(sx, sy),
        guardband_arcmin=g,
        test_limit_arcmin=max(a - g, 0.0),
        table_offset_arcmin=mu,
        p_good=p_good,
        p_bad=p_bad,
        p_accept=p_accept,
        p_accept_and_good=joint,
        p_accept_given_good=given_good,
        p_accept_given_bad=given_bad,
        false_accept=max(p_accept - joint, 0.0) if p_bad >= _RARE else given_bad * p_bad,
        false_reject=max(p_good - joint, 0.0),
    )


def acceptance_probabilities(
    platform_sigma_arcmin: float,
    acceptance_limit_arcmin: float,
    table_sigma_arcmin: float,
    guardband_arcmin: float = 0.0,
) -> AcceptanceResult:
    """Decision risks of the gyrocompass test, averaged over tables (eq 7.1–7.11).

    X ~ N(0, σx²) is the platform error, Y ~ N(0, σy²) the table error, Z = X + Y the test
    reading (eq 7.5). A platform is good when ``|X| ≤ a`` and accepted when ``|Z| ≤ a − g``.
    ``P(A, G)`` is evaluated exactly (Owen's T), not by the thesis's midpoint sum (eq 7.12, see
    :func:`p_accept_and_good_midpoint`). The probabilities are **averages over tables**; for one
    table with an estimated offset see :func:`acceptance_given_table_offset`.

    Parameters
    ----------
    platform_sigma_arcmin : float
        σx > 0, 1σ gyrocompass azimuth error of a good-population platform (8.5′, eq 6.4).
    acceptance_limit_arcmin : float
        a > 0, the acceptance limit (17′ = 2σ or 8.5′ = 1σ in the thesis).
    table_sigma_arcmin : float
        σy ≥ 0, 1σ azimuth misalignment of the table, e.g. from
        :func:`table_sigma_from_platforms`; 0 means a perfect table.
    guardband_arcmin : float, optional
        g ≥ 0; the test accepts when ``|Z| ≤ a − g``. ``g ≥ a`` accepts nothing. Default 0.

    Returns
    -------
    AcceptanceResult
        P(G), P(A), P(A, G), P(A | G), P(A | Ḡ), false accept and false reject, and the inputs.

    Raises
    ------
    ValueError
        If a σ or the limit is not finite and positive (σy may be 0), or the guardband is
        negative or not finite.

    Examples
    --------
    Four platforms averaged, 2σ acceptance interval (thesis Table III, second row):

    >>> r = acceptance_probabilities(8.5, 17.0, table_sigma_from_platforms(8.5, 4))
    >>> round(r.p_good, 4), round(r.p_accept, 4), round(r.p_accept_and_good, 4)
    (0.9545, 0.9264, 0.914)
    >>> round(r.p_accept_given_good, 4), round(r.p_accept_given_bad, 4)
    (0.9575, 0.2723)
    """
    sx = check_positive("platform_sigma_arcmin", platform_sigma_arcmin)
    a = check_positive("acceptance_limit_arcmin", acceptance_limit_arcmin)
    sy = check_nonnegative("table_sigma_arcmin", table_sigma_arcmin)
    g = check_nonnegative("guardband_arcmin", guardband_arcmin)
    return _result(sx, a, sy, g, 0.0)


def acceptance_given_table_offset(
    platform_sigma_arcmin: float,
    acceptance_limit_arcmin: float,
    table_offset_arcmin: float,
    offset_sigma_arcmin: float,
    guardband_arcmin: float = 0.0,
) -> AcceptanceResult:
    """Decision risks for one table whose azimuth offset has been estimated (eq 7.9 with E[Y]≠0).

    The logbook's running mean estimates this table's residual offset; given that estimate the
    table error is Y ~ N(offset, offset_sigma²), where ``offset_sigma`` is the standard error of
    the estimate (e.g. σx/√n, or 0 if the offset were known exactly). Unlike
    :func:`acceptance_probabilities` these risks are **for this table**, not an average over
    tables. P(G) is unchanged; P(A) and P(A, G) lose their symmetry, and P(A, G) is the general
    bivariate-normal rectangle, evaluated exactly with Owen's T function.

    Parameters
    ----------
    platform_sigma_arcmin : float
        σx > 0, 1σ platform azimuth error.
    acceptance_limit_arcmin : float
        a > 0, the acceptance limit.
    table_offset_arcmin : float
        Estimated offset of this table (finite, either sign).
    offset_sigma_arcmin : float
        Standard error ≥ 0 of that estimate.
    guardband_arcmin : float, optional
        g ≥ 0; accept when ``|Z| ≤ a − g``. Default 0.

    Returns
    -------
    AcceptanceResult
        With ``table_offset_arcmin`` set and ``table_sigma_arcmin = offset_sigma_arcmin``.

    Raises
    ------
    ValueError
        For a non-positive σx or a, a negative offset σ or guardband, or non-finite input.

    Examples
    --------
    A table estimated 5′ off, with a standard error of 2.1′, testing at ±17′:

    >>> r = acceptance_given_table_offset(8.5, 17.0, 5.0, 2.1)
    >>> round(r.p_accept_given_good, 3), round(r.p_accept_given_bad, 3)
    (0.934, 0.37)

    With no offset it equals the average-over-tables result for the same σy:

    >>> r0 = acceptance_given_table_offset(8.5, 17.0, 0.0, 4.25)
    >>> r1 = acceptance_probabilities(8.5, 17.0, 4.25)
    >>> abs(r0.p_accept_and_good - r1.p_accept_and_good) < 1e-14
    True
    """
    sx = check_positive("platform_sigma_arcmin", platform_sigma_arcmin)
    a = check_positive("acceptance_limit_arcmin", acceptance_limit_arcmin)
    mu = check_finite("table_offset_arcmin", table_offset_arcmin)
    tau = check_nonnegative("offset_sigma_arcmin", offset_sigma_arcmin)
    g = check_nonnegative("guardband_arcmin", guardband_arcmin)
    return _result(sx, a, tau, g, mu)


def p_accept_and_good_midpoint(
    platform_sigma_arcmin: float,
    acceptance_limit_arcmin: float,
    table_sigma_arcmin: float,
    dx_arcmin: float,
    guardband_arcmin: float = 0.0,
) -> float:
    """P(A, G) by the thesis's midpoint sum (eq 7.12), for comparison with the exact value.

    ``x_i = −a + (i − ½)Δx``, ``κ_i = x_i/σx``, ``Δκ = Δx/σx``, i = 1 … n with ``n = 2a/Δx``.
    The thesis requires n to be an integer; here ``n = max(1, round(2a/Δx))`` and Δx is then
    taken as ``2a/n`` exactly. Unlike the thesis, the normal CDF is evaluated to full precision
    rather than looked up in a 4-digit table.

    Parameters
    ----------
    platform_sigma_arcmin : float
        σx > 0.
    acceptance_limit_arcmin : float
        a > 0.
    table_sigma_arcmin : float
        σy ≥ 0.
    dx_arcmin : float
        Δx > 0, the step of the sum.
    guardband_arcmin : float, optional
        g ≥ 0 (the thesis has none); accept when ``|Z| ≤ a − g``.

    Returns
    -------
    float
        The midpoint approximation of P(A, G).

    Examples
    --------
    >>> round(p_accept_and_good_midpoint(8.5, 17.0, 8.5, 3.4), 4)
    0.8271
    """
    sx = check_positive("platform_sigma_arcmin", platform_sigma_arcmin)
    a = check_positive("acceptance_limit_arcmin", acceptance_limit_arcmin)
    sy = check_nonnegative("table_sigma_arcmin", table_sigma_arcmin)
    dx = check_positive("dx_arcmin", dx_arcmin)
    g = check_nonnegative("guardband_arcmin", guardband_arcmin)
    b = max(a - g, 0.0)
    if b == 0.0:
        return 0.0
    n = max(1, round(2.0 * a / dx))
    step = 2.0 * a / n
    x = -a + (np.arange(1, n + 1) - 0.5) * step
    kappa = x / sx
    density = np.exp(-0.5 * kappa * kappa) / math.sqrt(2.0 * math.pi)
    weight = _accept_weight(kappa, sx, 0.0, sy, b)
    return float(np.sum(density * weight) * step / sx)


def guardband_for_false_accept(
    platform_sigma_arcmin: float,
    acceptance_limit_arcmin: float,
    table_sigma_arcmin: float,
    target_false_accept: float,
    *,
    risk: Literal["joint", "given_bad"] = "joint",
    max_guardband_arcmin: float | None = None,
    table_offset_arcmin: float = 0.0,
) -> GuardbandSolution:
    """Smallest guardband g whose false-accept risk meets a target (beyond the thesis).

    Tightening the test limit to ``a − g`` lowers the false-accept risk monotonically, at the
    cost of more false rejects; this finds the smallest g with ``risk(g) ≤ target`` by Brent's
    method on the exact risks of :func:`acceptance_probabilities` (or, with a non-zero
    ``table_offset_arcmin``, of :func:`acceptance_given_table_offset`).

    Parameters
    ----------
    platform_sigma_arcmin : float
        σx > 0.
    acceptance_limit_arcmin : float
        a > 0.
    table_sigma_arcmin : float
        σy ≥ 0 (with an offset: the standard error of the offset estimate).
    target_false_accept : float
        Target risk, 0 < target < 1.
    risk : {"joint", "given_bad"}, optional
        ``"joint"`` (default) targets P(A, Ḡ) = P(A) − P(A, G), the fraction of all tested
        platforms that are bad and accepted; ``"given_bad"`` targets P(A | Ḡ) (eq 7.3).
    max_guardband_arcmin : float, optional
        Largest allowed guardband, 0 ≤ g_max ≤ a. Default a (at g = a nothing is accepted, so
        any positive target is attainable).
    table_offset_arcmin : float, optional
        Estimated offset of one particular table; default 0 (average over tables).

    Returns
    -------
    GuardbandSolution
        The guardband, a status (``zero_suffices``, ``solved`` or ``unattainable``), the risk
        achieved, a message and the full risk set at that guardband.

    Examples
    --------
    >>> s = guardband_for_false_accept(8.5, 17.0, 4.25, 0.005)
    >>> s.status, round(s.guardband_arcmin, 2), round(s.achieved, 6)
    ('solved', 2.94, 0.005)
    >>> guardband_for_false_accept(8.5, 17.0, 4.25, 0.05).status
    'zero_suffices'
    """
    sx = check_positive("platform_sigma_arcmin", platform_sigma_arcmin)
    a = check_positive("acceptance_limit_arcmin", acceptance_limit_arcmin)
    sy = check_nonnegative("table_sigma_arcmin", table_sigma_arcmin)
    target = check_open_unit("target_false_accept", target_false_accept)
    mu = check_finite("table_offset_arcmin", table_offset_arcmin)
    if risk not in ("joint", "given_bad"):
        raise ValueError(f"risk must be 'joint' or 'given_bad', got {risk!r}")
    if max_guardband_arcmin is None:
        g_max = a
    else:
        g_max = check_nonnegative("max_guardband_arcmin", max_guardband_arcmin)
        if g_max > a:
            raise ValueError(
                f"max_guardband_arcmin must be <= acceptance_limit_arcmin ({a}), got {g_max}"
            )

    def evaluate(g: float) -> tuple[float, AcceptanceResult]:
        result = _result(sx, a, sy, g, mu)
        value = result.false_accept if risk == "joint" else result.p_accept_given_bad
        return value, result

    name = "false accept P(A, Ḡ)" if risk == "joint" else "P(A | Ḡ)"
    value0, result0 = evaluate(0.0)
    if value0 <= target:
        return GuardbandSolution(
            guardband_arcmin=0.0,
            status="zero_suffices",
            risk=risk,
            target=target,
            achieved=value0,
            message=(
                f"No guardband needed: {name} is already {value0:.3g} ≤ {target:.3g} "
                f"when accepting within ±{a:g}′."
            ),
            acceptance=result0,
        )
    value_max, result_max = evaluate(g_max)
    if value_max > target:
        return GuardbandSolution(
            guardband_arcmin=g_max,
            status="unattainable",
            risk=risk,
            target=target,
            achieved=value_max,
            message=(
                f"Target not attainable: even the largest allowed guardband {g_max:g}′ "
                f"leaves {name} = {value_max:.3g} > {target:.3g}; improve the table alignment "
                "(average more platforms) instead."
            ),
            acceptance=result_max,
        )
    root = optimize.brentq(
        lambda g: evaluate(g)[0] - target, 0.0, g_max, xtol=1e-12 * a, rtol=1e-13, maxiter=200
    )
    g_root = float(root)
    value, result = evaluate(g_root)
    if value > target:  # land on the safe side of the bracket
        g_root = min(g_root + 2e-12 * a, g_max)
        value, result = evaluate(g_root)
    return GuardbandSolution(
        guardband_arcmin=g_root,
        status="solved",
        risk=risk,
        target=target,
        achieved=value,
        message=(
            f"Accept within ±{a - g_root:.2f}′ (guardband {g_root:.2f}′): {name} = {value:.3g}; "
            f"a good platform is then accepted with probability {result.p_accept_given_good:.3f}."
        ),
        acceptance=result,
    )


@dataclass(frozen=True)
class AcceptanceCurve:
    """Decision risks against the number of platforms averaged (thesis Tables III–V as a curve).

    Parameters
    ----------
    platforms_averaged : tuple of int
        The n values, in the order given.
    results : tuple of AcceptanceResult
        The exact risks at σy = σx/√n for each n.

    Examples
    --------
    >>> c = acceptance_curve(8.5, 17.0, (1, 4))
    >>> [round(r.p_accept_given_good, 4) for r in c.results]
    [0.8655, 0.9575]
    """

    platforms_averaged: tuple[int, ...]
    results: tuple[AcceptanceResult, ...]


def acceptance_curve(
    platform_sigma_arcmin: float,
    acceptance_limit_arcmin: float,
    platforms_averaged: tuple[int, ...] | list[int],
    guardband_arcmin: float = 0.0,
) -> AcceptanceCurve:
    """Exact acceptance risks for a table aligned by averaging each n of a list of platforms.

    Each point is :func:`acceptance_probabilities` with σy = σx/√n
    (:func:`table_sigma_from_platforms`, eqs 7.13–7.16): how P(A|G) rises and P(A|Ḡ) falls
    as the table is aligned more carefully (thesis VII.B, Tables III–V).

    Parameters
    ----------
    platform_sigma_arcmin : float
        σx > 0, arc minutes.
    acceptance_limit_arcmin : float
        a > 0, arc minutes.
    platforms_averaged : sequence of int
        The n values (each ≥ 1), at least one.
    guardband_arcmin : float, optional
        Guardband g, 0 ≤ g < a (accept when |z| ≤ a − g).

    Returns
    -------
    AcceptanceCurve
        One :class:`AcceptanceResult` per n.

    Raises
    ------
    ValueError
        For an empty list or an invalid value.

    Examples
    --------
    >>> c = acceptance_curve(8.5, 17.0, (64,))
    >>> round(c.results[0].table_sigma_arcmin, 4)
    1.0625
    """
    counts = tuple(check_int_at_least("platforms_averaged", n, 1) for n in platforms_averaged)
    if not counts:
        raise ValueError("platforms_averaged must not be empty")
    results = tuple(
        acceptance_probabilities(
            platform_sigma_arcmin,
            acceptance_limit_arcmin,
            table_sigma_from_platforms(platform_sigma_arcmin, n),
            guardband_arcmin,
        )
        for n in counts
    )
    return AcceptanceCurve(platforms_averaged=counts, results=results)
