"""Repository of benches: creation, rebuild by replay, and serialised actions.

The bench state is rebuilt from the newest snapshot plus the events after it (DESIGN.md 2).
A per-process cache keeps the newest serialised state of recently used benches; it is only a
cache — a second worker or a restarted server rebuilds the same state from the database.
Actions on one bench are serialised by locking its row (``SELECT … FOR UPDATE`` on PostgreSQL;
SQLite transactions start with ``BEGIN IMMEDIATE``), and ``(bench_id, sequence)`` is unique, so
no event is lost or duplicated.
"""

from __future__ import annotations

import hashlib
import json
import threading
from collections import OrderedDict
from dataclasses import asdict, dataclass
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.audit import append_audit, canonical_json
from app.db.bench_models import BenchEvent, BenchRecord, BenchSnapshot, PlatformRecord
from app.sim import Bench, BenchConfig, validate_params

__all__ = [
    "SNAPSHOT_EVERY",
    "AppliedAction",
    "StaleSequenceError",
    "apply_action",
    "bench_config",
    "create_bench",
    "list_benches",
    "list_events",
    "load_bench",
]

#: A snapshot is stored after every this many events.
SNAPSHOT_EVERY = 50
_CACHE_SIZE = 64


class StaleSequenceError(Exception):
    """The client's ``expected_sequence`` is not the bench's newest event (→ 409)."""

    def __init__(self, expected: int, actual: int) -> None:
        super().__init__(
            f"expected_sequence {expected} is stale: the bench is at sequence {actual}; "
            "reload the bench and try again"
        )
        self.expected = expected
        self.actual = actual


@dataclass(frozen=True)
class _Cached:
    sequence: int
    chain_hash: str
    state: str


class _StateCache:
    """bench id → the serialised state after one event, with that event's chain hash."""

    def __init__(self, size: int) -> None:
        self._size = size
        self._data: OrderedDict[int, _Cached] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, bench_id: int) -> _Cached | None:
        with self._lock:
            item = self._data.get(bench_id)
            if item is not None:
                self._data.move_to_end(bench_id)
            return item

    def put(self, bench_id: int, item: _Cached) -> None:
        with self._lock:
            self._data[bench_id] = item
            self._data.move_to_end(bench_id)
            while len(self._data) > self._size:
                self._data.popitem(last=False)

    def clear(self) -> None:
        with self._lock:
            self._data.clear()


state_cache = _StateCache(_CACHE_SIZE)


def bench_config(record: BenchRecord) -> BenchConfig:
    return BenchConfig(
        latitude_deg=record.latitude_deg,
        seed=record.seed,
        readout_device=record.readout_device,
        earth_preset=record.earth_preset,
    )


def create_bench(
    session: Session,
    *,
    name: str,
    latitude_deg: float,
    seed: int,
    readout_device: str = "synchro_bridge",
    earth_preset: str = "wgs84",
    site_id: int | None = None,
    actor: str | None = None,
) -> BenchRecord:
    """Create a bench. The configuration is validated by building the simulated bench."""
    record = BenchRecord(
        name=name,
        latitude_deg=latitude_deg,
        seed=seed,
        readout_device=readout_device,
        earth_preset=earth_preset,
        site_id=site_id,
        created_by=actor,
        last_sequence=0,
    )
    Bench.new(bench_config(record))  # raises ValueError for an impossible configuration
    session.add(record)
    session.flush()
    append_audit(
        session,
        actor=actor,
        action="bench.create",
        entity="benches",
        entity_id=record.id,
        content={
            "name": name,
            "latitude_deg": latitude_deg,
            "seed": seed,
            "readout_device": readout_device,
            "earth_preset": earth_preset,
            "site_id": site_id,
        },
    )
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
    """Put a unit on the bench's shelf (idempotent)."""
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
    append_audit(
        session,
        actor=actor,
        action="platform.register",
        entity="platforms",
        entity_id=record.id,
        content={"bench_id": bench_id, "model": model, "serial": serial},
    )
    return record


def list_benches(session: Session) -> list[BenchRecord]:
    return list(session.execute(select(BenchRecord).order_by(BenchRecord.id)).scalars())


def list_events(session: Session, bench_id: int, *, after: int = 0) -> list[BenchEvent]:
    return list(
        session.execute(
            select(BenchEvent)
            .where(BenchEvent.bench_id == bench_id, BenchEvent.sequence > after)
            .order_by(BenchEvent.sequence)
        ).scalars()
    )


def genesis_hash(config: BenchConfig) -> str:
    """The chain hash before any event: it covers the bench's configuration."""
    return _sha(canonical_json(asdict(config)))


def next_chain_hash(prev: str, action: str, params_json: str) -> str:
    return _sha(f"{prev}|{action}|{params_json}")


