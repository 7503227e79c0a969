"""When a self-aligning platform may call itself aligned: the designed transients' decay.

A platform's "ready" indication cannot know its own alignment error (that is what the bench
measures); what it knows is how long it has aligned and how its loops were designed. The
designed loops (thesis V.D) have closed-form initial-condition responses, so the time after
which the transient left by the rough alignment has decayed below a stated fraction is a
property of the design alone.

Level loops (4.4 with critical damping, 5.65–5.67: a double root at −1/τ, τ = 10 s)
    From an initial tilt θ₀ the N/S loop's tilt is θ(s) = θ₀ (s + K_bN)/(s + 1/τ)² (5.65 with
    δθ = θ₀/s), K_bN = 2/τ, so with x = t/τ::

        θ(t)/θ₀ = e^(−x) (1 + x)

Gyrocompass loop (4.5 with three equal roots, 5.68–5.70: ρ(s) = (s + α)³, α = 1/τ, τ = 900 s)
    From an initial azimuth error ψ₀ (v = θ_E = 0) the E/W loop of :mod:`app.physics.loops`
    gives V(s) = g Ω cos φ ψ₀/ρ(s) and ψ(s) = ψ₀ (ρ(s) − α³)/(s ρ(s))
    = ψ₀ (s² + 3αs + 3α²)/(s + α)³, so::

        ψ(t)/ψ₀ = e^(−x) (1 + x + x²/2)

    independent of latitude (K_N carries sec φ). Both envelopes fall monotonically from 1.

Ready criterion (this project's statement, not the thesis's)
    Ready when both designed transients have decayed to :data:`READY_FRACTION` = 1/60 of their
    start: the rough alignment's 1° azimuth error (V.D: "roughly aligned to within one degree
    of north") is then down to 1′, small beside the ≈ 6′ steady-state azimuth error of the
    thesis's 0.02 °/h east drift at 40° (5.57, 5.82) and the 8.5′ σx of 6.4 (1′ in quadrature adds
    0.7 % to σx). With τ = 900 s that is x = 7.753, t = 6978 s ≈ 1 h 56 min; the level loops
    (τ = 10 s) are down to 1/60 after 60 s. A start worse than 1° (up to the ±10° the bench
    accepts) still has that proportion left: the indication is a design figure, as a real
    platform's is, not a measurement of the error.

Examples
--------
>>> round(gyrocompass_envelope(0.0), 3), round(level_envelope(1.0), 4)
(1.0, 0.7358)
>>> round(settling_time_s(900.0, 1 / 60, "gyrocompass"))
6978
>>> round(alignment_ready_after_s())
6978
"""

from __future__ import annotations

import math
from typing import Literal

from scipy.optimize import brentq

from app.physics.defaults import GYROCOMPASS_TIME_CONSTANT_S, LEVEL_TIME_CONSTANT_S

__all__ = [
    "READY_FRACTION",
    "alignment_ready_after_s",
    "gyrocompass_envelope",
    "level_envelope",
    "settling_time_s",
]

READY_FRACTION: float = 1.0 / 60.0
"""Fraction of the rough-alignment transient left when a platform calls itself ready: 1° of
rough azimuth (V.D) down to 1′ (see the module docstring)."""


def level_envelope(x: float) -> float:
    """Designed level-loop tilt transient θ(t)/θ₀ = e^(−x)(1 + x), x = t/τ (5.65).

    Parameters
    ----------
    x : float
        Time over the level time constant, ≥ 0.

    Returns
    -------
    float
        The fraction of the initial tilt left.
    """
    return math.exp(-x) * (1.0 + x)


def gyrocompass_envelope(x: float) -> float:
    """Designed azimuth transient ψ(t)/ψ₀ = e^(−x)(1 + x + x²/2), x = t/τ (4.5, 5.68–5.70).

    Parameters
    ----------
    x : float
        Time over the gyrocompass time constant, ≥ 0.

    Returns
    -------
    float
        The fraction of the initial azimuth error left.
    """
    return math.exp(-x) * (1.0 + x + 0.5 * x * x)


def settling_time_s(
    time_constant_s: float,
    fraction: float,
    loop: Literal["level", "gyrocompass"],
) -> float:
    """Time after which a designed loop's transient has decayed to ``fraction`` of its start.

    Parameters
    ----------
    time_constant_s : float
        The loop's time constant τ, s (> 0).
    fraction : float
        Fraction left, 0 < fraction < 1.
    loop : {"level", "gyrocompass"}
        Which envelope (:func:`level_envelope`, :func:`gyrocompass_envelope`).

    Returns
    -------
    float
        t = τ x with envelope(x) = fraction, s.

    Raises
    ------
    ValueError
        For a time constant ≤ 0, a fraction outside (0, 1) or an unknown loop.
    """
    if not (math.isfinite(time_constant_s) and time_constant_s > 0):
        raise ValueError(f"time_constant_s must be > 0, got {time_constant_s!r}")
    if not 0.0 < fraction < 1.0:
        raise ValueError(f"fraction must be in (0, 1), got {fraction!r}")
    envelopes = {"level": level_envelope, "gyrocompass": gyrocompass_envelope}
    if loop not in envelopes:
        raise ValueError(f"loop must be 'level' or 'gyrocompass', got {loop!r}")
    env = envelopes[loop]
    hi = 1.0
    while env(hi) > fraction:
        hi *= 2.0
    x = brentq(lambda v: env(v) - fraction, 0.0, hi, xtol=1e-12, rtol=1e-12)
    return float(time_constant_s * x)


def alignment_ready_after_s(
    level_time_constant_s: float = LEVEL_TIME_CONSTANT_S,
    gyrocompass_time_constant_s: float = GYROCOMPASS_TIME_CONSTANT_S,
    fraction: float = READY_FRACTION,
) -> float:
    """Alignment time after which both designed transients are down to ``fraction``.

    Parameters
    ----------
    level_time_constant_s : float, optional
        Level loop τ, s (thesis: 10 s).
    gyrocompass_time_constant_s : float, optional
        Gyrocompass τ, s (thesis: 900 s).
    fraction : float, optional
        Fraction left (:data:`READY_FRACTION`).

    Returns
    -------
    float
        The larger of the two settling times, s.
    """
    return max(
        settling_time_s(level_time_constant_s, fraction, "level"),
        settling_time_s(gyrocompass_time_constant_s, fraction, "gyrocompass"),
    )
