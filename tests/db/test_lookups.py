"""The driver-level lookups (``app/db/lookups.py``) answer what the ordinary statements answer.

They run on a pooled DBAPI connection outside any transaction, with the SQL and the type
conversions SQLAlchemy compiled once, so each is compared here with the same statement run the
ordinary way (inside a session's transaction) on committed rows, on both databases: the token
check (expiry compared through ``UTCDateTime``, the role read back as a ``Role``), revocation
seen at once, and a bench's stamp. On PostgreSQL the connection goes back to the pool with
transactions on again.
"""

from __future__ import annotations

import secrets
from collections.abc import Iterator
from datetime import timedelta
from typing import Any

import pytest
from sqlalchemy import Engine, create_engine, delete, text
from sqlalchemy.orm import Session, sessionmaker
from sqlalchemy.pool import StaticPool

from app.db.base import utcnow
from app.db.bench_models import BenchRecord
from app.db.benches import bench_stamp
from app.db.models import Role, User
from app.db.users import check_session, create_session, resolve_session, resolve_token
from app.schemas.benches import BenchCreate
from app.services import accounts
from app.services import benches as svc
from tests.conftest import PASSWORD


@pytest.fixture
def factory(own_engine: Engine) -> sessionmaker[Session]:
    """Sessions on the module's own database: these tests commit (``own_engine``)."""
    return sessionmaker(bind=own_engine, expire_on_commit=False)


@pytest.fixture
def user(factory: sessionmaker[Session]) -> Iterator[User]:
    with factory() as session:
        record = accounts.add_user(
            session,
            username=f"look-{secrets.token_hex(4)}",
            password=PASSWORD,
            role=Role.supervisor,
            full_name="Lookup Tester",
        )
    yield record  # kept: users and tokens are chained, a deleted one would break the chain


def _token(factory: sessionmaker[Session], user: User, **kwargs: object) -> str:
    from app.db.users import create_token

    with factory() as session:
        issued = create_token(session, user=user, label="lookup", **kwargs)  # type: ignore[arg-type]
        session.commit()
    return issued.token


def _both(factory: sessionmaker[Session], token: str) -> tuple[object, object]:
    """(the driver-level answer, the ordinary statement's answer inside a transaction)."""
    with factory() as idle:
        fast = resolve_token(idle, token)
        assert not idle.in_transaction()  # it ran outside the session
    with factory() as session:
        session.connection()  # a transaction is open: the lookup runs inside it
        ordinary = resolve_token(session, token)
        assert session.in_transaction()
        session.rollback()
    return fast, ordinary


def test_token_lookup_equals_the_ordinary_statement(
    factory: sessionmaker[Session], user: User
) -> None:
    token = _token(factory, user)
    fast, ordinary = _both(factory, token)
    assert fast == ordinary
    assert fast is not None
    assert fast.principal.role is Role.supervisor  # type: ignore[attr-defined]
    assert fast.principal.full_name == "Lookup Tester"  # type: ignore[attr-defined]
    assert fast.principal.created_at.tzinfo is not None  # type: ignore[attr-defined]
    assert fast.read_only is False  # type: ignore[attr-defined]
    assert fast.last_used_at is None  # type: ignore[attr-defined]
    assert _both(factory, "svl_not-a-token") == (None, None)


def test_token_expiry_is_compared_as_a_time(factory: sessionmaker[Session], user: User) -> None:
    live = _token(factory, user, expires_at=utcnow() + timedelta(minutes=5))
    gone = _token(factory, user, expires_at=utcnow() - timedelta(minutes=5))
    assert _both(factory, live)[0] is not None
    assert _both(factory, gone) == (None, None)


def test_revoked_token_is_refused_at_once(factory: sessionmaker[Session], user: User) -> None:
    token = _token(factory, user)
    assert _both(factory, token)[0] is not None
    with factory() as session:
        session.execute(
            text("UPDATE api_tokens SET revoked_at = :now WHERE user_id = :uid"),
            {"now": utcnow(), "uid": user.id},
        )
        session.commit()
    assert _both(factory, token) == (None, None)


def test_bench_stamp_equals_the_record(factory: sessionmaker[Session]) -> None:
    with factory() as session:
        record = svc.create_bench(
            session, BenchCreate(name="stamped", latitude_deg=-33.5, seed=4), actor="t"
        )
    try:
        with factory() as session:
            fast = bench_stamp(session, record.id)
            assert not session.in_transaction()
            assert fast == svc.stamp_of(svc.get_bench(session, record.id))
            assert bench_stamp(session, record.id + 10_000) is None
    finally:
        with factory() as session:
            session.execute(delete(BenchRecord).where(BenchRecord.id == record.id))
            session.commit()


