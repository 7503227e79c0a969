"""Short-term gyro drift as a first-order Gauss–Markov process, and what a test sees of it.

Table II's footnote defines the short-term drift of the Kearfott C70 2516 010 gyro (0.02 °/h
level, 0.03 °/h azimuth) as "the standard deviation of 5 consecutive 1° of arc drift readings
during a total elapsed time of approximately 1 hour". A "1° of arc drift reading" is the
angle drifted over one reading divided by its duration: the *average* drift rate over a
window of W ≈ 1 h / 5 = 12 min. This module models the short-term drift m(t) as a stationary
first-order Gauss–Markov process (an Ornstein–Uhlenbeck process),

    ṁ = −m / T + w,    E[m(t) m(t + τ)] = σ² exp(−|τ| / T),

and gives in closed form (or one quadrature) what the footnote's measurement, the strip-chart
drift run of thesis VI.A.2 and a trim made from it see of the process.

Window averages (the footnote's readings)
    With r = W/T, one window's average has variance
    ``V = 2σ² (r − 1 + e^{−r}) / r²`` and two averages d ≥ 1 windows apart covariance
    ``σ² (1 − e^{−r})² e^{−(d−1) r} / r²`` (:func:`window_average_covariance`).
The footnote's statistic
    The sample standard deviation s (n − 1 divisor) of n readings x with covariance C:
    s² = xᵀ M x / (n − 1), M = I − 11ᵀ/n (the common mean cancels), so
    ``E[s²] = (tr C − 1ᵀC1 / n) / (n − 1)`` (:func:`expected_sample_variance`) and, with λ_i
    the eigenvalues of M C M / (n − 1), ``E[s] = (1/(2√π)) ∫₀^∞ (1 − Π (1 + 2λ_i t)^{−1/2})
    t^{−3/2} dt`` (the expectation of the square root of a Gaussian quadratic form;
    :func:`expected_sample_std`).
Parameters from the footnote
    E[s] = σ h(T) with h independent of σ. One figure cannot fix both σ and T; among all the
    first-order processes that give the footnote's figure, :func:`footnote_process` takes the
    one with the smallest stationary σ, i.e. T at the maximum of h (the correlation time the
    footnote's test measures most fully: a much longer T would show little change between
    readings, a much shorter one would be averaged away within each). For W = 12 min and
    n = 5 this is T ≈ 9.6 min with σ ≈ 1.49 × the footnote's figure.
A drift run's slope
    The least-squares slope of the integrated drift θ(t) = ∫₀ᵗ m over a run of length L is
    the weighted average ``b = ∫₀ᴸ w(s) m(s) ds`` with the parabolic weight
    ``w(s) = 6 s (L − s) / L³`` (continuous sampling; the chart's 1 s samples differ by
    O(1/n²)). :func:`slope_average_variance` gives Var b (≈ 2.4 σ² T / L for L ≫ T, so a
    finer drift estimate needs a longer run: :func:`run_length_for_resolution`);
    :func:`trim_residual_std` the
    spread of m(a) − b, the residual short-term drift at a time ``a`` after the run's start of
    a gyro trimmed with b: the trim ages toward √(σ² + Var b) as a grows past T.
Loops driven by the process
    :func:`filtered_stationary_covariance` solves the Lyapunov equation of a linear loop
    ẋ = A x + b m driven by the process (the stationary covariance of (x, m)), e.g. the
    gyrocompass loop's azimuth error (thesis 5.57–5.58 for a constant drift).

Examples
--------
>>> sigma, corr = footnote_process(0.02)
>>> round(corr / 60.0, 1), round(sigma / 0.02, 3)
(9.6, 1.49)
>>> round(footnote_expected_std(sigma, corr), 6)
0.02
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import integrate, linalg, optimize, signal

from app.stats._validation import check_int_at_least, check_nonnegative, check_positive

__all__ = [
    "FOOTNOTE_READINGS",
    "FOOTNOTE_WINDOW_S",
    "GaussMarkovStep",
    "expected_sample_std",
    "expected_sample_variance",
    "filtered_stationary_covariance",
    "footnote_expected_std",
    "footnote_process",
    "gauss_markov_step",
    "run_length_for_resolution",
    "slope_average_variance",
    "trim_residual_std",
    "window_average_covariance",
]

FOOTNOTE_READINGS: int = 5
"""Readings in Table II's footnote measurement ("5 consecutive 1° of arc drift readings")."""
FOOTNOTE_WINDOW_S: float = 3600.0 / FOOTNOTE_READINGS
"""Length of one footnote reading, s ("a total elapsed time of approximately 1 hour" / 5)."""

