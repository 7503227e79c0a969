"""Rows and queries of benches: the bench record, its append-only event log, snapshots, shelf.

No use case lives here (that is ``app/services/benches.py``): these functions read rows, or
write the rows a service hands them inside the service's ``writing`` transaction.

Integrity of the event log: ``(bench_id, sequence)`` is unique, and the bench row's
``last_sequence`` is advanced by a compare-and-set (:func:`claim_next_sequence`), so two
writers — threads or server processes — can never both store sequence *n*. Each event carries
a chain hash over the whole history before it (:func:`next_chain_hash`), so a cached state is
used only for exactly the history it was built from.
"""

from __future__ import annotations

import hashlib
import json
import typing
from collections.abc import Iterable, Mapping
from dataclasses import asdict
from typing import Any

from sqlalchemy import Select, Table, and_, bindparam, func, insert, literal_column, select, update
from sqlalchemy.orm import Session

from app.db.audit import append_record, canonical_json, register_audited
from app.db.base import utcnow
from app.db.bench_models import BenchEvent, BenchRecord, BenchSnapshot, PlatformRecord
from app.db.lookups import Lookup
from app.db.models import AuditHead
from app.sim import BenchConfig
from app.sim.shelf import DEFAULT_SHELF_SIZE

__all__ = [
    "SNAPSHOT_EVERY",
    "STAMP_COLUMNS",
    "bench_config",
    "bench_stamp",
    "bench_stamp_async",
    "chain_hash_at",
    "claim_next_sequence",
    "count_events",
    "genesis_hash",
    "get_bench",
    "insert_bench",
    "insert_event",
    "insert_snapshot",
    "last_event",
    "latest_events_by_bench",
    "latest_events_of",
    "latest_snapshot",
    "list_benches",
    "list_events",
    "list_platforms",
    "lock_bench",
    "next_chain_hash",
    "recent_events",
    "register_platform",
]

#: A snapshot is stored after every this many events.
SNAPSHOT_EVERY = 50


def bench_config(record: BenchRecord) -> BenchConfig:
    """The simulation configuration stored with a bench."""
    return BenchConfig(
        latitude_deg=record.latitude_deg,
        seed=record.seed,
        readout_device=record.readout_device,
        earth_preset=record.earth_preset,
        shelf_size=record.shelf_size,
        shelf_one_of_each_fault=bool(record.shelf_one_of_each_fault),
    )


def genesis_hash(config: BenchConfig) -> str:
    """The chain hash before any event: it covers the bench's configuration."""
    return _sha(canonical_json(asdict(config)))


def next_chain_hash(prev: str, action: str, params_json: str) -> str:
    """The chain hash of an event: sha256(previous chain hash | action | params)."""
    return _sha(f"{prev}|{action}|{params_json}")


def get_bench(session: Session, bench_id: int, *, refresh: bool = False) -> BenchRecord | None:
    """The bench row; ``refresh`` overwrites what the session holds with what is stored."""
    return session.get(BenchRecord, bench_id, populate_existing=refresh)


#: The bench row's columns that everything shown of a bench depends on besides its events:
#: all of them — ``last_sequence`` (advanced by every event, in the event's transaction) and the
#: row's own fields (a reused id or a renamed bench changes them; a column added later joins by
#: itself). Equal stamps, equal views.
STAMP_COLUMNS = tuple(BenchRecord.__table__.columns)
_STAMP_CHECK = Lookup(select(*STAMP_COLUMNS).where(BenchRecord.id == bindparam("bench_id")))


def bench_stamp(session: Session, bench_id: int) -> tuple[Any, ...] | None:
    """The bench row's :data:`STAMP_COLUMNS` (None if no such bench): one Core statement on the
    primary key, at the driver's cost (``app/db/lookups.py``); what a cache hit checks."""
    return _STAMP_CHECK.one_or_none(session, {"bench_id": bench_id})


async def bench_stamp_async(session: Session, bench_id: int) -> tuple[Any, ...] | None:
    """:func:`bench_stamp` for the event loop (``Lookup.one_or_none_async``)."""
    return await _STAMP_CHECK.one_or_none_async(session, {"bench_id": bench_id})


#: A bench's stamp with the audit chain's head before it: what a view of the bench that also
#: reads audited records (its logbook: results, corrections, exclusions, realignments; its
#: site) depends on. Every audited write advances the head in its own transaction.
def audited_stamp_select() -> Select[Any]:
    """``SELECT`` the audit head's id and the bench row's :data:`STAMP_COLUMNS`, from the
    benches: the caller adds which bench (directly, or through a row that names it)."""
    return (
        select(AuditHead.last_id, *STAMP_COLUMNS)
        .select_from(BenchRecord)
        .outerjoin(AuditHead, AuditHead.id == literal_column("1"))
    )


