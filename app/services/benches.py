"""The bench use cases: create a bench, see it, act on it, read its log and its truth.

Shared by the REST API and the pages (and by the procedures later). Each function owns its
transactions (``app/db/session.py``): reads end before anything is computed; an action is
computed from the loaded state first and then stored in one short write transaction that
advances the bench's sequence by compare-and-set, so concurrent writers (threads or server
processes) serialise on the database and none holds its lock while the simulation runs.

The state of a bench is rebuilt from the newest snapshot plus the events after it
(DESIGN.md §2); a per-process cache keeps the newest serialised state of recently used
benches, validated against the stored chain hash, so a second worker or a restarted server
always rebuilds exactly the stored history.
"""

from __future__ import annotations

import json
import random
import secrets
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session
from sqlalchemy.orm.attributes import set_committed_value

from app.db import benches as store
from app.db import sites as site_store
from app.db.bench_models import BenchEvent, BenchRecord
from app.db.models import Role
from app.db.session import end_read, writing
from app.physics.defaults import MAX_LATITUDE_DEG
from app.schemas.benches import (
    MAX_SEED,
    BenchCreate,
    BenchEventPublic,
    BenchPublic,
    BenchSummary,
    PlatformPublic,
)
from app.services.caching import LRU, StampedLRU
from app.services.errors import Conflict, Forbidden, Invalid, NotAllowedNow, NotFound, Stale
from app.sim import (
    ACTIONS,
    SIMULATION_VERSION,
    ActionNotAllowed,
    Bench,
    InvalidAction,
    UnsupportedSimulationVersion,
    check_simulation_version,
    validate_params,
)

__all__ = [
    "AppliedAction",
    "BenchStamp",
    "LoadedBench",
    "PublicView",
    "act",
    "bench_public",
    "bench_stamp",
    "bench_stamp_async",
    "cached_public_view",
    "clear_caches",
    "create_bench",
    "draw_seed",
    "event_public",
    "events_public",
    "get_bench",
    "list_summaries",
    "load",
    "may_see_seed",
    "public_view",
    "stamp_of",
    "state_cache",
    "summary",
    "truth",
]

#: How often an action is computed optimistically when another process stored an event
#: meanwhile (with a short random back-off between tries); then it takes the bench's lock.
OPTIMISTIC_ATTEMPTS = 4
_BACKOFF_S = 0.002
_CACHE_SIZE = 256


# --- the per-process state cache ----------------------------------------------------------


@dataclass(frozen=True)
class _Cached:
    """One bench's newest rebuilt state: serialised (to rebuild a mutable copy for an action)
    and its public view (answered as it is by reads, so a read rebuilds nothing; never
    mutated)."""

    sequence: int
    chain_hash: str
    state: str
    public: dict[str, Any]

    @classmethod
    def of(cls, sequence: int, chain_hash: str, bench: Bench, state: str | None = None) -> _Cached:
        return cls(
            sequence=sequence,
            chain_hash=chain_hash,
            state=state if state is not None else json.dumps(bench.to_snapshot()),
            public=bench.public_state(),
        )


#: bench id → the serialised state after one event, with that event's chain hash. The newest put
#: wins, even at a lower sequence: it may be of another history (a reused id), and an older
#: state of the same history only means a longer replay.
state_cache: LRU[int, _Cached] = LRU(_CACHE_SIZE)

#: A fixed set of locks, a bench's chosen by its id: memory does not grow with the number of
#: benches; two benches sharing a lock only wait for each other's (short) actions.
_BENCH_LOCKS = tuple(threading.Lock() for _ in range(64))


@contextmanager
def _serialised(bench_id: int) -> Iterator[None]:
    """Actions on one bench from this process one at a time (no wasted recomputation); other
    processes are serialised by the compare-and-set on the bench's sequence."""
    with _BENCH_LOCKS[bench_id % len(_BENCH_LOCKS)]:
        yield


# --- reading ------------------------------------------------------------------------------


def get_bench(session: Session, bench_id: int, *, refresh: bool = False) -> BenchRecord:
    """The bench record, or :class:`NotFound`; ``refresh`` reads it from the database even if
    the session holds it (one ``SELECT`` either way)."""
    record = store.get_bench(session, bench_id, refresh=refresh)
    if record is None:
        raise NotFound(f"no bench with id {bench_id}")
    return record


