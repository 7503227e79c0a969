"""Procedure runs (DESIGN §8): start a run, take and enter measurements, decide steps, work the
bench from a step, abort, sign off, grade — the use cases the API and the step pages share.

A run is stored as its records (:mod:`app.db.runs`) and rebuilt by
:func:`app.procedures.run.replay` on every read: it resumes exactly where it was after a
restart. A write reads the run, checks the new record against the rebuilt state
(:meth:`~app.procedures.run.RunState.check`), computes what it needs (a bench reading, the
step's analysis) with no transaction open, then inserts the record in one short write
transaction at sequence *n + 1*. Two technicians on one run race on that sequence's unique
constraint: the second gets :class:`~app.services.errors.Stale` (409), and with
``expected_sequence`` a write on a run that has moved on since the client read it is refused
before anything is done.

A step's decision runs its analysis (:mod:`app.services.run_analyses`) on the open attempt's
values, takes the worst of its verdict and the measurements' own limits, and goes on as the step
says (continue, repeat, stop). A step that ``records`` to the logbook writes the analysis's
logbook entries in the same transaction as the decision, through the logbook's storage, with
the same checks as the logbook's own services.

Sign-offs bind the signer (password entered again), the meaning (``performed``, then
``reviewed`` by a supervisor), the time and the SHA-256 of the run's canonical content; a signed
run takes no more records (its state is final), and a correction is a new run that names it.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, cast

from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from app.db import benches as bench_store
from app.db import logbook as logbook_store
from app.db import runs as store
from app.db import sites as site_store
from app.db.models import Role
from app.db.run_models import ProcedureRun, RunRecordRow
from app.db.session import end_read, writing
from app.db.users import Principal, get_user_by_username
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
from app.procedures.spec import Measurement, Procedure, Step
from app.schemas.logbook import (
    BarrelAdjustment,
    GyrocompassResultCreate,
    LevelingAdjustment,
    RealignmentCreate,
    RunningAverageParams,
)
from app.schemas.runs import (
    ActionCreate,
    AnalysisPublic,
    AttemptPublic,
    DecisionCreate,
    FigurePublic,
    LimitsPublic,
    LogbookLinkPublic,
    MeasurementCreate,
    MeasurementPublic,
    MeasurementSpecPublic,
    ProcedureDetail,
    ProcedurePublic,
    RunAbort,
    RunCorrectionCreate,
    RunCreate,
    RunPublic,
    RunsPublic,
    RunSummaryPublic,
    SignoffCreate,
    SignoffPublic,
    StepPublic,
    StepRef,
    StepSpecPublic,
    SuggestionPublic,
)
from app.security import verify_password
from app.services import benches as bench_svc
from app.services.errors import Forbidden, Invalid, NotAllowedNow, NotFound, Stale
from app.services.run_analyses import Context, StepAnalysis, analyse
from app.sim.table import TABLE_MODELS

__all__ = [
    "abort_run",
    "bench_action",
    "correct_run",
    "decide_step",
    "get_run",
    "list_procedures",
    "list_runs",
    "procedure_detail",
    "run_content_sha256",
    "runs_writing",
    "sign_run",
    "start_run",
    "take_bench_readings",
    "take_measurement",
]


# --- the procedures ---------------------------------------------------------------------------


def _procedure(name: str) -> Procedure:
    try:
        return PROCEDURES[name]
    except KeyError:
        raise Invalid(
            f"procedure: no procedure {name!r}; there are {', '.join(PROCEDURES)}",
            field="procedure",
        ) from None


def _summary(p: Procedure) -> ProcedurePublic:
    return ProcedurePublic(
        name=p.name,
        title=p.title,
        summary=p.summary,
        thesis=p.thesis,
        needs_platform=p.needs_platform,
        needs_validated_platform=p.needs_validated_platform,
        steps=[StepRef(key=s.key, title=s.title) for s in p.steps],
    )


def list_procedures() -> list[ProcedurePublic]:
    """Every procedure (API.md: ``GET /api/v1/procedures``), in the order a site uses them."""
    return [_summary(p) for p in PROCEDURES.values()]


def _measurement_spec(m: Measurement) -> MeasurementSpecPublic:
    lim = m.limits
    return MeasurementSpecPublic(
        name=m.name,
        label=m.label,
        unit=m.unit,
        kind=m.kind,
        entry_low=m.entry_low,
        entry_high=m.entry_high,
        limits=None
        if lim is None
        else LimitsPublic(
            low=lim.low,
            high=lim.high,
            marginal_low=lim.marginal_low,
            marginal_high=lim.marginal_high,
            source=lim.source,
        ),
        bench_action=None if m.reading is None else m.reading.action,
        bench_params=None if m.reading is None else dict(m.reading.params),
        help=m.help,
    )


def step_spec(s: Step) -> StepSpecPublic:
    """A step's declaration as the API shows it."""
    return StepSpecPublic(
        key=s.key,
        title=s.title,
        what=s.what,
        why=s.why,
        thesis=s.thesis,
        actions=list(s.actions),
        measurements=[_measurement_spec(m) for m in s.measurements],
        analysis=s.analysis,
        repeat_until_pass=s.repeat_until_pass,
        max_attempts=s.max_attempts,
        role=s.role,
        records=s.records,
        per_platform=s.per_platform,
    )