FloatArray = npt.NDArray[np.float64]


def window_average_covariance(
    sigma: float, correlation_time_s: float, window_s: float, readings: int
) -> FloatArray:
    """Covariance of consecutive window averages of a Gauss–Markov process (closed form).

    Parameters
    ----------
    sigma : float
        Stationary standard deviation σ of the process (any unit; the result is in its square).
    correlation_time_s : float
        Correlation time T, s (> 0).
    window_s : float
        Length W of each averaging window, s (> 0); the windows follow each other without gap.
    readings : int
        Number n of windows (≥ 1).

    Returns
    -------
    numpy.ndarray
        The n × n covariance matrix of the window averages.

    Examples
    --------
    >>> c = window_average_covariance(1.0, 1e-3, 1.0, 2)  # T ≪ W: nearly independent
    >>> round(float(c[0, 0]) / 2e-3, 3), bool(abs(c[0, 1]) < 1e-5)
    (0.999, True)
    >>> round(float(window_average_covariance(1.0, 1e6, 1.0, 3)[0, 2]), 5)  # T ≫ W: unchanged
    1.0
    """
    s = check_nonnegative("sigma", sigma)
    t = check_positive("correlation_time_s", correlation_time_s)
    w = check_positive("window_s", window_s)
    n = check_int_at_least("readings", readings, 1)
    r = w / t
    # 2(r − 1 + e^{−r})/r² and (1 − e^{−r})²/r², written stably for small r.
    var = 2.0 * (r + math.expm1(-r)) / r**2 if r > 1e-4 else 1.0 - r / 3.0 + r * r / 12.0
    lag1 = (-math.expm1(-r) / r) ** 2
    d = np.abs(np.subtract.outer(np.arange(n), np.arange(n)))
    cov = np.where(d == 0, var, lag1 * np.exp(-(np.maximum(d, 1) - 1) * r))
    return np.asarray(s * s * cov, dtype=np.float64)


def _check_cov(cov: FloatArray | list[list[float]]) -> FloatArray:
    c = np.asarray(cov, dtype=np.float64)
    if c.ndim != 2 or c.shape[0] != c.shape[1] or c.shape[0] < 2:
        raise ValueError(f"cov must be a square matrix of at least 2 × 2, got shape {c.shape}")
    if not np.all(np.isfinite(c)):
        raise ValueError("cov must be finite")
    return c


def expected_sample_variance(cov: FloatArray | list[list[float]]) -> float:
    """E[s²] of the sample variance (n − 1 divisor) of jointly Gaussian readings.

    Parameters
    ----------
    cov : array_like
        Covariance matrix C of the n ≥ 2 readings (their common mean cancels).

    Returns
    -------
    float
        ``(tr C − 1ᵀ C 1 / n) / (n − 1)``.

    Examples
    --------
    >>> expected_sample_variance(np.eye(5) * 4.0)
    4.0
    """
    c = _check_cov(cov)
    n = c.shape[0]
    return float((np.trace(c) - c.sum() / n) / (n - 1))