@dataclass
class LoadedBench:
    """A bench rebuilt after event ``sequence`` and the chain hash of that history."""

    bench: Bench
    sequence: int
    chain_hash: str


@dataclass(frozen=True)
class _Rows:
    """What a rebuild needs from the database: a starting state and the events after it."""

    start: int
    state: str | None
    chain_hash: str
    events: list[BenchEvent]


def _read_rows(session: Session, record: BenchRecord, *, use_snapshots: bool) -> _Rows:
    target = record.last_sequence
    start: int = 0
    state: str | None = None
    chain: str | None = None  # the genesis hash, computed only when the rebuild starts there
    cached = state_cache.get(record.id) if use_snapshots else None
    if (
        cached is not None
        and cached.sequence <= target
        and store.chain_hash_at(session, record, cached.sequence) == cached.chain_hash
    ):
        start, state, chain = cached.sequence, cached.state, cached.chain_hash
    if use_snapshots and start < target:
        snapshot = store.latest_snapshot(session, record.id, at_most=target, after=start)
        snapshot_chain = (
            store.chain_hash_at(session, record, snapshot.sequence) if snapshot else None
        )
        if snapshot is not None and snapshot_chain is not None:
            start, state, chain = snapshot.sequence, snapshot.state, snapshot_chain
    events = (
        store.list_events(session, record.id, after=start, up_to=target) if start < target else []
    )
    if chain is None:
        chain = store.genesis_hash(store.bench_config(record))
    return _Rows(start=start, state=state, chain_hash=chain, events=events)


def _rebuild(record: BenchRecord, rows: _Rows, *, use_snapshots: bool) -> LoadedBench:
    try:
        check_simulation_version(record.simulation_version)
    except UnsupportedSimulationVersion as exc:
        raise Conflict(exc.message) from None
    config = store.bench_config(record)
    bench = Bench.from_snapshot(config, json.loads(rows.state)) if rows.state else Bench.new(config)
    for event in rows.events:
        bench.apply(event.action, json.loads(event.params), event.sequence)
    sequence, chain = rows.start, rows.chain_hash
    if rows.events:
        sequence, chain = rows.events[-1].sequence, rows.events[-1].chain_hash
    if use_snapshots and (rows.events or rows.state is None):  # anything not from the cache
        state_cache.put(record.id, _Cached.of(sequence, chain, bench))
    return LoadedBench(bench=bench, sequence=sequence, chain_hash=chain)


def load(session: Session, record: BenchRecord, *, use_snapshots: bool = True) -> LoadedBench:
    """Rebuild the bench state after its newest event (cache → snapshot → replay).

    The rows are read first and the read transaction ended; the replay runs afterwards.
    ``use_snapshots=False`` replays the whole log from the configuration (an audit of the
    snapshots and the cache, and the benchmark's worst case).
    """
    rows = _read_rows(session, record, use_snapshots=use_snapshots)
    end_read(session)
    return _rebuild(record, rows, use_snapshots=use_snapshots)


def summary(record: BenchRecord) -> BenchSummary:
    return BenchSummary(
        id=record.id,
        name=record.name,
        latitude_deg=record.latitude_deg,
        readout_device=record.readout_device,
        earth_preset=record.earth_preset,
        site_id=record.site_id,
        sequence=record.last_sequence,
        created_at=record.created_at,
        created_by=record.created_by,
    )


def list_summaries(session: Session) -> list[BenchSummary]:
    data = [summary(r) for r in store.list_benches(session)]
    end_read(session)
    return data


def _public_state(session: Session, record: BenchRecord) -> dict[str, Any]:
    """The public view after the bench's newest event: from the cache when it holds exactly
    that history (one indexed query to check), else rebuilt."""
    cached = state_cache.get(record.id)
    if (
        cached is not None
        and cached.sequence == record.last_sequence
        and store.chain_hash_at(session, record, cached.sequence) == cached.chain_hash
    ):
        end_read(session)
        return cached.public
    return load(session, record).bench.public_state()


def may_see_seed(role: Role | None) -> bool:
    """Whether a user of ``role`` may set and see bench seeds (supervisors and admins).

    A seed with the open simulation rebuilds the hidden truth, so a technician never has it.
    """
    return role is not None and role.at_least(Role.supervisor)


#: What a bench's stored row says about everything shown of it (``app.db.benches.STAMP_COLUMNS``:
#: its ``last_sequence``, which every event advances in the event's own transaction, and the
#: row's fields). Equal stamps mean an equal history, so equal views.
BenchStamp = tuple[Any, ...]


