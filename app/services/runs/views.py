"""A run as the API and the pages show it (with its live analysis and the next thing to do), and the
listings of runs."""

from __future__ import annotations

import dataclasses
import hashlib
from collections.abc import Mapping, Sequence
from typing import Any, cast

from sqlalchemy.orm import Session

from app.db import runs as store
from app.db.run_models import ProcedureRun, RunRecordRow
from app.db.session import end_read
from app.procedures.catalog import PROCEDURES
from app.procedures.run import (
    MeasurementTaken,
)
from app.procedures.spec import Procedure, Step
from app.schemas.runs import (
    AnalysisPublic,
    AttemptPublic,
    FigurePublic,
    LogbookLinkPublic,
    MeasurementPublic,
    RunPublic,
    RunsPublic,
    RunSummaryPublic,
    SignoffPublic,
    StepPublic,
    SuggestionPublic,
)
from app.services import cursors
from app.services.errors import NotFound
from app.services.run_analyses import StepAnalysis
from app.services.runs._state import (
    _analysis_json,
    _live,
    _load,
    _Loaded,
    _pending,
    _values,
)


def run_content_sha256(run: ProcedureRun, rows: Sequence[RunRecordRow]) -> str:
    """SHA-256 of a run's canonical content: the run and every record, as the audit chains them.

    What a sign-off binds: any change to a record (or one more) changes it.
    """
    content = {
        "run": store.canonical_run(run),
        "records": [store.canonical_record(r) for r in rows],
    }
    return hashlib.sha256(store.dumps(content).encode()).hexdigest()


def _status(loaded: _Loaded) -> str:
    if loaded.signed:
        return "signed"
    return loaded.state.status


def _next_text(loaded: _Loaded, live: StepAnalysis | None, live_error: str | None) -> str:
    state = loaded.state
    if loaded.signed:
        if not loaded.reviewed:
            return (
                "Signed as performed. A supervisor (another person) signs it as reviewed next; "
                "it no longer changes (a correction is a new run that names this one)."
            )
        return "Signed and reviewed: nothing more to do. A correction is a new run that names it."
    if state.status == "aborted":
        return f"Aborted ({state.abort_reason}). Start a new run to do it again."
    if state.status == "completed":
        sign = "Sign it as performed (your password again); a supervisor then signs it as reviewed."
        if state.verdict == "pass":
            return f"The run passed. {sign}"
        stopped = next((p for p in state.steps if p.status == "stopped"), None)
        advice = ""
        if stopped is not None and stopped.attempts and stopped.attempts[-1].decision:
            advice = str(stopped.attempts[-1].decision.results.get("advice", "")).strip()
        where = f" at “{stopped.step.title}”" if stopped is not None else ""
        return f"The run failed{where}. {advice + ' ' if advice else ''}{sign}"
    progress = state.current
    assert progress is not None
    step = progress.step
    values = _values(loaded)
    missing = [m for m in step.measurements if m.name not in values]
    pending = _pending(state)
    if pending is not None:
        _key, _number, suggestions, advice = pending
        labels = [str(x.get("label", "")) for x in suggestions if x.get("label")]
        attempt = state.current_attempt or 1
        again = (
            f"then take attempt {attempt}'s readings" if attempt > 1 else "then take its readings"
        )
        if labels:
            return f"Step “{step.title}”: first {'; '.join(_lower(x) for x in labels)}; {again}."
        if advice:
            return f"Step “{step.title}”: {advice} Then take attempt {attempt}'s readings."
    if missing:
        m = missing[0]
        how = "take it on the bench" if m.reading is not None else "type it from the instrument"
        return f"Step “{step.title}”: record {m.label} ({how})."
    if live_error:
        return (
            f"Step “{step.title}”: the readings cannot be analysed ({live_error}); take them again."
        )
    if not step.measurements and step.analysis is None:
        return f"Step “{step.title}”: do it, then mark it done."
    if live is not None and live.verdict == "fail":
        attempt = state.current_attempt or 1
        if step.outcome("fail", attempt) == "repeat":
            return (
                f"Step “{step.title}”: not within the limit yet. Record this attempt; the page "
                "then gives what to adjust before the next one."
            )
        return f"Step “{step.title}”: outside the limit. Record this attempt: the run stops failed."
    if live is not None and live.advice:
        return f"Step “{step.title}”: {live.advice} Record this attempt to go on."
    return f"Step “{step.title}”: every reading is in; record this attempt."