def procedure_detail(name: str) -> ProcedureDetail:
    """One procedure with every step's declaration (``GET /api/v1/procedures/{name}``).

    Raises
    ------
    NotFound
        No such procedure.
    """
    p = PROCEDURES.get(name)
    if p is None:
        raise NotFound(f"no procedure {name!r}; there are {', '.join(PROCEDURES)}")
    return ProcedureDetail(**_summary(p).model_dump(), step_details=[step_spec(s) for s in p.steps])


# --- loading a run ----------------------------------------------------------------------------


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


# --- views ------------------------------------------------------------------------------------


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
    before: int | None = None
    if cursor is not None:
        try:
            before = int(cursor.removeprefix("r"))
            if not cursor.startswith("r") or before < 1:
                raise ValueError
        except ValueError:
            raise Invalid("cursor: not a runs listing's next_cursor", field="cursor") from None
    rows = store.list_runs(
        session,
        store.RunFilters(
            bench_id=bench_id, platform_serial=platform_serial, procedure=procedure, status=status
        ),
        before_id=before,
        limit=limit + 1,
    )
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
    return RunsPublic(data=data, next_cursor=f"r{data[-1].id}" if more and data else None)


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


# --- writes -----------------------------------------------------------------------------------


def start_run(session: Session, body: RunCreate, *, actor: Principal) -> RunPublic:
    """Start a run of a procedure on a bench (API.md: ``POST /api/v1/runs``).

    Raises
    ------
    Invalid
        Unknown procedure; a platform missing where the procedure needs one, or given where it
        needs none.
    NotFound
        No such bench.
    NotAllowedNow
        The procedure needs a validated platform and this one has not passed
        ``platform_validation`` on the bench.
    """
    procedure = _procedure(body.procedure)
    bench = bench_store.get_bench(session, body.bench_id)
    if bench is None:
        raise NotFound(f"no bench with id {body.bench_id}")
    serial = body.platform_serial
    model: str | None = None
    if procedure.needs_platform:
        if serial is None:
            raise Invalid(
                f"platform_serial: {procedure.title} works on one platform; name its serial",
                field="platform_serial",
            )
        models = logbook_store.models_mounted(session, body.bench_id, serial)
        shelf = bench_svc.bench_public(session, bench).model_dump()["shelf"] or []
        on_shelf = {str(u.get("serial")): str(u.get("model")) for u in shelf}
        if serial not in on_shelf and not models:
            raise Invalid(
                f"platform_serial: no unit {serial!r} on bench {body.bench_id}'s shelf; the "
                f"shelf holds {', '.join(sorted(on_shelf)) or 'none'}",
                field="platform_serial",
            )
        model = on_shelf.get(serial) or (models[0] if models else None)
        if procedure.needs_validated_platform and serial not in validated_serials(
            session, body.bench_id
        ):
            raise NotAllowedNow(
                f"platform {serial} has not passed platform validation on bench "
                f"{body.bench_id}: only a validated platform may align the table (VI.B); run "
                "platform_validation with it first"
            )
    elif serial is not None:
        raise Invalid(
            f"platform_serial: {procedure.title} works on the table, not one platform; leave it "
            "out",
            field="platform_serial",
        )
    with writing(session):
        run = store.insert_run(
            session,
            procedure=procedure.name,
            bench_id=body.bench_id,
            platform_serial=serial,
            platform_model=model,
            started_by=actor.username,
        )
        run_id = run.id
    return get_run(session, run_id)