def bench_stamp(session: Session, bench_id: int) -> BenchStamp:
    """The bench's stamp as stored now: one indexed Core query, and the read ends.

    What every cache hit of the read paths checks first, so no reader is ever answered from a
    view older than the database's (another process may have stored an event meanwhile).

    Raises
    ------
    NotFound
        No such bench.
    """
    return _found_stamp(session, bench_id, store.bench_stamp(session, bench_id))


async def bench_stamp_async(session: Session, bench_id: int) -> BenchStamp:
    """:func:`bench_stamp` for the event loop: never blocks it on a database round trip."""
    return _found_stamp(session, bench_id, await store.bench_stamp_async(session, bench_id))


def _found_stamp(session: Session, bench_id: int, stamp: BenchStamp | None) -> BenchStamp:
    end_read(session)
    if stamp is None:
        raise NotFound(f"no bench with id {bench_id}")
    return stamp


def stamp_of(record: BenchRecord) -> BenchStamp:
    """The stamp of a loaded bench record (what a view computed from it is stored under)."""
    return tuple(getattr(record, column.key) for column in store.STAMP_COLUMNS)


@dataclass(frozen=True)
class PublicView:
    """A bench's public view as computed at one stamp, with its JSON (the API's answer)."""

    stamp: BenchStamp
    public: BenchPublic
    json: bytes


#: (stamp, with the seed) → the public view computed at it. Keyed on the stamp, so never stale:
#: a newer event (from any process) changes the stamp and the old entry is not asked for again.
#: (bench id, with the seed) → (stamp, the view at that stamp): the newest stamp's only.
_public_views: StampedLRU[tuple[int, bool], PublicView] = StampedLRU(_CACHE_SIZE)


def cached_public_view(
    bench_id: int, stamp: BenchStamp, *, with_seed: bool = False
) -> PublicView | None:
    """The public view of the bench computed at exactly ``stamp``, if this process has it (no
    database); ``with_seed`` as for :func:`bench_public` (a technician's and a supervisor's
    views are kept apart: the seed is never in a technician's)."""
    return _public_views.get((bench_id, with_seed), stamp)


def public_view(session: Session, record: BenchRecord, *, with_seed: bool = False) -> PublicView:
    """The public view of ``record`` (from the cache when computed at its stamp already)."""
    stamp = stamp_of(record)
    cached = _public_views.get((record.id, with_seed), stamp)
    if cached is not None:
        end_read(session)
        return cached
    public = _bench_public(session, record, with_seed=with_seed)
    view = PublicView(stamp=stamp, public=public, json=public.model_dump_json().encode())
    _public_views.put((record.id, with_seed), stamp, view)
    return view


def clear_caches() -> None:
    """Forget every cached state and view (as a new process would start)."""
    state_cache.clear()
    _public_views.clear()


def bench_public(session: Session, record: BenchRecord, *, with_seed: bool = False) -> BenchPublic:
    """What a technician can see on a bench (never the hidden truth).

    ``with_seed`` (a supervisor's or admin's view, :func:`may_see_seed`) adds the seed.
    """
    return public_view(session, record, with_seed=with_seed).public


def _bench_public(session: Session, record: BenchRecord, *, with_seed: bool) -> BenchPublic:
    platforms = [
        PlatformPublic(id=p.id, model=p.model, serial=p.serial)
        for p in store.list_platforms(session, record.id)
    ]
    state = _public_state(session, record)
    return BenchPublic(
        **summary(record).model_dump(),
        sim_time_s=state["sim_time_s"],
        mode=state.get("mode"),
        platform=state.get("platform"),
        table=state.get("table") or {},
        last_action=state.get("last_action"),
        last_readings=state.get("last_readings"),
        platforms_on_hand=platforms,
        seed=record.seed if with_seed else None,
        shelf=state.get("shelf") or [],
    )


def truth(session: Session, record: BenchRecord) -> dict[str, Any]:
    """The hidden true values now in effect, and the seed (supervisor's view)."""
    seed = record.seed
    return {"seed": seed, **load(session, record).bench.truth()}


def event_public(event: BenchEvent) -> BenchEventPublic:
    return BenchEventPublic(
        id=event.id,
        sequence=event.sequence,
        action=event.action,
        params=json.loads(event.params),
        readings=json.loads(event.readings),
        sim_time_s=event.sim_time_s,
        user=event.user,
        at=event.at,
    )


