"""Append-only tables: triggers that refuse ``UPDATE`` and ``DELETE`` (DESIGN.md §9).

Used by the migrations (``op.execute`` of the statements below, through :func:`create` and
:func:`drop`), on SQLite and PostgreSQL:

- **SQLite**: ``BEFORE UPDATE`` and ``BEFORE DELETE`` triggers that ``RAISE(ABORT, …)``.
- **PostgreSQL**: a plpgsql function per table raising ``insufficient_privilege`` (SQLSTATE
  42501), called by a ``BEFORE UPDATE OR DELETE … FOR EACH ROW`` trigger and a
  ``BEFORE TRUNCATE`` statement trigger.

Every refusal's message starts with :data:`MESSAGE_PREFIX`, which :func:`is_violation`
recognises (``app/errors.py`` turns it into a clean 409, never a 500 showing SQL).

The triggers stop the application and anyone using its database role by mistake. The
table's *owner* can still drop or disable them (``ALTER TABLE … DISABLE TRIGGER USER``, or
``DROP TRIGGER`` on SQLite): that is what the audit chain's keyed MACs and checkpoints are for.
:func:`suspended` is that owner's switch, used by ``surveyless audit rekey`` (and by the tests
that play the tamperer), always inside one transaction so the triggers come back with it.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from sqlalchemy import Connection, text

__all__ = [
    "MESSAGE_PREFIX",
    "TABLES",
    "create",
    "create_statements",
    "drop",
    "drop_statements",
    "ensure",
    "is_violation",
    "missing",
    "suspended",
]

#: The tables made append-only by the migrations (the logbook's in 0006, the chain's in 0007,
#: the procedure runs' in 0008).
TABLES = (
    "audit_log",
    "bench_events",
    "gyrocompass_results",
    "realignments",
    "logbook_exclusions",
    "logbook_adjustments",
    "procedure_runs",
    "run_records",
    "run_signoffs",
    "run_logbook_links",
)

MESSAGE_PREFIX = "append-only:"


def _message(table: str) -> str:
    return f"{MESSAGE_PREFIX} {table} rows are never updated or deleted"


def create_statements(dialect: str, table: str) -> list[str]:
    """The SQL that makes ``table`` refuse ``UPDATE`` and ``DELETE`` on ``dialect``."""
    _check_name(table)
    message = _message(table)
    if dialect == "sqlite":
        return [
            f"CREATE TRIGGER {table}_no_{verb} BEFORE {verb.upper()} ON {table} "
            f"BEGIN SELECT RAISE(ABORT, '{message}'); END"
            for verb in ("update", "delete")
        ]
    if dialect == "postgresql":
        function = f"{table}_append_only"
        return [
            f"CREATE OR REPLACE FUNCTION {function}() RETURNS trigger LANGUAGE plpgsql AS $$ "
            f"BEGIN RAISE EXCEPTION '{message}' USING ERRCODE = 'insufficient_privilege'; END $$",
            f"CREATE TRIGGER {table}_append_only BEFORE UPDATE OR DELETE ON {table} "
            f"FOR EACH ROW EXECUTE FUNCTION {function}()",
            f"CREATE TRIGGER {table}_no_truncate BEFORE TRUNCATE ON {table} "
            f"FOR EACH STATEMENT EXECUTE FUNCTION {function}()",
        ]
    raise ValueError(f"append-only triggers are made for sqlite and postgresql, not {dialect}")


def drop_statements(dialect: str, table: str) -> list[str]:
    """The SQL that removes what :func:`create_statements` made."""
    _check_name(table)
    if dialect == "sqlite":
        return [f"DROP TRIGGER IF EXISTS {table}_no_{verb}" for verb in ("update", "delete")]
    if dialect == "postgresql":
        return [
            f"DROP TRIGGER IF EXISTS {table}_append_only ON {table}",
            f"DROP TRIGGER IF EXISTS {table}_no_truncate ON {table}",
            f"DROP FUNCTION IF EXISTS {table}_append_only()",
        ]
    raise ValueError(f"append-only triggers are made for sqlite and postgresql, not {dialect}")


def create(op: Any, table: str) -> None:
    """In a migration: make ``table`` append-only (``op`` is ``alembic.op``)."""
    for statement in create_statements(op.get_bind().dialect.name, table):
        op.execute(statement)


def drop(op: Any, table: str) -> None:
    """In a migration's downgrade: let ``table`` be updated and deleted again."""
    for statement in drop_statements(op.get_bind().dialect.name, table):
        op.execute(statement)


@contextmanager
def suspended(connection: Connection, table: str) -> Iterator[None]:
    """The triggers of ``table`` off for the rest of this block, in the caller's transaction.

    Only the table's owner may do this (on PostgreSQL ``ALTER TABLE … DISABLE TRIGGER USER``;
    on SQLite the triggers are dropped and created again). Meant for ``surveyless audit
    rekey`` and for tests that tamper on purpose; the transaction must be committed or rolled
    back as a whole, so the triggers are never left off.
    """
    dialect = connection.dialect.name
    if dialect == "postgresql":
        connection.execute(text(f"ALTER TABLE {_checked(table)} DISABLE TRIGGER USER"))
        try:
            yield
        finally:
            connection.execute(text(f"ALTER TABLE {table} ENABLE TRIGGER USER"))
        return
    for statement in drop_statements(dialect, table):
        connection.execute(text(statement))
    try:
        yield
    finally:
        for statement in create_statements(dialect, table):
            connection.execute(text(statement))


def _trigger_names(dialect: str, table: str) -> list[str]:
    if dialect == "sqlite":
        return [f"{table}_no_update", f"{table}_no_delete"]
    return [f"{table}_append_only", f"{table}_no_truncate"]


def missing(connection: Connection) -> list[str]:
    """The tables of :data:`TABLES` whose triggers are missing or disabled (dropped by the
    owner, or lost to a SQLite batch migration that recreated the table)."""
    dialect = connection.dialect.name
    if dialect == "sqlite":
        present = set(
            connection.execute(text("SELECT name FROM sqlite_master WHERE type = 'trigger'"))
            .scalars()
            .all()
        )
    elif dialect == "postgresql":
        present = set(
            connection.execute(
                text("SELECT tgname FROM pg_trigger WHERE NOT tgisinternal AND tgenabled <> 'D'")
            )
            .scalars()
            .all()
        )
    else:
        return []
    return [t for t in TABLES if not set(_trigger_names(dialect, t)) <= present]


def ensure(connection: Connection) -> list[str]:
    """Make every table of :data:`TABLES` append-only again where its triggers are missing or
    disabled (``surveyless migrate`` and ``serve`` call it); the tables it repaired."""
    repaired = missing(connection)
    dialect = connection.dialect.name
    for table in repaired:
        if dialect == "postgresql":
            connection.execute(text(f"ALTER TABLE {_checked(table)} ENABLE TRIGGER USER"))
        for statement in drop_statements(dialect, table) + create_statements(dialect, table):
            connection.execute(text(statement))
    return repaired


def is_violation(exc: BaseException) -> bool:
    """True when ``exc`` (a SQLAlchemy ``DBAPIError`` or a driver error) is a refusal of
    these triggers."""
    original = getattr(exc, "orig", None)
    return MESSAGE_PREFIX in str(original if original is not None else exc)


def _checked(table: str) -> str:
    _check_name(table)
    return table


def _check_name(table: str) -> None:
    if not table.replace("_", "").isalnum() or not table.isascii():
        raise ValueError(f"not a plain table name: {table!r}")
