"""Trimming a gyro's drift during the platform's validation (thesis VI.A.2), with its verdict.

After alignment the platform navigates, one gyro's loop is opened and its drift read from the
strip chart (:func:`app.stats.drift.fit_drift`; the bench's ``drift_run``); the drift-trim pot
is then turned "in the appropriate direction and amount until the rate of change of voltage at
T.P. is zero" (step 5). What the run measures besides the drift is the Earth rate the
platform's heading error lets in (6.1–6.2): negligible for the north gyro and for the east
gyro slewed 90° onto the meridian, two orders larger for the east gyro left at north — which
is why the thesis slews it (VI.A.2.b). The aligned platform's heading error is expected to be
zero with the alignment's σ (σx of the gyrocompass test), so the Earth-rate term enters as an
uncertainty only (:func:`app.stats.platform_tests.gyro_drift.earth_rate_in_drift_run`).

The verdict follows the drift test's ±2σ criteria (VII.A.3, with the short-term drift's wander
in the uncertainty u) and adds a *marginal* band (DESIGN §9): **pass** when ``|drift| + k u ≤
limit`` (within the limit beyond doubt); **marginal** when ``|drift| ≤ limit`` but not beyond
doubt (trimmed as far as this run can tell); **fail** when ``|drift| > limit`` (turn the pot);
**inconclusive** when the Earth rate the heading lets in is not negligible (the east gyro at
north). The turn is the data sheet's (:func:`app.stats.potentiometer.pot_turns_to_null`).

Why a marginal band: Table II's short-term drift wanders about the trimmed drift (a
Gauss–Markov process, :mod:`app.stats.gauss_markov`), and a run's slope averages that wander
over the run: a 30-minute run's wander is about 0.021 °/h, the level gyros' limit itself. A
pass beyond doubt needs u well below the limit, hence hours of recording; the run length given
is the one after which a gyro trimmed to zero passes beyond doubt with probability
:data:`PASS_PROBABILITY`.

Examples
--------
>>> t = drift_trim("north", 0.051, 0.002, 0.02, latitude_deg=40.0, limit_deg_per_h=0.02,
...                heading_sigma_arcmin=10.0, per_turn_deg_per_h=0.1, sense=-1)
>>> t.verdict, round(t.pot.turns, 2)
('fail', 0.51)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from app.physics.earth import PRESETS
from app.physics.units import ARCMIN_RAD, DEG_PER_H_RAD_S, DEG_RAD
from app.stats._validation import check_finite, check_nonnegative, check_positive
from app.stats.averaging import normal_quantile_two_sided
from app.stats.gauss_markov import run_length_for_resolution
from app.stats.platform_tests._common import check_choice
from app.stats.platform_tests.gyro_drift import COVERAGE_FACTOR, earth_rate_in_drift_run
from app.stats.potentiometer import PotTurn, pot_turns_to_null

__all__ = ["PASS_PROBABILITY", "DriftTrim", "TrimVerdict", "drift_trim"]

_GYROS = ("north", "east", "azimuth")

TrimVerdict = Literal["pass", "marginal", "fail", "inconclusive"]

PASS_PROBABILITY: float = 0.9
"""The chance that a gyro trimmed to zero passes beyond doubt after the run length offered
(``run_length_for_spec_s``): u = limit / (k + z), z the two-sided normal quantile."""


@dataclass(frozen=True)
class DriftTrim:
    """One drift run judged and the trim it asks for (VI.A.2).

    Attributes
    ----------
    gyro : str
        The gyro run.
    slewed_deg : float
        0, or 90 for the east gyro slewed onto the meridian.
    drift_deg_per_h : float
        The run's drift estimate, °/h.
    earth_rate_uncertainty_deg_per_h : float
        The Earth rate's part of the uncertainty (from the heading's σ), °/h.
    drift_std_error_deg_per_h : float
        u = √(chart² + Earth rate² + wander²), °/h.
    limit_deg_per_h : float
        The ± limit (Table II), °/h.
    coverage_factor : float
        k of the verdict.
    verdict : {"pass", "marginal", "fail", "inconclusive"}
        Pass: within the limit beyond doubt; marginal: within it by the estimate, not beyond
        doubt; fail: beyond it (turn the pot); inconclusive: the Earth rate the heading lets
        into the run is not negligible.
    pot : PotTurn
        The drift-trim pot turn that nulls the estimate (make it unless the verdict is pass).
    run_length_for_spec_s : float or None
        The drift-run length after which a gyro trimmed to zero passes beyond doubt with
        probability :data:`PASS_PROBABILITY` (None without the process's σ and T, when no run
        up to the longest does, or when the chart's and the Earth rate's parts alone exceed
        the uncertainty it needs).
    note : str
        What to do next, in words.
    """

    gyro: str
    slewed_deg: float
    drift_deg_per_h: float
    earth_rate_uncertainty_deg_per_h: float
    drift_std_error_deg_per_h: float
    limit_deg_per_h: float
    coverage_factor: float
    verdict: TrimVerdict
    pot: PotTurn
    run_length_for_spec_s: float | None
    note: str


def drift_trim(
    gyro: str,
    measured_drift_deg_per_h: float,
    measured_std_error_deg_per_h: float,
    wander_std_error_deg_per_h: float,
    *,
    latitude_deg: float,
    limit_deg_per_h: float,
    heading_sigma_arcmin: float,
    per_turn_deg_per_h: float,
    sense: int,
    slewed_deg: float = 0.0,
    backlash_turns: float = 0.0,
    last_turn_sign: int = 0,
    short_term_sigma_deg_per_h: float | None = None,
    correlation_time_s: float | None = None,
    coverage_factor: float = COVERAGE_FACTOR,
    earth_rate_rad_s: float = PRESETS["wgs84"].earth_rate_rad_s,
    max_run_s: float = 86400.0,
) -> DriftTrim:
    """Judge a drift run against the limit and give the trim and the run length (VI.A.2).

    Parameters
    ----------
    gyro : {"north", "east", "azimuth"}
        The gyro run.
    measured_drift_deg_per_h : float
        The run's drift (``drift_run``'s ``drift_estimate_deg_per_h``), °/h.
    measured_std_error_deg_per_h : float
        Its chart standard error, °/h (≥ 0).
    wander_std_error_deg_per_h : float
        Its short-term-drift wander standard error, °/h (≥ 0).
    latitude_deg : float
        Site latitude, degrees (|φ| < 90).
    limit_deg_per_h : float
        The ± limit, °/h (> 0; Table II's short-term drift for the gyro).
    heading_sigma_arcmin : float
        1σ of the aligned platform's heading, arc minutes (≥ 0; σx).
    per_turn_deg_per_h : float
        The drift-trim pot's nominal change per turn, °/h (> 0; the data sheet).
    sense : {1, -1}
        Sign of the drift's change per positive turn (the data sheet).
    slewed_deg : float
        0, or 90 for the east gyro slewed onto the meridian (VI.A.2.b).
    backlash_turns : float
        The pot's play, turns.
    last_turn_sign : {1, -1, 0}
        Sign of the last turn of this pot (0: none or unknown).
    short_term_sigma_deg_per_h : float, optional
        The gyro's short-term drift process σ, °/h (with ``correlation_time_s``).
    correlation_time_s : float, optional
        That process's correlation time, s.
    coverage_factor : float
        k (> 0).
    earth_rate_rad_s : float
        Ω, rad/s.
    max_run_s : float
        The longest run to offer, s.

    Returns
    -------
    DriftTrim

    Raises
    ------
    ValueError
        An unknown gyro, a slew other than 0 or 90 (or a slewed north or azimuth gyro), a
        non-finite or out-of-range value, or only one of the process's σ and T.

    Examples
    --------
    The east gyro left at north cannot be judged; slewed, it can.

    >>> kw = dict(latitude_deg=40.0, limit_deg_per_h=0.02, heading_sigma_arcmin=10.0,
    ...           per_turn_deg_per_h=0.01, sense=1)
    >>> drift_trim("east", 0.004, 0.001, 0.003, **kw).verdict
    'inconclusive'
    >>> drift_trim("east", 0.004, 0.001, 0.003, slewed_deg=90.0, **kw).verdict
    'pass'
    """
    check_choice("gyro", gyro, _GYROS)
    measured = check_finite("measured_drift_deg_per_h", measured_drift_deg_per_h)
    chart = check_nonnegative("measured_std_error_deg_per_h", measured_std_error_deg_per_h)
    wander = check_nonnegative("wander_std_error_deg_per_h", wander_std_error_deg_per_h)
    lat = check_finite("latitude_deg", latitude_deg)
    if abs(lat) >= 90.0:
        raise ValueError(f"latitude_deg must satisfy |latitude_deg| < 90, got {lat:g}")
    limit = check_positive("limit_deg_per_h", limit_deg_per_h)
    sigma = check_nonnegative("heading_sigma_arcmin", heading_sigma_arcmin) * ARCMIN_RAD
    slew = check_finite("slewed_deg", slewed_deg)
    if slew not in (0.0, 90.0):
        raise ValueError(f"slewed_deg must be 0 or 90, got {slew:g}")
    if gyro != "east" and slew != 0.0:
        raise ValueError(f"slewed_deg must be 0 for the {gyro} gyro (only the east one slews)")
    k = check_positive("coverage_factor", coverage_factor)
    if (short_term_sigma_deg_per_h is None) != (correlation_time_s is None):
        raise ValueError("give both short_term_sigma_deg_per_h and correlation_time_s, or neither")
    om_c = check_positive("earth_rate_rad_s", earth_rate_rad_s) * math.cos(lat * DEG_RAD)
    _, part_sd = earth_rate_in_drift_run(gyro, slew, 0.0, sigma, om_c)
    earth = part_sd / DEG_PER_H_RAD_S
    u = math.sqrt(chart**2 + earth**2 + wander**2)
    negligible = earth <= 0.1 * limit
    verdict: TrimVerdict
    if not negligible:
        verdict = "inconclusive"
    elif abs(measured) + k * u <= limit:
        verdict = "pass"
    elif abs(measured) <= limit:
        verdict = "marginal"
    else:
        verdict = "fail"
    pot = pot_turns_to_null(
        measured,
        per_turn=per_turn_deg_per_h,
        sense=sense,
        backlash_turns=backlash_turns,
        last_turn_sign=last_turn_sign,
    )
    run_length: float | None = None
    z = normal_quantile_two_sided(PASS_PROBABILITY)
    room = (limit / (k + z)) ** 2 - chart**2 - earth**2
    if short_term_sigma_deg_per_h is not None and correlation_time_s is not None and room > 0.0:
        run_length = run_length_for_resolution(
            check_positive("short_term_sigma_deg_per_h", short_term_sigma_deg_per_h),
            check_positive("correlation_time_s", correlation_time_s),
            math.sqrt(room),
            max_run_s=check_positive("max_run_s", max_run_s),
        )
    if not negligible:
        note = "the Earth rate the heading lets into this run is not negligible" + (
            ": slew the platform 90° and run the east gyro on the meridian (VI.A.2.b, 6.1–6.2)"
            if gyro == "east" and slew == 0.0
            else ": align the platform longer and run again"
        )
    elif verdict == "pass":
        note = "trimmed: the drift is within the limit beyond doubt"
    elif verdict == "fail":
        note = f"turn the drift-trim pot {pot.turns:+.2f} turns and run again"
    else:
        note = (
            f"trimmed as far as this run can tell: the drift is within the limit, not beyond "
            f"{k:g} u = {k * u:.4f} °/h"
        )
        if run_length is not None:
            note += f"; a run of about {run_length / 3600.0:.1f} h would settle it"
    return DriftTrim(
        gyro=gyro,
        slewed_deg=slew,
        drift_deg_per_h=measured,
        earth_rate_uncertainty_deg_per_h=earth,
        drift_std_error_deg_per_h=u,
        limit_deg_per_h=limit,
        coverage_factor=k,
        verdict=verdict,
        pot=pot,
        run_length_for_spec_s=run_length,
        note=note,
    )
