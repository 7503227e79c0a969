"""Faults of repaired platform units: the kinds, the acceptance criteria, the in-spec fraction.

A repaired unit arriving for its acceptance tests (thesis III.B, VII.A) either meets its spec
or has one or more *faults*. Each fault kind names the quantity at fault, the criterion a unit
fails and the VII.A test (or VI.A validation step) that finds it:

``bias_beyond_pot``
    An accelerometer's fixed bias exceeds what its bias potentiometer can null: |bias| >
    pot gain × sensitivity × (range − backlash/2). Bias nulling by ±1 g reversal (VI.A.1)
    drives the pot to its end stop (``at_stop: true``) and the reversal sum stays beyond the
    zero stability of Table I (1e-5 g).
``drift_beyond_pot``
    A gyro's fixed drift exceeds the drift-trim pot's reach (same form). Drift trimming
    (VI.A.2) hits the stop and the drift run still shows a slope.
``synchro_null``
    A gimbal pickoff synchro's error at its null (gimbal angle 0) exceeds the synchro null
    tolerance. The synchro null test (VII.A.4: table at zero azimuth and level) uses "the same
    acceptance criteria as for the gyrocompass test": the 2σ interval, ±17′ in azimuth (Table
    III) and ±12′ in level (2 × 6′, 6.3), the limits of
    :data:`app.sim.limits.ACCEPTANCE_TEST_LIMITS` the synchro null test's verdict uses. The
    offset is in the error at every gimbal angle, so such a unit usually fails the synchro
    linearity test (VII.A.5, same criterion) too.
``scale_factor``
    An accelerometer's scale factor error exceeds 0.0003 (relative). VII.A.2 accepts each
    reading of the scale factor test within ±0.0003 g, which is Table I's "scale factor
    variation 0.03 % per year" of the largest input, 1 g (the vertical accelerometer at zero
    tilt; the north accelerometer reads −0.5 g ± 0.0003 g at 30°). A faulty unit is drawn
    with at least 2.5 × 0.0003 so that its error shows already at the 0.5 g input of the 30°
    tilt.
``unstable_gyro``
    A gyro's short-term random drift is larger than Table II's (0.02 °/h level, 0.03 °/h
    azimuth): :attr:`~app.sim.platform.PlatformUnit.short_term_drift_sigma_rad_s` of that gyro
    is several times the spec's. Repeated drift runs scatter (VII.A.3) and the gyrocompass
    test after a re-turn-on errs.

How a unit is drawn (:meth:`app.sim.platform.PlatformSpec.draw`): each fault kind is present
with its rate (:attr:`~app.sim.platform.PlatformSpec.fault_rates`), independently; a present
fault puts one quantity (an axis, gyro or channel chosen at random) beyond its criterion by a
factor drawn from the spec's range; the quantities of an absent fault are drawn from the
spec distribution *conditioned on meeting the criterion* (redrawn until they do: the spec
distributions put at most a few tenths of a per cent beyond, see
``docs/thesis-vs-computed.md``). So a unit is in spec exactly when no fault was drawn, and
the in-spec fraction is Π (1 − rate) (:func:`in_spec_fraction`); :func:`failed_criteria`
checks the criteria from a unit's physical quantities alone, which the Monte Carlo test
compares with the stated fraction.

The rates are this simulation's choice (the thesis gives no failure rate of repaired units):
see :data:`FAULT_KINDS` and ``docs/thesis-vs-computed.md``.

Examples
--------
>>> import numpy as np
>>> from app.sim.platform import PLATFORM_MODELS
>>> spec = PLATFORM_MODELS["LN-12"]
>>> round(in_spec_fraction(spec), 4)
0.8238
>>> unit = spec.draw(np.random.default_rng(3), "LN-12", "12-1000", faults=("scale_factor",))
>>> unit.faults, failed_criteria(spec, unit)
(('scale_factor',), ('scale_factor',))
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING

from scipy.special import erfcinv as special_erfcinv

from app.physics.units import ARCMIN_RAD

if TYPE_CHECKING:
    from app.sim.platform import PlatformSpec, PlatformUnit

__all__ = [
    "FAULT_KINDS",
    "FaultKind",
    "bias_pot_reach_m_s2",
    "drift_pot_reach_rad_s",
    "failed_criteria",
    "fault_values",
    "in_spec_fraction",
    "pickoff_null_error_rad",
]


@dataclass(frozen=True)
class FaultKind:
    """One kind of fault of a repaired unit.

    Parameters
    ----------
    name : str
        Its key.
    title : str
        What is wrong, in a maintenance manual's words.
    criterion : str
        The acceptance criterion a faulty unit fails.
    found_by : str
        The test or validation step that finds it (thesis section).
    """

    name: str
    title: str
    criterion: str
    found_by: str


FAULT_KINDS: Mapping[str, FaultKind] = MappingProxyType(
    {
        k.name: k
        for k in (
            FaultKind(
                "bias_beyond_pot",
                "accelerometer bias beyond the bias potentiometer's range",
                "|bias| ≤ pot gain × sensitivity × (range − backlash/2)",
                "accelerometer bias nulling, VI.A.1 (the pot reaches its end stop)",
            ),
            FaultKind(
                "drift_beyond_pot",
                "gyro drift beyond the drift-trim potentiometer's range",
                "|fixed drift| ≤ pot gain × sensitivity × (range − backlash/2)",
                "gyro drift trimming, VI.A.2 (the pot reaches its end stop)",
            ),
            FaultKind(
                "synchro_null",
                "gimbal pickoff synchro out of its null tolerance",
                "|pickoff error at 0| ≤ the synchro null tolerance (±17′ azimuth, ±12′ level, "
                "VII.A.4)",
                "synchro null test, VII.A.4",
            ),
            FaultKind(
                "scale_factor",
                "accelerometer scale factor out of ±0.0003",
                "|scale factor error| ≤ 0.0003 (±0.0003 g at 1 g, Table I, VII.A.2)",
                "accelerometer scale factor test, VII.A.2",
            ),
            FaultKind(
                "unstable_gyro",
                "gyro with unstable (excessive short-term) drift",
                "short-term drift σ ≤ Table II (0.02 °/h level, 0.03 °/h azimuth)",
                "gyro drift test, VII.A.3 (repeated runs scatter)",
            ),
        )
    }
)
"""Every fault kind, by name, in the order of :attr:`PlatformSpec.fault_rates`."""


def bias_pot_reach_m_s2(spec: PlatformSpec, gain: float) -> float:
    """Largest bias a bias potentiometer of this gain can null, m/s².

    Parameters
    ----------
    spec : PlatformSpec
        The model's spec sheet.
    gain : float
        The pot's actual / nominal sensitivity.

    Returns
    -------
    float
        |gain| × sensitivity × (range − backlash/2).
    """
    return _pot_reach(spec, gain, spec.bias_pot_m_s2_per_turn, spec.bias_pot_backlash_turns)


def drift_pot_reach_rad_s(spec: PlatformSpec, gain: float) -> float:
    """Largest drift a drift-trim potentiometer of this gain can trim, rad/s.

    Parameters
    ----------
    spec : PlatformSpec
        The model's spec sheet.
    gain : float
        The pot's actual / nominal sensitivity.

    Returns
    -------
    float
        |gain| × sensitivity × (range − backlash/2).
    """
    return _pot_reach(spec, gain, spec.drift_pot_rad_s_per_turn, spec.drift_pot_backlash_turns)


def _pot_reach(spec: PlatformSpec, gain: float, per_turn: float, backlash_turns: float) -> float:
    """|gain| × sensitivity × (range − backlash/2): what a pot at its stop has moved."""
    return abs(gain) * abs(per_turn) * (spec.pot_range_turns - backlash_turns / 2)


def pickoff_null_error_rad(coefficients: tuple[float, ...]) -> float:
    """Error of a pickoff synchro at its null (gimbal angle 0), rad: c0 + c1 + c2.

    Parameters
    ----------
    coefficients : tuple of float
        ``(c0, s1, c1, s2, c2)`` (:func:`app.sim.platform.pickoff_error_rad`).

    Returns
    -------
    float
        The error at 0, rad.
    """
    c0, _s1, c1, _s2, c2 = coefficients
    return c0 + c1 + c2


def failed_criteria(spec: PlatformSpec, unit: PlatformUnit) -> tuple[str, ...]:
    """The fault kinds whose criteria a unit fails, from its physical quantities alone.

    Independent of :attr:`PlatformUnit.faults` (the drawn flags): the Monte Carlo test checks
    that the two agree and that the fraction of units failing none is the stated one.

    Parameters
    ----------
    spec : PlatformSpec
        The model's spec sheet.
    unit : PlatformUnit
        The unit.

    Returns
    -------
    tuple of str
        Names of :data:`FAULT_KINDS` failed, in that order (empty: in spec).
    """
    failed: list[str] = []
    if any(
        abs(b) > bias_pot_reach_m_s2(spec, g)
        for b, g in zip(unit.accel_bias_m_s2, unit.bias_pot_gain, strict=True)
    ):
        failed.append("bias_beyond_pot")
    if any(
        abs(d) > drift_pot_reach_rad_s(spec, g)
        for d, g in zip(unit.gyro_fixed_drift_rad_s, unit.drift_pot_gain, strict=True)
    ):
        failed.append("drift_beyond_pot")
    if any(
        abs(pickoff_null_error_rad(c)) > tol
        for c, tol in zip(
            unit.pickoff_coefficients_rad, spec.synchro_null_tolerance_rad, strict=True
        )
    ):
        failed.append("synchro_null")
    if any(abs(e) > spec.scale_factor_limit for e in unit.accel_scale_factor_error):
        failed.append("scale_factor")
    if any(
        s > s0 * (1 + 1e-12)
        for s, s0 in zip(
            unit.short_term_drift_sigma_rad_s, spec.gyro_short_term_sigma_rad_s, strict=True
        )
    ):
        failed.append("unstable_gyro")
    return tuple(failed)


def in_spec_fraction(spec: PlatformSpec) -> float:
    """Fraction of a model's repaired units that meet every criterion: Π (1 − rate).

    Parameters
    ----------
    spec : PlatformSpec
        The model's spec sheet.

    Returns
    -------
    float
        The probability that a unit drawn at the spec's rates has no fault.
    """
    return math.prod(1.0 - rate for _, rate in spec.fault_rates)


_WHY_RATE: Mapping[str, str] = MappingProxyType(
    {
        "bias_beyond_pot": "the thesis gives no failure rate of repaired units (III.B, VI.A.1); "
        "this simulation's choice: a few per cent, a unit whose bias nulling ends at the "
        "pot's stop",
        "drift_beyond_pot": "no rate in the thesis (VI.A.2); this simulation's choice: a gyro "
        "whose trim ends at the pot's stop, drift beyond Table II's 1 °/h untrimmed maximum",
        "synchro_null": "no rate in the thesis (VII.A.4); this simulation's choice",
        "scale_factor": "no rate in the thesis (VII.A.2); this simulation's choice",
        "unstable_gyro": "no rate in the thesis (VII.A.3, Table II's short-term drift); this "
        "simulation's choice, the most frequent: a gyro's drift stability is what a repair "
        "least controls",
    }
)


def fault_values(spec: PlatformSpec) -> list[dict[str, object]]:
    """The fault model's numbers for ``docs/thesis-vs-computed.md``: the acceptance criteria
    the thesis prints, each fault kind's rate (this simulation's choice) and the share of the
    in-spec distributions beyond each criterion that the draw conditions away.

    Parameters
    ----------
    spec : PlatformSpec
        The model's spec sheet.

    Returns
    -------
    list of dict
        Rows with ``equation``, ``quantity``, ``printed``, ``computed``, ``unit``, ``reason``.
    """

    def beyond(k_sigma: float) -> float:
        """Two-sided normal tail beyond k σ."""
        return math.erfc(k_sigma / math.sqrt(2.0))

    az_tol, level_tol = (t / ARCMIN_RAD for t in spec.synchro_null_tolerance_rad[:2])
    rows: list[dict[str, object]] = [
        {
            "equation": "VII.A.2",
            "quantity": "accelerometer scale factor test tolerance per reading, ±",
            "printed": 0.0003,
            "computed": spec.scale_factor_limit,
            "unit": "g",
            "reason": "Table I's 0.03 % per year of the largest input (1 g); a unit whose "
            "relative scale factor error exceeds it is the scale_factor fault",
        },
        {
            "equation": "VII.A.4",
            "quantity": "synchro null tolerance, azimuth, ± (the gyrocompass test's acceptance)",
            "printed": 17.0,
            "computed": az_tol,
            "unit": "arcmin",
            "reason": "VII.A.4: 'the same as for the gyrocompass test', the 2σ interval of "
            "Table III (ACCEPTANCE_TEST_LIMITS, the synchro null test's own limit)",
        },
        {
            "equation": "VII.A.4",
            "quantity": "synchro null tolerance, level, ±",
            "printed": None,
            "computed": level_tol,
            "unit": "arcmin",
            "reason": "not printed: 2 × the 6′ level σ of 6.3, the gyrocompass test's level "
            "criterion (ACCEPTANCE_TEST_LIMITS)",
        },
    ]
    for name, rate in spec.fault_rates:
        rows.append(
            {
                "equation": FAULT_KINDS[name].found_by.split(", ")[-1].split(" ")[0],
                "quantity": f"rate of '{name}': {FAULT_KINDS[name].title}",
                "printed": None,
                "computed": rate,
                "unit": "",
                "reason": _WHY_RATE[name],
            }
        )
    rows.append(
        {
            "equation": "III.B",
            "quantity": "fraction of repaired units in spec, Π (1 − rate)",
            "printed": None,
            "computed": in_spec_fraction(spec),
            "unit": "",
            "reason": "from the rates above (independent kinds); a seeded Monte Carlo test "
            "checks the draw against it",
        }
    )
    pickoff_sigma = spec.pickoff_sigma_rad / ARCMIN_RAD
    conditioned = (
        (
            "azimuth pickoff error at null beyond the tolerance",
            beyond(az_tol / pickoff_sigma),
            f"N(0, {pickoff_sigma:g}′) beyond ±{az_tol:g}′",
        ),
        (
            "level pickoff error at null beyond the tolerance, per channel",
            beyond(level_tol / pickoff_sigma),
            f"N(0, {pickoff_sigma:g}′) beyond ±{level_tol:g}′ (a 2σ bound: the level "
            "channels' null errors of an in-spec unit are noticeably truncated)",
        ),
        (
            "scale factor error beyond 0.0003, per accelerometer",
            beyond(spec.scale_factor_limit / spec.accel_scale_factor_error_sigma),
            "N(0, 1e-4) beyond ±3e-4 (Table I's 0.03 % as 3σ)",
        ),
        (
            "bias beyond the bias pot's reach (nominal pot), per accelerometer",
            beyond(bias_pot_reach_m_s2(spec, 1.0) / spec.accel_bias_sigma_m_s2),
            "N(0, 1e-5 g) beyond the pot's reach",
        ),
        (
            "fixed drift beyond the drift pot's reach (nominal pot), per gyro",
            beyond(drift_pot_reach_rad_s(spec, 1.0) / spec.gyro_fixed_drift_sigma_rad_s[0]),
            "N(0, 0.1 °/h) beyond the pot's reach",
        ),
    )
    for quantity, share, what in conditioned:
        k = math.sqrt(2.0) * special_erfcinv(share)
        # σ of a normal truncated at ±kσ: √(1 − 2kφ(k) / (1 − tail))
        phi = math.exp(-k * k / 2) / math.sqrt(2 * math.pi)
        shrink = 1.0 - math.sqrt(1.0 - 2 * k * phi / (1.0 - share))
        rows.append(
            {
                "equation": "—",
                "quantity": f"in-spec draw conditioned away: {quantity}",
                "printed": None,
                "computed": share,
                "unit": "",
                "reason": f"{what}: an in-spec unit's quantity is redrawn until it meets the "
                "criterion, so that a unit is out of spec exactly when it has a fault; this "
                f"share of the spec distribution is removed and its σ shrinks by "
                f"{100 * shrink:.2g} %",
            }
        )
    return rows
