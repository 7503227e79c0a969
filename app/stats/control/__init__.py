"""Shift detection on gyrocompass results and the running-average realignment rule.

Thesis VIII: keep a record of the gyrocompass test results on each table; after 16 more
platforms (configurable) readjust the table azimuth by the average misalignment they show. Each
result is ``Z = X + Y``: the platform's own error X ~ N(0, σx²) plus the table's residual
misalignment Y, constant within an epoch. Between realignments the results should therefore
scatter with σx about a steady mean; a table that was bumped shows a step in that mean.

Two classical detectors standardize the results by the platform σ (taken from the spec):

* the tabular two-sided CUSUM (Page 1954; reference value k and decision interval h in σ units),
  with the Brook–Evans Markov-chain average run length (:func:`cusum_average_run_length`);
* the EWMA chart (Roberts 1959) with the exact time-varying limits
  ``target ± L σ √(λ/(2−λ) (1 − (1−λ)^{2i}))``.

:func:`realignment_recommendation` combines the count rule of the thesis with the detectors and
returns a sentence a technician can act on.

The rooms: :mod:`~app.stats.control.detectors` (CUSUM, EWMA, the average run length),
:mod:`~app.stats.control.recommendation` (the rule over a whole series),
:mod:`~app.stats.control.incremental` (the detectors' state advanced result by result and the
rule on an epoch's sums, what the logbook serves) and ``_reasons`` (the rule's sentences, one
source for both forms). Every name is importable from here.

Examples
--------
>>> r = realignment_recommendation([1.0, -2.0, 0.5], 8.5)
>>> r.recommended, r.trigger, r.results_until_due
(False, 'none', 13)
"""

from app.stats.control.detectors import (
    CusumResult,
    EwmaResult,
    cusum,
    cusum_average_run_length,
    ewma,
)
from app.stats.control.incremental import (
    RealignmentDecision,
    ShiftDetectorState,
    WindowSums,
    advance_shift_detector,
    realignment_decision,
    shift_detector_start,
)
from app.stats.control.recommendation import Recommendation, realignment_recommendation

__all__ = [
    "CusumResult",
    "EwmaResult",
    "RealignmentDecision",
    "Recommendation",
    "ShiftDetectorState",
    "WindowSums",
    "advance_shift_detector",
    "cusum",
    "cusum_average_run_length",
    "ewma",
    "realignment_decision",
    "realignment_recommendation",
    "shift_detector_start",
]
