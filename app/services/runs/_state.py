"""A run loaded and rebuilt from its records, what its step's analysis may know (the context), the
analysis as stored, what the last decision asks for first, and the one write every record goes
through (checked against the run's state, inserted at sequence n + 1)."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any, cast

from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from app.db import benches as bench_store
from app.db import runs as store
from app.db import sites as site_store
from app.db.run_models import ProcedureRun, RunRecordRow
from app.db.session import writing
from app.procedures.catalog import PROCEDURES
from app.procedures.run import (
    MeasurementTaken,
    RunAborted,
    RunError,
    RunRecord,
    RunState,
    StepDecided,
    replay,
)
from app.procedures.spec import Procedure, Step
from app.schemas.logbook import (
    RunningAverageParams,
)
from app.services.errors import Invalid, NotAllowedNow, NotFound, Stale
from app.services.run_analyses import Context, StepAnalysis, analyse
from app.sim.table import TABLE_MODELS


def _record_of(row: RunRecordRow) -> RunRecord:
    payload = store.loads(row.payload)
    if row.kind == "measurement":
        return MeasurementTaken(
            row.step,
            row.attempt,
            row.name,
            float(row.value if row.value is not None else math.nan),
            cast(Any, row.source),
            row.bench_sequence,
            payload.get("data"),
        )
    if row.kind == "decision":
        return StepDecided(
            row.step, row.attempt, cast(Any, row.verdict), cast(Any, row.outcome), payload
        )
    return RunAborted(row.reason)


@dataclass
class _Loaded:
    run: ProcedureRun
    procedure: Procedure
    rows: list[RunRecordRow]
    state: RunState
    signed: bool
    reviewed: bool = False

    @property
    def sequence(self) -> int:
        return len(self.rows)


def _load(session: Session, run_id: int) -> _Loaded:
    run = store.get_run(session, run_id)
    if run is None:
        raise NotFound(f"no run with id {run_id}")
    procedure = PROCEDURES.get(run.procedure)
    if procedure is None:  # a procedure withdrawn from the catalog: its runs stay readable
        raise NotFound(f"run {run_id}'s procedure {run.procedure!r} is no longer offered")
    rows = store.records_of(session, run_id)
    state = replay(procedure, [_record_of(r) for r in rows])
    meanings = {s.meaning for s in store.signoffs_of(session, run_id)}
    return _Loaded(run, procedure, rows, state, "performed" in meanings, "reviewed" in meanings)


def _table_model(text: str) -> str:
    for key in TABLE_MODELS:
        if key in text:
            return key
    return next(iter(TABLE_MODELS))


class _Lazy(Mapping[str, Any]):
    """``ctx.extra``: each lookup made only when an analysis asks for it (then kept)."""

    def __init__(self, loaders: Mapping[str, Callable[[], Any]]) -> None:
        self._loaders = loaders
        self._values: dict[str, Any] = {}

    def __getitem__(self, key: str) -> Any:
        if key not in self._values:
            self._values[key] = self._loaders[key]()
        return self._values[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._loaders)

    def __len__(self) -> int:
        return len(self._loaders)


def validated_serials(session: Session, bench_id: int) -> list[str]:
    """The platforms whose newest completed ``platform_validation`` run on the bench passed."""
    rows = store.list_runs(
        session,
        store.RunFilters(bench_id=bench_id, procedure="platform_validation"),
        before_id=None,
        limit=1000,
    )
    verdicts: dict[str, str | None] = {}
    for run, last, _performed, _reviewed in rows:  # newest first: the first seen counts
        if run.platform_serial is None or run.platform_serial in verdicts:
            continue
        if last is not None and last.status_after == "completed":
            verdicts[run.platform_serial] = last.verdict_after
    return sorted(s for s, v in verdicts.items() if v == "pass")


def _context(session: Session, loaded: _Loaded, step: Step) -> Context:
    bench = bench_store.get_bench(session, loaded.run.bench_id)
    if bench is None:
        raise NotFound(f"no bench with id {loaded.run.bench_id}")
    site = site_store.get_site(session, bench.site_id) if bench.site_id is not None else None
    progress = next(p for p in loaded.state.steps if p.step.key == step.key)
    decided = [a for a in progress.attempts if a.decision is not None]
    open_attempt = (
        progress.attempts[-1]
        if progress.attempts and progress.attempts[-1].decision is None
        else None
    )
    earlier: dict[str, Mapping[str, Any]] = {}
    for p in loaded.state.steps:
        done = [a for a in p.attempts if a.decision is not None]
        if done and p.step.key != step.key:
            earlier[p.step.key] = _results_of(done[-1].decision.results)  # type: ignore[union-attr]
    bench_id = loaded.run.bench_id

    def running() -> dict[str, Any]:
        from app.services.logbook import running_average

        return running_average(session, bench_id, RunningAverageParams()).model_dump(mode="json")

    return Context(
        step=step.key,
        platform_model=loaded.run.platform_model,
        platform_serial=loaded.run.platform_serial,
        table_model=_table_model(site.table_model if site is not None else ""),
        latitude_deg=float(bench.latitude_deg),
        latitude_uncertainty_arcmin=float(site.latitude_uncertainty_arcmin) if site else 1.0,
        readout_device=str(bench.readout_device),
        previous=[_results_of(a.decision.results) for a in decided],  # type: ignore[union-attr]
        previous_values=[{k: v.value for k, v in a.values.items()} for a in decided],
        earlier=earlier,
        data={k: v.data for k, v in (open_attempt.values.items() if open_attempt else ())},
        extra=_Lazy(
            {
                "running_average": running,
                "validated_serials": lambda: validated_serials(session, bench_id),
                "platform_model": lambda: (
                    (site.platform_model if site is not None else "") or loaded.run.platform_model
                ),
            }
        ),
    )


def _results_of(stored: Mapping[str, Any]) -> dict[str, Any]:
    """An analysis's own ``results`` from a stored decision (which keeps figures and advice
    beside them)."""
    inner = stored.get("results")
    return dict(inner) if isinstance(inner, Mapping) else {}


def _finite(value: Any) -> Any:
    """``value`` as JSON can hold it: non-finite floats become null, mappings plain dicts."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {str(k): _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if hasattr(value, "item") and callable(value.item):  # a numpy scalar
        return _finite(value.item())
    return value