def expected_sample_std(cov: FloatArray | list[list[float]]) -> float:
    """E[s], the expected sample standard deviation of jointly Gaussian readings (quadrature).

    s² = xᵀ M x / (n − 1) is a Gaussian quadratic form Σ λ_i z_i² with λ_i the eigenvalues of
    M C M / (n − 1) and z_i independent standard normals, and
    E[√Q] = (1/(2√π)) ∫₀^∞ (1 − Π (1 + 2λ_i t)^{−1/2}) t^{−3/2} dt, integrated here in
    u = √(λ_max t).

    Parameters
    ----------
    cov : array_like
        Covariance matrix C of the n ≥ 2 readings.

    Returns
    -------
    float
        E[s] (for independent readings of variance σ², c₄(n) σ).

    Examples
    --------
    >>> round(expected_sample_std(np.eye(5)), 4)  # c4(5) = 3√(2π)/8 ≈ 0.9400
    0.94
    """
    c = _check_cov(cov)
    n = c.shape[0]
    m = np.eye(n) - 1.0 / n
    lam = np.linalg.eigvalsh(m @ c @ m / (n - 1))
    lam = lam[lam > 1e-14 * max(float(lam.max()), 0.0)] if lam.max() > 0 else lam[:0]
    if lam.size == 0:
        return 0.0
    top = float(lam.max())
    ratio = lam / top

    def integrand(u: float) -> float:
        # t = u² / λ_max: dt t^{-3/2} = 2 √λ_max du / u².
        if u < 1e-6:
            return float(2.0 * ratio.sum())  # the limit at u → 0 of the expression below
        return float(2.0 * (1.0 - np.prod((1.0 + 2.0 * ratio * u * u) ** -0.5)) / (u * u))

    head, _ = integrate.quad(integrand, 0.0, 1.0, limit=200)
    tail, _ = integrate.quad(integrand, 1.0, math.inf, limit=200)
    return float(math.sqrt(top) * (head + tail) / (2.0 * math.sqrt(math.pi)))


def footnote_expected_std(
    sigma: float,
    correlation_time_s: float,
    window_s: float = FOOTNOTE_WINDOW_S,
    readings: int = FOOTNOTE_READINGS,
) -> float:
    """What Table II's footnote measurement reads on average for a Gauss–Markov drift.

    Parameters
    ----------
    sigma : float
        Stationary σ of the drift process (°/h, or any unit).
    correlation_time_s : float
        Correlation time T, s.
    window_s : float, optional
        Length of one reading, s (default 12 min).
    readings : int, optional
        Number of consecutive readings (default 5).

    Returns
    -------
    float
        E[s] of the readings' sample standard deviation, in the unit of ``sigma``.

    Examples
    --------
    >>> round(footnote_expected_std(1.0, 720.0), 3)
    0.667
    """
    return expected_sample_std(
        window_average_covariance(sigma, correlation_time_s, window_s, readings)
    )


def footnote_process(
    footnote_std: float,
    window_s: float = FOOTNOTE_WINDOW_S,
    readings: int = FOOTNOTE_READINGS,
) -> tuple[float, float]:
    """The least-variance first-order Gauss–Markov process that reads ``footnote_std``.

    E[s] = σ h(T) (:func:`footnote_expected_std`); T is taken at the maximum of h (bounded
    scalar search over log T), then σ = footnote_std / h(T).

    Parameters
    ----------
    footnote_std : float
        Table II's figure (°/h, or any unit), > 0.
    window_s : float, optional
        Length of one reading, s.
    readings : int, optional
        Number of readings (≥ 2).

    Returns
    -------
    tuple of float
        (σ in the unit of ``footnote_std``, T in s).

    Examples
    --------
    >>> sigma, corr = footnote_process(0.03)
    >>> round(sigma, 4)
    0.0447
    """
    target = check_positive("footnote_std", footnote_std)
    w = check_positive("window_s", window_s)
    n = check_int_at_least("readings", readings, 2)

    def neg_h(log_ratio: float) -> float:
        return -footnote_expected_std(1.0, w * math.exp(log_ratio), w, n)

    best = optimize.minimize_scalar(
        neg_h, bounds=(-4.0, 4.0), method="bounded", options={"xatol": 1e-6}
    )
    corr = w * math.exp(float(best.x))
    return target / -float(best.fun), corr


@dataclass(frozen=True)
class GaussMarkovStep:
    """Exact joint draw of a Gauss–Markov process over one step (see :func:`gauss_markov_step`).

    Parameters
    ----------
    end : numpy.ndarray
        The process at the end of each step.
    average : numpy.ndarray
        Its exact average over each step.
    """

    end: FloatArray
    average: FloatArray


