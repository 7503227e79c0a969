"""Shared pieces of the logbook's use cases: records or NotFound, the public form of a result, the
listings' cursor and page-size checks."""

from __future__ import annotations

import dataclasses
from typing import Any

from sqlalchemy.orm import Session

from app.db import benches as bench_store
from app.db import logbook as store
from app.db.bench_models import BenchRecord
from app.db.logbook_models import Exclusion, GyrocompassResult
from app.schemas.logbook import (
    MAX_LIMIT,
    GyrocompassResultPublic,
)
from app.services import cursors
from app.services.errors import Invalid, NotFound

__all__ = ["public_result"]


def _bench(session: Session, bench_id: int) -> BenchRecord:
    record = bench_store.get_bench(session, bench_id)
    if record is None:
        raise NotFound(f"no bench with id {bench_id}")
    return record


def _result(session: Session, result_id: int) -> GyrocompassResult:
    row = store.get_result(session, result_id)
    if row is None:
        raise NotFound(f"no gyrocompass result with id {result_id}")
    return row


def public_result(
    row: GyrocompassResult, exclusion: Exclusion | None = None, superseded_by: int | None = None
) -> GyrocompassResultPublic:
    out = GyrocompassResultPublic.model_validate(row)
    return out.model_copy(
        update={
            "excluded": exclusion is not None,
            "exclusion_reason": None if exclusion is None else exclusion.reason,
            "superseded_by": superseded_by,
        }
    )


def _filters_of(filters: store.ResultFilters | dict[str, Any]) -> dict[str, Any]:
    return dict(filters) if isinstance(filters, dict) else dataclasses.asdict(filters)


def _after(
    cursor: str | None, listing: str, filters: store.ResultFilters | dict[str, Any]
) -> int | None:
    """The id a cursor of ``listing`` under ``filters`` continues after (None: the start)."""
    if cursor is None:
        return None
    return cursors.decode(cursor, listing, _filters_of(filters))


def _next_cursor(listing: str, filters: store.ResultFilters | dict[str, Any], last_id: int) -> str:
    return cursors.encode(listing, _filters_of(filters), last_id)


def _check_limit(limit: int) -> int:
    if not 1 <= limit <= MAX_LIMIT:
        raise Invalid(f"limit must be between 1 and {MAX_LIMIT}, got {limit}", field="limit")
    return limit
