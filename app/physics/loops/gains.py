"""Loop gain design (thesis V.D, eqs 5.65–5.70; loops of Figs 10–11, 4.4–4.5).

Conventions: see :mod:`app.physics.loops`.

Examples
--------
>>> from app.physics.earth import earth_model
>>> gains = design_loop_gains(earth_model("bott1971"))
>>> round(gains.k_rn), round(gains.k_bn, 2), round(gains.k_re, 3)
(6898, 0.2, 2.555)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from app.physics.defaults import GYROCOMPASS_TIME_CONSTANT_S, LEVEL_TIME_CONSTANT_S
from app.physics.earth import EarthModel

__all__ = ["LoopGains", "design_loop_gains"]


def _check_positive(value: float, name: str) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite positive number, got {value!r}")


@dataclass(frozen=True)
class LoopGains:
    """Gains of the level and gyrocompass loops (thesis Figs 10–11, eqs 4.4–4.5).

    Parameters
    ----------
    k_rn : float
        N/S level loop forward gain K_RN (dimensionless).
    k_bn : float
        N/S level loop damping gain K_bN, 1/s.
    k_re : float
        E/W level / gyrocompass forward gain K_RE (dimensionless).
    k_be : float
        E/W loop damping gain K_bE, 1/s.
    k_n : float
        Gyrocompass (azimuth) gain K_N (dimensionless).
    earth : EarthModel
        Earth constants the gains were designed for and the loops run with.
    level_time_constant_s : float
        Level loop time constant τ the gains were designed for (informational), s.
    gyrocompass_time_constant_s : float
        Gyrocompass time constant τ the gains were designed for (informational), s.

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> g = design_loop_gains(earth_model())
    >>> round(g.k_be, 5)
    0.00333
    """

    k_rn: float
    k_bn: float
    k_re: float
    k_be: float
    k_n: float
    earth: EarthModel
    level_time_constant_s: float = math.nan
    gyrocompass_time_constant_s: float = math.nan

    def __post_init__(self) -> None:
        for name in ("k_rn", "k_bn", "k_re", "k_be", "k_n"):
            _check_positive(getattr(self, name), name)

    @property
    def schuler_frequency_rad_s(self) -> float:
        """ω₀ = √(g/R) of the Earth model, rad/s."""
        return self.earth.schuler_frequency_rad_s

    @property
    def level_natural_frequency_rad_s(self) -> float:
        """Level loop natural frequency ω₀√K_RN, rad/s (= 1/τ when critically damped)."""
        return self.earth.schuler_frequency_rad_s * math.sqrt(self.k_rn)


def design_loop_gains(
    earth: EarthModel,
    level_time_constant_s: float = LEVEL_TIME_CONSTANT_S,
    gyrocompass_time_constant_s: float = GYROCOMPASS_TIME_CONSTANT_S,
) -> LoopGains:
    """Design the loop gains as the thesis does (eqs 5.65–5.70).

    Level loops critically damped with a double root at −1/τ: (1/τ)² = ω₀² K_R and
    K_b = 2ω₀√K_R (5.65–5.67; the same for the N/S and E/W level loops). Gyrocompass loop
    with three equal roots at −α, α = 1/τ: K_bE = 3α, ω₀² K_RE = 3α²,
    K_N = α³/(ω₀² K_RE Ω) (5.68–5.70).

    Parameters
    ----------
    earth : EarthModel
        Earth constants (ω₀ and Ω enter the gains).
    level_time_constant_s : float, optional
        Level loop time constant τ, s (thesis: 10 s).
    gyrocompass_time_constant_s : float, optional
        Gyrocompass time constant τ, s (thesis: 15 min = 900 s).

    Returns
    -------
    LoopGains
        The designed gains.

    Raises
    ------
    ValueError
        When a time constant is not a finite positive number.

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> g = design_loop_gains(earth_model("bott1971"))
    >>> round(g.k_rn, 1), round(g.k_n, 3)
    (6898.4, 5.079)
    """
    _check_positive(level_time_constant_s, "level_time_constant_s")
    _check_positive(gyrocompass_time_constant_s, "gyrocompass_time_constant_s")
    w0_sq = earth.gravity_m_s2 / earth.earth_radius_m
    k_rn = (1.0 / level_time_constant_s) ** 2 / w0_sq
    k_bn = 2.0 * math.sqrt(w0_sq * k_rn)
    alpha = 1.0 / gyrocompass_time_constant_s
    k_be = 3.0 * alpha
    k_re = 3.0 * alpha**2 / w0_sq
    k_n = alpha**3 / (w0_sq * k_re * earth.earth_rate_rad_s)
    return LoopGains(
        k_rn=k_rn,
        k_bn=k_bn,
        k_re=k_re,
        k_be=k_be,
        k_n=k_n,
        earth=earth,
        level_time_constant_s=float(level_time_constant_s),
        gyrocompass_time_constant_s=float(gyrocompass_time_constant_s),
    )