def _step_coefficients(r: float) -> tuple[float, float, float, float, float]:
    """(φ, a, b, c, E[Ī]/m₀) of one step h = r T: m⁺ = φ m + σ a z₁, Ī = m E + σ (b z₁ + c z₂)."""
    phi = math.exp(-r)
    one = -math.expm1(-r)  # 1 − φ, stable
    if r < 1e-4:
        var_avg, mean_avg, cov = 2.0 * r / 3.0 - r * r / 2.0, 1.0 - r / 2.0, r * (1.0 - r)
    else:
        var_avg = (2.0 * r - 2.0 * one - one * one) / (r * r)
        mean_avg, cov = one / r, one * one / r
    a = math.sqrt(one * (1.0 + phi))
    b = cov / a if a > 0.0 else 0.0
    c = math.sqrt(max(var_avg - b * b, 0.0))
    return phi, a, b, c, mean_avg


def gauss_markov_step(
    start: FloatArray | Sequence[float],
    sigma: FloatArray | Sequence[float],
    correlation_time_s: float,
    step_s: float | FloatArray,
    normals: FloatArray,
) -> GaussMarkovStep:
    """Propagate independent Gauss–Markov processes exactly over consecutive steps.

    Given m_k, the end value m_{k+1} and the step's average Ī_k are jointly Gaussian with, for
    φ = e^{−h/T}: E[m_{k+1}] = φ m_k, E[Ī_k] = m_k T(1 − φ)/h,
    Var m_{k+1} = σ²(1 − φ²), Var Ī_k = σ²(2Th − 2T²(1 − φ) − T²(1 − φ)²)/h²,
    Cov = σ² T(1 − φ)²/h. Each step uses two standard normals per process (Cholesky factor of
    that 2 × 2 covariance), so the path is exact at the step ends and the averages are exact
    too (the integrated drift, an angle, is exact at every step end).

    Parameters
    ----------
    start : array_like
        Process values at the start, shape (p,).
    sigma : array_like
        Stationary σ of each process, shape (p,).
    correlation_time_s : float
        Correlation time T, s (> 0).
    step_s : float or numpy.ndarray
        Step h, s (> 0): one for all steps, or one per step, shape (k,).
    normals : numpy.ndarray
        Standard normals, shape (k, p, 2) for k steps.

    Returns
    -------
    GaussMarkovStep
        ``end`` and ``average``, each of shape (k, p).

    Examples
    --------
    >>> z = np.zeros((3, 1, 2))
    >>> r = gauss_markov_step([1.0], [0.5], 100.0, 100.0, z)
    >>> [round(float(x), 4) for x in r.end[:, 0]]
    [0.3679, 0.1353, 0.0498]
    """
    m0 = np.asarray(start, dtype=np.float64)
    sig = np.asarray(sigma, dtype=np.float64)
    t = check_positive("correlation_time_s", correlation_time_s)
    z = np.asarray(normals, dtype=np.float64)
    if z.ndim != 3 or z.shape[1:] != (m0.size, 2) or sig.shape != m0.shape:
        raise ValueError(
            f"normals must have shape (k, {m0.size}, 2) and sigma shape {m0.shape}, "
            f"got {z.shape} and {sig.shape}"
        )
    k = z.shape[0]
    if np.ndim(step_s) == 0:
        h_one = check_positive("step_s", float(step_s))
        coef = np.array([_step_coefficients(h_one / t)] * k).T if k else np.zeros((5, 0))
    else:
        h = np.asarray(step_s, dtype=np.float64)
        if h.shape != (k,) or not (np.all(np.isfinite(h)) and np.all(h > 0.0)):
            raise ValueError(f"step_s must be positive and finite, one per step ({k})")
        coef = np.array([_step_coefficients(float(x) / t) for x in h]).T.reshape(5, k)
    phi, a, b, c, mean_avg = coef
    e_end = sig * (a[:, None] * z[:, :, 0])
    e_avg = sig * (b[:, None] * z[:, :, 0] + c[:, None] * z[:, :, 1])
    if k and np.all(phi == phi[0]):
        # m_{i+1} = φ m_i + e_i: one linear filter for equal steps (exact recurrence)
        ends = signal.lfilter([1.0], [1.0, -phi[0]], e_end, axis=0, zi=phi[0] * m0[None, :])[0]
    else:
        ends = np.empty((k, m0.size))
        prev = m0.copy()
        for i in range(k):
            prev = phi[i] * prev + e_end[i]
            ends[i] = prev
    starts = np.vstack([m0[None, :], ends[:-1]]) if k else ends
    averages = starts * mean_avg[:, None] + e_avg
    return GaussMarkovStep(end=ends, average=averages)


