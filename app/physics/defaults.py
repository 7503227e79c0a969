"""The thesis's default inputs and the latitude limit: one place for every layer.

The physics and statistics functions take these as their default arguments, the request
schemas (:mod:`app.schemas.analysis`) as their field defaults and ranges, and the Analysis
pages as the values shown in an empty form. Change a default here and every face changes.

Values (M. E. Bott, 1971):

* loop time constants τ = 10 s (level) and 900 s (gyrocompass), V.D, eqs 5.65–5.70;
* accelerometer bias 1e-5 g (Table I), gyro drift 0.02 °/h on all three gyros (Table II and
  5.83), latitude known to 1 mile ≈ 1′, gyro input axes within 10″, rough alignment within 1°
  (V.D); an initial tilt of 30′ (not in the thesis: a start for time responses);
* σx = 8.5′ (6.4), acceptance limit a = 2σx = 17′ (VII.B), n = 4 platforms averaged,
  k = 8.5′ at 95 % confidence (6.5–6.6); the level σ of one platform 6′ (6.3);
* |latitude| ≤ 85°: the gyrocompass loop has sec φ (5.46–5.57), which diverges at the pole.

Examples
--------
>>> ACCEPTANCE_LIMIT_ARCMIN == 2 * PLATFORM_SIGMA_ARCMIN
True
"""

from __future__ import annotations

__all__ = [
    "ACCEL_BIAS_G",
    "ACCEPTANCE_LIMIT_ARCMIN",
    "CONFIDENCE",
    "GYROCOMPASS_TIME_CONSTANT_S",
    "GYRO_DRIFT_DEG_PER_H",
    "GYRO_MISALIGNMENT_ARCSEC",
    "HALF_INTERVAL_ARCMIN",
    "INITIAL_AZIMUTH_ERROR_DEG",
    "INITIAL_TILT_ARCMIN",
    "LATITUDE_ERROR_ARCMIN",
    "LEVEL_SIGMA_ARCMIN",
    "LEVEL_TIME_CONSTANT_S",
    "MAX_LATITUDE_DEG",
    "PLATFORMS_AVERAGED",
    "PLATFORM_SIGMA_ARCMIN",
]

MAX_LATITUDE_DEG: float = 85.0
"""Largest |latitude| accepted: the gyrocompass loop gain has sec φ, which diverges at the pole."""

LEVEL_TIME_CONSTANT_S: float = 10.0
"""Level loop time constant τ, s (thesis V.D, 5.65–5.67)."""
GYROCOMPASS_TIME_CONSTANT_S: float = 900.0
"""Gyrocompass loop time constant τ = 15 min, s (thesis V.D, 5.68–5.70)."""

ACCEL_BIAS_G: float = 1e-5
"""Accelerometer bias (zero stability, thesis Table I), g."""
GYRO_DRIFT_DEG_PER_H: float = 0.02
"""Gyro drift of the north, east and azimuth gyros (thesis Table II, 5.83), °/h."""
LATITUDE_ERROR_ARCMIN: float = 1.0
"""Error of the latitude setting (latitude known to about 1 mile), arc minutes."""
GYRO_MISALIGNMENT_ARCSEC: float = 10.0
"""Gyro input-axis deviation λ (interaxis coupling, 5.5–5.10), arc seconds."""
INITIAL_AZIMUTH_ERROR_DEG: float = 1.0
"""Rough alignment azimuth error ψ₀ (thesis V.D), degrees."""
INITIAL_TILT_ARCMIN: float = 30.0
"""Initial tilt about both level axes for time responses (not from the thesis), arc minutes."""

PLATFORM_SIGMA_ARCMIN: float = 8.5
"""σx of one platform's azimuth alignment (eq 6.4, rounded from √72 = 8.485), arc minutes."""
LEVEL_SIGMA_ARCMIN: float = 6.0
"""Level σ of one platform (eq 6.3, Figure 20), arc minutes."""
ACCEPTANCE_LIMIT_ARCMIN: float = 17.0
"""Gyrocompass test acceptance limit a = 2σx (thesis VII.B), arc minutes."""
PLATFORMS_AVERAGED: int = 4
"""Platforms averaged to align the table (thesis VI.D: n = 4 for k = σ at 95 %)."""
HALF_INTERVAL_ARCMIN: float = 8.5
"""Half-interval k of the table's mean alignment (6.5–6.6), arc minutes."""
CONFIDENCE: float = 0.95
"""Two-sided confidence γ of that interval (6.5–6.6)."""