def _lower(text: str) -> str:
    return text[:1].lower() + text[1:]


def _measurement_public(
    step: Step, taken: MeasurementTaken, row: RunRecordRow
) -> MeasurementPublic:
    m = step.measurement(taken.name)
    lim = m.limits
    data = taken.data or {}
    return MeasurementPublic(
        name=m.name,
        label=m.label,
        kind=m.kind,
        value=taken.value,
        unit=m.unit,
        low=None if lim is None else lim.low,
        high=None if lim is None else lim.high,
        verdict=None if lim is None else lim.verdict(taken.value),
        source=taken.source,
        bench_sequence=taken.bench_sequence,
        platform_serial=data.get("platform_serial") if isinstance(data, Mapping) else None,
        sequence=row.sequence,
        recorded_at=row.recorded_at,
        recorded_by=row.recorded_by,
    )


def _analysis_public(results: Mapping[str, Any]) -> AnalysisPublic | None:
    if "figures" not in results:
        return None
    return AnalysisPublic(
        verdict=results.get("verdict"),
        figures=[FigurePublic(**f) for f in results.get("figures", [])],
        advice=str(results.get("advice", "")),
        suggestions=[SuggestionPublic(**s) for s in results.get("suggestions", [])],
        results=dict(results.get("results", {})),
    )


def _view(session: Session, loaded: _Loaded) -> RunPublic:
    by_key: dict[tuple[str, int, str], RunRecordRow] = {}
    decisions: dict[tuple[str, int], RunRecordRow] = {}
    for r in loaded.rows:
        if r.kind == "measurement":
            by_key[(r.step, r.attempt, r.name)] = r
        elif r.kind == "decision":
            decisions[(r.step, r.attempt)] = r
    steps: list[StepPublic] = []
    for progress in loaded.state.steps:
        attempts: list[AttemptPublic] = []
        for a in progress.attempts:
            ms = [
                _measurement_public(progress.step, t, by_key[(progress.step.key, a.number, n)])
                for n, t in a.values.items()
            ]
            d = decisions.get((progress.step.key, a.number))
            attempts.append(
                AttemptPublic(
                    number=a.number,
                    measurements=ms,
                    verdict=a.decision.verdict if a.decision else None,
                    outcome=a.decision.outcome if a.decision else None,
                    analysis=_analysis_public(a.decision.results) if a.decision else None,
                    decided_at=d.recorded_at if d else None,
                    decided_by=d.recorded_by if d else None,
                )
            )
        steps.append(
            StepPublic(
                key=progress.step.key,
                title=progress.step.title,
                status=progress.status,
                verdict=progress.verdict,
                measurements=attempts[-1].measurements if attempts else [],
                attempts=attempts,
            )
        )
    live, live_error = _live(session, loaded)
    current = loaded.state.current
    signoffs = store.signoffs_of(session, loaded.run.id)
    corrected_by = store.correction_of(session, loaded.run.id)
    run = loaded.run
    return RunPublic(
        id=run.id,
        procedure=run.procedure,
        title=loaded.procedure.title,
        bench_id=run.bench_id,
        platform_serial=run.platform_serial,
        platform_model=run.platform_model,
        status=cast(Any, _status(loaded)),
        current_step=None if current is None else current.step.key,
        current_attempt=loaded.state.current_attempt,
        verdict=loaded.state.verdict,
        sequence=loaded.sequence,
        steps=steps,
        live=None if live is None else _analysis_public(_analysis_json(live)),
        suggestions=[SuggestionPublic(**x) for x in (_pending(loaded.state) or ("", 0, [], ""))[2]],
        next=_next_text(loaded, live, live_error),
        abort_reason=loaded.state.abort_reason,
        signoffs=[SignoffPublic.model_validate(s, from_attributes=True) for s in signoffs],
        content_sha256=run_content_sha256(run, loaded.rows),
        logbook=[
            LogbookLinkPublic(kind=link.kind, record_id=link.record_id, sequence=link.sequence)
            for link in store.links_of(session, run.id)
        ],
        corrects_id=run.corrects_id,
        corrected_by=corrected_by,
        reason=run.reason,
        started_at=run.started_at,
        started_by=run.started_by,
    )


