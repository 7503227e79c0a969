"""The trainer's grade of a procedure run (DESIGN §8): its verdict against the bench's truth.

The supervisor's trainer view shows the hidden truth beside a run's results and this grade; the
API returns the same (``GET /api/v1/runs/{id}/grade``). The truth is the bench's now
(:func:`app.services.benches.truth`), graded against its specs by
:func:`app.services.grading.grade`; a run is graded on the rows its procedure deals with:

- **A**: the run passed and the truth passes;
- **B**: the run failed and the truth fails too (the fault was found, not fixed);
- **C**: the run failed while the truth passes (a false reject: work redone for nothing);
- **F**: the run passed while the truth fails — a false accept, the trainee who believed a
  table 7.6′ off was aligned;
- **incomplete**: the run has not completed.

``score`` is the fraction of the graded rows the truth passes.

The procedures that conclude on the table's azimuth (alignment, averaging, realignment) promise
an interval, not the facility's ±30″: the table's true error within the run's own 95 % half
interval about its estimate (what four platforms can promise is ±4 to 8′, VI.D). They are
graded on that promise, from the ``table_azimuth_estimate_arcmin`` and
``table_azimuth_half_interval_arcmin`` their last concluding step gives; without them, on the
floor an alignment by the platforms reaches (1′, VI.E).
"""

from __future__ import annotations

from sqlalchemy.orm import Session

from app.db.session import end_read
from app.schemas.runs import GradeItemPublic, RunGradePublic, RunPublic
from app.services import benches as bench_svc
from app.services import runs as runs_svc
from app.services.grading import GradeRow, grade

__all__ = ["RELEVANT", "grade_run"]

#: Which truth rows each procedure is graded on (by the start of the row's quantity).
RELEVANT: dict[str, tuple[str, ...]] = {
    "site_setup": (),
    "accelerometer_bias_nulling": ("North accelerometer", "East accelerometer", "Vertical acc"),
    "gyro_drift_trimming": ("North gyro", "East gyro", "Azimuth gyro"),
    "platform_validation": (
        "North acc",
        "East acc",
        "Vertical acc",
        "North gyro",
        "East gyro",
        "Azimuth gyro",
    ),
    "platform_acceptance_tests": (
        "North acc",
        "East acc",
        "Vertical acc",
        "North gyro",
        "East gyro",
        "Azimuth gyro",
    ),
    "table_leveling": ("Table level",),
    "table_azimuth_alignment": ("Table azimuth",),
    "multi_platform_averaging": ("Table azimuth",),
    "running_average_realignment": ("Table azimuth",),
}


def _unit_text(row: GradeRow) -> str:
    if row.value is None:
        return "not measurable"
    if row.unit == "g":
        return f"{row.value * 1e6:+.1f} µg".replace("-", "−")
    digits = 4 if row.unit == "°/h" else 2
    sep = " " if row.unit == "°/h" else ""
    return f"{row.value:+.{digits}f}{sep}{row.unit}".replace("-", "−")


def _limit_text(row: GradeRow) -> str:
    if row.unit == "g":
        return f"±{row.limit * 1e6:g} µg ({row.spec})"
    sep = " " if row.unit == "°/h" else ""
    return f"±{row.limit:g}{sep}{row.unit} ({row.spec})"


AZIMUTH_PROCEDURES = frozenset(
    {"table_azimuth_alignment", "multi_platform_averaging", "running_average_realignment"}
)


def _stated_interval(run: RunPublic) -> tuple[float, float] | None:
    """The run's last stated estimate of the table's azimuth error and its 95 % half interval."""
    found: tuple[float, float] | None = None
    for step in run.steps:
        for attempt in step.attempts:
            r = attempt.analysis.results if attempt.analysis is not None else {}
            e = r.get("table_azimuth_estimate_arcmin")
            h = r.get("table_azimuth_half_interval_arcmin")
            if isinstance(e, int | float) and isinstance(h, int | float):
                found = (float(e), float(h))
    return found


def _interval_item(
    run: RunPublic, truth_arcmin: float, stated: tuple[float, float]
) -> GradeItemPublic:
    e, h = stated
    inside = abs(truth_arcmin - e) <= h
    sign = lambda x: f"{x:+.2f}".replace("-", "−")  # noqa: E731
    return GradeItemPublic(
        item="Table azimuth within the run's stated interval",
        measured=f"run said {sign(e)}′ ± {h:.2f}′ (95 %) east of north",
        truth=f"{sign(truth_arcmin)}′ east of north",
        error=f"{sign(truth_arcmin - e)}′ from the run's estimate"
        + ("" if inside else ": outside the interval the run promised"),
        verdict_shown=run.verdict,
        verdict_true="pass" if inside else "fail",
        agrees=None if run.verdict is None else (run.verdict == "pass") == inside,
    )


def grade_run(session: Session, run_id: int) -> RunGradePublic:
    """Grade run ``run_id`` against its bench's hidden truth (supervisor and admin only: the
    route checks the role).

    Raises
    ------
    NotFound
        No such run.
    """
    run = runs_svc.get_run(session, run_id)
    record = bench_svc.get_bench(session, run.bench_id)
    truth = bench_svc.truth(session, record)
    end_read(session)
    prefixes = RELEVANT.get(run.procedure, ())
    rows = [
        r
        for r in grade(truth)
        if prefixes and r.quantity.startswith(prefixes) and r.verdict != "not_measurable"
    ]
    extra: list[GradeItemPublic] = []
    if run.procedure in AZIMUTH_PROCEDURES:
        stated = _stated_interval(run)
        azimuth = truth.get("table_azimuth_misalignment_arcmin")
        if stated is not None and isinstance(azimuth, int | float):
            rows = []
            extra = [_interval_item(run, float(azimuth), stated)]
        else:
            rows = [r for r in rows if "floor" in r.spec]
    shown = run.verdict
    items = [
        GradeItemPublic(
            item=r.quantity,
            measured=f"run verdict: {shown or '—'}",
            truth=f"{_unit_text(r)} against {_limit_text(r)}",
            error=r.meaning,
            verdict_shown=shown,
            verdict_true=r.verdict,
            agrees=None if shown is None else (shown == "pass") == (r.verdict == "pass"),
        )
        for r in rows
    ] + extra
    truth_pass = all(i.verdict_true == "pass" for i in items)
    score = sum(i.verdict_true == "pass" for i in items) / len(items) if items else None
    if run.status not in ("completed", "signed") or shown is None:
        letter, summary = "incomplete", "The run has not completed: nothing to grade yet."
    elif shown == "pass" and truth_pass:
        letter, summary = "A", "Passed, and the hidden truth agrees: the work is within spec."
    elif shown == "fail" and not truth_pass:
        letter, summary = "B", "Failed, and the truth agrees: the fault was found, not fixed."
    elif shown == "fail":
        letter, summary = "C", "Failed although the truth is within spec: a false reject."
    else:
        bad = ", ".join(i.item for i in items if i.verdict_true != "pass")
        letter, summary = "F", f"Passed although the truth is out of spec ({bad}): a false accept."
    return RunGradePublic(run_id=run_id, grade=letter, score=score, summary=summary, items=items)
