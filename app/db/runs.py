"""Rows and queries of procedure runs (DESIGN.md §8, §9): runs, records, sign-offs, links.

Append-only: every function here inserts or reads. Each insert appends an audit entry whose
content is ``canonical_<record>(row)`` of the stored row, so the verifier recomputes it from the
row itself. A record's ``sequence`` is unique per run: of two writers that read the same run,
the second's insert fails on the constraint (:func:`insert_record` raises ``IntegrityError``,
the service's conflict).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from sqlalchemy import Select, and_, bindparam, func, select
from sqlalchemy.orm import Session, aliased

from app.db.audit import add_record, iso, register_audited
from app.db.base import utcnow
from app.db.bench_models import BenchRecord
from app.db.benches import audited_stamp_select
from app.db.lookups import Lookup
from app.db.run_models import ProcedureRun, RunLogbookLink, RunRecordRow, RunSignoff

__all__ = [
    "RunFilters",
    "canonical_link",
    "canonical_record",
    "canonical_run",
    "canonical_signoff",
    "correction_of",
    "dumps",
    "get_run",
    "insert_link",
    "insert_record",
    "insert_run",
    "insert_signoff",
    "links_of",
    "list_runs",
    "loads",
    "records_of",
    "run_stamp",
    "run_stamp_async",
    "runs_linking",
    "signoffs_of",
]


def dumps(value: Any) -> str:
    """Canonical JSON text (sorted keys, no spaces): what a payload is stored and hashed as."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def loads(text: str) -> dict[str, Any]:
    """A stored payload back as a mapping (``{}`` for an empty one)."""
    value = json.loads(text) if text else {}
    return value if isinstance(value, dict) else {}


#: What everything shown of a run depends on, in one indexed lookup: the audit chain's head
#: (every audited write — the run's records, sign-offs and logbook links, a correcting run, the
#: logbook results, exclusions and epochs a live analysis reads, a site's edit, a user's role —
#: advances it in its own transaction) and the run's bench's stamp (its events and row fields,
#: ``app.db.benches.STAMP_COLUMNS``). No row: no such run.
_RUN_STAMP = Lookup(
    audited_stamp_select()
    .join(ProcedureRun, ProcedureRun.bench_id == BenchRecord.id)
    .where(ProcedureRun.id == bindparam("run_id"))
)


def run_stamp(session: Session, run_id: int) -> tuple[Any, ...] | None:
    """The run's stamp (see ``_RUN_STAMP``), or None if no such run: at the driver's cost."""
    return _RUN_STAMP.one_or_none(session, {"run_id": run_id})


async def run_stamp_async(session: Session, run_id: int) -> tuple[Any, ...] | None:
    """:func:`run_stamp` for the event loop (``Lookup.one_or_none_async``)."""
    return await _RUN_STAMP.one_or_none_async(session, {"run_id": run_id})


def canonical_run(row: ProcedureRun) -> dict[str, Any]:
    """The audited content of a run: every stored column."""
    return {
        "id": row.id,
        "procedure": row.procedure,
        "bench_id": row.bench_id,
        "platform_serial": row.platform_serial,
        "platform_model": row.platform_model,
        "corrects_id": row.corrects_id,
        "reason": row.reason,
        "started_at": iso(row.started_at),
        "started_by": row.started_by,
    }


def canonical_record(row: RunRecordRow) -> dict[str, Any]:
    """The audited content of a run record: every stored column (the payload as its text)."""
    return {
        "id": row.id,
        "run_id": row.run_id,
        "sequence": row.sequence,
        "kind": row.kind,
        "step": row.step,
        "attempt": row.attempt,
        "name": row.name,
        "value": row.value,
        "source": row.source,
        "bench_sequence": row.bench_sequence,
        "verdict": row.verdict,
        "outcome": row.outcome,
        "reason": row.reason,
        "payload": row.payload,
        "status_after": row.status_after,
        "verdict_after": row.verdict_after,
        "recorded_at": iso(row.recorded_at),
        "recorded_by": row.recorded_by,
    }