def _analysis_json(a: StepAnalysis) -> dict[str, Any]:
    return cast(
        dict[str, Any],
        _finite(
            {
                "verdict": a.verdict,
                "figures": [
                    {
                        "label": f.label,
                        "value": f.value,
                        "unit": f.unit,
                        "text": f.text,
                        "low": f.low,
                        "high": f.high,
                        "verdict": f.verdict,
                        "note": f.note,
                    }
                    for f in a.figures
                ],
                "advice": a.advice,
                "suggestions": [
                    {"action": s.action, "params": dict(s.params), "label": s.label}
                    for s in a.suggestions
                ],
                "results": dict(a.results),
            }
        ),
    )


def _pending(state: RunState) -> tuple[str, int, list[dict[str, Any]], str] | None:
    """What the last decision asks to be done before the current attempt's readings: the
    current step's failed attempt (a repeat), or, before any reading of a step, the step just
    finished (e.g. "turn the barrel by the mean", then confirm on north). (Its step key, the
    attempt number it came from, its suggestions and advice.)"""
    progress = state.current
    if progress is None:
        return None
    if (
        progress.attempts
        and progress.attempts[-1].decision is None
        and progress.attempts[-1].values
    ):
        return None  # readings taken since: the suggestion has been acted on
    decided = [a for a in progress.attempts if a.decision is not None]
    source = None
    if decided:
        if decided[-1].decision.outcome == "repeat":  # type: ignore[union-attr]
            source = (progress.step.key, decided[-1])
    else:
        index = state.steps.index(progress)
        if index > 0:
            before = [a for a in state.steps[index - 1].attempts if a.decision is not None]
            if before and before[-1].decision.outcome == "continue":  # type: ignore[union-attr]
                source = (state.steps[index - 1].step.key, before[-1])
    if source is None:
        return None
    key, attempt = source
    results = attempt.decision.results  # type: ignore[union-attr]
    suggestions = [dict(x) for x in results.get("suggestions", []) if isinstance(x, Mapping)]
    if not suggestions and not decided:
        return None
    return key, attempt.number, suggestions, str(results.get("advice", "")).strip()


def _values(loaded: _Loaded) -> dict[str, float]:
    progress = loaded.state.current
    if progress is None or not progress.attempts or progress.attempts[-1].decision is not None:
        return {}
    return {k: v.value for k, v in progress.attempts[-1].values.items()}


def _live(session: Session, loaded: _Loaded) -> tuple[StepAnalysis | None, str | None]:
    """The open attempt's analysis when its measurements are all in (and why not, else)."""
    progress = loaded.state.current
    if progress is None:
        return None, None
    step = progress.step
    values = _values(loaded)
    if step.analysis is None or any(m.name not in values for m in step.measurements):
        return None, None
    try:
        return analyse(step.analysis, values, _context(session, loaded, step)), None
    except Invalid as exc:
        return None, exc.message


def _check_fresh(loaded: _Loaded, expected: int | None) -> None:
    if loaded.signed:
        raise NotAllowedNow(
            f"run {loaded.run.id} is signed and never changes; a correction is a new run"
        )
    if expected is not None and expected != loaded.sequence:
        raise Stale(
            f"expected_sequence {expected} is stale: run {loaded.run.id} has {loaded.sequence} "
            "records now (someone else recorded on it meanwhile); reload the run and go on "
            "from where it is",
            current=loaded.sequence,
        )


def _check(loaded: _Loaded, record: RunRecord) -> None:
    try:
        loaded.state.check(record)
    except RunError as exc:
        text = str(exc)
        field = text.split(":", 1)[0] if ":" in text.split(" ", 1)[0] else None
        if loaded.state.status != "in_progress":
            raise NotAllowedNow(text) from None
        raise Invalid(text, field=field) from None


def _insert(
    session: Session,
    loaded: _Loaded,
    record: RunRecord,
    *,
    actor: str,
    then: Callable[[int], None] | None = None,
    **fields: Any,
) -> None:
    """Store ``record`` at the next sequence (and run ``then`` in the same transaction)."""
    state = loaded.state
    state.apply(record)  # the state after it: the stored status
    sequence = loaded.sequence + 1
    try:
        with writing(session):
            store.insert_record(
                session,
                run_id=loaded.run.id,
                sequence=sequence,
                status_after=state.status,
                verdict_after=state.verdict,
                recorded_by=actor,
                **fields,
            )
            if then is not None:
                then(sequence)
    except IntegrityError:
        raise Stale(
            f"run {loaded.run.id} moved on while this was being recorded (another technician "
            "on the same run): nothing of yours was stored; reload the run and go on from "
            "where it is",
            current=sequence,
        ) from None