def slope_average_variance(sigma: float, correlation_time_s: float, run_s: float) -> float:
    """Variance of a drift run's least-squares slope as a weighted average of the process.

    Var b = σ² ∫₀ᴸ∫₀ᴸ w(s) w(u) e^{−|s−u|/T} ds du with w(s) = 6 s (L − s)/L³, reduced to
    2σ² ∫₀ᴸ e^{−τ/T} K(τ) dτ with K(τ) = ∫₀^{L−τ} w(s) w(s + τ) ds, a polynomial.

    Parameters
    ----------
    sigma : float
        Stationary σ of the process.
    correlation_time_s : float
        Correlation time T, s.
    run_s : float
        Run length L, s.

    Returns
    -------
    float
        Var b, in the square of the unit of ``sigma``.

    Examples
    --------
    >>> round(slope_average_variance(1.0, 1e9, 600.0), 6)  # T ≫ L: b = m
    1.0
    >>> round(slope_average_variance(1.0, 1.0, 1e4) / (2 * 1.2 / 1e4), 3)  # T ≪ L: 2σ²T∫w²
    1.0
    """
    s = check_nonnegative("sigma", sigma)
    t = check_positive("correlation_time_s", correlation_time_s)
    run = check_positive("run_s", run_s)
    return float(2.0 * s * s * _slope_weight_integral(run / t))


@functools.lru_cache(maxsize=4096)
def _slope_weight_integral(r: float) -> float:
    """∫₀¹ e^{−r τ} K(τ) dτ for :func:`slope_average_variance` (r = L/T), remembered: a
    quadrature over polynomial objects (tens of ms), asked again with the same r by every view
    of a drift analysis and by each root search of :func:`run_length_for_resolution`."""
    # In units of L: w(x) = 6 x (1 − x); K(τ) = ∫₀^{1−τ} w(x) w(x + τ) dx is a polynomial.
    w = np.polynomial.Polynomial([0.0, 6.0, -6.0])
    x = np.polynomial.Polynomial([0.0, 1.0])

    def k_of(tau: float) -> float:
        shifted = w(x + tau)
        prim = (w * shifted).integ()
        return float(prim(1.0 - tau) - prim(0.0))

    val, _ = integrate.quad(lambda tau: math.exp(-r * tau) * k_of(tau), 0.0, 1.0, limit=200)
    return float(val)


def run_length_for_resolution(
    sigma: float, correlation_time_s: float, resolution: float, max_run_s: float = 86400.0
) -> float | None:
    """Shortest drift run whose slope has spread ``resolution`` about the long-run drift.

    Solves √Var b(L) = resolution (:func:`slope_average_variance`, decreasing in L) by
    bracketing root search.

    Parameters
    ----------
    sigma : float
        Stationary σ of the process.
    correlation_time_s : float
        Correlation time T, s.
    resolution : float
        Wanted 1σ of the run's drift estimate, in the unit of ``sigma`` (> 0).
    max_run_s : float, optional
        Longest run considered, s.

    Returns
    -------
    float or None
        The run length L, s (0 when even an instantaneous reading is within it, that is
        ``resolution`` ≥ σ); None when no run up to ``max_run_s`` reaches it.

    Examples
    --------
    >>> L = run_length_for_resolution(0.03, 577.0, 0.01)
    >>> round(L / 60.0), round(math.sqrt(slope_average_variance(0.03, 577.0, L)), 6)
    (204, 0.01)
    """
    s = check_positive("sigma", sigma)
    t = check_positive("correlation_time_s", correlation_time_s)
    r = check_positive("resolution", resolution)
    top = check_positive("max_run_s", max_run_s)
    return _run_length(s, t, r, top)