_AUDITED_STAMP_CHECK = Lookup(audited_stamp_select().where(BenchRecord.id == bindparam("bench_id")))


def audited_bench_stamp(session: Session, bench_id: int) -> tuple[Any, ...] | None:
    """(audit head id, *:data:`STAMP_COLUMNS`) of the bench, None if no such bench: one lookup."""
    return _AUDITED_STAMP_CHECK.one_or_none(session, {"bench_id": bench_id})


async def audited_bench_stamp_async(session: Session, bench_id: int) -> tuple[Any, ...] | None:
    """:func:`audited_bench_stamp` for the event loop (``Lookup.one_or_none_async``)."""
    return await _AUDITED_STAMP_CHECK.one_or_none_async(session, {"bench_id": bench_id})


def list_benches(session: Session) -> list[BenchRecord]:
    return list(session.execute(select(BenchRecord).order_by(BenchRecord.id)).scalars())


def insert_bench(
    session: Session,
    *,
    name: str,
    latitude_deg: float,
    seed: int,
    readout_device: str,
    earth_preset: str,
    site_id: int | None,
    actor: str | None,
    simulation_version: int,
    shelf_size: int = DEFAULT_SHELF_SIZE,
    shelf_one_of_each_fault: bool = False,
) -> BenchRecord:
    """Insert a bench row (with its audit entry). The caller has validated the configuration."""
    record = BenchRecord(
        simulation_version=simulation_version,
        shelf_size=shelf_size,
        shelf_one_of_each_fault=shelf_one_of_each_fault,
        name=name,
        latitude_deg=latitude_deg,
        seed=seed,
        readout_device=readout_device,
        earth_preset=earth_preset,
        site_id=site_id,
        created_by=actor,
        last_sequence=0,
    )
    session.add(record)
    session.flush()
    append_record(session, actor=actor, action="bench.create", entity="benches", record=record)
    return record


def list_platforms(session: Session, bench_id: int) -> list[PlatformRecord]:
    return list(
        session.execute(
            select(PlatformRecord)
            .where(PlatformRecord.bench_id == bench_id)
            .order_by(PlatformRecord.model, PlatformRecord.serial)
        ).scalars()
    )


def register_platform(
    session: Session, bench_id: int, model: str, serial: str, *, actor: str | None = None
) -> PlatformRecord:
    """Record that a unit was mounted on the bench (idempotent)."""
    existing = session.execute(
        select(PlatformRecord).where(
            PlatformRecord.bench_id == bench_id,
            PlatformRecord.model == model,
            PlatformRecord.serial == serial,
        )
    ).scalar_one_or_none()
    if existing is not None:
        return existing
    record = PlatformRecord(bench_id=bench_id, model=model, serial=serial)
    session.add(record)
    session.flush()
    append_record(
        session, actor=actor, action="platform.register", entity="platforms", record=record
    )
    return record


def list_events(
    session: Session,
    bench_id: int,
    *,
    after: int = 0,
    up_to: int | None = None,
    limit: int | None = None,
) -> list[BenchEvent]:
    """Events with ``after < sequence ≤ up_to``, oldest first, at most ``limit`` of them.

    ``up_to`` pins a rebuild to the history its caller read (PostgreSQL's READ COMMITTED shows
    each statement the events committed meanwhile)."""
    query = (
        select(BenchEvent)
        .where(BenchEvent.bench_id == bench_id, BenchEvent.sequence > after)
        .order_by(BenchEvent.sequence)
    )
    if up_to is not None:
        query = query.where(BenchEvent.sequence <= up_to)
    if limit is not None:
        query = query.limit(limit)
    return list(session.execute(query).scalars())


def recent_events(session: Session, bench_id: int, limit: int) -> list[BenchEvent]:
    """The newest ``limit`` events, newest first (an index range scan: cost independent of
    how long the history is)."""
    return list(
        session.execute(
            select(BenchEvent)
            .where(BenchEvent.bench_id == bench_id)
            .order_by(BenchEvent.sequence.desc())
            .limit(limit)
        ).scalars()
    )


def count_events(session: Session, bench_id: int) -> int:
    return int(
        session.execute(
            select(func.count()).select_from(BenchEvent).where(BenchEvent.bench_id == bench_id)
        ).scalar_one()
    )