def test_the_connection_returns_with_transactions_on(own_engine: Engine, user: User) -> None:
    # one connection only, so the next user is the lookup's own connection
    single = create_engine(own_engine.url, poolclass=StaticPool)
    try:
        factory = sessionmaker(bind=single, expire_on_commit=False)
        token = _token(factory, user)
        with factory() as session:
            assert resolve_token(session, token) is not None
        with factory() as session:
            session.execute(
                text("UPDATE users SET full_name = 'changed' WHERE id = :id"), {"id": user.id}
            )
            session.rollback()  # undone: the statement ran inside a transaction
        with factory() as session:
            name = session.execute(
                text("SELECT full_name FROM users WHERE id = :id"), {"id": user.id}
            ).scalar_one()
        assert name == "Lookup Tester"
    finally:
        single.dispose()


def test_session_check_equals_the_ordinary_statement(
    factory: sessionmaker[Session], user: User
) -> None:
    with factory() as session:
        cookie = create_session(session, user=user, lifetime_s=600).cookie_value
        session.commit()
    with factory() as idle:
        fast = check_session(idle, cookie)
        assert not idle.in_transaction()  # it ran outside the session
    with factory() as session:
        ordinary = resolve_session(session, cookie)
        assert fast is not None and ordinary is not None
        for name in ("id", "user_id", "csrf_token", "created_at", "expires_at", "revoked_at"):
            assert getattr(fast, name) == getattr(ordinary, name), name
        for name in ("id", "username", "full_name", "role", "is_active", "created_at"):
            assert getattr(fast.user, name) == getattr(ordinary.user, name), name
        assert fast.user.role is Role.supervisor
        assert fast.user.password_hash is None  # never read for a page request
        session.execute(
            text("UPDATE web_sessions SET revoked_at = :now WHERE user_id = :uid"),
            {"now": utcnow(), "uid": user.id},
        )
        session.commit()
    with factory() as idle:
        assert check_session(idle, cookie) is None
    with factory() as session:
        session.execute(text("DELETE FROM web_sessions WHERE user_id = :uid"), {"uid": user.id})
        session.commit()


def test_the_event_loop_lookups_answer_the_same(
    own_engine: Engine, factory: sessionmaker[Session], user: User
) -> None:
    """``one_or_none_async``: on PostgreSQL through the server's asynchronous pool (opened as
    the app's lifespan opens it) or, without one, a worker thread; on SQLite inline. Each
    answers what the synchronous lookup answers, and sees a revocation at once."""
    import asyncio
    from concurrent.futures import ThreadPoolExecutor

    from app.db import lookups
    from app.db.benches import bench_stamp_async
    from app.db.users import check_session_async, resolve_token_async

    token = _token(factory, user)
    with factory() as session:
        cookie = create_session(session, user=user, lifetime_s=600).cookie_value
        record = svc.create_bench(
            session, BenchCreate(name="stamped", latitude_deg=12.5, seed=5), actor="t"
        )
        session.commit()

    async def answers() -> tuple[object, ...]:
        with factory() as session:
            principal = await resolve_token_async(session, token)
            web = await check_session_async(session, cookie)
            stamp = await bench_stamp_async(session, record.id)
            missing = await bench_stamp_async(session, record.id + 10_000)
            assert not session.in_transaction()
        return principal, (web.id, web.user.username) if web else None, stamp, missing

    with factory() as session:
        web = check_session(session, cookie)
        expected = (
            resolve_token(session, token),
            (web.id, web.user.username) if web else None,
            bench_stamp(session, record.id),
            None,
        )

    async def with_pool() -> tuple[tuple[object, ...], int]:
        await lookups.open_async_lookups(own_engine)
        try:
            got = await answers()
            pool = lookups._async_pool_for(own_engine)
            used = pool.get_stats().get("requests_num", 0) if pool is not None else 0
            return got, used
        finally:
            await lookups.close_async_lookups(own_engine)

    def run(coroutine: Any) -> Any:
        # in a thread of its own: a browser test of the same worker may leave this thread's
        # event loop running
        with ThreadPoolExecutor(1) as pool:
            return pool.submit(asyncio.run, coroutine).result()

    # the rows are kept: benches and sessions are chained, a deleted one would break the chain
    assert run(answers()) == expected  # no pool: a thread (PostgreSQL) or inline
    got, used = run(with_pool())
    assert got == expected
    if own_engine.dialect.name == "postgresql":
        assert used >= 4  # the four lookups went through the loop's own pool
    else:
        assert used == 0  # SQLite never opens one
    with factory() as session:
        session.execute(
            text("UPDATE api_tokens SET revoked_at = :now WHERE user_id = :uid"),
            {"now": utcnow(), "uid": user.id},
        )
        session.commit()
    got, _ = run(with_pool())
    assert got[0] is None  # revoked: refused at once on the loop too


