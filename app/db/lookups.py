"""Single-row lookups that every request makes, run at the driver's cost.

The token check of every API request and a bench's stamp (what every cached bench read checks)
are one indexed ``SELECT`` each. Through a ``Session`` (or even a Core ``Connection``) one costs
several times what the database spends on it: the unit of work, ``BEGIN``/``COMMIT``, the
execution context and the result object, each time. A :class:`Lookup` compiles its statement
once per dialect with SQLAlchemy — the same SQL, the same bind and result conversions of the
columns' types (``UTCDateTime``, ``Enum``) — and runs it on a pooled DBAPI connection with no
transaction around it: a lone ``SELECT`` is atomic by itself (SQLite in autocommit, PostgreSQL
with ``autocommit`` on for the one statement), so it holds no snapshot and takes no lock.

On PostgreSQL a lookup is a network round trip. Run from a worker thread it costs a thread hop
on each side and the two threads' handover of the GIL — under 32 connections more than the
lookup itself. A server therefore opens, for its event loop, a small pool of psycopg's
asynchronous connections (:func:`open_async_lookups`, from the app's lifespan) and
:meth:`Lookup.one_or_none_async` awaits the lookup on the loop: no thread, and the loop serves
other requests while the answer travels. Without that pool (a test client with no lifespan, or
a session in a transaction) it falls back to the worker thread; on SQLite (a local read that
never waits for a writer, WAL) it runs inline.

``tests/db/test_lookups.py`` checks each lookup against the same statement run the ordinary
way, on both databases and by both paths.
"""

from __future__ import annotations

import asyncio
import logging
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import anyio.to_thread
from sqlalchemy import Engine, Select
from sqlalchemy.engine import Dialect
from sqlalchemy.exc import DBAPIError
from sqlalchemy.exc import TimeoutError as PoolTimeoutError
from sqlalchemy.orm import Session

__all__ = [
    "ASYNC_LOOKUP_CONNECTIONS",
    "ASYNC_LOOKUP_TIMEOUT_S",
    "Lookup",
    "close_async_lookups",
    "open_async_lookups",
]

#: Connections of a server's asynchronous lookup pool: a lookup holds one for a round trip
#: (a fraction of a millisecond), so a few serve dozens of concurrent requests.
ASYNC_LOOKUP_CONNECTIONS = 8
#: How long a lookup waits for one of them before the request gets a 503 (as for the main pool).
ASYNC_LOOKUP_TIMEOUT_S = 10.0

_Processor = Callable[[Any], Any] | None


@dataclass(frozen=True)
class _Prepared:
    sql: str
    positional: tuple[str, ...] | None
    """Bind names in order for a positional paramstyle (SQLite's ``?``), else None."""
    binds: Mapping[str, _Processor]


