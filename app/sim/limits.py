"""Spec limits of the simulated equipment: thesis Tables I and II and the facility spec.

One place for every limit a grade or a spec value of the simulation uses:

* :data:`TABLE_I` — Kearfott C70 2401 005 accelerometer (thesis Table I);
* :data:`TABLE_II` — Kearfott C70 2516 010 miniature floated rate integrating gyro (Table II);
* :data:`FACILITY_SPEC` — the test facility's ±30″ table alignment requirement (thesis II) and
  the ±1′ floor a site's latitude error puts under the azimuth (VI.E);
* :data:`SPEC_LIMITS` — the limits the supervisor's grade compares the hidden residual errors
  with, keyed as the truth's quantities are (``accel_bias_g`` …);
* :data:`ACCEPTANCE_TEST_LIMITS` — the limits of the acceptance tests of a repaired platform
  (thesis VII.A): accelerometer scale factor, synchro null and linearity, gyro drift.

Each limit is a :class:`SpecLimit` ``(value, unit, source)``, a named tuple, so
``value, unit, source = SPEC_LIMITS["accel_bias_g"]`` works. The platform's spec sheet
(:mod:`app.sim.platform`) takes its statistics from these tables.

Examples
--------
>>> TABLE_I["zero_stability_g"].value
1e-05
>>> value, unit, source = SPEC_LIMITS["gyro_drift_azimuth_deg_per_h"]
>>> value, unit, source
(0.03, '°/h', 'short-term drift, Table II')
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import NamedTuple

from app.physics.defaults import ACCEPTANCE_LIMIT_ARCMIN, LEVEL_SIGMA_ARCMIN, PLATFORM_SIGMA_ARCMIN

__all__ = [
    "ACCEPTANCE_TEST_LIMITS",
    "FACILITY_SPEC",
    "SPEC_LIMITS",
    "TABLE_I",
    "TABLE_II",
    "SpecLimit",
]


class SpecLimit(NamedTuple):
    """One limit: its value, unit and where it comes from.

    Parameters
    ----------
    value : float
        The limit (a 1σ value or a ± bound, as ``source`` says).
    unit : str
        Its unit as shown (``"g"``, ``"°/h"``, ``"′"``, ``"″"``, ``""`` for a ratio).
    source : str
        Where it comes from (thesis table or section).
    """

    value: float
    unit: str
    source: str


TABLE_I: Mapping[str, SpecLimit] = MappingProxyType(
    {
        "scale_factor_ma_per_g": SpecLimit(4.9475, "mA/g", "scale factor, Table I"),
        "threshold_g": SpecLimit(2e-7, "g", "threshold, Table I"),
        "zero_stability_g": SpecLimit(1e-5, "g", "zero stability, Table I"),
        "scale_factor_variation_per_year": SpecLimit(
            3e-4, "", "scale factor variation 0.03 % per year, Table I"
        ),
    }
)
"""Kearfott C70 2401 005 accelerometer (thesis Table I); the bias and drift values are 1σ (V.D)."""

TABLE_II: Mapping[str, SpecLimit] = MappingProxyType(
    {
        "short_term_drift_level_deg_per_h": SpecLimit(
            0.02, "°/h", "short-term drift (level gyros), Table II"
        ),
        "short_term_drift_azimuth_deg_per_h": SpecLimit(
            0.03, "°/h", "short-term drift (azimuth gyro), Table II"
        ),
        "fixed_torque_untrimmed_deg_per_h": SpecLimit(
            1.0, "°/h", "fixed torque, maximum untrimmed at null, Table II"
        ),
        "fixed_torque_shift_spread_deg_per_h": SpecLimit(
            0.5, "°/h", "fixed torque shift, maximum spread, Table II"
        ),
        "torquer_linearity": SpecLimit(0.0025, "", "torquer linearity 0.25 % of maximum, Table II"),
    }
)
"""Kearfott C70 2516 010 gyro (thesis Table II)."""

#: The level knowledge VII.A.2's scale factor test needs: the tilt at which the north
#: accelerometer's 0.5 g reading at 30° moves by Table I's 0.0003 g (1.19′; printed 1.2′).
_LEVEL_KNOWLEDGE_ARCSEC = (
    math.degrees(math.asin(0.5 + TABLE_I["scale_factor_variation_per_year"].value) - math.asin(0.5))
    * 3600.0
)

FACILITY_SPEC: Mapping[str, SpecLimit] = MappingProxyType(
    {
        "table_azimuth_arcsec": SpecLimit(30.0, "″", "±30″ facility spec (thesis II)"),
        "table_level_arcsec": SpecLimit(30.0, "″", "±30″ facility spec (thesis II)"),
        "table_azimuth_floor_arcmin": SpecLimit(1.0, "′", "±1′: the latitude-error floor (VI.E)"),
        # VIII: the spirit level levels the table "ten times better than 1.2 arc minutes", the
        # level knowledge the accelerometer scale factor test needs (VII.A.2: "arcsin(0.500 +
        # 0.0003) is 30° 1.2′"), computed from Table I's 0.0003 g rather than typed in.
        "table_leveling_target_arcsec": SpecLimit(
            _LEVEL_KNOWLEDGE_ARCSEC / 10.0,
            "″",
            "ten times better than the 1.2′ of the scale factor test (VII.A.2, VIII)",
        ),
    }
)
"""The tilt table's alignment requirement and the floor the latitude error sets."""

