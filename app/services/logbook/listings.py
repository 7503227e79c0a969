"""The logbook's listings: keyset pages of results (filtered), realignments, exclusions and
adjustments, and the results streamed for an export in constant memory."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

from pydantic import BaseModel
from sqlalchemy.orm import Session

from app.db import logbook as store
from app.db.session import end_read
from app.schemas.logbook import (
    AdjustmentPublic,
    AdjustmentsPublic,
    ExclusionPublic,
    ExclusionsPublic,
    GyrocompassResultPublic,
    GyrocompassResultsPublic,
    RealignmentPublic,
    RealignmentsPublic,
)
from app.services.errors import Invalid
from app.services.logbook._common import (
    _after,
    _bench,
    _check_limit,
    _next_cursor,
    public_result,
)

__all__ = [
    "EXPORT_CHUNK",
    "ResultQuery",
    "check_listing",
    "export_results",
    "list_adjustments",
    "list_exclusions",
    "list_realignments",
    "list_results",
]

#: Rows read per short read transaction while an export streams.
EXPORT_CHUNK = 1000

_P = TypeVar("_P", bound=BaseModel)


@dataclass(frozen=True)
class ResultQuery:
    """A results listing: its filters, the cursor and the page size."""

    filters: store.ResultFilters
    cursor: str | None = None
    limit: int = 100


def _check_period(filters: store.ResultFilters) -> None:
    start, end = filters.recorded_from, filters.recorded_to
    if start is not None and end is not None and start > end:
        raise Invalid(
            f"recorded_from: {start.isoformat()} is after recorded_to {end.isoformat()}; "
            "the period must start before it ends",
            field="recorded_from",
        )


def list_results(session: Session, query: ResultQuery) -> GyrocompassResultsPublic:
    """One page of results (keyset pagination: ``next_cursor`` continues after the last).

    Raises
    ------
    Invalid
        A period that ends before it starts, a cursor not of this listing, a bad limit.
    """
    _check_period(query.filters)
    limit = _check_limit(query.limit)
    after = _after(query.cursor, "results", query.filters)
    if query.filters.bench_id is not None:
        _bench(session, query.filters.bench_id)
    rows = store.list_results(session, query.filters, after=after, limit=limit + 1)
    end_read(session)
    more = len(rows) > limit
    rows = rows[:limit]
    data = [public_result(r.result, r.exclusion, r.superseded_by) for r in rows]
    cursor = _next_cursor("results", query.filters, rows[-1].result.id) if more and rows else None
    return GyrocompassResultsPublic(data=data, count=len(data), next_cursor=cursor)


def export_results(
    session: Session, query: ResultQuery, *, everything: bool
) -> Iterator[GyrocompassResultPublic]:
    """Every result of the listing from the cursor on (or one page when not ``everything``),
    read :data:`EXPORT_CHUNK` rows at a time, each chunk in its own short read transaction:
    constant memory, and no transaction held while the rows are sent."""
    after = _after(query.cursor, "results", query.filters)
    remaining = None if everything else _check_limit(query.limit)
    while remaining is None or remaining > 0:
        size = EXPORT_CHUNK if remaining is None else min(EXPORT_CHUNK, remaining)
        rows = store.list_results(session, query.filters, after=after, limit=size)
        end_read(session)
        session.expunge_all()  # the rows sent are not kept in the identity map
        if not rows:
            return
        for r in rows:
            yield public_result(r.result, r.exclusion, r.superseded_by)
        after = rows[-1].result.id
        if remaining is not None:
            remaining -= len(rows)
        if len(rows) < size:
            return


def check_listing(session: Session, query: ResultQuery) -> None:
    """Raise what :func:`export_results` would, before a streamed response starts."""
    _check_period(query.filters)
    _after(query.cursor, "results", query.filters)
    _check_limit(query.limit)
    if query.filters.bench_id is not None:
        _bench(session, query.filters.bench_id)
    end_read(session)


def _page(
    session: Session,
    *,
    listing: str,
    rows_of: Callable[..., Sequence[Any]],
    public: type[_P],
    bench_id: int | None,
    cursor: str | None,
    limit: int,
) -> tuple[list[_P], str | None]:
    """One keyset page of a bench's (or every bench's) records, oldest first: the rows as
    ``public`` models and the cursor after the last (None on the last page)."""
    limit = _check_limit(limit)
    filters = {"bench_id": bench_id}
    after = _after(cursor, listing, filters)
    if bench_id is not None:
        _bench(session, bench_id)
    rows = list(rows_of(session, bench_id=bench_id, after=after, limit=limit + 1))
    end_read(session)
    more = len(rows) > limit
    rows = rows[:limit]
    return [public.model_validate(r) for r in rows], (
        _next_cursor(listing, filters, rows[-1].id) if more else None
    )


def list_realignments(
    session: Session, *, bench_id: int | None, cursor: str | None, limit: int
) -> RealignmentsPublic:
    data, after = _page(
        session,
        listing="realignments",
        rows_of=store.list_realignments,
        public=RealignmentPublic,
        bench_id=bench_id,
        cursor=cursor,
        limit=limit,
    )
    return RealignmentsPublic(data=data, count=len(data), next_cursor=after)


def list_exclusions(
    session: Session, *, bench_id: int | None, cursor: str | None, limit: int
) -> ExclusionsPublic:
    data, after = _page(
        session,
        listing="exclusions",
        rows_of=store.list_exclusions,
        public=ExclusionPublic,
        bench_id=bench_id,
        cursor=cursor,
        limit=limit,
    )
    return ExclusionsPublic(data=data, count=len(data), next_cursor=after)


def list_adjustments(
    session: Session, *, bench_id: int | None, cursor: str | None, limit: int
) -> AdjustmentsPublic:
    data, after = _page(
        session,
        listing="adjustments",
        rows_of=store.list_adjustments,
        public=AdjustmentPublic,
        bench_id=bench_id,
        cursor=cursor,
        limit=limit,
    )
    return AdjustmentsPublic(data=data, count=len(data), next_cursor=after)
