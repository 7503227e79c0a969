"""The run's other writes: start, correct a signed run, decide a step (with its logbook records),
a bench action from a step, abort, sign."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from app.db import benches as bench_store
from app.db import logbook as logbook_store
from app.db import runs as store
from app.db.models import Role
from app.db.session import end_read, writing
from app.db.users import Principal, get_user_by_username
from app.procedures.catalog import PROCEDURES
from app.procedures.run import (
    RunAborted,
    StepDecided,
)
from app.procedures.spec import Step
from app.schemas.logbook import (
    BarrelAdjustment,
    GyrocompassResultCreate,
    LevelingAdjustment,
    RealignmentCreate,
)
from app.schemas.runs import (
    ActionCreate,
    DecisionCreate,
    RunAbort,
    RunCorrectionCreate,
    RunCreate,
    RunPublic,
    SignoffCreate,
    SignoffPublic,
)
from app.security import verify_password
from app.services import benches as bench_svc
from app.services.errors import Forbidden, Invalid, NotAllowedNow, NotFound
from app.services.run_analyses import StepAnalysis, analyse
from app.services.runs._state import (
    _analysis_json,
    _check,
    _check_fresh,
    _context,
    _insert,
    _load,
    _Loaded,
    _pending,
    _values,
    validated_serials,
)
from app.services.runs.catalog import (
    _procedure,
)
from app.services.runs.views import (
    get_run,
    run_content_sha256,
)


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
                f"“{PROCEDURES['platform_validation'].title}” with it first"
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