class Lookup:
    """One ``SELECT`` returning at most one row, compiled once per dialect.

    Parameters
    ----------
    statement : Select
        With a ``bindparam`` for every value supplied at run time.
    """

    def __init__(self, statement: Select[Any]) -> None:
        self._statement = statement
        self._prepared: dict[str, _Prepared] = {}
        #: dialect name → the result conversions, made from the first answer's column types
        #: (PostgreSQL's type codes choose some of them).
        self._results: dict[str, tuple[_Processor, ...]] = {}
        self._lock = threading.Lock()

    def _prepare(self, dialect: Dialect) -> _Prepared:
        prepared = self._prepared.get(dialect.name)
        if prepared is not None:
            return prepared
        compiled = self._statement.compile(dialect=dialect)
        binds = {
            name: bind.type.dialect_impl(dialect).bind_processor(dialect)
            for name, bind in compiled.binds.items()
        }
        positional = tuple(compiled.positiontup or ()) if dialect.positional else None
        prepared = _Prepared(str(compiled), positional, binds)
        with self._lock:
            self._prepared[dialect.name] = prepared
        return prepared

    def one_or_none(self, session: Session, params: Mapping[str, Any]) -> tuple[Any, ...] | None:
        """Run the lookup with ``params`` (by bind name): the converted row, or None.

        On a pooled DBAPI connection when ``session`` is bound to an engine and has no
        transaction open; otherwise (a transaction the lookup must see, as in the tests' rolled
        back sessions) as an ordinary statement of the session, which the caller ends.

        Raises
        ------
        RuntimeError
            When the statement returns more than one row.
        """
        bind = session.get_bind()
        if not isinstance(bind, Engine) or session.in_transaction():
            row = session.connection().execute(self._statement, params).one_or_none()
            return tuple(row) if row is not None else None
        return self._convert(bind.dialect, self._run(bind, params))

    async def one_or_none_async(
        self, session: Session, params: Mapping[str, Any]
    ) -> tuple[Any, ...] | None:
        """:meth:`one_or_none` for the event loop: never blocks it on a network round trip.

        On PostgreSQL through the server's asynchronous pool when one is open on this loop,
        otherwise in a worker thread; on SQLite (and for a session in a transaction, as in the
        tests' rolled-back sessions, which only SQLite's inline path or a thread may use) as
        :meth:`one_or_none`.
        """
        bind = session.get_bind()
        if isinstance(bind, Engine) and bind.dialect.name == "postgresql":
            pool = _async_pool_for(bind) if not session.in_transaction() else None
            if pool is not None:
                return self._convert(bind.dialect, await self._run_async(pool, bind, params))
            return await anyio.to_thread.run_sync(self.one_or_none, session, params)
        if isinstance(bind, Engine) and bind.dialect.name == "sqlite":
            return self.one_or_none(session, params)
        return await anyio.to_thread.run_sync(self.one_or_none, session, params)

    def _convert(self, dialect: Dialect, rows: list[Any]) -> tuple[Any, ...] | None:
        if not rows:
            return None
        if len(rows) > 1:
            raise RuntimeError("a lookup statement returned more than one row")
        results = self._results[dialect.name]
        return tuple(
            processor(value) if processor is not None else value
            for processor, value in zip(results, rows[0], strict=True)
        )

    def _bound_args(self, prepared: _Prepared, params: Mapping[str, Any]) -> Any:
        values = {
            name: (processor(params[name]) if processor is not None else params[name])
            for name, processor in prepared.binds.items()
        }
        if prepared.positional is not None:
            return tuple(values[name] for name in prepared.positional)
        return values

    async def _run_async(self, pool: Any, engine: Engine, params: Mapping[str, Any]) -> list[Any]:
        import psycopg
        import psycopg_pool

        prepared = self._prepare(engine.dialect)
        args = self._bound_args(prepared, params)
        try:
            async with pool.connection(timeout=ASYNC_LOOKUP_TIMEOUT_S) as connection:
                cursor = await connection.execute(prepared.sql, args)
                rows: list[Any] = await cursor.fetchmany(2)
                self._result_processors(engine.dialect, cursor.description)
        except psycopg_pool.PoolTimeout as exc:
            # No connection in time: busy (or unreachable), as the main pool's timeout is.
            raise PoolTimeoutError(
                f"no lookup connection within {ASYNC_LOOKUP_TIMEOUT_S} s"
            ) from exc
        except psycopg.Error as exc:
            # A broken connection is discarded by the pool when it is returned; the error is
            # wrapped as SQLAlchemy wraps the same error on the synchronous path.
            raise DBAPIError.instance(prepared.sql, args, exc, psycopg.Error) from exc
        return rows

    def _result_processors(self, dialect: Dialect, description: Any) -> tuple[_Processor, ...]:
        results = self._results.get(dialect.name)
        if results is None:
            results = tuple(
                column.type.dialect_impl(dialect).result_processor(dialect, entry[1])
                for column, entry in zip(self._statement.selected_columns, description, strict=True)
            )
            with self._lock:
                self._results[dialect.name] = results
        return results

    def _run(self, engine: Engine, params: Mapping[str, Any]) -> list[Any]:
        prepared = self._prepare(engine.dialect)
        args = self._bound_args(prepared, params)
        dbapi_error: Any = engine.dialect.loaded_dbapi.Error
        postgres = engine.dialect.name == "postgresql"
        raw = engine.raw_connection()  # a pool checkout (pre-pinged on PostgreSQL)
        driver: Any = raw.driver_connection
        cursor = None
        invalidated = False
        try:
            if postgres:
                driver.autocommit = True  # one statement, one round trip, no transaction
            cursor = raw.cursor()
            cursor.execute(prepared.sql, args)
            rows: list[Any] = list(cursor.fetchmany(2))
            self._result_processors(engine.dialect, cursor.description)
            cursor.close()
        except dbapi_error as exc:
            if engine.dialect.is_disconnect(exc, driver, cursor):
                raw.invalidate(exc)
                invalidated = True
            # wrapped as SQLAlchemy wraps it (so a busy database is a 503, app/errors.py)
            raise DBAPIError.instance(prepared.sql, args, exc, dbapi_error) from exc
        finally:
            if postgres and not invalidated:
                try:
                    driver.autocommit = False  # the pool's next user gets transactions again
                except dbapi_error as exc:
                    raw.invalidate(exc)
            raw.close()  # back to the pool (reset there)
        return rows