def events_public(
    session: Session, bench_id: int, *, after: int = 0, limit: int | None = None
) -> list[BenchEventPublic]:
    """The ordered event log (or the page of it after sequence ``after``)."""
    get_bench(session, bench_id)
    events = store.list_events(session, bench_id, after=after, limit=limit)
    end_read(session)
    return [event_public(e) for e in events]


# --- writing ------------------------------------------------------------------------------


def draw_seed() -> int:
    """A bench seed from the operating system's secure random source, in [0, MAX_SEED]."""
    return secrets.randbelow(MAX_SEED + 1)


def create_bench(
    session: Session, body: BenchCreate, *, actor: str | None, role: Role | None = None
) -> BenchRecord:
    """Create a bench from the validated create request (the API and the page).

    ``role`` is the acting user's: the interfaces always pass it. Only a supervisor or admin
    may choose the seed (training replays); without one it is drawn by :func:`draw_seed`.
    ``role=None`` is an internal caller acting for no user (tests, tools), which may.

    Raises
    ------
    Forbidden
        A technician gave a seed.
    Invalid
        The site does not exist, or the configuration cannot be simulated.
    """
    if body.seed is not None and role is not None and not may_see_seed(role):
        raise Forbidden(
            "seed: only a supervisor or admin may choose a bench's seed; leave it out and "
            "the server draws one"
        )
    site = site_store.get_site(session, body.site_id) if body.site_id is not None else None
    if body.site_id is not None and site is None:
        raise Invalid(f"site_id: no site with id {body.site_id}", field="site_id")
    latitude_deg = body.latitude_deg
    if latitude_deg is None:
        if site is None:
            raise Invalid(
                f"latitude_deg: give the latitude in degrees within ±{MAX_LATITUDE_DEG:g} "
                "(north positive), or a site_id whose latitude is used",
                field="latitude_deg",
            )
        latitude_deg = site.latitude_deg
    seed = body.seed if body.seed is not None else draw_seed()
    record = BenchRecord(
        name=body.name,
        latitude_deg=latitude_deg,
        seed=seed,
        readout_device=body.readout_device,
        earth_preset=body.earth_preset,
        shelf_size=body.shelf_size,
        shelf_one_of_each_fault=body.shelf_one_of_each_fault,
    )
    try:
        Bench.new(store.bench_config(record))
    except ValueError as exc:
        field = "shelf_size" if "shelf_size" in str(exc) else "latitude_deg"
        raise Invalid(str(exc), field=field) from None
    with writing(session):
        created = store.insert_bench(
            session,
            name=body.name,
            latitude_deg=latitude_deg,
            seed=seed,
            readout_device=body.readout_device,
            earth_preset=body.earth_preset,
            site_id=body.site_id,
            actor=actor,
            simulation_version=SIMULATION_VERSION,
            shelf_size=body.shelf_size,
            shelf_one_of_each_fault=body.shelf_one_of_each_fault,
        )
    return created


@dataclass(frozen=True)
class AppliedAction:
    event: BenchEvent
    readings: dict[str, Any]
    bench: Bench


class _Overtaken(Exception):
    """Another writer stored the next event first."""


@dataclass(frozen=True)
class _Computed:
    sequence: int
    readings: dict[str, Any]
    sim_time_s: float
    chain_hash: str
    state: str
    bench: Bench


def _compute(loaded: LoadedBench, action: str, params: dict[str, Any]) -> _Computed:
    """Apply the action to the loaded state (pure computation: no database)."""
    sequence = loaded.sequence + 1
    try:
        result = loaded.bench.apply(action, params, sequence)
    except InvalidAction as exc:
        raise Invalid(exc.message, field=exc.field) from None
    except ActionNotAllowed as exc:
        raise NotAllowedNow(exc.message) from None
    return _Computed(
        sequence=sequence,
        readings=json.loads(json.dumps(result.readings)),
        sim_time_s=float(result.sim_time_s),
        chain_hash=store.next_chain_hash(
            loaded.chain_hash, action, json.dumps(params, sort_keys=True)
        ),
        state=json.dumps(loaded.bench.to_snapshot()),
        bench=loaded.bench,
    )