def correct_run(
    session: Session, run_id: int, body: RunCorrectionCreate, *, actor: Principal
) -> RunPublic:
    """Start a new run that corrects signed run ``run_id`` (the signed run is never changed).

    Raises
    ------
    NotFound
        No such run.
    NotAllowedNow
        The run is not signed (an unsigned run is finished or aborted instead), or already
        has a correction.
    """
    loaded = _load(session, run_id)
    if not loaded.signed:
        raise NotAllowedNow(
            f"run {run_id} is not signed: go on with it, or abort it and start anew; only a "
            "signed run is corrected by a new one"
        )
    try:
        with writing(session):
            run = store.insert_run(
                session,
                procedure=loaded.run.procedure,
                bench_id=loaded.run.bench_id,
                platform_serial=loaded.run.platform_serial,
                platform_model=loaded.run.platform_model,
                started_by=actor.username,
                corrects_id=run_id,
                reason=body.reason,
            )
            new_id = run.id
    except IntegrityError:
        raise NotAllowedNow(f"run {run_id} already has a correction") from None
    return get_run(session, new_id)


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


def _parse_series(text: str, m: Measurement) -> dict[str, list[float]]:
    times: list[float] = []
    values: list[float] = []
    for number, line in enumerate(text.strip().splitlines(), start=1):
        if not line.strip():
            continue
        parts = [p for p in line.replace(";", ",").replace("\t", ",").split(",") if p.strip()]
        if len(parts) == 1:
            parts = line.split()
        try:
            t, v = (float(p) for p in parts)
        except ValueError:
            raise Invalid(
                f'series: line {number} is not "time_s, value" ({line.strip()[:40]!r})',
                field="series",
            ) from None
        if not (math.isfinite(t) and math.isfinite(v)):
            raise Invalid(f"series: line {number} has a number that is not finite", field="series")
        try:
            m.check_entry(v)
        except ValueError as exc:
            raise Invalid(f"series: line {number}: {exc}", field="series") from None
        if times and t <= times[-1]:
            raise Invalid(
                f"series: line {number}: times must increase ({t:g} s after {times[-1]:g} s)",
                field="series",
            )
        times.append(t)
        values.append(v)
    if len(times) < 3:
        raise Invalid("series: at least three “time_s, value” lines", field="series")
    out = {"time_s": times, "values": values}
    if m.reading is not None and m.reading.key:
        out[_series_value_key(m)] = values
    return out


def _series_value_key(m: Measurement) -> str:
    return "volts" if m.unit.strip() == "V" else "values"


def _series_from_reading(reading: Any) -> dict[str, Any]:
    if not isinstance(reading, Mapping):
        raise Invalid("the bench's reading is not a series")
    out = {k: (list(v) if isinstance(v, list | tuple) else v) for k, v in reading.items()}
    if "values" not in out:
        key = next((k for k, v in out.items() if k != "time_s" and isinstance(v, list)), None)
        if key is not None:
            out["values"] = out[key]
    return out


def _mounted_serial(bench: Any) -> str | None:
    platform = bench.public_state().get("platform") if bench is not None else None
    return None if not platform else platform.get("serial")