SPEC_LIMITS: Mapping[str, SpecLimit] = MappingProxyType(
    {
        "accel_bias_g": SpecLimit(
            TABLE_I["zero_stability_g"].value, "g", "zero stability, Table I"
        ),
        "gyro_drift_level_deg_per_h": SpecLimit(
            TABLE_II["short_term_drift_level_deg_per_h"].value, "°/h", "short-term drift, Table II"
        ),
        "gyro_drift_azimuth_deg_per_h": SpecLimit(
            TABLE_II["short_term_drift_azimuth_deg_per_h"].value,
            "°/h",
            "short-term drift, Table II",
        ),
        "table_azimuth_spec_arcmin": SpecLimit(
            FACILITY_SPEC["table_azimuth_arcsec"].value / 60.0,
            "′",
            FACILITY_SPEC["table_azimuth_arcsec"].source,
        ),
        "table_azimuth_floor_arcmin": FACILITY_SPEC["table_azimuth_floor_arcmin"],
        "table_level_arcsec": FACILITY_SPEC["table_level_arcsec"],
    }
)
"""The supervisor's grade: each hidden residual error against its limit (same keys and values as
``app.web.benches.GRADE_LIMITS``, which this replaces)."""

ACCEPTANCE_TEST_LIMITS: Mapping[str, SpecLimit] = MappingProxyType(
    {
        # VII.A.2: "the level angle must be known well enough to provide 0.0003 g
        # sensitivity ... 0.5 ± 0.0003 g for the north accelerometer and 0.866 ± 0.0003 g for
        # the vertical": the 0.03 %/year scale factor variation of Table I at 1 g.
        "accel_scale_factor_g": SpecLimit(
            TABLE_I["scale_factor_variation_per_year"].value * 1.0,
            "g",
            "±0.0003 g: scale factor variation 0.03 % per year of 1 g (VII.A.2, Table I)",
        ),
        # VII.A.4–5: "the acceptance criteria is the same as for the gyrocompass test": the
        # gyrocompass test's ±a, a = 2σ (VII.B: 17′ for σx = 8.5′; 12′ for the 6′ level σ).
        "synchro_azimuth_arcmin": SpecLimit(
            ACCEPTANCE_LIMIT_ARCMIN,
            "′",
            "gyrocompass test acceptance ±2σx = ±17′ (VII.A.1, VII.A.4–5, VII.B)",
        ),
        "synchro_level_arcmin": SpecLimit(
            2.0 * LEVEL_SIGMA_ARCMIN,
            "′",
            "gyrocompass test acceptance ±2σ of the 6′ level σ = ±12′ (6.3, VII.A.1, VII.A.4–5)",
        ),
        # VII.A.3: drift against Table II; the heading compared with the table is known to the
        # gyrocompass test's accuracy, σx = 8.5′ (6.4), which the thesis calls sufficient.
        "gyro_drift_level_deg_per_h": SpecLimit(
            TABLE_II["short_term_drift_level_deg_per_h"].value,
            "°/h",
            "short-term drift (level gyros), Table II (VII.A.3)",
        ),
        "gyro_drift_azimuth_deg_per_h": SpecLimit(
            TABLE_II["short_term_drift_azimuth_deg_per_h"].value,
            "°/h",
            "short-term drift (azimuth gyro), Table II (VII.A.3)",
        ),
        "drift_test_heading_sigma_arcmin": SpecLimit(
            PLATFORM_SIGMA_ARCMIN,
            "′",
            "1σ of the heading compared with the table: the gyrocompass test's σx (VII.A.3, 6.4)",
        ),
    }
)
"""The acceptance tests of a repaired platform (thesis VII.A): each test's ± limit (the stats
functions of :mod:`app.stats.platform_tests` take them as arguments; the services pass these)."""