def last_event(
    session: Session,
    bench_id: int,
    action: str | Iterable[str],
    *,
    sequence: int | None = None,
    before: int | None = None,
) -> BenchEvent | None:
    """The newest event of ``action`` (one name or several; or exactly the one at
    ``sequence``, if of that action; or the newest before sequence ``before``)."""
    names = [action] if isinstance(action, str) else sorted(set(action))
    query = select(BenchEvent).where(BenchEvent.bench_id == bench_id, BenchEvent.action.in_(names))
    if before is not None:
        query = query.where(BenchEvent.sequence < before)
    if sequence is not None:
        query = query.where(BenchEvent.sequence == sequence)
    return session.execute(query.order_by(BenchEvent.sequence.desc()).limit(1)).scalar_one_or_none()


def latest_events_of(
    session: Session, bench_id: int, actions: Iterable[str]
) -> dict[str, BenchEvent]:
    """action → its newest event, for each of ``actions`` that has one (the last reading of
    each instrument), by the ``(bench_id, action, sequence)`` index."""
    names = sorted(set(actions))
    newest = (
        select(func.max(BenchEvent.sequence))
        .where(BenchEvent.bench_id == bench_id, BenchEvent.action.in_(names))
        .group_by(BenchEvent.action)
    )
    rows = session.execute(
        select(BenchEvent).where(BenchEvent.bench_id == bench_id, BenchEvent.sequence.in_(newest))
    ).scalars()
    return {event.action: event for event in rows}


def latest_events_by_bench(
    session: Session, actions: Iterable[str]
) -> dict[int, dict[str, BenchEvent]]:
    """bench id → {action: its newest event} for each of ``actions``, over every bench, in one
    statement (grouped on the ``(bench_id, action, sequence)`` index)."""
    names = sorted(set(actions))
    newest = (
        select(
            BenchEvent.bench_id.label("bench_id"),
            func.max(BenchEvent.sequence).label("sequence"),
        )
        .where(BenchEvent.action.in_(names))
        .group_by(BenchEvent.bench_id, BenchEvent.action)
        .subquery()
    )
    rows = session.execute(
        select(BenchEvent).join(
            newest,
            and_(
                BenchEvent.bench_id == newest.c.bench_id, BenchEvent.sequence == newest.c.sequence
            ),
        )
    ).scalars()
    out: dict[int, dict[str, BenchEvent]] = {}
    for event in rows:
        out.setdefault(event.bench_id, {})[event.action] = event
    return out


def latest_snapshot(
    session: Session, bench_id: int, *, at_most: int, after: int = 0
) -> BenchSnapshot | None:
    """The newest snapshot with ``after < sequence ≤ at_most``."""
    return session.execute(
        select(BenchSnapshot)
        .where(
            BenchSnapshot.bench_id == bench_id,
            BenchSnapshot.sequence <= at_most,
            BenchSnapshot.sequence > after,
        )
        .order_by(BenchSnapshot.sequence.desc())
        .limit(1)
    ).scalar_one_or_none()


#: The chain hash of one event, on the (bench_id, sequence) unique index (``app/db/lookups.py``).
_CHAIN_HASH_AT = Lookup(
    select(BenchEvent.chain_hash).where(
        BenchEvent.bench_id == bindparam("bench_id"), BenchEvent.sequence == bindparam("sequence")
    )
)


def chain_hash_at(session: Session, record: BenchRecord, sequence: int) -> str | None:
    """The chain hash after event ``sequence`` (the genesis hash at 0), None if no such event.

    Checked before every action (is the cached state this history's?): a Core lookup on the
    unique index, inside the caller's transaction when one is open.
    """
    if sequence == 0:
        return genesis_hash(bench_config(record))
    row = _CHAIN_HASH_AT.one_or_none(session, {"bench_id": record.id, "sequence": sequence})
    return str(row[0]) if row is not None else None


def lock_bench(session: Session, bench_id: int) -> BenchRecord | None:
    """The bench row, locked for this write transaction (``FOR UPDATE`` on PostgreSQL; SQLite's
    ``BEGIN IMMEDIATE`` already holds the database) and freshly read."""
    return session.execute(
        select(BenchRecord)
        .where(BenchRecord.id == bench_id)
        .with_for_update()
        .execution_options(populate_existing=True)
    ).scalar_one_or_none()


