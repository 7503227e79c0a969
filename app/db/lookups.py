"""Single-row lookups that every request makes, run at the driver's cost.

The token check of every API request and a bench's stamp (what every cached bench read checks)
are one indexed ``SELECT`` each. Through a ``Session`` (or even a Core ``Connection``) one costs
several times what the database spends on it: the unit of work, ``BEGIN``/``COMMIT``, the
execution context and the result object, each time. A :class:`Lookup` compiles its statement
once per dialect with SQLAlchemy — the same SQL, the same bind and result conversions of the
columns' types (``UTCDateTime``, ``Enum``) — and runs it on a pooled DBAPI connection with no
transaction around it: a lone ``SELECT`` is atomic by itself (SQLite in autocommit, PostgreSQL
with ``autocommit`` on for the one statement), so it holds no snapshot and takes no lock.

``tests/db/test_lookups.py`` checks each lookup against the same statement run the ordinary
way, on both databases.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from sqlalchemy import Engine, Select
from sqlalchemy.engine import Dialect
from sqlalchemy.exc import DBAPIError
from sqlalchemy.orm import Session

__all__ = ["Lookup"]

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
        rows = self._run(bind, params)
        if not rows:
            return None
        if len(rows) > 1:
            raise RuntimeError("a lookup statement returned more than one row")
        results = self._results[bind.dialect.name]
        return tuple(
            processor(value) if processor is not None else value
            for processor, value in zip(results, rows[0], strict=True)
        )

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
        values = {
            name: (processor(params[name]) if processor is not None else params[name])
            for name, processor in prepared.binds.items()
        }
        args: Any = (
            tuple(values[name] for name in prepared.positional)
            if prepared.positional is not None
            else values
        )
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
