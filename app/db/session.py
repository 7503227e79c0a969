"""Engine, session factory and the two kinds of transaction.

Transactions say what they do (DESIGN.md §2):

- **Reads** use SQLAlchemy's ordinary autobegin. On SQLite that is a *deferred* ``BEGIN``: in WAL
  mode a reader takes no lock that blocks a writer, and many read at once. A reader ends its
  transaction with :func:`end_read` as soon as its rows are loaded, before it computes or
  renders, so no snapshot is held across a computation.
- **Writes** go through :func:`writing`, which starts the transaction with ``BEGIN IMMEDIATE`` on
  SQLite (the write lock is taken at once, so a second writer waits for it up to the busy timeout
  instead of failing on a lock upgrade) and commits at the end of the block. A unit of work that
  writes loads what it needs, computes, and only then opens its short ``writing`` block.
  PostgreSQL needs no such care: its row locks are taken by the statements themselves.

A burst waits rather than fails: the pool is sized for the server's worker threads, and SQLite
waits up to :data:`SQLITE_BUSY_TIMEOUT_S` for the write lock. A request that still cannot get the
database gets a 503 with ``Retry-After`` (see :func:`is_database_busy` and ``app/errors.py``).
"""

from __future__ import annotations

import os
import sqlite3
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Literal

from sqlalchemy import Engine, create_engine, event
from sqlalchemy.engine import make_url
from sqlalchemy.exc import DBAPIError, OperationalError
from sqlalchemy.exc import TimeoutError as PoolTimeoutError
from sqlalchemy.orm import Session, sessionmaker

__all__ = [
    "POOL_CAPACITY",
    "POOL_SIZE",
    "POOL_TIMEOUT_S",
    "SQLITE_BUSY_TIMEOUT_S",
    "WORKER_THREADS",
    "StorageFault",
    "end_read",
    "is_database_busy",
    "is_database_unreachable",
    "make_engine",
    "make_session_factory",
    "storage_fault",
    "writing",
]

#: Connections kept open between bursts (transactions are short, so fewer than the threads).
POOL_SIZE = 20
#: Every thread that can hold a connection at once: AnyIO's 40 worker threads (a request holds
#: at most one) and the event loop (SQLite token and session lookups), so under a burst no
#: request waits for a connection and the loop never does.
POOL_CAPACITY = 40 + 1  # WORKER_THREADS + the loop
#: Worker threads for synchronous handlers (AnyIO's default, set explicitly by the app).
WORKER_THREADS = POOL_CAPACITY - 1
#: Extra connections opened under a burst, closed again when it has passed.
POOL_MAX_OVERFLOW = POOL_CAPACITY - POOL_SIZE
#: How long a request waits for a free connection before it gets a 503.
POOL_TIMEOUT_S = 10.0
#: How long a SQLite writer waits for another writer's lock before it gets a 503.
SQLITE_BUSY_TIMEOUT_S = 10.0

#: Execution option that makes :func:`_on_begin` start a SQLite transaction IMMEDIATE.
_WRITE_OPTION = "surveyless_write"


def make_engine(url: str, *, echo: bool = False) -> Engine:
    """Create an engine for ``url``, configuring SQLite pragmas and the parent folder."""
    parsed = make_url(url)
    pool: dict[str, Any] = {
        "pool_size": POOL_SIZE,
        "max_overflow": POOL_MAX_OVERFLOW,
        "pool_timeout": POOL_TIMEOUT_S,
    }
    if parsed.get_backend_name() == "sqlite":
        database = parsed.database
        in_memory = not database or database == ":memory:" or database.startswith("file:")
        if not in_memory:
            assert database is not None
            Path(database).parent.mkdir(parents=True, exist_ok=True)
            _owner_only(Path(database))
        engine = create_engine(
            url,
            echo=echo,
            connect_args={"check_same_thread": False, "timeout": SQLITE_BUSY_TIMEOUT_S},
            **({} if in_memory else pool),
        )
        _configure_sqlite(engine)
        return engine
    if parsed.get_backend_name() == "postgresql" and parsed.drivername == "postgresql":
        parsed = parsed.set(drivername="postgresql+psycopg")
    return create_engine(parsed, echo=echo, pool_pre_ping=True, **pool)