def test_run_stamp_is_the_audit_head_and_the_bench_stamp(factory: sessionmaker[Session]) -> None:
    """What a run page's cached render is keyed on: the audit chain's head as stored and the
    run's bench's stamp; it moves with any audited write; None for no such run; the loop's
    path answers the same."""
    import asyncio
    from concurrent.futures import ThreadPoolExecutor

    from sqlalchemy import select

    from app.db.models import AuditHead
    from app.db.runs import run_stamp, run_stamp_async
    from app.db.users import Principal
    from app.schemas.runs import RunCreate
    from app.services import runs as runs_svc

    with factory() as session:
        record = svc.create_bench(
            session, BenchCreate(name="run stamp", latitude_deg=20.0, seed=6), actor="t"
        )
        actor = Principal(
            id=0, username="t", role=Role.technician, full_name="T", created_at=utcnow()
        )
        run = runs_svc.start_run(
            session, RunCreate(procedure="table_leveling", bench_id=record.id), actor=actor
        )
    with factory() as session:
        head = session.execute(select(AuditHead.last_id).where(AuditHead.id == 1)).scalar_one()
        bench = svc.stamp_of(svc.get_bench(session, record.id))
        session.rollback()
        first = run_stamp(session, run.id)
        assert not session.in_transaction()
        assert first == (head, *bench)
        assert run_stamp(session, run.id + 10_000) is None

        def loop() -> Any:
            with ThreadPoolExecutor(1) as pool:
                return pool.submit(asyncio.run, run_stamp_async(session, run.id)).result()

        assert loop() == first
    with factory() as session:
        svc.create_bench(session, BenchCreate(name="another", latitude_deg=21.0), actor="t")
    with factory() as session:
        second = run_stamp(session, run.id)
        assert second is not None and second[0] > first[0] and second[1:] == first[1:]


def test_two_servers_on_one_engine_keep_their_own_pools(own_engine: Engine) -> None:
    """Two apps in one process on one engine, each on its own event loop (as two test servers
    are): each opens its own lookup pool, and one's shutdown leaves the other's working (it
    closed the other loop's pool: "future belongs to a different loop")."""
    import asyncio
    import threading
    from concurrent.futures import ThreadPoolExecutor

    from app.db import lookups
    from app.db.benches import bench_stamp_async

    with Session(own_engine, expire_on_commit=False) as session:
        record = svc.create_bench(
            session, BenchCreate(name="two loops", latitude_deg=10.0, seed=7), actor="t"
        )
        session.commit()
    opened = threading.Event()
    closed = threading.Event()

    async def first() -> tuple[object, object]:
        await lookups.open_async_lookups(own_engine)
        try:
            opened.set()
            await asyncio.get_running_loop().run_in_executor(None, closed.wait, 60)
            with Session(own_engine) as session:
                stamp = await bench_stamp_async(session, record.id)
            return stamp, lookups._async_pool_for(own_engine)
        finally:
            await lookups.close_async_lookups(own_engine)

    async def second() -> object:
        await lookups.open_async_lookups(own_engine)
        try:
            return lookups._async_pool_for(own_engine)
        finally:
            await lookups.close_async_lookups(own_engine)

    with ThreadPoolExecutor(2) as pool:
        one = pool.submit(asyncio.run, first())
        assert opened.wait(60)
        other = pool.submit(asyncio.run, second()).result()
        closed.set()
        stamp, own = one.result()
    assert stamp is not None and stamp[0] == record.id
    if own_engine.dialect.name == "postgresql":
        assert own is not None and other is not None and own is not other
    assert not [k for k in lookups._ASYNC_POOLS if k[0] == id(own_engine)]
