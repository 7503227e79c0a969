"""The supervisor's grade: each residual error now in effect on a bench against its spec.

A pure function of the bench's truth (:meth:`app.sim.Bench.truth`, as returned by
:func:`app.services.benches.truth`): the same rows feed the bench page's truth panel and the
``grade`` field of ``GET /api/v1/benches/{id}/truth``, so a page never grades on its own.

Limits
------
- Accelerometer bias: the Table I zero stability (0.00001 g), as the platform model's spec
  sheet in :mod:`app.sim.platform` holds it.
- Gyro drift: the Table II short-term drift (0.02 °/h level gyros, 0.03 °/h azimuth gyro),
  applied to the trimmed drift (fixed part plus the trim pots, ``gyro_drift_trimmed_deg_per_h``)
  about which the short-term Gauss–Markov process wanders (``PlatformSpec``).
- Tilt table: the facility specification, ±30″ in level and azimuth (thesis I), and for the
  azimuth also the ±1′ floor the latitude error sets on any alignment by the platforms
  (thesis V.D, VI.E).

Every limit comes from :mod:`app.sim.limits` (:data:`app.sim.SPEC_LIMITS` and
:data:`app.sim.FACILITY_SPEC`), the one source of the thesis's tables.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

from app.sim import FACILITY_SPEC, SPEC_LIMITS

__all__ = [
    "TABLE_AZIMUTH_FLOOR_ARCMIN",
    "TABLE_AZIMUTH_SPEC_ARCSEC",
    "TABLE_LEVEL_SPEC_ARCSEC",
    "GradeRow",
    "SpecLimits",
    "Verdict",
    "grade",
    "spec_limits",
]

Verdict = Literal["pass", "fail", "not_measurable"]

#: The tilt-table facility specification, arcsec (thesis I: "aligned to within ± 30 arc seconds
#: in both level and azimuth").
TABLE_AZIMUTH_SPEC_ARCSEC = FACILITY_SPEC["table_azimuth_arcsec"].value
TABLE_LEVEL_SPEC_ARCSEC = FACILITY_SPEC["table_level_arcsec"].value
#: The azimuth floor of an alignment by the platforms: latitude known to about 1 mile ≈ 1′
#: (thesis V.D, VI.E).
TABLE_AZIMUTH_FLOOR_ARCMIN = FACILITY_SPEC["table_azimuth_floor_arcmin"].value


@dataclass(frozen=True)
class SpecLimits:
    """The limits of one platform model's grade, in the units the truth reports."""

    accel_bias_g: float
    gyro_drift_level_deg_per_h: float
    gyro_drift_azimuth_deg_per_h: float


def spec_limits() -> SpecLimits:
    """The Table I/II limits a platform is graded against (:data:`app.sim.SPEC_LIMITS`, the one
    source; every simulated model is built to those tables).

    Examples
    --------
    >>> limits = spec_limits()
    >>> round(limits.accel_bias_g, 12), round(limits.gyro_drift_level_deg_per_h, 12)
    (1e-05, 0.02)
    """
    return SpecLimits(
        accel_bias_g=SPEC_LIMITS["accel_bias_g"].value,
        gyro_drift_level_deg_per_h=SPEC_LIMITS["gyro_drift_level_deg_per_h"].value,
        gyro_drift_azimuth_deg_per_h=SPEC_LIMITS["gyro_drift_azimuth_deg_per_h"].value,
    )


@dataclass(frozen=True)
class GradeRow:
    """One graded quantity.

    Attributes
    ----------
    quantity
        What is graded, e.g. "North accelerometer bias".
    value
        Its true value now, in ``unit`` (None when not measurable: no platform mounted).
    unit
        "g", "°/h", "′" or "″".
    limit
        The verdict is "pass" when ``|value| <= limit``.
    spec
        Where the limit comes from.
    verdict
        "pass", "fail" or "not_measurable".
    meaning
        What the verdict means for the technician's work.
    """

    quantity: str
    value: float | None
    unit: str
    limit: float
    spec: str
    verdict: Verdict
    meaning: str


