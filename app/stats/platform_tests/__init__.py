"""The acceptance tests of a repaired platform on the tilt table (thesis VII.A): pure analyses.

Each function takes the readings a bench action (or a technician copying a real instrument)
gives and the test's ± limit, and returns the errors and a verdict; the limits come from
:data:`app.sim.limits.ACCEPTANCE_TEST_LIMITS` through the services (this layer never imports
the simulation).

* :func:`accel_scale_factor_test` (:mod:`.scale_factor`) — VII.A.2: each reading against its
  expected value (±0.0003 g) and, from the readings at opposite senses (0°/180°, 90°/270°, the
  30° and 60° tilts), each accelerometer's scale factor error and bias by least squares;
* :func:`synchro_null_test` (:mod:`.synchros`) — VII.A.4: each pickoff at the table's zero
  against ±a;
* :func:`synchro_linearity_test` (:mod:`.synchros`) — VII.A.5: the platform's readout against
  the table's angles;
* :func:`gyro_drift_test` (:mod:`.gyro_drift`) — VII.A.3: a drift run's rate with the
  Earth-rate part that the platform's heading (compared with the level table) lets in,
  removed, its uncertainty (the chart's, the Earth rate's and the short-term drift's wander)
  carried, and a verdict of pass, fail or inconclusive at the gyrocompass test's ±2σ.
* :func:`short_term_drift_test` (:mod:`.short_term_drift`) — VII.A.3 with Table II's footnote:
  the standard deviation of 5 consecutive drift readings against Table II's short-term drift
  (a gyro that is unstable), judged with :func:`quadratic_form_sf` (Imhof).

The geometry of the table, what the caged accelerometers and the gimbal pickoffs of an aligned
platform should read at a setting (:func:`expected_specific_force_g`,
:func:`expected_gimbal_angles_deg`), is in :mod:`.geometry`; the verdict type and the
validation the tests share are in the private :mod:`._common`.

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

from app.stats.platform_tests.geometry import (
    ACCEL_AXES,
    SYNCHRO_CHANNELS,
    expected_gimbal_angles_deg,
    expected_specific_force_g,
)
from app.stats.platform_tests.gyro_drift import (
    COVERAGE_FACTOR,
    GyroDriftTestResult,
    gyro_drift_test,
)
from app.stats.platform_tests.scale_factor import (
    AccelAxisResult,
    AccelReading,
    AccelReadingResult,
    AccelScaleFactorResult,
    accel_scale_factor_test,
)
from app.stats.platform_tests.short_term_drift import (
    TWO_SIGMA_ONE_SIDED,
    ShortTermDriftResult,
    quadratic_form_sf,
    short_term_drift_test,
)
from app.stats.platform_tests.synchros import (
    SynchroChannelResult,
    SynchroLinearityResult,
    SynchroNullResult,
    SynchroPoint,
    synchro_linearity_test,
    synchro_null_test,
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