def take_measurement(
    session: Session, run_id: int, body: MeasurementCreate, *, actor: Principal
) -> RunPublic:
    """Record a measurement of the current step: read on the simulated bench, or typed.

    ``source="simulated"`` performs the measurement's bench action with its parameters and
    takes the reading (the bench event's sequence is kept with it); ``"entered"`` checks the
    typed value (or series) against the instrument's range.

    Raises
    ------
    NotFound
        No such run.
    Invalid
        Not the current step, no such measurement, a value outside its entry range, a
        simulated reading of a measurement the bench cannot give.
    NotAllowedNow
        The run has ended, or the bench is not in the state the reading needs.
    Stale
        ``expected_sequence`` stale, or another writer got there first.
    """
    loaded = _load(session, run_id)
    end_read(session)
    _check_fresh(loaded, body.expected_sequence)
    attempt = loaded.state.current_attempt or 0
    probe = MeasurementTaken(body.step, attempt, body.name, 0.0, body.source)
    _check(loaded, probe)
    step = loaded.procedure.step(body.step)
    m = step.measurement(body.name)
    data: dict[str, Any] = {}
    bench_sequence: int | None = None
    if body.source == "simulated":
        if m.reading is None:
            raise Invalid(
                f'source: {m.label} is not read on the simulated bench; type it (source "entered")',
                field="source",
            )
        applied = bench_svc.act(
            session,
            loaded.run.bench_id,
            action=m.reading.action,
            params=dict(m.reading.params),
            actor=actor.username,
            role=actor.role,
        )
        end_read(session)
        bench_sequence = applied.event.sequence
        value, data = _bench_value(m, applied)
    else:
        if m.kind == "series":
            if body.series is None:
                raise Invalid(
                    f'series: {m.label} is a strip chart: give "time_s, value" lines',
                    field="series",
                )
            data["series"] = _parse_series(body.series, m)
            value = float(len(data["series"]["time_s"]))
        else:
            if body.value is None:
                raise Invalid(
                    f"value: type {m.label} ({m.entry_low:g} to {m.entry_high:g} {m.unit})",
                    field="value",
                )
            try:
                value = m.check_entry(body.value)
            except ValueError as exc:
                raise Invalid(f"value: {exc}", field="value") from None
        if body.platform_serial is not None:
            data["platform_serial"] = body.platform_serial
        elif step.per_platform:
            raise Invalid(
                "platform_serial: each value of this step is one platform's: name its serial",
                field="platform_serial",
            )
    payload_data = _finite(data) if data else None
    record = MeasurementTaken(
        body.step, attempt, body.name, value, body.source, bench_sequence, payload_data
    )
    _insert(
        session,
        loaded,
        record,
        actor=actor.username,
        kind="measurement",
        step=body.step,
        attempt=attempt,
        name=body.name,
        value=value,
        source=body.source,
        bench_sequence=bench_sequence,
        payload={"data": payload_data} if payload_data else {},
    )
    return get_run(session, run_id)


def take_bench_readings(
    session: Session, run_id: int, step_key: str, *, expected_sequence: int | None, actor: Principal
) -> RunPublic:
    """Take every bench measurement of the current step still missing in its attempt, each
    distinct bench action done once (a scale factor position gives all its accelerometers from
    one performance), in the declared order (a table setting before the readings it affects).

    Raises
    ------
    As :func:`take_measurement`; ``Invalid`` when the step has nothing left to read on the
    bench.
    """
    loaded = _load(session, run_id)
    end_read(session)
    _check_fresh(loaded, expected_sequence)
    progress = loaded.state.current
    if progress is None:
        raise NotAllowedNow(f"run {run_id} is {loaded.state.status.replace('_', ' ')}")
    step = progress.step
    if step_key != step.key:
        raise Invalid(f"step: the run is on step {step.key!r}, not {step_key!r}", field="step")
    have = _values(loaded)
    todo = [m for m in step.measurements if m.reading is not None and m.name not in have]
    if not todo:
        raise Invalid(
            "step: every bench reading of this step is in; read one again with its own button",
            field="step",
        )
    attempt = loaded.state.current_attempt or 1
    taken: list[tuple[MeasurementTaken, dict[str, Any]]] = []
    done: dict[tuple[str, str], Any] = {}
    for m in todo:
        assert m.reading is not None
        key = (m.reading.action, store.dumps(dict(m.reading.params)))
        applied = done.get(key)
        if applied is None:
            applied = done[key] = bench_svc.act(
                session,
                loaded.run.bench_id,
                action=m.reading.action,
                params=dict(m.reading.params),
                actor=actor.username,
                role=actor.role,
            )
            end_read(session)
            # a later action may change what an earlier one read: read it again after it
            done = {k: v for k, v in done.items() if k == key}
        value, data = _bench_value(m, applied)
        record = MeasurementTaken(
            step.key, attempt, m.name, value, "simulated", applied.event.sequence, data or None
        )
        loaded.state.check(record)
        taken.append((record, data))
    sequence = loaded.sequence
    try:
        with writing(session):
            for record, data in taken:
                sequence += 1
                loaded.state.apply(record)
                store.insert_record(
                    session,
                    run_id=loaded.run.id,
                    sequence=sequence,
                    status_after=loaded.state.status,
                    verdict_after=loaded.state.verdict,
                    recorded_by=actor.username,
                    kind="measurement",
                    step=step.key,
                    attempt=attempt,
                    name=record.name,
                    value=record.value,
                    source="simulated",
                    bench_sequence=record.bench_sequence,
                    payload={"data": data} if data else {},
                )
    except IntegrityError:
        raise Stale(
            f"run {run_id} moved on while this was being recorded (another technician on the "
            "same run): nothing of yours was stored; reload the run and go on from where it is",
            current=sequence,
        ) from None
    return get_run(session, run_id)


