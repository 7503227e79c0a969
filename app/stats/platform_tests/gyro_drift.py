"""The gyro drift test on the tilt table (thesis VII.A.3), with its wander-aware verdict.

:func:`gyro_drift_test` takes a drift run's rate and removes the Earth-rate part that the
platform's heading (compared with the level table) lets in, carries its uncertainty (the
chart's, the Earth rate's and the short-term drift's wander) and gives a verdict of pass,
fail or inconclusive at the gyrocompass test's ±2σ (:data:`COVERAGE_FACTOR`).

Examples
--------
>>> r = gyro_drift_test("azimuth", 0.01, 0.001, 0.0, 0.0, 0.0, None, 40.0, 0.03, 8.5,
...                     wander_std_error_deg_per_h=0.002, table_tilt_deg=0.0)
>>> r.earth_rate_deg_per_h, r.verdict
(0.0, 'pass')
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from app.physics.earth import PRESETS
from app.physics.units import ARCMIN_RAD, DEG_PER_H_RAD_S, DEG_RAD
from app.stats._validation import check_finite, check_nonnegative, check_positive
from app.stats.gauss_markov import run_length_for_resolution
from app.stats.platform_tests._common import check_choice, wrap_arcmin

__all__ = [
    "COVERAGE_FACTOR",
    "GyroDriftTestResult",
    "drift_verdict",
    "earth_rate_in_drift_run",
    "gyro_drift_test",
]

_WGS84_EARTH_RATE = PRESETS["wgs84"].earth_rate_rad_s
_GYROS = ("north", "east", "azimuth")

DriftVerdict = Literal["pass", "fail", "inconclusive"]

COVERAGE_FACTOR: float = 2.0
"""k of the gyro drift test's verdict: a drift is judged beyond doubt only k standard
uncertainties from the limit. VII.A.3 takes the gyrocompass test's acceptance criteria for the
drift test, and those are ±2σ (the ±17′ of ±2 × 8.5′, VII.A.1, VII.B): k = 2, so an in-spec
gyro fails, and an out-of-spec one passes, with probability at most Φ(−2) ≈ 2.3 %."""


def earth_rate_in_drift_run(
    gyro: str, slewed_deg: float, heading_error_rad: float, heading_sigma_rad: float, om_c: float
) -> tuple[float, float]:
    """The Earth rate a heading error lets into a drift run, and its standard uncertainty.

    The computer torques each gyro with the Earth rate along its nominal axis; a heading error
    ψ (east of the nominal heading) lets in, in each gyro's own sense (thesis 5.1–5.2,
    6.1–6.2): north gyro +ψ²/2 Ω cos φ; east gyro at north +ψ Ω cos φ; east gyro slewed 90°
    −ψ²/2 Ω cos φ; azimuth gyro nothing to second order. The uncertainty for a heading known
    to σ: Ω cos φ σ for the linear term, Ω cos φ √(ψ²σ² + σ⁴/2) for the quadratic one.

    Parameters
    ----------
    gyro : {"north", "east", "azimuth"}
        The gyro run.
    slewed_deg : float
        0, or 90 for the east gyro slewed onto the meridian (VI.A.2.b).
    heading_error_rad : float
        ψ, rad.
    heading_sigma_rad : float
        σ of ψ, rad (≥ 0).
    om_c : float
        Ω cos φ, rad/s.

    Returns
    -------
    tuple of float
        (the Earth-rate part, its standard uncertainty), rad/s.

    Examples
    --------
    Thesis 6.2: one degree across the meridian lets Ω cos φ × 1° into the east gyro (the
    thesis prints 0.261 °/h; at 40° it is 0.201 °/h).

    >>> om_c = 7.2921150e-5 * math.cos(math.radians(40.0))
    >>> part, _ = earth_rate_in_drift_run("east", 0.0, math.radians(1.0), 0.0, om_c)
    >>> round(part / DEG_PER_H_RAD_S, 3)
    0.201
    """
    psi, sigma = heading_error_rad, heading_sigma_rad
    if gyro == "azimuth":
        return 0.0, 0.0
    if gyro == "east" and slewed_deg == 0.0:
        return psi * om_c, sigma * om_c
    sign = 1.0 if gyro == "north" else -1.0
    return sign * 0.5 * psi**2 * om_c, om_c * math.sqrt(psi**2 * sigma**2 + 0.5 * sigma**4)


def drift_verdict(
    drift: float, uncertainty: float, limit: float, k: float, *, negligible: bool = True
) -> DriftVerdict:
    """Pass when ``|drift| + k u ≤ limit`` (and the Earth rate is negligible), fail when
    ``|drift| − k u > limit``, otherwise inconclusive (VII.A.3's ±2σ criteria).

    Parameters
    ----------
    drift : float
        The drift estimate.
    uncertainty : float
        Its standard uncertainty u (same unit, ≥ 0).
    limit : float
        The ± limit (same unit, > 0).
    k : float
        Coverage factor.
    negligible : bool
        Whether the Earth-rate uncertainty is negligible (≤ a tenth of the limit); a pass
        needs it.

    Returns
    -------
    {"pass", "fail", "inconclusive"}

    Examples
    --------
    >>> drift_verdict(0.005, 0.004, 0.02, 2.0), drift_verdict(0.05, 0.004, 0.02, 2.0)
    ('pass', 'fail')
    """
    if negligible and abs(drift) + k * uncertainty <= limit:
        return "pass"
    if abs(drift) - k * uncertainty > limit:
        return "fail"
    return "inconclusive"


def _phi(x: float) -> float:
    """Standard normal distribution function."""
    return 0.5 * math.erfc(-x / math.sqrt(2.0))


@dataclass(frozen=True)
class GyroDriftTestResult:
    """The gyro drift test (VII.A.3).

    Parameters
    ----------
    gyro : {"north", "east", "azimuth"}
        The gyro.
    slewed_deg : float
        The platform's slew during the run (0, or 90 for the east gyro, VI.A.2.b).
    heading_error_arcmin : float
        The platform's heading east of its nominal heading (north, or east when slewed) as
        the table shows it: east of the level table's 0° line (turned by the slew), from the
        table's rotation, the slew and the azimuth pickoff, arc minutes.
    earth_rate_deg_per_h : float
        The Earth-rate part that heading lets into the gyro's measured rate, °/h.
    earth_rate_uncertainty_deg_per_h : float
        Its 1σ uncertainty from the heading's (``heading_sigma_arcmin``), °/h.
    measured_drift_deg_per_h : float
        The drift run's rate, °/h.
    drift_deg_per_h : float
        Measured minus the Earth-rate part: the estimate of the gyro's drift, °/h.
    drift_wander_std_error_deg_per_h : float
        The run's spread about the gyro's long-run drift from the short-term drift's wander
        (the run's ``drift_wander_std_error_deg_per_h``), °/h.
    drift_std_error_deg_per_h : float
        The standard uncertainty u of ``drift_deg_per_h`` as an estimate of the gyro's
        long-run (trimmed) drift: root-sum-square of the run's chart standard error, the
        Earth-rate uncertainty and the wander, °/h.
    earth_rate_negligible : bool
        The Earth-rate uncertainty is at most a tenth of the limit ("an order of magnitude
        less", VI.A.2); otherwise the test's geometry lets Earth rate pass for drift (an east
        gyro tested without the 90° slew, 6.1–6.2).
    limit_deg_per_h : float
        The ± limit, °/h.
    coverage_factor : float
        k (:data:`COVERAGE_FACTOR`).
    false_fail_probability : float
        The largest probability that this verdict rule fails an in-spec gyro at this u: that
        of a gyro exactly at the limit, Φ(−k) + Φ(−k − 2 limit/u).
    false_pass_probability : float
        The largest probability that it passes a gyro just beyond the limit:
        Φ(−k) − Φ(k − 2 limit/u) when the pass region is not empty (2 limit > 2 k u), else 0.
    verdict : {"pass", "fail", "inconclusive"}
        pass: ``|drift| + k u ≤ limit`` and the Earth rate negligible; fail:
        ``|drift| − k u > limit``; otherwise inconclusive (the run cannot tell).
    run_length_to_resolve_s : float or None
        For an inconclusive verdict with the Earth rate negligible: the drift-run length whose
        wander would decide it were the estimate to stay at this value
        (:func:`app.stats.gauss_markov.run_length_for_resolution` with the data sheet's
        process); None otherwise, or when no run up to ``max_run_s`` would.
    note : str
        What to do when the test cannot judge (empty on a pass or a fail with nothing to add):
        slew an east gyro tested at north 90°, align the table in azimuth (VI.B), or record a
        longer run.
    """

    gyro: str
    slewed_deg: float
    heading_error_arcmin: float
    earth_rate_deg_per_h: float
    earth_rate_uncertainty_deg_per_h: float
    measured_drift_deg_per_h: float
    drift_deg_per_h: float
    drift_wander_std_error_deg_per_h: float
    drift_std_error_deg_per_h: float
    earth_rate_negligible: bool
    limit_deg_per_h: float
    coverage_factor: float
    false_fail_probability: float
    false_pass_probability: float
    verdict: DriftVerdict
    run_length_to_resolve_s: float | None = None
    note: str = ""


def gyro_drift_test(
    gyro: str,
    measured_drift_deg_per_h: float,
    measured_std_error_deg_per_h: float,
    slewed_deg: float,
    table_azimuth_deg: float,
    azimuth_synchro_start_arcmin: float,
    azimuth_synchro_end_arcmin: float | None,
    latitude_deg: float,
    limit_deg_per_h: float,
    heading_sigma_arcmin: float,
    earth_rate_rad_s: float = _WGS84_EARTH_RATE,
    *,
    wander_std_error_deg_per_h: float,
    table_tilt_deg: float,
    short_term_sigma_deg_per_h: float | None = None,
    correlation_time_s: float | None = None,
    coverage_factor: float = COVERAGE_FACTOR,
    max_run_s: float = 86400.0,
) -> GyroDriftTestResult:
    """Gyro drift test: the drift run with the platform's heading compared with the table (VII.A.3).

    "The heading of the inertial platform must be compared to the rotary tilt table to assure
    that a component of earth rate is not identified as gyro drift." The table must be level
    (``table_tilt_deg`` 0): the azimuth pickoff reads the Z-Y-X azimuth of the case against
    the stable element, which is the platen rotation A only on a level table (tilted by T it
    is atan2(sin A, cos T cos A), 4° off at A = 45°, T = 30°, :func:`expected_gimbal_angles_deg`).
    On the level table the platform's heading east of its nominal heading, measured from the
    table's 0° line, is ψ = A − slew − azimuth pickoff; the pickoff read at the start and the
    end of the run is averaged (the chart's least-squares slope is the rate at mid-run, where a
    steadily drifting heading has that mean). The computer torques each gyro with the Earth
    rate along its nominal axis; a heading error ψ lets in, in each gyro's own sense (thesis
    5.1–5.2, 6.1–6.2, with the sign convention of :mod:`app.physics.loops`):

    * north gyro: +ψ²/2 Ω cos φ (on the meridian: negligible);
    * east gyro, not slewed: +ψ Ω cos φ (across the meridian: 0.261 °/h per degree, 6.2);
    * east gyro slewed 90° (its axis on the meridian, pointing south): −ψ²/2 Ω cos φ;
    * azimuth gyro: nothing to second order (its Earth rate Ω sin φ does not depend on ψ).

    The part is removed from the measured rate. Its uncertainty follows from the heading's σ
    (the table's alignment and the pickoff: the gyrocompass test's σx, which the thesis calls
    sufficient): Ω cos φ σ for the linear term, Ω cos φ √(ψ²σ² + σ⁴/2) for the quadratic one
    (the standard deviation of (ψ + e)²/2 for e ~ N(0, σ²)).

    What is judged is the gyro's long-run (trimmed) drift, about which Table II's short-term
    drift wanders; a run's slope is a weighted average of the wander
    (:func:`app.stats.gauss_markov.slope_average_variance`), so the run's
    ``drift_wander_std_error_deg_per_h`` is part of the uncertainty:
    u = √(chart² + Earth rate² + wander²). The verdict takes the gyrocompass test's criteria
    (VII.A.3 says they suffice; ±2σ, VII.A.1): pass when |drift| + k u ≤ limit, fail when
    |drift| − k u > limit, otherwise inconclusive, with the run length that would decide it.
    Table II's 0.02 °/h is what its footnote's measurement reads (the standard deviation of
    5 consecutive 12-minute readings); the process's own σ is about 1.49 times that
    (:func:`app.stats.gauss_markov.footnote_process`), and a 15-minute run's wander, about
    0.02 °/h, is as large as the limit: one short run rarely decides.

    Parameters
    ----------
    gyro : {"north", "east", "azimuth"}
        The gyro tested.
    measured_drift_deg_per_h : float
        The drift run's rate (:func:`app.stats.drift.fit_drift`), °/h.
    measured_std_error_deg_per_h : float
        Its standard error from the chart, °/h (≥ 0).
    slewed_deg : float
        0, or 90 (the east gyro tested slewed, VI.A.2.b); the north gyro is tested at 0.
    table_azimuth_deg : float
        The platen rotation A during the run, degrees clockwise.
    azimuth_synchro_start_arcmin : float
        The azimuth pickoff reading at the start of the run, arc minutes.
    azimuth_synchro_end_arcmin : float or None
        The reading at its end (None: the start reading alone), arc minutes.
    latitude_deg : float
        Site latitude φ, degrees (|φ| < 90).
    limit_deg_per_h : float
        The ± drift limit, °/h (> 0; Table II).
    heading_sigma_arcmin : float
        1σ of the heading known from the table, arc minutes (≥ 0).
    earth_rate_rad_s : float, optional
        Ω, rad/s (default WGS 84).
    wander_std_error_deg_per_h : float
        The run's wander standard error, °/h (≥ 0; the run's
        ``drift_wander_std_error_deg_per_h``).
    table_tilt_deg : float
        The platen tilt as set during the run, degrees: must be 0 (the level table).
    short_term_sigma_deg_per_h : float, optional
        The data sheet's short-term drift process σ of this gyro, °/h, for
        ``run_length_to_resolve_s`` (with ``correlation_time_s`` or neither; without them
        it is None).
    correlation_time_s : float, optional
        That process's correlation time T, s.
    coverage_factor : float, optional
        k (> 0; default :data:`COVERAGE_FACTOR`).
    max_run_s : float, optional
        The longest drift run the bench can record, s (default 24 h): a longer one is not
        offered as ``run_length_to_resolve_s``.

    Returns
    -------
    GyroDriftTestResult
        The Earth-rate part, the drift, its uncertainty and the verdict.

    Raises
    ------
    ValueError
        An unknown gyro, a slew other than 0 or 90 (or a slewed north gyro), a tilted table,
        a non-finite value, a latitude of ±90° or more, or a non-positive limit.

    Examples
    --------
    An east gyro run unslewed with the platform 10′ east of north at 40°: the Earth rate is
    ten times the drift spec, and the test says it cannot judge.

    >>> r = gyro_drift_test("east", 0.035, 0.001, 0.0, 0.0, -9.0, -11.0, 40.0, 0.02, 8.5,
    ...                     wander_std_error_deg_per_h=0.002, table_tilt_deg=0.0)
    >>> round(r.earth_rate_deg_per_h, 4), round(r.drift_deg_per_h, 4), r.earth_rate_negligible
    (0.0335, 0.0015, False)
    >>> r.verdict
    'inconclusive'
    >>> r = gyro_drift_test("east", 0.005, 0.001, 90.0, 0.0, -5410.0, None, 40.0, 0.02, 8.5,
    ...                     wander_std_error_deg_per_h=0.004, table_tilt_deg=0.0)
    >>> r.earth_rate_negligible, r.verdict
    (True, 'pass')
    >>> r = gyro_drift_test("east", 0.005, 0.001, 90.0, 0.0, -5410.0, None, 40.0, 0.02, 8.5,
    ...                     wander_std_error_deg_per_h=0.0214, table_tilt_deg=0.0,
    ...                     short_term_sigma_deg_per_h=0.0298, correlation_time_s=577.0)
    >>> r.verdict, round(r.run_length_to_resolve_s / 3600, 1)
    ('inconclusive', 6.2)
    """
    check_choice("gyro", gyro, _GYROS)
    measured = check_finite("measured_drift_deg_per_h", measured_drift_deg_per_h)
    measured_se = check_nonnegative("measured_std_error_deg_per_h", measured_std_error_deg_per_h)
    wander = check_nonnegative("wander_std_error_deg_per_h", wander_std_error_deg_per_h)
    tilt = check_finite("table_tilt_deg", table_tilt_deg)
    if tilt != 0.0:
        raise ValueError(
            f"table_tilt_deg must be 0 (the drift test compares the heading with a level "
            f"table, VII.A.3), got {tilt:g}"
        )
    slew = check_finite("slewed_deg", slewed_deg)
    if slew not in (0.0, 90.0):
        raise ValueError(f"slewed_deg must be 0 or 90, got {slew:g}")
    if gyro == "north" and slew != 0.0:
        raise ValueError("slewed_deg must be 0 for the north gyro (it is tested at north)")
    table_az = check_finite("table_azimuth_deg", table_azimuth_deg)
    synchro = check_finite("azimuth_synchro_start_arcmin", azimuth_synchro_start_arcmin)
    if azimuth_synchro_end_arcmin is not None:
        end = check_finite("azimuth_synchro_end_arcmin", azimuth_synchro_end_arcmin)
        synchro += 0.5 * wrap_arcmin(end - synchro)
    lat = check_finite("latitude_deg", latitude_deg)
    if abs(lat) >= 90.0:
        raise ValueError(f"latitude_deg must satisfy |latitude_deg| < 90, got {lat:g}")
    limit = check_positive("limit_deg_per_h", limit_deg_per_h)
    sigma = check_nonnegative("heading_sigma_arcmin", heading_sigma_arcmin) * ARCMIN_RAD
    om_c = check_positive("earth_rate_rad_s", earth_rate_rad_s) * math.cos(lat * DEG_RAD)
    k = check_positive("coverage_factor", coverage_factor)
    if (short_term_sigma_deg_per_h is None) != (correlation_time_s is None):
        raise ValueError("give both short_term_sigma_deg_per_h and correlation_time_s, or neither")
    psi_arcmin = wrap_arcmin((table_az - slew) * 60.0 - synchro)
    part, part_sd = earth_rate_in_drift_run(gyro, slew, psi_arcmin * ARCMIN_RAD, sigma, om_c)
    part_deg_h = part / DEG_PER_H_RAD_S
    part_sd_deg_h = part_sd / DEG_PER_H_RAD_S
    drift = measured - part_deg_h
    u = math.sqrt(measured_se**2 + part_sd_deg_h**2 + wander**2)
    negligible = part_sd_deg_h <= 0.1 * limit
    verdict = drift_verdict(drift, u, limit, k, negligible=negligible)
    if u > 0.0:
        false_fail = _phi(-k) + _phi(-k - 2.0 * limit / u)
        false_pass = max(0.0, _phi(-k) - _phi(k - 2.0 * limit / u)) if limit > k * u else 0.0
    else:
        false_fail, false_pass = 0.0, 0.0
    run_length: float | None = None
    note = ""
    if not negligible and gyro == "east" and slew == 0.0:
        note = (
            "the east gyro tested at north takes ψ Ω cos φ for drift: slew the platform 90° "
            "and test it again (VI.A.2.b, 6.1–6.2)"
        )
    elif not negligible:
        note = (
            f"the heading is {abs(psi_arcmin):.0f}′ from the table's: the Earth rate it lets in "
            "is not known well enough; align the table in azimuth (VI.B) and test again"
        )
    elif verdict == "inconclusive":
        # The wander that would decide it, the estimate staying where it is (the chart's and
        # the heading's parts kept as they are: a longer run only shrinks the chart's).
        need = abs(abs(drift) - limit) / k
        room = need**2 - measured_se**2 - part_sd_deg_h**2
        head = (
            f"inconclusive: |drift| is within {k:g} u = {k * u:.4f} °/h of the {limit:g} °/h limit"
        )
        if short_term_sigma_deg_per_h is None or correlation_time_s is None:
            note = f"{head}: record a longer run and judge again"
        elif room <= 0.0:
            note = (
                f"{head}, and the chart's and the heading's uncertainties alone are wider than "
                "the margin: a longer run alone cannot decide it"
            )
        else:
            run_length = run_length_for_resolution(
                check_positive("short_term_sigma_deg_per_h", short_term_sigma_deg_per_h),
                check_positive("correlation_time_s", correlation_time_s),
                math.sqrt(room),
                max_run_s=check_positive("max_run_s", max_run_s),
            )
            if run_length is not None:
                note = (
                    f"{head}; record a longer run: about {run_length / 60:.0f} min would decide "
                    "it were the drift estimate to stay at this value"
                )
            else:
                note = (
                    f"{head}, too close for a run of up to {max_run_s / 3600:g} h to decide it: "
                    "record a longer run and judge again; until then the drift is not shown to "
                    "be within the limit"
                )
    return GyroDriftTestResult(
        gyro=gyro,
        slewed_deg=slew,
        heading_error_arcmin=psi_arcmin,
        earth_rate_deg_per_h=part_deg_h,
        earth_rate_uncertainty_deg_per_h=part_sd_deg_h,
        measured_drift_deg_per_h=measured,
        drift_deg_per_h=drift,
        drift_wander_std_error_deg_per_h=wander,
        drift_std_error_deg_per_h=u,
        earth_rate_negligible=negligible,
        limit_deg_per_h=limit,
        coverage_factor=k,
        false_fail_probability=false_fail,
        false_pass_probability=false_pass,
        verdict=verdict,
        run_length_to_resolve_s=run_length,
        note=note,
    )