def canonical_signoff(row: RunSignoff) -> dict[str, Any]:
    """The audited content of a sign-off: every stored column."""
    return {
        "id": row.id,
        "run_id": row.run_id,
        "meaning": row.meaning,
        "signer": row.signer,
        "signer_name": row.signer_name,
        "signer_role": row.signer_role,
        "content_sha256": row.content_sha256,
        "records": row.records,
        "signed_at": iso(row.signed_at),
    }


def canonical_link(row: RunLogbookLink) -> dict[str, Any]:
    """The audited content of a run's logbook link."""
    return {
        "id": row.id,
        "run_id": row.run_id,
        "sequence": row.sequence,
        "kind": row.kind,
        "record_id": row.record_id,
    }


AUDITED: dict[str, tuple[type[Any], Callable[[Any], dict[str, Any]]]] = {
    "procedure_runs": (ProcedureRun, canonical_run),
    "run_records": (RunRecordRow, canonical_record),
    "run_signoffs": (RunSignoff, canonical_signoff),
    "run_logbook_links": (RunLogbookLink, canonical_link),
}
for _entity, (_model, _canonical) in AUDITED.items():
    register_audited(_entity, _model, _canonical)


# --- writes -----------------------------------------------------------------------------------


def insert_run(
    session: Session,
    *,
    procedure: str,
    bench_id: int,
    platform_serial: str | None,
    platform_model: str | None,
    started_by: str,
    corrects_id: int | None = None,
    reason: str = "",
) -> ProcedureRun:
    """Insert a run with its audit entry (in the caller's write transaction)."""
    row = ProcedureRun(
        procedure=procedure,
        bench_id=bench_id,
        platform_serial=platform_serial,
        platform_model=platform_model,
        corrects_id=corrects_id,
        reason=reason,
        started_at=utcnow(),
        started_by=started_by,
    )
    add_record(
        session,
        actor=started_by,
        action="run.correct" if corrects_id else "run.start",
        entity="procedure_runs",
        record=row,
    )
    return row


def insert_record(session: Session, **fields: Any) -> RunRecordRow:
    """Insert one run record with its audit entry; ``IntegrityError`` when its sequence is taken.

    ``fields`` are :class:`~app.db.run_models.RunRecordRow`'s columns; ``payload`` may be a
    mapping (stored as canonical JSON).
    """
    payload = fields.pop("payload", {})
    row = RunRecordRow(
        payload=payload if isinstance(payload, str) else dumps(payload),
        recorded_at=utcnow(),
        **fields,
    )
    add_record(
        session,
        actor=row.recorded_by,
        action=f"run.{row.kind}",
        entity="run_records",
        record=row,
    )
    return row


def insert_signoff(
    session: Session,
    *,
    run_id: int,
    meaning: str,
    signer: str,
    signer_name: str,
    signer_role: str,
    content_sha256: str,
    records: int,
) -> RunSignoff:
    """Insert a sign-off with its audit entry; ``IntegrityError`` when that meaning is signed."""
    row = RunSignoff(
        run_id=run_id,
        meaning=meaning,
        signer=signer,
        signer_name=signer_name,
        signer_role=signer_role,
        content_sha256=content_sha256,
        records=records,
        signed_at=utcnow(),
    )
    add_record(
        session, actor=signer, action=f"run.sign.{meaning}", entity="run_signoffs", record=row
    )
    return row


def insert_link(
    session: Session, *, run_id: int, sequence: int, kind: str, record_id: int, actor: str
) -> RunLogbookLink:
    """Link a logbook record to the run record that wrote it (audited)."""
    row = RunLogbookLink(run_id=run_id, sequence=sequence, kind=kind, record_id=record_id)
    add_record(session, actor=actor, action="run.link", entity="run_logbook_links", record=row)
    return row


# --- reads ------------------------------------------------------------------------------------


def get_run(session: Session, run_id: int) -> ProcedureRun | None:
    """The run ``run_id`` (None when there is none)."""
    return session.get(ProcedureRun, run_id)


def records_of(session: Session, run_id: int) -> list[RunRecordRow]:
    """A run's records in order."""
    return list(
        session.execute(
            select(RunRecordRow)
            .where(RunRecordRow.run_id == run_id)
            .order_by(RunRecordRow.sequence)
        ).scalars()
    )