def get_run(session: Session, run_id: int) -> RunPublic:
    """A run as it stands (API.md: ``GET /api/v1/runs/{id}``).

    Raises
    ------
    NotFound
        No such run.
    """
    view = _view(session, _load(session, run_id))
    end_read(session)
    return view


#: What a run's view depends on, as stored now (``app.db.runs.run_stamp``: the audit chain's
#: head and the run's bench's stamp). Equal stamps, equal views: every audited write advances
#: the head, every bench event the bench's stamp.
RunStamp = tuple[Any, ...]


async def run_stamp_async(session: Session, run_id: int) -> RunStamp:
    """The run's stamp as stored now: one indexed query awaited on the event loop (never
    blocking it on a round trip), and the read ends.

    What a cached render of the run's page checks first, so no reader is answered from a view
    older than the database's (another process may have recorded meanwhile).

    Raises
    ------
    NotFound
        No such run.
    """
    return _found(run_id, await store.run_stamp_async(session, run_id), session)


def _found(run_id: int, stamp: RunStamp | None, session: Session) -> RunStamp:
    end_read(session)
    if stamp is None:
        raise NotFound(f"no run with id {run_id}")
    return stamp


def runs_writing(session: Session, kind: str, record_id: int) -> list[int]:
    """The runs whose decisions wrote logbook record ``(kind, record_id)`` (its report's link)."""
    ids = store.runs_linking(session, kind, record_id)
    end_read(session)
    return ids


def list_runs(
    session: Session,
    *,
    bench_id: int | None = None,
    platform_serial: str | None = None,
    procedure: str | None = None,
    status: str | None = None,
    cursor: str | None = None,
    limit: int = 100,
) -> RunsPublic:
    """Runs newest first (API.md: ``GET /api/v1/runs?bench_id=&platform_serial=&procedure=&status=``).

    ``cursor`` is the previous page's ``next_cursor``.

    Raises
    ------
    Invalid
        A cursor that is not one of this listing's.
    """
    filters = store.RunFilters(
        bench_id=bench_id, platform_serial=platform_serial, procedure=procedure, status=status
    )
    listing_filters = dataclasses.asdict(filters)
    before = None if cursor is None else cursors.decode(cursor, "runs", listing_filters)
    rows = store.list_runs(session, filters, before_id=before, limit=limit + 1)
    end_read(session)
    data = []
    for run, last, performed, _reviewed in rows[:limit]:
        proc = PROCEDURES.get(run.procedure)
        status_now = "signed" if performed else (last.status_after if last else "in_progress")
        data.append(
            RunSummaryPublic(
                id=run.id,
                procedure=run.procedure,
                title=proc.title if proc else run.procedure,
                bench_id=run.bench_id,
                platform_serial=run.platform_serial,
                status=cast(Any, status_now),
                verdict=cast(Any, last.verdict_after if last else None),
                current_step=_current_step_of(proc, last),
                sequence=last.sequence if last else 0,
                started_at=run.started_at,
                started_by=run.started_by,
                updated_at=last.recorded_at if last else run.started_at,
            )
        )
    more = len(rows) > limit
    after = cursors.encode("runs", listing_filters, data[-1].id) if more and data else None
    return RunsPublic(data=data, next_cursor=after)


def _current_step_of(proc: Procedure | None, last: RunRecordRow | None) -> str | None:
    if proc is None:
        return None
    if last is None:
        return proc.steps[0].key
    if last.status_after != "in_progress":
        return None
    if last.kind == "decision" and last.outcome == "continue":
        i = proc.index(last.step) if last.step in [s.key for s in proc.steps] else -1
        return proc.steps[i + 1].key if 0 <= i < len(proc.steps) - 1 else None
    return last.step