def claim_next_sequence(session: Session, bench_id: int, previous: int) -> bool:
    """Advance the bench's ``last_sequence`` from ``previous`` to ``previous + 1``, only if it
    still is ``previous`` (compare-and-set). False when another writer got there first.

    A Core statement on the session's connection (the write transaction's): the ORM's bulk
    update path would cost more than the statement itself on every action.
    """
    result = session.connection().execute(
        update(BenchRecord)
        .where(BenchRecord.id == bench_id, BenchRecord.last_sequence == previous)
        .values(last_sequence=previous + 1)
    )
    return bool(getattr(result, "rowcount", 0) == 1)


_EVENTS = typing.cast(Table, BenchEvent.__table__)


def insert_event(
    session: Session,
    *,
    bench_id: int,
    sequence: int,
    action: str,
    params: Mapping[str, Any],
    readings: Mapping[str, Any],
    sim_time_s: float,
    chain_hash: str,
    actor: str | None,
) -> BenchEvent:
    """Append one event row with its audit entry: one Core ``INSERT … RETURNING`` (no unit of
    work, no flush) and the chain's three statements. The returned event belongs to no
    session (a plain value; events are never changed)."""
    event = BenchEvent(
        bench_id=bench_id,
        sequence=sequence,
        action=action,
        params=json.dumps(params, sort_keys=True),
        chain_hash=chain_hash,
        readings=json.dumps(readings, sort_keys=True),
        sim_time_s=sim_time_s,
        user=actor,
        at=utcnow(),
    )
    values = {c.key: getattr(event, c.key) for c in _EVENTS.columns if c.key != "id"}
    event.id = (
        session.connection()
        .execute(insert(_EVENTS).values(values).returning(_EVENTS.c.id))
        .scalar_one()
    )
    append_record(
        session, actor=actor, action=f"bench.{action}", entity="bench_events", record=event
    )
    return event


def insert_snapshot(session: Session, bench_id: int, sequence: int, state: str) -> None:
    session.add(BenchSnapshot(bench_id=bench_id, sequence=sequence, state=state))
    session.flush()


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


# --- what the audit chain holds of each record (DESIGN.md §9) -----------------------------


def _bench_content(row: Any) -> dict[str, Any]:
    """A bench's row without ``last_sequence`` (which every event advances; the events are
    chained themselves). Mutable: a rename is chained with the new state."""
    return {
        "name": row.name,
        "site_id": row.site_id,
        "latitude_deg": row.latitude_deg,
        "seed": row.seed,
        "readout_device": row.readout_device,
        "earth_preset": row.earth_preset,
        "shelf_size": row.shelf_size,
        "shelf_one_of_each_fault": bool(row.shelf_one_of_each_fault),
        "simulation_version": row.simulation_version,
        "created_at": row.created_at,
        "created_by": row.created_by,
    }


def _event_content(row: Any) -> dict[str, Any]:
    """An event as stored: its parameters' text, its readings' SHA-256 (they can be long),
    the bench chain's hash, who and when."""
    return {
        "bench_id": row.bench_id,
        "sequence": row.sequence,
        "action": row.action,
        "params": row.params,
        "readings_sha256": _sha(row.readings),
        "sim_time_s": row.sim_time_s,
        "chain_hash": row.chain_hash,
        "user": row.user,
        "at": row.at,
    }


def _platform_content(row: Any) -> dict[str, Any]:
    return {
        "bench_id": row.bench_id,
        "model": row.model,
        "serial": row.serial,
        "created_at": row.created_at,
    }


def _event_follows(row: Any, state: dict[Any, Any], session: Session) -> str | None:
    """A bench event, in chain order, continues its own bench's history: the next sequence,
    and the bench chain's hash recomputed from the previous one (the bench's genesis hash
    from its configuration for the first)."""
    before = state.get(row.bench_id)
    if before is None:
        bench = session.get(BenchRecord, row.bench_id)
        if bench is None:
            return f"the bench {row.bench_id} of bench event {row.id} is missing"
        before = (0, genesis_hash(bench_config(bench)))
    sequence, chain = before
    if row.sequence != sequence + 1:
        return f"bench {row.bench_id}: event {row.sequence} follows event {sequence}"
    if row.chain_hash != next_chain_hash(chain, row.action, row.params):
        return f"bench {row.bench_id}: event {row.sequence}'s chain hash does not follow"
    state[row.bench_id] = (row.sequence, row.chain_hash)
    return None


register_audited("benches", BenchRecord, _bench_content, mutable=True)
register_audited("bench_events", BenchEvent, _event_content, follows=_event_follows)
register_audited("platforms", PlatformRecord, _platform_content)
