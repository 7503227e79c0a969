"""Statistics of the tilt-table alignment (thesis VI.D, VII.B, VIII): pure functions.

* :mod:`app.stats.acceptance` — acceptance-test decision risks P(G), P(A), P(A, G), … (7.1–7.12),
  guardbands, risks given one table's estimated offset;
* :mod:`app.stats.averaging` — platforms required (6.5–6.6), confidence intervals (Figs 19–20,
  Student t), the fixed-error floor, running statistics of a logbook epoch;
* :mod:`app.stats.drift` — gyro drift from a strip-chart drift run: least-squares slope and its
  standard error (VI.A.2);
* :mod:`app.stats.gauss_markov` — the short-term drift as a Gauss–Markov process: what Table
  II's footnote measurement, a drift run and a trim see of it;
* :mod:`app.stats.control` — CUSUM/EWMA shift detection and the realignment recommendation (VIII);
* :mod:`app.stats.platform_tests` — the acceptance tests of a repaired platform (VII.A):
  accelerometer scale factor, synchro null and linearity, gyro drift against the table;
* :mod:`app.stats.thesis` — the thesis's printed numbers beside the computed ones.
"""

from app.stats.acceptance import (
    AcceptanceCurve,
    AcceptanceResult,
    GuardbandSolution,
    acceptance_curve,
    acceptance_given_table_offset,
    acceptance_probabilities,
    guardband_for_false_accept,
    p_accept_and_good_midpoint,
    table_sigma_from_platforms,
)
from app.stats.averaging import (
    ConfidenceCurves,
    HalfIntervalWithFloor,
    MeanInterval,
    PlatformsRequired,
    RunningStatistics,
    confidence_curves,
    confidence_half_interval,
    half_interval_with_floor,
    mean_confidence_interval,
    normal_quantile_two_sided,
    platforms_required,
    platforms_required_with_floor,
    running_statistics,
    values_since_last_realignment,
)
from app.stats.control import (
    CusumResult,
    EwmaResult,
    Recommendation,
    cusum,
    cusum_average_run_length,
    ewma,
    realignment_recommendation,
)
from app.stats.drift import DriftFit, fit_drift

__all__ = [
    "AcceptanceCurve",
    "AcceptanceResult",
    "ConfidenceCurves",
    "CusumResult",
    "DriftFit",
    "EwmaResult",
    "GuardbandSolution",
    "HalfIntervalWithFloor",
    "MeanInterval",
    "PlatformsRequired",
    "Recommendation",
    "RunningStatistics",
    "acceptance_curve",
    "acceptance_given_table_offset",
    "acceptance_probabilities",
    "confidence_curves",
    "confidence_half_interval",
    "cusum",
    "cusum_average_run_length",
    "ewma",
    "fit_drift",
    "guardband_for_false_accept",
    "half_interval_with_floor",
    "mean_confidence_interval",
    "normal_quantile_two_sided",
    "p_accept_and_good_midpoint",
    "platforms_required",
    "platforms_required_with_floor",
    "realignment_recommendation",
    "running_statistics",
    "table_sigma_from_platforms",
    "values_since_last_realignment",
]