def _bench_value(m: Measurement, applied: Any) -> tuple[float, dict[str, Any]]:
    """A measurement's value (and data) from a bench action's readings."""
    assert m.reading is not None
    data: dict[str, Any] = {}
    reading = applied.readings.get(m.reading.key)
    if m.kind == "series":
        data["series"] = _series_from_reading(reading)
        value = float(len(data["series"].get("values") or []))
    else:
        if not isinstance(reading, int | float) or isinstance(reading, bool):
            raise Invalid(f"the bench gave no number for {m.label}")
        value = float(reading)
    serial = _mounted_serial(applied.bench)
    if serial is not None:
        data["platform_serial"] = serial
    return value, cast(dict[str, Any], _finite(data))


def _logbook_writes(
    session: Session,
    loaded: _Loaded,
    step: Step,
    analysis: StepAnalysis | None,
    actor: Principal,
    source: str,
) -> Callable[[int], None] | None:
    """What the decision writes to the logbook (validated now, written in its transaction)."""
    if step.records is None or analysis is None or not analysis.logbook:
        return None
    bench_id = loaded.run.bench_id
    bodies: list[Any] = []
    for entry in analysis.logbook:
        fields = dict(entry)
        try:
            if step.records == "gyrocompass_result":
                fields.setdefault("source", source)
                bodies.append(GyrocompassResultCreate.model_validate(fields))
            elif step.records == "realignment":
                bodies.append(RealignmentCreate.model_validate(fields))
            elif fields.get("kind") == "leveling":
                bodies.append(LevelingAdjustment.model_validate(fields))
            else:
                bodies.append(BarrelAdjustment.model_validate(fields))
        except ValueError as exc:
            raise Invalid(f"the step's logbook record cannot be written: {exc}") from None
    if step.records == "realignment" and not actor.role.at_least(Role.supervisor):
        raise Forbidden("only a supervisor or admin may record a realignment")

    def write(sequence: int) -> None:
        from app.services.logbook.records import insert_logbook_record

        for body in bodies:
            kind, record_id = insert_logbook_record(session, bench_id, body, actor=actor.username)
            store.insert_link(
                session,
                run_id=loaded.run.id,
                sequence=sequence,
                kind=kind,
                record_id=record_id,
                actor=actor.username,
            )

    return write


def decide_step(
    session: Session, run_id: int, body: DecisionCreate, *, actor: Principal
) -> RunPublic:
    """Close the current step's attempt: its analysis, its verdict, how the run goes on.

    Raises
    ------
    NotFound
        No such run.
    Invalid
        Not the current step; a measurement still missing; readings the analysis cannot use.
    Forbidden
        A supervisor's step decided by a technician.
    NotAllowedNow, Stale
        As :func:`take_measurement`.
    """
    loaded = _load(session, run_id)
    _check_fresh(loaded, body.expected_sequence)
    progress = loaded.state.current
    if progress is None:
        raise NotAllowedNow(f"run {run_id} is {loaded.state.status.replace('_', ' ')}")
    step = progress.step
    if body.step != step.key:
        raise Invalid(f"step: the run is on step {step.key!r}, not {body.step!r}", field="step")
    if step.role == "supervisor" and not actor.role.at_least(Role.supervisor):
        raise Forbidden(f"step {step.title!r} is decided by a supervisor or admin")
    attempt = loaded.state.current_attempt or 1
    values = _values(loaded)
    missing = [m.label for m in step.measurements if m.name not in values]
    if missing:
        raise Invalid(f"step {step.key!r} still needs {', '.join(missing)}", field="step")
    analysis = None
    if step.analysis is not None:
        analysis = analyse(step.analysis, values, _context(session, loaded, step))
    end_read(session)
    verdict = loaded.state.attempt_verdict(analysis.verdict if analysis else None)
    outcome = step.outcome(verdict, attempt)
    results = _analysis_json(analysis) if analysis else {}
    sources = {
        v.source for v in (progress.attempts[-1].values.values() if progress.attempts else ())
    }
    then = _logbook_writes(
        session,
        loaded,
        step,
        analysis,
        actor,
        "entered" if "entered" in sources or not sources else "simulated",
    )
    record = StepDecided(step.key, attempt, verdict, outcome, results)
    _insert(
        session,
        loaded,
        record,
        actor=actor.username,
        then=then,
        kind="decision",
        step=step.key,
        attempt=attempt,
        verdict=verdict,
        outcome=outcome,
        payload=results,
    )
    return get_run(session, run_id)