def _replay(bench: Bench, events: list[BenchEvent]) -> None:
    for event in events:
        bench.apply(event.action, json.loads(event.params), event.sequence)


def _chain_hash_at(session: Session, record: BenchRecord, sequence: int) -> str | None:
    if sequence == 0:
        return genesis_hash(bench_config(record))
    return session.execute(
        select(BenchEvent.chain_hash).where(
            BenchEvent.bench_id == record.id, BenchEvent.sequence == sequence
        )
    ).scalar_one_or_none()


@dataclass
class LoadedBench:
    bench: Bench
    chain_hash: str


def load_bench(session: Session, record: BenchRecord, *, use_snapshots: bool = True) -> LoadedBench:
    """Rebuild the bench state after its newest event (cache → snapshot → replay)."""
    config = bench_config(record)
    start = 0
    bench: Bench | None = None
    if use_snapshots:
        cached = state_cache.get(record.id)
        if (
            cached is not None
            and cached.sequence <= record.last_sequence
            and _chain_hash_at(session, record, cached.sequence) == cached.chain_hash
        ):
            start = cached.sequence
            bench = Bench.from_snapshot(config, json.loads(cached.state))
        if start < record.last_sequence:
            snapshot = session.execute(
                select(BenchSnapshot)
                .where(
                    BenchSnapshot.bench_id == record.id,
                    BenchSnapshot.sequence <= record.last_sequence,
                    BenchSnapshot.sequence > start,
                )
                .order_by(BenchSnapshot.sequence.desc())
                .limit(1)
            ).scalar_one_or_none()
            if snapshot is not None:
                start = snapshot.sequence
                bench = Bench.from_snapshot(config, json.loads(snapshot.state))
    if bench is None:
        bench = Bench.new(config)
        start = 0
    events = list_events(session, record.id, after=start)
    _replay(bench, events)
    chain = events[-1].chain_hash if events else _chain_hash_at(session, record, start)
    assert chain is not None
    if use_snapshots and events:
        state_cache.put(
            record.id,
            _Cached(record.last_sequence, chain, json.dumps(bench.to_snapshot())),
        )
    return LoadedBench(bench=bench, chain_hash=chain)


@dataclass(frozen=True)
class AppliedAction:
    event: BenchEvent
    readings: dict[str, Any]
    bench: Bench


def lock_bench(session: Session, bench_id: int) -> BenchRecord | None:
    return session.execute(
        select(BenchRecord).where(BenchRecord.id == bench_id).with_for_update()
    ).scalar_one_or_none()


def apply_action(
    session: Session,
    record: BenchRecord,
    *,
    action: str,
    params: dict[str, Any],
    actor: str | None,
    expected_sequence: int | None = None,
) -> AppliedAction:
    """Apply one action to a bench locked by :func:`lock_bench` and append its event.

    Raises
    ------
    StaleSequenceError
        ``expected_sequence`` given and not the bench's newest sequence.
    app.sim.ActionNotAllowed, app.sim.InvalidAction
        From the simulated bench; nothing is stored then.
    """
    if expected_sequence is not None and expected_sequence != record.last_sequence:
        raise StaleSequenceError(expected_sequence, record.last_sequence)
    params = validate_params(action, params)
    loaded = load_bench(session, record)
    bench = loaded.bench
    sequence = record.last_sequence + 1
    result = bench.apply(action, params, sequence)
    readings = json.loads(json.dumps(result.readings))
    params_json = json.dumps(params, sort_keys=True)
    event = BenchEvent(
        bench_id=record.id,
        sequence=sequence,
        action=action,
        params=params_json,
        chain_hash=next_chain_hash(loaded.chain_hash, action, params_json),
        readings=json.dumps(readings, sort_keys=True),
        sim_time_s=float(result.sim_time_s),
        user=actor,
    )
    session.add(event)
    record.last_sequence = sequence
    session.flush()
    append_audit(
        session,
        actor=actor,
        action=f"bench.{action}",
        entity="bench_events",
        entity_id=event.id,
        content={
            "bench_id": record.id,
            "sequence": sequence,
            "action": action,
            "params": params,
            "readings_sha256": _sha(event.readings),
            "sim_time_s": event.sim_time_s,
        },
    )
    if action == "mount_platform":
        register_platform(
            session, record.id, str(params.get("model")), str(params.get("serial")), actor=actor
        )
    state = json.dumps(bench.to_snapshot())
    if sequence % SNAPSHOT_EVERY == 0:
        session.add(BenchSnapshot(bench_id=record.id, sequence=sequence, state=state))
        session.flush()
    state_cache.put(record.id, _Cached(sequence, event.chain_hash, state))
    return AppliedAction(event=event, readings=readings, bench=bench)


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()