@functools.lru_cache(maxsize=1024)
def _run_length(s: float, t: float, r: float, top: float) -> float | None:
    """:func:`run_length_for_resolution` on checked arguments, remembered (a root search of
    some ten quadratures, asked again by every view of the same drift analysis)."""
    if r >= s:
        return 0.0

    def excess(run: float) -> float:
        return math.sqrt(slope_average_variance(s, t, run)) - r

    if excess(top) > 0.0:
        return None
    return float(optimize.brentq(excess, 1e-9 * t, top, xtol=1e-6 * t))


def trim_residual_std(sigma: float, correlation_time_s: float, run_s: float, age_s: float) -> float:
    """Spread of the short-term drift left by a trim, ``age_s`` after the drift run started.

    A trim removes the run's slope b (:func:`slope_average_variance`); the residual at time a
    is m(a) − b, with Var = σ² + Var b − 2 Cov(b, m(a)) and
    Cov(b, m(a)) = σ² ∫₀ᴸ w(s) e^{−|a−s|/T} ds.

    Parameters
    ----------
    sigma : float
        Stationary σ of the process.
    correlation_time_s : float
        Correlation time T, s.
    run_s : float
        Drift run length L, s.
    age_s : float
        Time a from the run's start, s (≥ 0; a ≥ L is after the run).

    Returns
    -------
    float
        Standard deviation of m(a) − b.

    Examples
    --------
    >>> sigma, run = 0.03, 600.0
    >>> fresh = trim_residual_std(sigma, 700.0, run, run / 2)
    >>> aged = trim_residual_std(sigma, 700.0, run, run + 6 * 3600.0)
    >>> fresh < aged, round(aged**2 / (sigma**2 + slope_average_variance(sigma, 700.0, run)), 6)
    (True, 1.0)
    """
    s = check_nonnegative("sigma", sigma)
    t = check_positive("correlation_time_s", correlation_time_s)
    run = check_positive("run_s", run_s)
    a = check_nonnegative("age_s", age_s)

    def kernel(u: float) -> float:
        return 6.0 * u * (run - u) / run**3 * math.exp(-abs(a - u) / t)

    points = [a] if 0.0 < a < run else None
    cov, _ = integrate.quad(kernel, 0.0, run, points=points, limit=200)
    var = s * s * (1.0 + slope_average_variance(1.0, t, run) - 2.0 * cov)
    return math.sqrt(max(var, 0.0))


def filtered_stationary_covariance(
    a: FloatArray, b: FloatArray, sigma: float, correlation_time_s: float
) -> FloatArray:
    """Stationary covariance of a stable linear loop driven by a Gauss–Markov input.

    The augmented state z = (x, m) obeys ż = F z + (0, …, 0, 1) w with F = [[A, b], [0, −1/T]]
    and white noise of intensity 2σ²/T; its stationary covariance P solves the Lyapunov
    equation F P + P Fᵀ + Q = 0.

    Parameters
    ----------
    a : numpy.ndarray
        State matrix A of the loop, shape (n, n) (stable).
    b : numpy.ndarray
        Input column b through which the process enters, shape (n,).
    sigma : float
        Stationary σ of the process.
    correlation_time_s : float
        Correlation time T, s.

    Returns
    -------
    numpy.ndarray
        P, shape (n + 1, n + 1); the last row and column are the process's own.

    Examples
    --------
    >>> p = filtered_stationary_covariance(np.array([[-1.0]]), np.array([1.0]), 1.0, 1.0)
    >>> round(float(p[0, 0]), 6)  # 1/(1+1) for an RC filter of time constant T
    0.5
    """
    s = check_nonnegative("sigma", sigma)
    t = check_positive("correlation_time_s", correlation_time_s)
    am = np.asarray(a, dtype=np.float64)
    bv = np.asarray(b, dtype=np.float64).reshape(-1)
    n = am.shape[0]
    if am.shape != (n, n) or bv.shape != (n,):
        raise ValueError(f"a must be square and b match it, got {am.shape} and {bv.shape}")
    f = np.zeros((n + 1, n + 1))
    f[:n, :n] = am
    f[:n, n] = bv
    f[n, n] = -1.0 / t
    q = np.zeros((n + 1, n + 1))
    q[n, n] = 2.0 * s * s / t
    return np.asarray(linalg.solve_continuous_lyapunov(f, -q), dtype=np.float64)