def signoffs_of(session: Session, run_id: int) -> list[RunSignoff]:
    """A run's sign-offs, oldest first."""
    return list(
        session.execute(
            select(RunSignoff).where(RunSignoff.run_id == run_id).order_by(RunSignoff.id)
        ).scalars()
    )


def links_of(session: Session, run_id: int) -> list[RunLogbookLink]:
    """The logbook records a run wrote, in order."""
    return list(
        session.execute(
            select(RunLogbookLink)
            .where(RunLogbookLink.run_id == run_id)
            .order_by(RunLogbookLink.id)
        ).scalars()
    )


def runs_linking(session: Session, kind: str, record_id: int) -> list[int]:
    """The runs that wrote logbook record ``(kind, record_id)``."""
    return list(
        session.execute(
            select(RunLogbookLink.run_id).where(
                RunLogbookLink.kind == kind, RunLogbookLink.record_id == record_id
            )
        ).scalars()
    )


@dataclass(frozen=True)
class RunFilters:
    """A runs listing's filters (None: any)."""

    bench_id: int | None = None
    platform_serial: str | None = None
    procedure: str | None = None
    status: str | None = None
    corrects_id: int | None = None


def _last_sequence() -> Any:
    """Each run's newest record sequence: a correlated subquery, one index probe on the unique
    ``(run_id, sequence)`` per run listed, so a listing's cost does not grow with history."""
    return (
        select(func.max(RunRecordRow.sequence))
        .where(RunRecordRow.run_id == ProcedureRun.id)
        .correlate(ProcedureRun)
        .scalar_subquery()
    )


def list_runs(
    session: Session, filters: RunFilters, *, before_id: int | None, limit: int
) -> list[tuple[ProcedureRun, RunRecordRow | None, bool, bool]]:
    """Runs newest first with their last record and whether each is signed performed/reviewed.

    ``status`` is ``in_progress`` (no record yet, or the last says so), ``completed``,
    ``aborted`` (the last record's ``status_after``) or ``signed`` (a ``performed`` sign-off).
    """
    record = aliased(RunRecordRow)
    performed = aliased(RunSignoff)
    reviewed = aliased(RunSignoff)
    query: Select[Any] = (
        select(ProcedureRun, record, performed.id, reviewed.id)
        .select_from(ProcedureRun)
        .outerjoin(
            record, and_(record.run_id == ProcedureRun.id, record.sequence == _last_sequence())
        )
        .outerjoin(
            performed, and_(performed.run_id == ProcedureRun.id, performed.meaning == "performed")
        )
        .outerjoin(
            reviewed, and_(reviewed.run_id == ProcedureRun.id, reviewed.meaning == "reviewed")
        )
    )
    if filters.bench_id is not None:
        query = query.where(ProcedureRun.bench_id == filters.bench_id)
    if filters.platform_serial is not None:
        query = query.where(ProcedureRun.platform_serial == filters.platform_serial)
    if filters.procedure is not None:
        query = query.where(ProcedureRun.procedure == filters.procedure)
    if filters.corrects_id is not None:
        query = query.where(ProcedureRun.corrects_id == filters.corrects_id)
    if filters.status == "signed":
        query = query.where(performed.id.is_not(None))
    elif filters.status == "in_progress":
        query = query.where(
            performed.id.is_(None),
            (record.id.is_(None)) | (record.status_after == "in_progress"),
        )
    elif filters.status is not None:
        query = query.where(performed.id.is_(None), record.status_after == filters.status)
    if before_id is not None:
        query = query.where(ProcedureRun.id < before_id)
    rows = session.execute(query.order_by(ProcedureRun.id.desc()).limit(limit)).all()
    return [(r[0], r[1], r[2] is not None, r[3] is not None) for r in rows]


def correction_of(session: Session, run_id: int) -> int | None:
    """The run that corrects ``run_id`` (None when none does); one index probe."""
    return session.execute(
        select(ProcedureRun.id).where(ProcedureRun.corrects_id == run_id)
    ).scalar_one_or_none()
