"""Two clients acting on one bench at once: actions are serialised, nothing lost or duplicated.

These tests commit for real (each thread has its own session, as two workers would), so they
clean up the bench they make. Within one process the service serialises actions on a bench with
a lock; across processes the compare-and-set on the bench's sequence does. The tests run both
ways: ``one_process`` keeps the lock, ``many_processes`` removes it, so the threads race on the
database as separate server processes would.
"""

from __future__ import annotations

import json
import threading
from collections.abc import Iterator
from contextlib import contextmanager

import pytest
from sqlalchemy import Engine, select
from sqlalchemy.orm import Session, sessionmaker

from app.db.bench_models import BenchEvent, BenchRecord
from app.db.benches import list_events
from app.schemas.benches import BenchCreate
from app.services import benches as svc
from app.services.benches import act, state_cache
from app.services.errors import Stale
from app.sim import Bench, BenchConfig


@contextmanager
def _no_lock(_bench_id: int) -> Iterator[None]:
    yield


@pytest.fixture(params=["one_process", "many_processes"], autouse=True)
def processes(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> str:
    if request.param == "many_processes":
        monkeypatch.setattr(svc, "_serialised", _no_lock)
    return str(request.param)


@pytest.fixture
def factory(own_engine: Engine) -> sessionmaker[Session]:
    """Sessions on the module's own database: these tests commit (``own_engine``)."""
    return sessionmaker(bind=own_engine, expire_on_commit=False)


@pytest.fixture
def bench_id(factory: sessionmaker[Session]) -> Iterator[int]:
    with factory() as session:
        body = BenchCreate(name="concurrent", latitude_deg=40.0, seed=5)
        bid = svc.create_bench(session, body, actor="test").id
    yield bid  # kept: bench events are append-only, and the audit chain covers them
    state_cache.clear()


def test_parallel_actions_are_serialised(factory: sessionmaker[Session], bench_id: int) -> None:
    threads, per_thread = 4, 6
    errors: list[BaseException] = []
    barrier = threading.Barrier(threads)

    def worker(k: int) -> None:
        try:
            barrier.wait()
            for _ in range(per_thread):
                with factory() as session:
                    direction = "cw" if k % 2 else "ccw"
                    act(
                        session,
                        bench_id,
                        action="tap_barrel",
                        params={"direction": direction},
                        actor=f"user{k}",
                    )
        except BaseException as exc:
            errors.append(exc)

    pool = [threading.Thread(target=worker, args=(k,)) for k in range(threads)]
    for t in pool:
        t.start()
    for t in pool:
        t.join(timeout=120)
    assert not errors, errors
    with factory() as session:
        events = list_events(session, bench_id)
        record = session.get(BenchRecord, bench_id)
        assert record is not None
        assert [e.sequence for e in events] == list(range(1, threads * per_thread + 1))
        assert record.last_sequence == threads * per_thread
        # The stored history replays to the stored readings.
        fresh = Bench.new(BenchConfig(latitude_deg=40.0, seed=5))
        for e in events:
            assert fresh.apply(e.action, json.loads(e.params), e.sequence).readings == json.loads(
                e.readings
            )
        state_cache.clear()
        rebuilt = svc.load(session, record, use_snapshots=False).bench
        assert rebuilt.public_state() == fresh.public_state()


def test_same_expected_sequence_one_wins(factory: sessionmaker[Session], bench_id: int) -> None:
    outcomes: list[int] = []
    barrier = threading.Barrier(2)
    lock = threading.Lock()

    def worker() -> None:
        barrier.wait()
        with factory() as session:
            try:
                act(
                    session,
                    bench_id,
                    action="read_compass",
                    params={},
                    actor="x",
                    expected_sequence=0,
                )
                code = 200
            except Stale:
                code = 409
        with lock:
            outcomes.append(code)

    pool = [threading.Thread(target=worker) for _ in range(2)]
    for t in pool:
        t.start()
    for t in pool:
        t.join(timeout=60)
    assert sorted(outcomes) == [200, 409]
    with factory() as session:
        count = len(
            session.execute(select(BenchEvent).where(BenchEvent.bench_id == bench_id))
            .scalars()
            .all()
        )
        assert count == 1


def test_expected_sequence_holds_when_another_action_lands_mid_read(
    factory: sessionmaker[Session],
    bench_id: int,
    monkeypatch: pytest.MonkeyPatch,
    processes: str,
) -> None:
    """Another process stores an event after this action read the bench's sequence but before
    it read the events (PostgreSQL's READ COMMITTED shows each statement what was committed
    meanwhile): the action, sent with the sequence it saw, must get 409, not be stored on top."""
    from app.db import benches as store

    if processes == "one_process":
        pytest.skip("the rival is another process: within one, the bench lock serialises them")

    with factory() as session:
        act(session, bench_id, action="read_compass", params={}, actor="a")
    state_cache.clear()  # make the action read the events
    real = store.list_events
    interfered = []

    def list_events_after_a_rival(*args: object, **kwargs: object) -> object:
        if not interfered:
            interfered.append(True)
            with factory() as rival:
                act(rival, bench_id, action="tap_barrel", params={"direction": "cw"}, actor="b")
        return real(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(store, "list_events", list_events_after_a_rival)
    with factory() as session, pytest.raises(Stale):
        act(session, bench_id, action="read_compass", params={}, actor="a", expected_sequence=1)
    assert interfered
    with factory() as session:
        assert [e.sequence for e in real(session, bench_id)] == [1, 2]