def _owner_only(path: Path) -> None:
    """Create the SQLite file owner-only (0600) before SQLite does, and keep its journal files
    so: the logbook is nobody else's to read on a shared machine."""
    if not path.exists():
        os.close(os.open(path, os.O_WRONLY | os.O_CREAT, 0o600))
    for companion in (path, path.with_name(path.name + "-wal"), path.with_name(path.name + "-shm")):
        if companion.exists() and companion.stat().st_mode & 0o077:
            companion.chmod(0o600)


def _configure_sqlite(engine: Engine) -> None:
    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_connection: Any, _record: Any) -> None:
        # Take transaction control from pysqlite so the BEGIN below is what runs.
        dbapi_connection.isolation_level = None
        cursor = dbapi_connection.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        database = engine.url.database
        if database and database != ":memory:" and not database.startswith("file:"):
            _owner_only(Path(database))  # the -wal and -shm files WAL mode just made
        cursor.execute("PRAGMA foreign_keys=ON")
        cursor.execute(f"PRAGMA busy_timeout={int(SQLITE_BUSY_TIMEOUT_S * 1000)}")
        cursor.close()

    @event.listens_for(engine, "begin")
    def _on_begin(connection: Any) -> None:
        statement = (
            "BEGIN IMMEDIATE" if connection.get_execution_options().get(_WRITE_OPTION) else "BEGIN"
        )
        # Straight to the driver: BEGIN is not a statement worth SQLAlchemy's execution
        # pipeline, which would cost more than the rest of a token check. SQLAlchemy does not
        # wrap errors raised in this event, so a busy database is wrapped here, as it would be.
        try:
            connection.connection.driver_connection.execute(statement)
        except sqlite3.Error as exc:
            raise OperationalError(statement, None, exc) from exc


def make_session_factory(engine: Engine) -> sessionmaker[Session]:
    return sessionmaker(bind=engine, expire_on_commit=False)


def end_read(session: Session) -> None:
    """End a read transaction, keeping the loaded objects usable (they are not expired).

    Called as soon as a request has read what it needs: the connection goes back to the pool
    and no snapshot is held while the request computes or renders.

    Raises
    ------
    RuntimeError
        When the session holds unsaved changes: writes belong in :func:`writing`.
    """
    if session.new or session.dirty or session.deleted:
        raise RuntimeError("end_read() on a session with unsaved changes; use writing()")
    if session.in_transaction():
        session.commit()  # a read-only commit: nothing is written, nothing is expired


@contextmanager
def writing(session: Session) -> Iterator[Session]:
    """A short write transaction: ``BEGIN IMMEDIATE`` on SQLite, committed at the end.

    Any read transaction still open is ended first, so the write starts from a fresh snapshot
    and takes the lock at once. On an exception the transaction is rolled back and the
    exception propagates.
    """
    end_read(session)
    session.connection(execution_options={_WRITE_OPTION: True})
    try:
        yield session
        session.commit()
    except BaseException:
        session.rollback()
        raise


def is_database_busy(exc: BaseException) -> bool:
    """True for the errors that mean "the database is busy now, try again shortly".

    SQLite's "database is locked" after the busy timeout, and a pool with no free connection
    within :data:`POOL_TIMEOUT_S`. They become 503 with ``Retry-After``, never 500.
    """
    if isinstance(exc, PoolTimeoutError):
        return True
    if isinstance(exc, OperationalError):
        text = str(exc.orig).lower() if exc.orig is not None else str(exc).lower()
        return "database is locked" in text or "database table is locked" in text
    return False


#: Words of the drivers' messages when the server cannot be reached at all (not a busy lock).
_UNREACHABLE = (
    "connection refused",
    "could not connect",
    "connection failed",
    "server closed the connection",
    "terminating connection",
    "connection is closed",
    "connection timeout expired",
    "timeout expired",
    "no route to host",
    "name or service not known",
    "could not translate host name",
    "the database system is starting up",
    "the database system is shutting down",
    "unable to open database file",
    "couldn't get a connection",
    "consuming input failed",
    "server conn crashed",
    "ssl syscall error",
    "eof detected",
)