@dataclass
class _AsyncPool:
    loop: asyncio.AbstractEventLoop
    pool: Any  # psycopg_pool.AsyncConnectionPool


#: (id(engine), id(loop)) → the asynchronous lookup pool a server opened for the engine on its
#: event loop. Keyed by both: two servers on one engine (two apps in one process, each with its
#: loop) each have their own, and one's shutdown closes only its own.
_ASYNC_POOLS: dict[tuple[int, int], _AsyncPool] = {}


def _async_pool_for(engine: Engine) -> Any:
    try:
        loop = asyncio.get_running_loop()
    except RuntimeError:
        return None
    entry = _ASYNC_POOLS.get((id(engine), id(loop)))
    return entry.pool if entry is not None and entry.loop is loop else None


async def open_async_lookups(engine: Engine) -> None:
    """Open the asynchronous lookup pool for ``engine`` on the running loop (PostgreSQL only).

    Called from the app's lifespan; connections are opened lazily, in the background, so a
    server starts (and stays up) while the database is unreachable.
    """
    loop = asyncio.get_running_loop()
    key = (id(engine), id(loop))
    known = _ASYNC_POOLS.get(key)
    if engine.dialect.name != "postgresql" or (known is not None and known.loop is loop):
        return
    from psycopg_pool import AsyncConnectionPool

    url = engine.url.set(drivername="postgresql")
    pool = AsyncConnectionPool(
        url.render_as_string(hide_password=False),
        min_size=1,
        max_size=ASYNC_LOOKUP_CONNECTIONS,
        kwargs={"autocommit": True},  # one statement, one round trip, no transaction
        open=False,
        name="surveyless-lookups",
        # Keep trying through an outage of any length (with the pool's back-off): the server
        # answers again by itself when the database is back. Its retries are not logged one
        # by one: the outage is one line of the app's (app.errors).
        reconnect_timeout=10.0**9,
    )
    logging.getLogger("psycopg.pool").setLevel(logging.ERROR)
    await pool.open(wait=False)
    _ASYNC_POOLS[key] = _AsyncPool(loop, pool)


async def close_async_lookups(engine: Engine) -> None:
    """Close what :func:`open_async_lookups` opened for ``engine`` (the app's shutdown)."""
    entry = _ASYNC_POOLS.pop((id(engine), id(asyncio.get_running_loop())), None)
    if entry is not None:
        await entry.pool.close()
