"""The synchro null and linearity tests on the tilt table (thesis VII.A.4–5): pure analyses.

* :func:`synchro_null_test` — VII.A.4: each gimbal pickoff at the table's zero against ±a;
* :func:`synchro_linearity_test` — VII.A.5: the platform's readout against the table's angles
  (:func:`app.stats.platform_tests.geometry.expected_gimbal_angles_deg`).

Both judge the azimuth pickoff against the azimuth limit and the two level pickoffs against the
level limit (the gyrocompass test's acceptance criteria), channel by channel.

Examples
--------
>>> r = synchro_null_test(0.0, 0.0, 0.0, 17.0, 12.0)
>>> [c.channel for c in r.channels], r.verdict
(['azimuth', 'level_north_south', 'level_east_west'], 'pass')
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from app.stats._validation import check_finite, check_positive
from app.stats.platform_tests._common import (
    Verdict,
    all_pass,
    require_nonempty,
    to_verdict,
    wrap_arcmin,
)
from app.stats.platform_tests.geometry import SYNCHRO_CHANNELS, expected_gimbal_angles_deg

__all__ = [
    "SynchroChannelResult",
    "SynchroLinearityResult",
    "SynchroNullResult",
    "SynchroPoint",
    "synchro_linearity_test",
    "synchro_null_test",
]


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
        verdict=to_verdict(worst <= limit),
    )


def _synchro_limits(azimuth_limit_arcmin: float, level_limit_arcmin: float) -> tuple[float, float]:
    """The tests' (azimuth, level) ± limits, checked positive."""
    return (
        check_positive("azimuth_limit_arcmin", azimuth_limit_arcmin),
        check_positive("level_limit_arcmin", level_limit_arcmin),
    )


def _pickoff_readings(
    prefix: str, azimuth: float, level_north_south: float, level_east_west: float
) -> tuple[float, float, float]:
    """The three pickoff readings (in :data:`SYNCHRO_CHANNELS` order), checked finite; an error
    names the argument ``prefix`` + its field name (``"points[2].azimuth_arcmin"``)."""
    return (
        check_finite(f"{prefix}azimuth_arcmin", azimuth),
        check_finite(f"{prefix}level_north_south_arcmin", level_north_south),
        check_finite(f"{prefix}level_east_west_arcmin", level_east_west),
    )


def _channels(
    errors: Sequence[list[float]], limits: tuple[float, float]
) -> tuple[SynchroChannelResult, ...]:
    """Each channel's errors (in :data:`SYNCHRO_CHANNELS` order) against its limit: the azimuth
    limit for the azimuth pickoff, the level limit for the two level ones."""
    az_lim, lv_lim = limits
    return tuple(
        _channel(name, errs, az_lim if name == "azimuth" else lv_lim)
        for name, errs in zip(SYNCHRO_CHANNELS, errors, strict=True)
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
    limits = _synchro_limits(azimuth_limit_arcmin, level_limit_arcmin)
    az, ns, ew = _pickoff_readings(
        "", azimuth_arcmin, level_north_south_arcmin, level_east_west_arcmin
    )
    channels = _channels(([wrap_arcmin(az)], [ns], [ew]), limits)
    return SynchroNullResult(channels=channels, verdict=all_pass(c.verdict for c in channels))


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
    limits = _synchro_limits(azimuth_limit_arcmin, level_limit_arcmin)
    require_nonempty("points", points, "point")
    expected: list[tuple[float, float, float]] = []
    errors: list[list[float]] = [[], [], []]
    for i, p in enumerate(points):
        exp_deg = expected_gimbal_angles_deg(p.table_tilt_deg, p.table_azimuth_deg)
        exp = (exp_deg[0] * 60.0, exp_deg[1] * 60.0, exp_deg[2] * 60.0)
        expected.append(exp)
        read = _pickoff_readings(
            f"points[{i}].",
            p.azimuth_arcmin,
            p.level_north_south_arcmin,
            p.level_east_west_arcmin,
        )
        for j in range(3):
            errors[j].append(wrap_arcmin(read[j] - exp[j]))
    channels = _channels(errors, limits)
    return SynchroLinearityResult(
        expected_arcmin=tuple(expected),
        channels=channels,
        verdict=all_pass(c.verdict for c in channels),
    )