def act(
    session: Session,
    bench_id: int,
    *,
    action: Any,
    params: dict[str, Any],
    actor: str | None,
    expected_sequence: int | None = None,
    role: Role | None = None,
) -> AppliedAction:
    """Apply one action to a bench and store its event.

    ``role`` is the acting user's: a supervisor's action (an :class:`~app.sim.ActionSpec`
    with ``role="supervisor"``, e.g. ``add_shelf_unit``) is refused without a supervisor's or
    admin's role.

    The state is loaded and the action computed with no transaction open; then one short write
    transaction advances the bench's sequence by compare-and-set and appends the event. When
    another server process stored an event in between, the action is recomputed on the new
    state (a few times, with a random back-off); should that keep happening, the last try
    takes the bench's lock first, so every action makes progress.

    Raises
    ------
    NotFound
        No such bench.
    Invalid
        Unknown action or bad parameter (the message lists what is allowed).
    Forbidden
        A supervisor's action by a technician (or with no role given).
    NotAllowedNow
        The bench is not in the state the action needs (the message says what comes first).
    Stale
        ``expected_sequence`` given and not the bench's newest sequence.
    """
    if not isinstance(action, str):
        raise Invalid("action: required, a string naming the action")
    try:
        params = validate_params(action, params)
    except InvalidAction as exc:
        raise Invalid(exc.message) from None
    if ACTIONS[action].role == "supervisor" and (
        role is None or not role.at_least(Role.supervisor)
    ):
        raise Forbidden(f"{action} is a supervisor's or admin's action")
    with _serialised(bench_id):
        for attempt in range(OPTIMISTIC_ATTEMPTS):
            record = get_bench(session, bench_id, refresh=True)
            _check_expected(expected_sequence, record.last_sequence)
            computed = _compute(load(session, record), action, params)
            try:
                with writing(session):
                    if not store.claim_next_sequence(session, bench_id, computed.sequence - 1):
                        raise _Overtaken()
                    event = _append(session, record, action, params, computed, actor)
            except (_Overtaken, IntegrityError):
                if expected_sequence is not None:  # another action landed after it was read
                    raise Stale(
                        f"expected_sequence {expected_sequence} is stale: another action was "
                        "stored on this bench meanwhile; reload the bench and try again"
                    ) from None
                time.sleep(random.uniform(0, _BACKOFF_S * 2**attempt))
                continue
            return _applied(record, event, computed)
        with writing(session):  # contended by other processes: take the bench's lock first
            locked = store.lock_bench(session, bench_id)
            if locked is None:
                raise NotFound(f"no bench with id {bench_id}")
            _check_expected(expected_sequence, locked.last_sequence)
            rows = _read_rows(session, locked, use_snapshots=True)
            computed = _compute(_rebuild(locked, rows, use_snapshots=True), action, params)
            if not store.claim_next_sequence(session, bench_id, computed.sequence - 1):
                raise RuntimeError("bench sequence moved while its row was locked")
            event = _append(session, locked, action, params, computed, actor)
        return _applied(locked, event, computed)


def _check_expected(expected: int | None, actual: int) -> None:
    if expected is not None and expected != actual:
        raise _stale(expected, actual)


def _append(
    session: Session,
    record: BenchRecord,
    action: str,
    params: dict[str, Any],
    computed: _Computed,
    actor: str | None,
) -> BenchEvent:
    """The rows of one action, inside the caller's write transaction."""
    event = store.insert_event(
        session,
        bench_id=record.id,
        sequence=computed.sequence,
        action=action,
        params=params,
        readings=computed.readings,
        sim_time_s=computed.sim_time_s,
        chain_hash=computed.chain_hash,
        actor=actor,
    )
    if action == "mount_platform":
        store.register_platform(
            session, record.id, str(params.get("model")), str(params.get("serial")), actor=actor
        )
    if computed.sequence % store.SNAPSHOT_EVERY == 0:
        store.insert_snapshot(session, record.id, computed.sequence, computed.state)
    return event


def _applied(record: BenchRecord, event: BenchEvent, computed: _Computed) -> AppliedAction:
    set_committed_value(record, "last_sequence", computed.sequence)
    state_cache.put(
        record.id,
        _Cached.of(computed.sequence, computed.chain_hash, computed.bench, computed.state),
    )
    return AppliedAction(event=event, readings=computed.readings, bench=computed.bench)


def _stale(expected: int, actual: int) -> Stale:
    return Stale(
        f"expected_sequence {expected} is stale: the bench is at sequence {actual}; "
        "reload the bench and try again",
        current=actual,
    )
