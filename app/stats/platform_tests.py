"""The acceptance tests of a repaired platform on the tilt table (thesis VII.A): pure analyses.

Each function takes the readings a bench action (or a technician copying a real instrument)
gives and the test's ± limit, and returns the errors and a verdict; the limits come from
:data:`app.sim.limits.ACCEPTANCE_TEST_LIMITS` through the services (this layer never imports
the simulation).

Geometry of the table (the convention is defined in :mod:`app.sim.table`): the platen turns by
A clockwise seen from above, and the cradle tilts it by T lowering the base's 0° side. A level,
aligned table with the platform caged to it then puts the specific force

    north = −g sin T cos A,   east = +g sin T sin A,   vertical = +g cos T

on the accelerometers (VII.A.2: at T = 30°, A = 0° the north accelerometer reads
−g sin 30° = −0.5 g and the vertical g cos 30° = 0.866 g), and the gimbal pickoffs read the
case against the stable element: the Z-Y-X angles (azimuth, level E/W, level N/S) of
R_y(−T) R_z(A), e.g. azimuth A at T = 0, level E/W −T at A = 0.

* :func:`accel_scale_factor_test` — VII.A.2: each reading against its expected value (±0.0003 g)
  and, from the readings at opposite senses (0°/180°, 90°/270°, the 30° and 60° tilts), each
  accelerometer's scale factor error and bias by least squares;
* :func:`synchro_null_test` — VII.A.4: each pickoff at the table's zero against ±a;
* :func:`synchro_linearity_test` — VII.A.5: the platform's readout against the table's angles;
* :func:`gyro_drift_test` — VII.A.3: a drift run's rate with the Earth-rate part that the
  platform's heading (compared with the level table) lets in, removed, its uncertainty (the
  chart's, the Earth rate's and the short-term drift's wander) carried, and a verdict of pass,
  fail or inconclusive at the gyrocompass test's ±2σ.
* :func:`short_term_drift_test` — VII.A.3 with Table II's footnote: the standard deviation of 5
  consecutive drift readings against Table II's short-term drift (a gyro that is unstable).

Examples
--------
>>> r = accel_scale_factor_test(
...     [
...         AccelReading("north", 30.0, 0.0, -0.50010),
...         AccelReading("north", 30.0, 180.0, 0.50010),
...     ],
...     limit_g=3e-4,
... )
>>> a = r.axes[0]
>>> a.axis, round(a.scale_factor_error, 6), a.verdict
('north', 0.0002, 'pass')
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy import integrate, optimize

from app.physics.earth import PRESETS
from app.physics.units import ARCMIN_RAD, DEG_PER_H_RAD_S, DEG_RAD
from app.stats._validation import (
    check_finite,
    check_nonnegative,
    check_open_unit,
    check_positive,
)
from app.stats.gauss_markov import (
    FOOTNOTE_WINDOW_S,
    footnote_process,
    run_length_for_resolution,
    window_average_covariance,
)

__all__ = [
    "ACCEL_AXES",
    "COVERAGE_FACTOR",
    "SYNCHRO_CHANNELS",
    "TWO_SIGMA_ONE_SIDED",
    "AccelAxisResult",
    "AccelReading",
    "AccelReadingResult",
    "AccelScaleFactorResult",
    "GyroDriftTestResult",
    "ShortTermDriftResult",
    "SynchroChannelResult",
    "SynchroLinearityResult",
    "SynchroNullResult",
    "SynchroPoint",
    "accel_scale_factor_test",
    "expected_gimbal_angles_deg",
    "expected_specific_force_g",
    "gyro_drift_test",
    "quadratic_form_sf",
    "short_term_drift_test",
    "synchro_linearity_test",
    "synchro_null_test",
]

Verdict = Literal["pass", "fail"]

ACCEL_AXES: tuple[str, str, str] = ("north", "east", "vertical")
"""Accelerometer axes, in the order of :func:`expected_specific_force_g`."""
SYNCHRO_CHANNELS: tuple[str, str, str] = ("azimuth", "level_north_south", "level_east_west")
"""Gimbal pickoff channels, in the order of :func:`expected_gimbal_angles_deg`."""

_WGS84_EARTH_RATE = PRESETS["wgs84"].earth_rate_rad_s


def _verdict(ok: bool) -> Verdict:
    return "pass" if ok else "fail"


def _wrap_arcmin(x: float) -> float:
    """Wrap an angle in arc minutes to [−10800′, 10800′)."""
    return (x + 10800.0) % 21600.0 - 10800.0


def expected_specific_force_g(
    tilt_deg: float, azimuth_deg: float, local_gravity_g: float = 1.0
) -> tuple[float, float, float]:
    """What the caged accelerometers should read at a table setting (VII.A.2).

    Parameters
    ----------
    tilt_deg : float
        Platen tilt T, degrees (lowering the base's 0° side).
    azimuth_deg : float
        Platen rotation A, degrees clockwise seen from above.
    local_gravity_g : float, optional
        Local gravity in the g of the scale factor (default 1: the bench's gravity is
        standard gravity; a real site's normal gravity differs by up to 0.3 %, ten times the
        test's ±0.0003 g, so a real shop must enter its own).

    Returns
    -------
    tuple of float
        (north, east, vertical) = g (−sin T cos A, sin T sin A, cos T), g.

    Examples
    --------
    >>> [round(x, 4) for x in expected_specific_force_g(30.0, 0.0)]
    [-0.5, 0.0, 0.866]
    >>> [round(x, 4) for x in expected_specific_force_g(30.0, 270.0)]
    [0.0, -0.5, 0.866]
    """
    t = check_finite("tilt_deg", tilt_deg) * DEG_RAD
    a = check_finite("azimuth_deg", azimuth_deg) * DEG_RAD
    g = check_positive("local_gravity_g", local_gravity_g)
    # + 0.0 turns a −0.0 into 0.0 (a reading shown as "−0.000000" would mislead)
    return (
        -g * math.sin(t) * math.cos(a) + 0.0,
        g * math.sin(t) * math.sin(a) + 0.0,
        g * math.cos(t) + 0.0,
    )


def expected_gimbal_angles_deg(tilt_deg: float, azimuth_deg: float) -> tuple[float, float, float]:
    """What the gimbal pickoffs of an aligned platform should read at a table setting (VII.A.5).

    The Z-Y-X angles of the case against the stable element, R_y(−T) R_z(A) on a level table
    whose 0° line is on north (:mod:`app.sim.table`): azimuth (case clockwise of the stable
    element), level about north (case east side down positive) and level about east (case
    north side up positive).

    Parameters
    ----------
    tilt_deg : float
        Platen tilt T, degrees.
    azimuth_deg : float
        Platen rotation A, degrees clockwise.

    Returns
    -------
    tuple of float
        (azimuth, level_north_south, level_east_west), degrees; azimuth in (−180, 180].

    Examples
    --------
    >>> [round(x, 9) + 0.0 for x in expected_gimbal_angles_deg(20.0, 0.0)]
    [0.0, 0.0, -20.0]
    >>> [round(x, 9) + 0.0 for x in expected_gimbal_angles_deg(20.0, 90.0)]
    [90.0, -20.0, 0.0]
    """
    t = check_finite("tilt_deg", tilt_deg) * DEG_RAD
    a = check_finite("azimuth_deg", azimuth_deg) * DEG_RAD
    st, ct, sa, ca = math.sin(t), math.cos(t), math.sin(a), math.cos(a)
    # R_y(−T) R_z(A): rows [[ct ca, −ct sa, −st], [sa, ca, 0], [st ca, −st sa, ct]]
    yaw = math.atan2(sa, ct * ca)
    pitch = math.asin(max(-1.0, min(1.0, -st * ca)))
    roll = math.atan2(-st * sa, ct)
    return yaw / DEG_RAD + 0.0, roll / DEG_RAD + 0.0, pitch / DEG_RAD + 0.0


# -- accelerometer scale factor test (VII.A.2) ----------------------------------------------


@dataclass(frozen=True)
class AccelReading:
    """One accelerometer reading of the scale factor test.

    Parameters
    ----------
    axis : {"north", "east", "vertical"}
        The accelerometer.
    tilt_deg : float
        Table tilt T when read, degrees.
    azimuth_deg : float
        Table (platen) rotation A when read, degrees clockwise.
    accel_g : float
        The reading (DVM volts over the nominal scale factor), g.
    """

    axis: str
    tilt_deg: float
    azimuth_deg: float
    accel_g: float


@dataclass(frozen=True)
class AccelReadingResult:
    """One reading against its expected value.

    Parameters
    ----------
    axis, tilt_deg, azimuth_deg, accel_g
        The reading (:class:`AccelReading`).
    expected_g : float
        The expected reading, g (:func:`expected_specific_force_g`).
    deviation_g : float
        Reading minus expected, g.
    verdict : {"pass", "fail"}
        ``|deviation_g| ≤ limit_g``.
    """

    axis: str
    tilt_deg: float
    azimuth_deg: float
    accel_g: float
    expected_g: float
    deviation_g: float
    verdict: Verdict


@dataclass(frozen=True)
class AccelAxisResult:
    """One accelerometer's result.

    Parameters
    ----------
    axis : str
        The accelerometer.
    readings : int
        Number of its readings.
    max_abs_deviation_g : float
        Largest |reading − expected|, g.
    scale_factor_error : float or None
        Least-squares slope of the readings on the expected values, minus 1 (None unless
        the readings span at least two different inputs, e.g. 0° and 180°).
    bias_g : float or None
        The fit's intercept over its slope: the accelerometer's bias, g.
    scale_factor_error_g : float or None
        ``scale_factor_error`` × 1 g: what it does to a 1 g input, compared with the limit.
    verdict : {"pass", "fail"}
        Every reading within ±limit and, when estimated, ``|scale_factor_error_g| ≤ limit``.
    """

    axis: str
    readings: int
    max_abs_deviation_g: float
    scale_factor_error: float | None
    bias_g: float | None
    scale_factor_error_g: float | None
    verdict: Verdict


@dataclass(frozen=True)
class AccelScaleFactorResult:
    """The accelerometer scale factor test (VII.A.2).

    Parameters
    ----------
    readings : tuple of AccelReadingResult
        Each reading against its expected value, in the order given.
    axes : tuple of AccelAxisResult
        Each tested accelerometer (in :data:`ACCEL_AXES` order).
    limit_g : float
        The ± limit, g.
    local_gravity_g : float
        Local gravity used for the expected values, g.
    verdict : {"pass", "fail"}
        Every tested accelerometer passes.
    """

    readings: tuple[AccelReadingResult, ...]
    axes: tuple[AccelAxisResult, ...]
    limit_g: float
    local_gravity_g: float
    verdict: Verdict


def accel_scale_factor_test(
    readings: Sequence[AccelReading], limit_g: float, local_gravity_g: float = 1.0
) -> AccelScaleFactorResult:
    """Accelerometer scale factor test: readings at known gravity components (thesis VII.A.2).

    The thesis compares each reading with its gravity component ("−g sin 30° = −0.5 g for the
    north accelerometer ... 0.5 ± 0.0003 g") at tilts of 30° and 60° and rotations of 0°, 90°,
    180° and 270° ("opposite sense acceleration inputs"). A reading is (1 + k)(f + b) for a
    scale factor error k and a bias b, so the readings of one accelerometer at different
    inputs f lie on a line: its least-squares slope is 1 + k and its intercept (1 + k) b.
    Two opposite senses at one tilt give k = (r₊ − r₋)/(f₊ − f₋) − 1 exactly, free of the
    bias and, to first order, of the platform's mounting error (it reverses with the case).

    Parameters
    ----------
    readings : sequence of AccelReading
        At least one reading.
    limit_g : float
        The ± limit, g (> 0; 0.0003 g in the thesis).
    local_gravity_g : float, optional
        Local gravity in the g of the scale factor (:func:`expected_specific_force_g`).

    Returns
    -------
    AccelScaleFactorResult
        Per reading and per accelerometer, with verdicts.

    Raises
    ------
    ValueError
        No readings, an unknown axis, a non-finite value or a non-positive limit.

    Examples
    --------
    A unit whose north accelerometer is 0.05 % high and biased +2e-5 g:

    >>> k, b = 5e-4, 2e-5
    >>> rs = [AccelReading("north", 30.0, a, (1 + k) * (f + b))
    ...       for a, f in ((0.0, -0.5), (180.0, 0.5))]
    >>> r = accel_scale_factor_test(rs, 3e-4)
    >>> round(r.axes[0].scale_factor_error, 9), round(r.axes[0].bias_g, 9), r.verdict
    (0.0005, 2e-05, 'fail')
    """
    limit = check_positive("limit_g", limit_g)
    g = check_positive("local_gravity_g", local_gravity_g)
    if len(readings) == 0:
        raise ValueError("readings must hold at least one reading")
    results: list[AccelReadingResult] = []
    for i, r in enumerate(readings):
        if r.axis not in ACCEL_AXES:
            allowed = ", ".join(repr(a) for a in ACCEL_AXES)
            raise ValueError(f"readings[{i}].axis must be one of {allowed}, got {r.axis!r}")
        value = check_finite(f"readings[{i}].accel_g", r.accel_g)
        expected = expected_specific_force_g(r.tilt_deg, r.azimuth_deg, g)[ACCEL_AXES.index(r.axis)]
        dev = value - expected
        results.append(
            AccelReadingResult(
                axis=r.axis,
                tilt_deg=float(r.tilt_deg),
                azimuth_deg=float(r.azimuth_deg),
                accel_g=value,
                expected_g=expected,
                deviation_g=dev,
                verdict=_verdict(abs(dev) <= limit),
            )
        )
    axes: list[AccelAxisResult] = []
    for axis in ACCEL_AXES:
        mine = [r for r in results if r.axis == axis]
        if not mine:
            continue
        f = np.array([r.expected_g for r in mine])
        y = np.array([r.accel_g for r in mine])
        k: float | None = None
        bias: float | None = None
        k_g: float | None = None
        # The spread of inputs must exceed rounding: two readings at one setting give no slope.
        if float(np.ptp(f)) > 1e-6 * g:
            slope, intercept = (float(c) for c in np.polyfit(f, y, 1))
            k = slope - 1.0
            bias = intercept / slope
            k_g = k * g
        max_dev = max(abs(r.deviation_g) for r in mine)
        ok = all(r.verdict == "pass" for r in mine) and (k_g is None or abs(k_g) <= limit)
        axes.append(
            AccelAxisResult(
                axis=axis,
                readings=len(mine),
                max_abs_deviation_g=max_dev,
                scale_factor_error=k,
                bias_g=bias,
                scale_factor_error_g=k_g,
                verdict=_verdict(ok),
            )
        )
    return AccelScaleFactorResult(
        readings=tuple(results),
        axes=tuple(axes),
        limit_g=limit,
        local_gravity_g=g,
        verdict=_verdict(all(a.verdict == "pass" for a in axes)),
    )


# -- synchro null and linearity tests (VII.A.4–5) -------------------------------------------


@dataclass(frozen=True)
class SynchroChannelResult:
    """One pickoff channel's result.

    Parameters
    ----------
    channel : {"azimuth", "level_north_south", "level_east_west"}
        The channel.
    errors_arcmin : tuple of float
        Reading minus expected at each point, arc minutes (the null test has one point).
    max_abs_error_arcmin : float
        Largest |error|, arc minutes.
    spread_arcmin : float
        Largest minus smallest error, arc minutes: the part that changes with the angle,
        free of a constant offset (0 for one point).
    limit_arcmin : float
        The ± limit, arc minutes.
    verdict : {"pass", "fail"}
        Every |error| ≤ limit.
    """

    channel: str
    errors_arcmin: tuple[float, ...]
    max_abs_error_arcmin: float
    spread_arcmin: float
    limit_arcmin: float
    verdict: Verdict


def _channel(channel: str, errors: list[float], limit: float) -> SynchroChannelResult:
    worst = max(abs(e) for e in errors)
    return SynchroChannelResult(
        channel=channel,
        errors_arcmin=tuple(errors),
        max_abs_error_arcmin=worst,
        spread_arcmin=max(errors) - min(errors),
        limit_arcmin=limit,
        verdict=_verdict(worst <= limit),
    )


@dataclass(frozen=True)
class SynchroNullResult:
    """The synchro null test (VII.A.4).

    Parameters
    ----------
    channels : tuple of SynchroChannelResult
        Azimuth, level N/S, level E/W (their one error is the null error: the reading).
    verdict : {"pass", "fail"}
        Every channel passes.
    """

    channels: tuple[SynchroChannelResult, ...]
    verdict: Verdict


def synchro_null_test(
    azimuth_arcmin: float,
    level_north_south_arcmin: float,
    level_east_west_arcmin: float,
    azimuth_limit_arcmin: float,
    level_limit_arcmin: float,
) -> SynchroNullResult:
    """Synchro null test: each pickoff with the table at zero azimuth and level (VII.A.4).

    "The rotary tilt table is adjusted to zero azimuth and level, and each of the gyro pickoff
    synchro angles is measured. The acceptance criteria is the same as for the gyrocompass
    test." With the platform aligned, each pickoff should read zero; its reading is its null
    error together with the platform's alignment error and the table's (the gyrocompass test's
    sum of errors, VI.C).

    Parameters
    ----------
    azimuth_arcmin : float
        The azimuth pickoff, arc minutes (the case clockwise of the stable element).
    level_north_south_arcmin : float
        The level pickoff about north, arc minutes (the case's east side down).
    level_east_west_arcmin : float
        The level pickoff about east, arc minutes (the case's north side up).
    azimuth_limit_arcmin : float
        The azimuth ± limit, arc minutes (> 0).
    level_limit_arcmin : float
        The level ± limit, arc minutes (> 0).

    Returns
    -------
    SynchroNullResult
        Each channel's null error and verdict.

    Raises
    ------
    ValueError
        A non-finite reading or a non-positive limit.

    Examples
    --------
    >>> r = synchro_null_test(-3.2, 14.0, 1.5, 17.0, 12.0)
    >>> [c.verdict for c in r.channels], r.verdict
    (['pass', 'fail', 'pass'], 'fail')
    """
    az_lim = check_positive("azimuth_limit_arcmin", azimuth_limit_arcmin)
    lv_lim = check_positive("level_limit_arcmin", level_limit_arcmin)
    values = (
        _wrap_arcmin(check_finite("azimuth_arcmin", azimuth_arcmin)),
        check_finite("level_north_south_arcmin", level_north_south_arcmin),
        check_finite("level_east_west_arcmin", level_east_west_arcmin),
    )
    channels = tuple(
        _channel(name, [v], az_lim if name == "azimuth" else lv_lim)
        for name, v in zip(SYNCHRO_CHANNELS, values, strict=True)
    )
    return SynchroNullResult(
        channels=channels, verdict=_verdict(all(c.verdict == "pass" for c in channels))
    )


@dataclass(frozen=True)
class SynchroPoint:
    """One point of the synchro linearity test: the table's angles and the platform's readout.

    Parameters
    ----------
    table_tilt_deg : float
        Table tilt as set and read on its scale, degrees.
    table_azimuth_deg : float
        Platen rotation as set and read on its vernier, degrees clockwise.
    azimuth_arcmin, level_north_south_arcmin, level_east_west_arcmin : float
        The pickoff readings, arc minutes.
    """

    table_tilt_deg: float
    table_azimuth_deg: float
    azimuth_arcmin: float
    level_north_south_arcmin: float
    level_east_west_arcmin: float


@dataclass(frozen=True)
class SynchroLinearityResult:
    """The synchro linearity test (VII.A.5).

    Parameters
    ----------
    expected_arcmin : tuple of tuple of float
        Per point, the expected (azimuth, level N/S, level E/W), arc minutes.
    channels : tuple of SynchroChannelResult
        Per channel, the error at each point (reading − expected), its worst and its spread.
    verdict : {"pass", "fail"}
        Every channel passes.
    """

    expected_arcmin: tuple[tuple[float, float, float], ...]
    channels: tuple[SynchroChannelResult, ...]
    verdict: Verdict


def synchro_linearity_test(
    points: Sequence[SynchroPoint], azimuth_limit_arcmin: float, level_limit_arcmin: float
) -> SynchroLinearityResult:
    """Synchro linearity test: platform readout against the table's angles (VII.A.5).

    "The rotary tilt table is adjusted to various angles and the external readout of tilt table
    and inertial platform should agree. The acceptance criteria is the same as for the
    gyrocompass test." The expected readout at each point is
    :func:`expected_gimbal_angles_deg`; each channel's error is reading − expected, judged
    against ±limit. The spread of a channel's errors (largest − smallest) is the part that
    varies with the angle, free of the channel's null offset and of the table's misalignment.

    Parameters
    ----------
    points : sequence of SynchroPoint
        At least one point.
    azimuth_limit_arcmin : float
        The azimuth ± limit, arc minutes (> 0).
    level_limit_arcmin : float
        The level ± limit, arc minutes (> 0).

    Returns
    -------
    SynchroLinearityResult
        Expected readouts, per-channel errors and the verdict.

    Raises
    ------
    ValueError
        No points, a non-finite value or a non-positive limit.

    Examples
    --------
    >>> pts = [SynchroPoint(0.0, a, a * 60 + 2.0, 0.5, -0.5) for a in (0.0, 90.0, 180.0)]
    >>> r = synchro_linearity_test(pts, 17.0, 12.0)
    >>> [round(e, 6) for e in r.channels[0].errors_arcmin], r.verdict
    ([2.0, 2.0, 2.0], 'pass')
    """
    az_lim = check_positive("azimuth_limit_arcmin", azimuth_limit_arcmin)
    lv_lim = check_positive("level_limit_arcmin", level_limit_arcmin)
    if len(points) == 0:
        raise ValueError("points must hold at least one point")
    expected: list[tuple[float, float, float]] = []
    errors: list[list[float]] = [[], [], []]
    for i, p in enumerate(points):
        exp_deg = expected_gimbal_angles_deg(p.table_tilt_deg, p.table_azimuth_deg)
        exp = (exp_deg[0] * 60.0, exp_deg[1] * 60.0, exp_deg[2] * 60.0)
        expected.append(exp)
        read = (
            check_finite(f"points[{i}].azimuth_arcmin", p.azimuth_arcmin),
            check_finite(f"points[{i}].level_north_south_arcmin", p.level_north_south_arcmin),
            check_finite(f"points[{i}].level_east_west_arcmin", p.level_east_west_arcmin),
        )
        for j in range(3):
            errors[j].append(_wrap_arcmin(read[j] - exp[j]))
    channels = tuple(
        _channel(name, errors[j], az_lim if name == "azimuth" else lv_lim)
        for j, name in enumerate(SYNCHRO_CHANNELS)
    )
    return SynchroLinearityResult(
        expected_arcmin=tuple(expected),
        channels=channels,
        verdict=_verdict(all(c.verdict == "pass" for c in channels)),
    )


# -- gyro drift test (VII.A.3) ---------------------------------------------------------------

DriftVerdict = Literal["pass", "fail", "inconclusive"]

COVERAGE_FACTOR: float = 2.0
"""k of the gyro drift test's verdict: a drift is judged beyond doubt only k standard
uncertainties from the limit. VII.A.3 takes the gyrocompass test's acceptance criteria for the
drift test, and those are ±2σ (the ±17′ of ±2 × 8.5′, VII.A.1, VII.B): k = 2, so an in-spec
gyro fails, and an out-of-spec one passes, with probability at most Φ(−2) ≈ 2.3 %."""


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
    gyros = ("north", "east", "azimuth")
    if gyro not in gyros:
        raise ValueError(f"gyro must be one of {', '.join(map(repr, gyros))}, got {gyro!r}")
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
        synchro += 0.5 * _wrap_arcmin(end - synchro)
    lat = check_finite("latitude_deg", latitude_deg)
    if abs(lat) >= 90.0:
        raise ValueError(f"latitude_deg must satisfy |latitude_deg| < 90, got {lat:g}")
    limit = check_positive("limit_deg_per_h", limit_deg_per_h)
    sigma = check_nonnegative("heading_sigma_arcmin", heading_sigma_arcmin) * ARCMIN_RAD
    om_c = check_positive("earth_rate_rad_s", earth_rate_rad_s) * math.cos(lat * DEG_RAD)
    k = check_positive("coverage_factor", coverage_factor)
    if (short_term_sigma_deg_per_h is None) != (correlation_time_s is None):
        raise ValueError("give both short_term_sigma_deg_per_h and correlation_time_s, or neither")
    psi_arcmin = _wrap_arcmin((table_az - slew) * 60.0 - synchro)
    psi = psi_arcmin * ARCMIN_RAD
    if gyro == "azimuth":
        part, part_sd = 0.0, 0.0
    elif gyro == "east" and slew == 0.0:
        part, part_sd = psi * om_c, sigma * om_c
    else:
        sign = 1.0 if gyro == "north" else -1.0
        part = sign * 0.5 * psi**2 * om_c
        part_sd = om_c * math.sqrt(psi**2 * sigma**2 + 0.5 * sigma**4)
    part_deg_h = part / DEG_PER_H_RAD_S
    part_sd_deg_h = part_sd / DEG_PER_H_RAD_S
    drift = measured - part_deg_h
    u = math.sqrt(measured_se**2 + part_sd_deg_h**2 + wander**2)
    negligible = part_sd_deg_h <= 0.1 * limit
    if negligible and abs(drift) + k * u <= limit:
        verdict: DriftVerdict = "pass"
    elif abs(drift) - k * u > limit:
        verdict = "fail"
    else:
        verdict = "inconclusive"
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


# -- short-term drift: Table II's footnote measurement (VII.A.3) ----------------------------

#: One-sided tail of the thesis's 2σ acceptance criterion, 1 − Φ(2): the default false-reject
#: probability of :func:`short_term_drift_test` for a gyro exactly at Table II.
TWO_SIGMA_ONE_SIDED: float = 0.5 * math.erfc(2.0 / math.sqrt(2.0))


@dataclass(frozen=True)
class ShortTermDriftResult:
    """Table II's footnote measurement of a gyro's short-term drift (VII.A.3).

    Parameters
    ----------
    readings_deg_per_h : tuple of float
        The consecutive drift readings, °/h.
    mean_deg_per_h : float
        Their mean, °/h (the gyro's residual drift; it does not enter the figure).
    std_deg_per_h : float
        Their sample standard deviation (n − 1 divisor), °/h: the footnote's figure.
    limit_deg_per_h : float
        Table II's short-term drift, °/h.
    exceeds_table_ii : bool
        ``std_deg_per_h`` > ``limit_deg_per_h``: the figure compared with Table II's at face
        value (a gyro exactly at Table II does so about half the time: Table II's figure is
        the *expected* reading, :func:`app.stats.gauss_markov.footnote_process`).
    critical_std_deg_per_h : float
        The figure a gyro exactly at Table II exceeds with probability ``false_reject``, °/h.
    p_value : float
        Probability that a gyro exactly at Table II reads at least ``std_deg_per_h``.
    false_reject : float
        The false-reject probability the verdict allows a gyro at Table II.
    verdict : {"pass", "fail"}
        ``std_deg_per_h ≤ critical_std_deg_per_h``.
    """

    readings_deg_per_h: tuple[float, ...]
    mean_deg_per_h: float
    std_deg_per_h: float
    limit_deg_per_h: float
    exceeds_table_ii: bool
    critical_std_deg_per_h: float
    p_value: float
    false_reject: float
    verdict: Verdict


def quadratic_form_sf(weights: Sequence[float] | np.ndarray, x: float) -> float:
    """P(Σ λ_i z_i² > x) for independent standard normals z_i (Imhof 1961, central case).

    P = 1/2 + (1/π) ∫₀^∞ sin θ(u) / (u ρ(u)) du with θ(u) = ½ Σ arctan(λ_i u) − ½ x u and
    ρ(u) = Π (1 + λ_i² u²)^{1/4}; the weights are scaled by their largest first.

    Parameters
    ----------
    weights : sequence of float
        The λ_i (≥ 0, at least one > 0).
    x : float
        The threshold.

    Returns
    -------
    float
        The survival probability, in [0, 1].

    Raises
    ------
    ValueError
        A negative or non-finite weight, no positive weight, or a non-finite ``x``.

    Examples
    --------
    Equal unit weights give the chi-square distribution: for 2 degrees of freedom e^{−x/2}.

    >>> round(quadratic_form_sf([1.0, 1.0], 3.0), 6), round(math.exp(-1.5), 6)
    (0.22313, 0.22313)
    """
    lam = np.asarray(weights, dtype=np.float64).reshape(-1)
    if lam.size == 0 or not np.all(np.isfinite(lam)) or np.any(lam < 0.0):
        raise ValueError("weights must be finite and >= 0")
    top = float(lam.max())
    if top <= 0.0:
        raise ValueError("weights must hold at least one weight > 0")
    q = check_finite("x", x)
    if q <= 0.0:
        return 1.0
    r, y = lam[lam > 0.0] / top, q / top

    def phase(u: float) -> float:
        return 0.5 * float(np.arctan(r * u).sum())

    def amplitude(u: float) -> float:
        return 1.0 / (u * float(np.prod((1.0 + (r * u) ** 2) ** 0.25)))

    def integrand(u: float) -> float:
        if u < 1e-12:
            return 0.5 * (float(r.sum()) - y)  # the limit of sin θ / (u ρ) at u → 0
        return math.sin(phase(u) - 0.5 * y * u) * amplitude(u)

    # Head: a few periods of the oscillation; tail: sin(a − yu/2) = sin a cos(yu/2) −
    # cos a sin(yu/2) as two Fourier integrals (QUADPACK's QAWF), the phase a(u) settling.
    edge = 8.0 * math.pi / y + 10.0
    head, _ = integrate.quad(integrand, 0.0, edge, limit=400)
    tail_c, _ = integrate.quad(
        lambda u: math.sin(phase(u)) * amplitude(u), edge, math.inf, weight="cos", wvar=0.5 * y
    )
    tail_s, _ = integrate.quad(
        lambda u: math.cos(phase(u)) * amplitude(u), edge, math.inf, weight="sin", wvar=0.5 * y
    )
    tail = tail_c - tail_s
    return min(1.0, max(0.0, 0.5 + (head + tail) / math.pi))


@functools.lru_cache(maxsize=64)
def _footnote_at_spec(
    limit: float, window_s: float, n: int, alpha: float
) -> tuple[tuple[float, ...], float]:
    """The weights λ_i of s² and the critical s for a gyro exactly at Table II (cached: a
    shop's limits are few)."""
    sigma, corr = footnote_process(limit, window_s, n)
    cov = window_average_covariance(sigma, corr, window_s, n)
    m = np.eye(n) - 1.0 / n
    lam = np.linalg.eigvalsh(m @ cov @ m / (n - 1))
    lam = lam[lam > 1e-12 * float(lam.max())]
    # The critical s²: bracket it from the mean Σλ upward, then solve sf = α.
    hi = float(lam.sum())
    while quadratic_form_sf(lam, hi) > alpha:
        hi *= 2.0
    crit_sq = float(optimize.brentq(lambda q: quadratic_form_sf(lam, q) - alpha, 0.0, hi))
    return tuple(float(v) for v in lam), math.sqrt(crit_sq)


def short_term_drift_test(
    readings_deg_per_h: Sequence[float],
    limit_deg_per_h: float,
    window_s: float = FOOTNOTE_WINDOW_S,
    false_reject: float = TWO_SIGMA_ONE_SIDED,
) -> ShortTermDriftResult:
    """Short-term drift of a gyro: Table II's footnote measurement against Table II (VII.A.3).

    Table II's footnote: "Drift (short term) is based on the standard deviation of 5
    consecutive 1° of arc drift readings during a total elapsed time of approximately 1 hour";
    Table II gives 0.02 °/h (level gyros) and 0.03 °/h (azimuth gyro). The figure is the
    sample standard deviation s (n − 1 divisor) of the readings, each the angle drifted over
    one reading divided by its duration (the average drift rate over the reading).

    Table II's figure is what such a measurement reads *on average* for a gyro at spec; one
    measurement of five readings scatters about it (about half of the gyros exactly at Table
    II read more). The verdict therefore takes the short-term drift as the least-variance
    first-order Gauss–Markov process that reads Table II's figure on average
    (:func:`app.stats.gauss_markov.footnote_process`), for which s² = Σ λ_i z_i² with λ_i the
    eigenvalues of M C M / (n − 1) (C the covariance of the window averages,
    :func:`app.stats.gauss_markov.window_average_covariance`, M = I − 11ᵀ/n), and fails a gyro
    whose figure a gyro at Table II exceeds with probability at most ``false_reject``
    (:func:`quadratic_form_sf`).

    Parameters
    ----------
    readings_deg_per_h : sequence of float
        The consecutive drift readings, °/h (at least 2; the footnote's 5).
    limit_deg_per_h : float
        Table II's short-term drift of the gyro, °/h (> 0).
    window_s : float, optional
        Length of one reading, s (default 12 min: 1 h over 5 readings).
    false_reject : float, optional
        False-reject probability allowed a gyro exactly at Table II, in (0, 1) (default
        1 − Φ(2) ≈ 0.023, the one-sided tail of the thesis's 2σ acceptance criterion).

    Returns
    -------
    ShortTermDriftResult
        The figure, its comparison with Table II and the verdict.

    Raises
    ------
    ValueError
        Fewer than 2 readings, a non-finite reading, a non-positive limit or window, or a
        ``false_reject`` outside (0, 1).

    Examples
    --------
    >>> r = short_term_drift_test([0.010, 0.030, 0.015, 0.040, 0.020], 0.02)
    >>> round(r.std_deg_per_h, 4), r.exceeds_table_ii, r.verdict
    (0.012, False, 'pass')
    >>> r = short_term_drift_test([0.01, 0.12, -0.05, 0.15, 0.0], 0.02)
    >>> round(r.std_deg_per_h, 4), r.verdict
    (0.085, 'fail')
    """
    values = [check_finite(f"readings_deg_per_h[{i}]", v) for i, v in enumerate(readings_deg_per_h)]
    n = len(values)
    if n < 2:
        raise ValueError(f"readings_deg_per_h must hold at least 2 readings, got {n}")
    limit = check_positive("limit_deg_per_h", limit_deg_per_h)
    window = check_positive("window_s", window_s)
    alpha = check_open_unit("false_reject", false_reject)
    x = np.asarray(values)
    std = float(x.std(ddof=1))
    lam, crit = _footnote_at_spec(limit, window, n, alpha)
    return ShortTermDriftResult(
        readings_deg_per_h=tuple(values),
        mean_deg_per_h=float(x.mean()),
        std_deg_per_h=std,
        limit_deg_per_h=limit,
        exceeds_table_ii=std > limit,
        critical_std_deg_per_h=crit,
        p_value=quadratic_form_sf(np.array(lam), std * std),
        false_reject=alpha,
        verdict=_verdict(std <= crit),
    )
