"""The accelerometer scale factor test on the tilt table (thesis VII.A.2): a pure analysis.

Each reading is judged against its expected gravity component
(:func:`app.stats.platform_tests.geometry.expected_specific_force_g`, ±0.0003 g in the thesis)
and, from the readings at opposite senses (0°/180°, 90°/270°, the 30° and 60° tilts), each
accelerometer's scale factor error and bias are fitted by least squares
(:func:`accel_scale_factor_test`).

Examples
--------
>>> r = accel_scale_factor_test([AccelReading("vertical", 0.0, 0.0, 1.0001)], limit_g=3e-4)
>>> round(r.readings[0].deviation_g, 6), r.axes[0].scale_factor_error, r.verdict
(0.0001, None, 'pass')
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from app.stats._validation import check_finite, check_positive
from app.stats.platform_tests._common import (
    Verdict,
    all_pass,
    check_choice,
    require_nonempty,
    to_verdict,
)
from app.stats.platform_tests.geometry import ACCEL_AXES, expected_specific_force_g

__all__ = [
    "AccelAxisResult",
    "AccelReading",
    "AccelReadingResult",
    "AccelScaleFactorResult",
    "accel_scale_factor_test",
]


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
    require_nonempty("readings", readings, "reading")
    results: list[AccelReadingResult] = []
    for i, r in enumerate(readings):
        check_choice(f"readings[{i}].axis", r.axis, ACCEL_AXES)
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
                verdict=to_verdict(abs(dev) <= limit),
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
                verdict=to_verdict(ok),
            )
        )
    return AccelScaleFactorResult(
        readings=tuple(results),
        axes=tuple(axes),
        limit_g=limit,
        local_gravity_g=g,
        verdict=all_pass(a.verdict for a in axes),
    )
