"""Earth models: Earth rate, gravity and radius, and the Schuler frequency they imply.

Two presets (DESIGN.md §3):

``wgs84``
    Ω = 7.292115e-5 rad/s (WGS 84 Earth rotation rate), g = 9.80665 m/s² (standard
    gravity), R = 6 371 000 m (mean Earth radius). Normal gravity varies only between
    9.780 and 9.832 m/s² from equator to pole, which moves ω₀ by less than 0.3 %; a constant
    g keeps the loop design (thesis 5.65–5.70) independent of the site, so the preset uses
    g_n. Override ``gravity_m_s2`` for a local value. ω₀ = √(g/R) = 1.2407e-3 rad/s and the
    Schuler period is 84.4 min.

``bott1971``
    The constants the thesis computes with. It prints ω₀ = √(g/R) = 1.204e-3 rad/s (text
    after 4.2 and 4.4) and uses that value in 5.66–5.70, yet quotes an 84.4-minute Schuler
    period, which implies ω₀ = 2π/(84.4·60 s) = 1.2407e-3 rad/s: the printed 1.204 is a
    transposition of 1.240. The preset reproduces the value the thesis *computed with*:
    g = 9.80665 m/s² and R = g/(1.204e-3)² ≈ 6 764 998 m (an effective radius; only g/R and
    g enter the loop models), so ω₀ is 1.204e-3 rad/s to rounding and the period is 86.98 min.
    Ω = 15.04 °/h = 7.29160e-5 rad/s: the thesis never prints Ω, but its 5.74 (0.0562″)
    needs Ω ≈ 15.04 °/h (15.00 °/h gives 0.0561″), and 15.04 °/h is the sidereal rate
    rounded as navigation texts of the time quote it.

Examples
--------
>>> em = earth_model("bott1971")
>>> round(em.schuler_frequency_rad_s, 9)
0.001204
>>> round(earth_model().schuler_period_s / 60, 1)
84.4
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from app.physics.units import DEG_PER_H_RAD_S, STANDARD_GRAVITY_M_S2

__all__ = [
    "BOTT1971_SCHULER_FREQUENCY_RAD_S",
    "PRESETS",
    "EarthModel",
    "EarthPreset",
    "earth_model",
]

EarthPreset = Literal["wgs84", "bott1971"]

BOTT1971_SCHULER_FREQUENCY_RAD_S: float = 1.204e-3
"""ω₀ as printed in the thesis (text after eq 4.2) and used in 5.66–5.70."""


@dataclass(frozen=True)
class EarthModel:
    """Earth constants used by every analysis.

    Parameters
    ----------
    preset : str
        Name of the preset the values came from (``"wgs84"`` or ``"bott1971"``), kept even
        when a value was overridden so the origin is traceable.
    earth_rate_rad_s : float
        Earth rotation rate Ω, rad/s.
    gravity_m_s2 : float
        Gravity magnitude g at the site, m/s².
    earth_radius_m : float
        Earth radius R, m (enters only through g/R).

    Examples
    --------
    >>> EarthModel("wgs84", 7.292115e-5, 9.80665, 6_371_000.0).schuler_period_s > 5000
    True
    """

    preset: str
    earth_rate_rad_s: float
    gravity_m_s2: float
    earth_radius_m: float

    def __post_init__(self) -> None:
        for name in ("earth_rate_rad_s", "gravity_m_s2", "earth_radius_m"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite positive number, got {value!r}")

    @property
    def schuler_frequency_rad_s(self) -> float:
        """Undamped Schuler frequency ω₀ = √(g/R), rad/s (thesis 4.2)."""
        return math.sqrt(self.gravity_m_s2 / self.earth_radius_m)

    @property
    def schuler_period_s(self) -> float:
        """Schuler period 2π/ω₀, s (thesis: "84.4 minutes")."""
        return 2.0 * math.pi / self.schuler_frequency_rad_s

    @property
    def schuler_period_min(self) -> float:
        """Schuler period in minutes."""
        return self.schuler_period_s / 60.0


PRESETS: dict[str, EarthModel] = {
    "wgs84": EarthModel(
        preset="wgs84",
        earth_rate_rad_s=7.292115e-5,
        gravity_m_s2=STANDARD_GRAVITY_M_S2,
        earth_radius_m=6_371_000.0,
    ),
    "bott1971": EarthModel(
        preset="bott1971",
        earth_rate_rad_s=15.04 * DEG_PER_H_RAD_S,
        gravity_m_s2=STANDARD_GRAVITY_M_S2,
        earth_radius_m=STANDARD_GRAVITY_M_S2 / BOTT1971_SCHULER_FREQUENCY_RAD_S**2,
    ),
}
"""The named presets (read-only by convention; use :func:`earth_model` to override)."""


def earth_model(
    preset: str = "wgs84",
    *,
    earth_rate_rad_s: float | None = None,
    gravity_m_s2: float | None = None,
    earth_radius_m: float | None = None,
) -> EarthModel:
    """Return a preset Earth model, optionally with some constants overridden.

    Parameters
    ----------
    preset : {"wgs84", "bott1971"}, optional
        Base constants (default ``"wgs84"``); see the module docstring for their origin.
    earth_rate_rad_s : float, optional
        Override of Ω, rad/s (> 0).
    gravity_m_s2 : float, optional
        Override of g, m/s² (> 0).
    earth_radius_m : float, optional
        Override of R, m (> 0).

    Returns
    -------
    EarthModel
        The model; ``preset`` names the base preset.

    Raises
    ------
    ValueError
        For an unknown preset or a non-finite / non-positive override.

    Examples
    --------
    >>> earth_model("bott1971", earth_rate_rad_s=7.3e-5).earth_rate_rad_s
    7.3e-05
    """
    try:
        base = PRESETS[preset]
    except (KeyError, TypeError):
        allowed = ", ".join(repr(p) for p in PRESETS)
        raise ValueError(f"unknown earth preset {preset!r}; allowed: {allowed}") from None
    return EarthModel(
        preset=base.preset,
        earth_rate_rad_s=base.earth_rate_rad_s if earth_rate_rad_s is None else earth_rate_rad_s,
        gravity_m_s2=base.gravity_m_s2 if gravity_m_s2 is None else gravity_m_s2,
        earth_radius_m=base.earth_radius_m if earth_radius_m is None else earth_radius_m,
    )