@dataclass(frozen=True)
class _Item:
    quantity: str
    value: Any
    unit: str
    limit: float
    spec: str
    passed: str
    failed: str


def _row(item: _Item) -> GradeRow:
    value = item.value
    number = (
        float(value) if isinstance(value, int | float) and not isinstance(value, bool) else None
    )
    if number is None or not math.isfinite(number):
        return GradeRow(
            item.quantity,
            None,
            item.unit,
            item.limit,
            item.spec,
            "not_measurable",
            "No platform mounted: nothing to grade yet.",
        )
    ok = abs(number) <= item.limit
    return GradeRow(
        item.quantity,
        number,
        item.unit,
        item.limit,
        item.spec,
        "pass" if ok else "fail",
        item.passed if ok else item.failed,
    )


def _level_label(axis: str) -> str:
    return {"north_south": "N/S", "east_west": "E/W"}.get(axis, axis.replace("_", " "))


def grade(truth: Mapping[str, Any]) -> list[GradeRow]:
    """Grade the residual errors in ``truth`` against their specs.

    Parameters
    ----------
    truth
        ``accel_bias_g`` ({axis: g or None}), ``gyro_drift_trimmed_deg_per_h`` (or, without
        it, ``gyro_drift_deg_per_h``; {gyro: °/h or None}),
        ``table_azimuth_misalignment_arcmin``, ``table_level_error_arcsec`` ({axis: ″}) and
        ``platform``, as :meth:`app.sim.Bench.truth`.

    Returns
    -------
    list of GradeRow
        Accelerometer biases, gyro drifts, the table azimuth (spec and floor), the table level.
    """
    limits = spec_limits()
    items: list[_Item] = []
    for axis, value in (truth.get("accel_bias_g") or {}).items():
        items.append(
            _Item(
                f"{axis.capitalize()} accelerometer bias",
                value,
                "g",
                limits.accel_bias_g,
                "Table I zero stability",
                "Nulled within spec.",
                "Null the bias again (±1 g reversal, thesis VI.A.1).",
            )
        )
    # The trim is graded (fixed drift plus the pots), not the short-term drift wandering about
    # it at this instant: a perfectly trimmed gyro's short-term part exceeds Table II's figure
    # half the time (its σ is 1.49 × the figure, app.sim.platform).
    drifts = truth.get("gyro_drift_trimmed_deg_per_h") or truth.get("gyro_drift_deg_per_h")
    for gyro, value in (drifts or {}).items():
        azimuth = gyro == "azimuth"
        items.append(
            _Item(
                f"{gyro.capitalize()} gyro drift",
                value,
                "°/h",
                limits.gyro_drift_azimuth_deg_per_h
                if azimuth
                else limits.gyro_drift_level_deg_per_h,
                "Table II short-term drift",
                "Trimmed within spec.",
                (
                    "Trim again by the control transformer (thesis VI.A.3)."
                    if azimuth
                    else "Trim again by a drift run (thesis VI.A.2)."
                ),
            )
        )
    azimuth_error = truth.get("table_azimuth_misalignment_arcmin")
    items.append(
        _Item(
            "Table azimuth misalignment",
            azimuth_error,
            "′",
            TABLE_AZIMUTH_SPEC_ARCSEC / 60.0,
            "facility spec (thesis I)",
            "Meets the facility spec in azimuth.",
            "Realign the table in azimuth (thesis VI.B).",
        )
    )
    items.append(
        _Item(
            "Table azimuth misalignment",
            azimuth_error,
            "′",
            TABLE_AZIMUTH_FLOOR_ARCMIN,
            "latitude-error floor (thesis VI.E)",
            "Within what an alignment by the platforms reaches.",
            "Beyond the floor: realign (thesis VI.B).",
        )
    )
    for axis, value in (truth.get("table_level_error_arcsec") or {}).items():
        items.append(
            _Item(
                f"Table level {_level_label(axis)}",
                value,
                "″",
                TABLE_LEVEL_SPEC_ARCSEC,
                "facility spec (thesis I)",
                "Meets the facility spec in level.",
                "Relevel by spirit-level reversal (thesis VI.B).",
            )
        )
    return [_row(item) for item in items]