def is_database_unreachable(exc: BaseException) -> bool:
    """True for the errors that mean "the database cannot be reached" (an outage): a refused or
    dropped connection, an unknown host, a server starting or shutting down, a file that cannot
    be opened; from SQLAlchemy, psycopg, or psycopg's pool (the event-loop lookups)."""
    seen: set[int] = set()
    current: BaseException | None = exc
    while current is not None and id(current) not in seen:
        seen.add(id(current))
        name = type(current).__name__
        module = type(current).__module__
        if name == "PoolTimeout" and module.startswith("psycopg_pool"):
            return True
        text = str(current).lower()
        if isinstance(current, DBAPIError) and current.connection_invalidated:
            return True
        if any(word in text for word in _UNREACHABLE) and (
            isinstance(current, OperationalError | DBAPIError)
            or module.startswith(("psycopg", "sqlite3"))
        ):
            return True
        orig = getattr(current, "orig", None)
        current = orig if isinstance(orig, BaseException) else current.__cause__
    return False


#: What :func:`storage_fault` names: the database refuses writes (a read-only file, directory,
#: file system or transaction), its disk is full, or writing to the disk failed.
StorageFault = Literal["read-only", "full", "io-error"]

#: Words of the drivers' messages for each storage fault (SQLite's and PostgreSQL's), checked
#: in this order.
_STORAGE_FAULTS: tuple[tuple[StorageFault, tuple[str, ...]], ...] = (
    (
        "read-only",
        (
            "attempt to write a readonly database",  # SQLITE_READONLY (file, dir or mode=ro)
            "in a read-only transaction",  # PostgreSQL 25006 (default_transaction_read_only)
            "read-only file system",  # EROFS
        ),
    ),
    (
        "full",
        (
            "database or disk is full",  # SQLITE_FULL (ENOSPC)
            "no space left on device",  # PostgreSQL 53100 disk_full, and ENOSPC anywhere
            "disk quota exceeded",  # EDQUOT
            "could not extend file",  # PostgreSQL 53100 disk_full
        ),
    ),
    ("io-error", ("disk i/o error",)),  # SQLITE_IOERR_* (EFBIG at a file-size limit, EIO)
)
#: PostgreSQL's SQLSTATEs for the same faults.
_STORAGE_SQLSTATES: dict[str, StorageFault] = {"25006": "read-only", "53100": "full"}


def storage_fault(exc: BaseException) -> StorageFault | None:
    """Which storage fault ``exc`` is, or None for any other error.

    ``"read-only"`` when the database cannot be written at all (SQLite's "attempt to write a
    readonly database": the file, its folder or its file system made read-only, or an engine
    opened ``mode=ro``; PostgreSQL's read-only transaction), ``"full"`` when its disk is full
    (SQLite's "database or disk is full", PostgreSQL's ``disk_full``), ``"io-error"`` when
    writing failed (SQLite's "disk I/O error", e.g. a write past a file-size limit). The write
    was rolled back: nothing of it is stored. They become a 503 (read-only) or a 507 (full,
    I/O error) saying so, never a 500 (``app/errors.py``); reads go on working.
    """
    seen: set[int] = set()
    current: BaseException | None = exc
    while current is not None and id(current) not in seen:
        seen.add(id(current))
        sqlstate = getattr(current, "sqlstate", None)
        if isinstance(sqlstate, str) and sqlstate in _STORAGE_SQLSTATES:
            return _STORAGE_SQLSTATES[sqlstate]
        text = str(current).lower()
        if isinstance(current, DBAPIError | sqlite3.Error) or type(current).__module__.startswith(
            "psycopg"
        ):
            for fault, words in _STORAGE_FAULTS:
                if any(word in text for word in words):
                    return fault
        orig = getattr(current, "orig", None)
        current = orig if isinstance(orig, BaseException) else current.__cause__
    return None
