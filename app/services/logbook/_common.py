"""Shared pieces of the logbook's use cases: records or NotFound, the public form of a result, the
listings' cursor and page-size checks."""

from __future__ import annotations

from sqlalchemy.orm import Session

from app.db import benches as bench_store
from app.db import logbook as store
from app.db.bench_models import BenchRecord
from app.db.logbook_models import Exclusion, GyrocompassResult
from app.schemas.logbook import (
    MAX_LIMIT,
    GyrocompassResultPublic,
)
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


def _after(cursor: str | None) -> int | None:
    if cursor is None:
        return None
    try:
        return store.decode_cursor(cursor)
    except ValueError as exc:
        raise Invalid(f"cursor: {exc}", field="cursor") from None


def _check_limit(limit: int) -> int:
    if not 1 <= limit <= MAX_LIMIT:
        raise Invalid(f"limit must be between 1 and {MAX_LIMIT}, got {limit}", field="limit")
    return limit