def bench_action(
    session: Session, run_id: int, body: ActionCreate, *, actor: Principal
) -> tuple[dict[str, Any], RunPublic]:
    """Do one of the current step's bench actions (or one its analysis suggests) from the run.

    The action goes to the run's bench like any other (its event log keeps it); the run records
    nothing by it. Returns the action's readings and the run.

    Raises
    ------
    Invalid
        Not an action of the current step (the message lists those it offers), or a bad
        parameter.
    NotAllowedNow, Stale
        The run has ended or is signed; ``expected_sequence`` stale.
    """
    loaded = _load(session, run_id)
    end_read(session)
    _check_fresh(loaded, body.expected_sequence)
    progress = loaded.state.current
    if progress is None:
        raise NotAllowedNow(f"run {run_id} is {loaded.state.status.replace('_', ' ')}")
    offered = list(progress.step.actions)
    pending = _pending(loaded.state)
    for suggestion in pending[2] if pending is not None else []:
        if suggestion.get("action") not in offered:
            offered.append(str(suggestion.get("action")))
    if body.action not in offered:
        raise Invalid(
            f"action: step {progress.step.title!r} offers {', '.join(offered) or 'no bench actions'}"
            f", not {body.action!r}",
            field="action",
        )
    applied = bench_svc.act(
        session,
        loaded.run.bench_id,
        action=body.action,
        params=dict(body.params),
        actor=actor.username,
        role=actor.role,
    )
    return dict(applied.readings), get_run(session, run_id)


def abort_run(session: Session, run_id: int, body: RunAbort, *, actor: Principal) -> RunPublic:
    """Abandon a run, with the reason (it stays in the record, its measurements kept).

    Raises
    ------
    NotFound, NotAllowedNow, Stale
        As :func:`take_measurement`.
    """
    loaded = _load(session, run_id)
    end_read(session)
    _check_fresh(loaded, body.expected_sequence)
    record = RunAborted(body.reason)
    _check(loaded, record)
    _insert(session, loaded, record, actor=actor.username, kind="abort", reason=body.reason)
    return get_run(session, run_id)


def sign_run(
    session: Session, run_id: int, body: SignoffCreate, *, actor: Principal
) -> SignoffPublic:
    """Sign a completed run: ``performed`` (its technician) then ``reviewed`` (a supervisor).

    The password is checked again (a signature is the signer's own act). The signature binds
    the signer, the meaning, the time and :func:`run_content_sha256` of the run as signed.

    Raises
    ------
    NotFound
        No such run.
    NotAllowedNow
        The run is not completed; ``reviewed`` before ``performed``; that meaning already
        signed.
    Forbidden
        ``reviewed`` by a technician, or by the one who signed it performed.
    Unauthenticated-like Invalid
        A wrong password (422 naming ``password``).
    """
    loaded = _load(session, run_id)
    signoffs = store.signoffs_of(session, run_id)
    user = get_user_by_username(session, actor.username)
    end_read(session)
    if loaded.state.status != "completed":
        raise NotAllowedNow(
            f"run {run_id} is {loaded.state.status.replace('_', ' ')}: only a completed run is "
            "signed"
        )
    meanings = {s.meaning: s for s in signoffs}
    if body.meaning in meanings:
        raise NotAllowedNow(f"run {run_id} is already signed as {body.meaning}")
    if body.meaning == "reviewed":
        if "performed" not in meanings:
            raise NotAllowedNow(f"run {run_id} is reviewed after it is signed as performed")
        if not actor.role.at_least(Role.supervisor):
            raise Forbidden("a run is signed as reviewed by a supervisor or admin")
        if meanings["performed"].signer == actor.username:
            raise Forbidden("the reviewer must be another person than the one who performed it")
    if user is None or not user.is_active or not verify_password(user.password_hash, body.password):
        raise Invalid(
            "password: that is not your password; enter it again to sign", field="password"
        )
    digest = run_content_sha256(loaded.run, loaded.rows)
    try:
        with writing(session):
            row = store.insert_signoff(
                session,
                run_id=run_id,
                meaning=body.meaning,
                signer=actor.username,
                signer_name=actor.full_name,
                signer_role=actor.role.value,
                content_sha256=digest,
                records=loaded.sequence,
            )
            out = SignoffPublic.model_validate(row, from_attributes=True)
    except IntegrityError:
        raise NotAllowedNow(f"run {run_id} is already signed as {body.meaning}") from None
    return out
