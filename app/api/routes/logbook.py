"""The maintenance logbook (API.md "Logbook"; thesis VIII): gyrocompass results per bench, the
running average and its realignment recommendation, realignment epochs, exclusions,
corrections, a platform's history, and the listings other tools read.

Roles: a technician (or anyone with a token) may record a result, and correct one they recorded;
a supervisor or admin may correct any, exclude a result from the running average, and record a
realignment (403 otherwise).

Listings are cursor-paginated (``limit`` ≤ 1000, ``cursor`` from the previous page's
``next_cursor``). ``?format=csv`` and ``?format=json`` export the whole listing from the cursor on
(or ``limit`` rows when given), streamed: read and sent a thousand rows at a time.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator, Sequence
from datetime import UTC, datetime
from typing import Annotated, Any, Literal, Protocol

from fastapi import APIRouter, Body, Depends, Path, Query, Request, status
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import Response
from pydantic import BaseModel, BeforeValidator

from app.csvout import csv_stream, json_stream
from app.db.logbook import ResultFilters
from app.db.models import Role
from app.db.users import Principal
from app.deps import ApiUser, BenchIdPath, ResultIdPath, SessionDep, require_api_role
from app.schemas.logbook import (
    MAX_ID,
    MAX_LIMIT,
    AdjustmentPublic,
    AdjustmentsPublic,
    BarrelAdjustment,
    ChartParams,
    ChartsPublic,
    ExclusionCreate,
    ExclusionPublic,
    ExclusionsPublic,
    GyrocompassCorrectionCreate,
    GyrocompassResultCreate,
    GyrocompassResultPublic,
    GyrocompassResultsPublic,
    LevelingAdjustment,
    RealignmentCreate,
    RealignmentPublic,
    RealignmentsPublic,
    ResultHistoryPublic,
    RunningAverageParams,
    RunningAveragePublic,
)
from app.services import logbook as svc

router = APIRouter(tags=["logbook"])

SupervisorUser = Annotated[Principal, Depends(require_api_role(Role.supervisor))]
Limit = Annotated[int | None, Query(ge=1, le=MAX_LIMIT, description=f"page size, 1 to {MAX_LIMIT}")]
Cursor = Annotated[
    str | None,
    Query(
        max_length=200,
        description="the previous page's next_cursor",
        json_schema_extra={"x-rules": {"cursor": "a next_cursor this server issued"}},
    ),
]
Format = Annotated[
    Literal["json", "csv"] | None,
    Query(description="csv or json: export the whole listing, streamed"),
]
History = Annotated[
    bool, Query(description="include superseded records (the history of each correction)")
]
BenchId = BenchIdPath
ResultId = ResultIdPath
BenchFilter = Annotated[int | None, Query(ge=1, le=MAX_ID, description="only this bench")]
Serial = Annotated[str, Path(max_length=64, pattern=r"^[^\x00-\x1f\x7f]+$")]
SerialFilter = Annotated[
    str | None, Query(max_length=64, pattern=r"^[^\x00-\x1f\x7f]+$", description="only this serial")
]
_CSV: dict[int | str, dict[str, Any]] = {200: {"content": {"text/csv": {}, "application/json": {}}}}
_COLUMNS = list(GyrocompassResultPublic.model_fields)


class _Page(Protocol):
    @property
    def data(self) -> Sequence[BaseModel]: ...

    @property
    def next_cursor(self) -> str | None: ...


def _listing(
    fetch: Callable[[str | None, int], _Page],
    format: str | None,
    cursor: str | None,
    limit: int | None,
    columns: list[str],
    filename: str,
) -> Any:
    """A page (no ``format``), or the whole listing from ``cursor`` on exported as CSV or
    JSON, fetched a page of :data:`MAX_LIMIT` at a time (each its own short read) and streamed;
    with ``limit``, that many rows."""
    if format is None:
        return fetch(cursor, limit or 100)

    # The first page is read before the answer starts: a bad cursor (or any refusal) is then a
    # clear 422, not an error in the middle of a streamed 200.
    first = fetch(cursor, MAX_LIMIT if limit is None else min(limit, MAX_LIMIT))

    def rows() -> Iterator[BaseModel]:
        after, left = cursor, limit
        page = first
        while True:
            yield from page.data
            if left is not None:
                left -= len(page.data)
            if page.next_cursor is None or (left is not None and left <= 0):
                return
            after = page.next_cursor
            page = fetch(after, MAX_LIMIT if left is None else min(left, MAX_LIMIT))

    if format == "csv":
        return csv_stream(rows(), columns, filename)
    return json_stream(rows())


def _no_number(value: object) -> object:
    # pydantic would read "0.5" as a Unix time; the parameter is an ISO date or time
    if isinstance(value, str) and re.fullmatch(
        r"\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*", value
    ):
        raise ValueError("must be an ISO 8601 date or time (2026-01-31 or 2026-01-31T08:00:00Z)")
    return value


#: A time filter: an ISO 8601 date or time (UTC when no zone), never a bare number.
IsoTime = Annotated[datetime | None, BeforeValidator(_no_number)]


def _utc(value: datetime | None) -> datetime | None:
    if value is None or value.tzinfo is not None:
        return value
    return value.replace(tzinfo=UTC)


def _results(
    request: Request,
    session: SessionDep,
    query: svc.ResultQuery,
    format: str | None,
    *,
    everything_by_default: bool,
    filename: str,
) -> Any:
    """A page of results, or the whole listing streamed (``format``, or by default)."""
    paged = format is None and not (everything_by_default and query.limit == 0)
    if paged:
        return svc.list_results(session, query)
    limited = query.limit != 0
    if not limited:
        query = svc.ResultQuery(filters=query.filters, cursor=query.cursor, limit=MAX_LIMIT)
    svc.check_listing(session, query)
    rows = svc.export_results(session, query, everything=not limited)
    if format == "csv":
        return csv_stream(rows, _COLUMNS, filename)
    return json_stream(rows)


@router.post(
    "/benches/{bench_id}/gyrocompass-results",
    response_model=GyrocompassResultPublic,
    status_code=status.HTTP_201_CREATED,
    summary="Record a gyrocompass result on this bench's tilt table",
    description=(
        "The verdict `accepted` is |azimuth difference| ≤ `azimuth_limit_arcmin` (default 17′ "
        "= 2σx, thesis VII.B Table III) and both |level differences| ≤ `level_limit_arcmin` "
        "(default 12′ = 2 × 6′, eq 6.3); limits 1′ to 60′. Any signed-in role. The result "
        "joins the bench's current epoch."
    ),
)
def post_result(
    bench_id: BenchId, body: GyrocompassResultCreate, user: ApiUser, session: SessionDep
) -> GyrocompassResultPublic:
    return svc.record_result(session, bench_id, body, actor=user.username)


@router.get(
    "/benches/{bench_id}/gyrocompass-results",
    response_model=GyrocompassResultsPublic,
    summary="Every result on this bench, oldest first",
    description=(
        "Without `limit`, every (current) result, streamed; with `limit`, one page and its "
        "`next_cursor`. `history=true` adds the superseded records."
    ),
    responses=_CSV,
)
def get_bench_results(
    request: Request,
    bench_id: BenchId,
    _user: ApiUser,
    session: SessionDep,
    limit: Limit = None,
    cursor: Cursor = None,
    history: History = False,
    format: Format = None,
) -> Any:
    filters = ResultFilters(bench_id=bench_id, current_only=not history)
    query = svc.ResultQuery(filters=filters, cursor=cursor, limit=limit or 0)
    return _results(
        request,
        session,
        query,
        format,
        everything_by_default=True,
        filename=f"bench-{bench_id}-gyrocompass-results.csv",
    )


@router.get(
    "/benches/{bench_id}/running-average",
    response_model=RunningAveragePublic,
    summary="The running average since the last realignment, and whether to realign",
    description=(
        "`n`, `mean_arcmin`, `std_arcmin` (sample), `ci95_half_width_arcmin` (Student t, n − 1 "
        "degrees of freedom) of the current epoch's results (excluded and superseded ones left "
        "out); `floor`: the fixed errors (readout device, latitude; thesis VI.E) and the half "
        "width including them, √(h² + (1.96 σ_f)²). `realignment_recommended` and `reason`: a "
        "shift detected (CUSUM or EWMA, limits in `shift_detector`), `realign_every` results "
        "(default 16, thesis VIII), or the interval excluding zero by more than "
        "`offset_tolerance_arcmin`. `acceptance`: P(A|G), P(A|Ḡ) for the table's σy, and given "
        "its estimated offset."
    ),
)
async def get_running_average(
    bench_id: BenchId,
    _user: ApiUser,
    session: SessionDep,
    params: Annotated[RunningAverageParams, Query()],
) -> Response:
    # One lookup of the bench's audited stamp, awaited on the loop as the token check is; the
    # answer made at that stamp as it is, else computed in a worker thread.
    stamp, body = await svc.cached_running_average_json(session, bench_id, params)
    if body is None:
        body = await run_in_threadpool(svc.running_average_json, session, bench_id, params, stamp)
    return Response(body, media_type="application/json")


@router.get(
    "/benches/{bench_id}/logbook-charts",
    response_model=ChartsPublic,
    summary="The bench logbook's plots: control chart and histogram of the current epoch",
    description=(
        "The last `points` results of the epoch with the CUSUM sums, the EWMA statistic and "
        "its limits, the running mean; the histogram of the azimuth differences with the "
        "N(mean, σx²) curve scaled to counts."
    ),
)
def get_charts(
    bench_id: BenchId,
    _user: ApiUser,
    session: SessionDep,
    params: Annotated[ChartParams, Query()],
) -> ChartsPublic:
    return svc.charts(session, bench_id, params, points=params.points)


@router.post(
    "/benches/{bench_id}/realignments",
    response_model=RealignmentPublic,
    status_code=status.HTTP_201_CREATED,
    summary="Record a realignment (supervisor or admin): starts a new epoch",
    description=(
        "The running average counts only results recorded after it. `platforms_averaged` "
        "(default: the results in the running average now) sets the table's σy = σx/√n for "
        "the acceptance statistics."
    ),
)
def post_realignment(
    bench_id: BenchId, body: RealignmentCreate, user: SupervisorUser, session: SessionDep
) -> RealignmentPublic:
    return svc.record_realignment(session, bench_id, body, actor=user.username, role=user.role)


@router.get(
    "/benches/{bench_id}/realignments",
    response_model=RealignmentsPublic,
    summary="This bench's realignment epochs, oldest first",
    responses=_CSV,
)
def get_bench_realignments(
    bench_id: BenchId,
    _user: ApiUser,
    session: SessionDep,
    limit: Limit = None,
    cursor: Cursor = None,
    format: Format = None,
) -> Any:
    return _listing(
        lambda after, size: svc.list_realignments(
            session, bench_id=bench_id, cursor=after, limit=size
        ),
        format,
        cursor,
        limit,
        list(RealignmentPublic.model_fields),
        f"bench-{bench_id}-realignments.csv",
    )


@router.get(
    "/gyrocompass-results",
    response_model=GyrocompassResultsPublic,
    summary="Results across benches, filtered; newest first unless order=oldest",
    description=(
        "Filters: `bench_id`, `serial`, `accepted`, `recorded_from` ≤ recorded_at < "
        "`recorded_to` (ISO dates or times, UTC when no zone). Current records unless "
        "`history=true`. Paged (`limit`, default 100); `format=csv|json` exports."
    ),
    responses=_CSV,
)
def get_results(
    request: Request,
    _user: ApiUser,
    session: SessionDep,
    bench_id: BenchFilter = None,
    serial: SerialFilter = None,
    accepted: bool | None = None,
    recorded_from: IsoTime = None,
    recorded_to: IsoTime = None,
    order: Literal["newest", "oldest"] = "newest",
    history: History = False,
    limit: Limit = None,
    cursor: Cursor = None,
    format: Format = None,
) -> Any:
    filters = ResultFilters(
        bench_id=bench_id,
        serial=serial,
        accepted=accepted,
        recorded_from=_utc(recorded_from),
        recorded_to=_utc(recorded_to),
        current_only=not history,
        newest_first=order == "newest",
    )
    default = 0 if format is not None else 100
    query = svc.ResultQuery(filters=filters, cursor=cursor, limit=limit or default)
    return _results(
        request, session, query, format, everything_by_default=False, filename="gyrocompass.csv"
    )


@router.get(
    "/gyrocompass-results/{result_id}",
    response_model=GyrocompassResultPublic,
    summary="One result, with whether it is excluded or superseded",
)
def get_result(result_id: ResultId, _user: ApiUser, session: SessionDep) -> GyrocompassResultPublic:
    return svc.get_result(session, result_id)


@router.get(
    "/gyrocompass-results/{result_id}/history",
    response_model=ResultHistoryPublic,
    summary="A result's history: the original and every correction, the current one last",
)
def get_result_history(
    result_id: ResultId, _user: ApiUser, session: SessionDep
) -> ResultHistoryPublic:
    return svc.result_history(session, result_id)


@router.post(
    "/gyrocompass-results/{result_id}/corrections",
    response_model=GyrocompassResultPublic,
    status_code=status.HTTP_201_CREATED,
    summary="Correct a result: a new record, with a reason, that takes its place",
    description=(
        "By the user who recorded it, or a supervisor or admin (403 otherwise). 409 when it "
        "was already corrected (correct the current record) or is excluded. Nothing is "
        "overwritten: the original stays, superseded."
    ),
)
def post_correction(
    result_id: ResultId, body: GyrocompassCorrectionCreate, user: ApiUser, session: SessionDep
) -> GyrocompassResultPublic:
    return svc.correct_result(session, result_id, body, actor=user.username, role=user.role)


@router.post(
    "/gyrocompass-results/{result_id}/exclusion",
    response_model=ExclusionPublic,
    status_code=status.HTTP_201_CREATED,
    summary="Exclude a result from the running average (supervisor or admin), with a reason",
    description="409 when already excluded or superseded by a correction.",
)
def post_exclusion(
    result_id: ResultId, body: ExclusionCreate, user: SupervisorUser, session: SessionDep
) -> ExclusionPublic:
    return svc.exclude_result(session, result_id, body, actor=user.username, role=user.role)


@router.get(
    "/gyrocompass-corrections",
    response_model=GyrocompassResultsPublic,
    summary="Corrections (results that correct another), oldest first",
    responses=_CSV,
)
def get_corrections(
    request: Request,
    _user: ApiUser,
    session: SessionDep,
    bench_id: BenchFilter = None,
    limit: Limit = None,
    cursor: Cursor = None,
    format: Format = None,
) -> Any:
    filters = ResultFilters(bench_id=bench_id, current_only=False, corrections_only=True)
    default = 0 if format is not None else 100
    query = svc.ResultQuery(filters=filters, cursor=cursor, limit=limit or default)
    return _results(
        request, session, query, format, everything_by_default=False, filename="corrections.csv"
    )


@router.get(
    "/platforms/{serial:path}/gyrocompass-results",
    response_model=GyrocompassResultsPublic,
    summary="A platform's history: its results across benches, oldest first",
    responses=_CSV,
)
def get_platform_history(
    request: Request,
    serial: Serial,
    _user: ApiUser,
    session: SessionDep,
    history: History = False,
    limit: Limit = None,
    cursor: Cursor = None,
    format: Format = None,
) -> Any:
    filters = ResultFilters(serial=serial, current_only=not history)
    default = 0 if format is not None else 100
    query = svc.ResultQuery(filters=filters, cursor=cursor, limit=limit or default)
    return _results(
        request, session, query, format, everything_by_default=False, filename="platform.csv"
    )


@router.get(
    "/realignments",
    response_model=RealignmentsPublic,
    summary="Realignment epochs across benches, oldest first",
    responses=_CSV,
)
def get_realignments(
    _user: ApiUser,
    session: SessionDep,
    bench_id: BenchFilter = None,
    limit: Limit = None,
    cursor: Cursor = None,
    format: Format = None,
) -> Any:
    return _listing(
        lambda after, size: svc.list_realignments(
            session, bench_id=bench_id, cursor=after, limit=size
        ),
        format,
        cursor,
        limit,
        list(RealignmentPublic.model_fields),
        "realignments.csv",
    )


@router.post(
    "/benches/{bench_id}/adjustments",
    response_model=AdjustmentPublic,
    status_code=status.HTTP_201_CREATED,
    summary="Record an adjustment of the table: a leveling screw turned or the barrel rotated",
    description=(
        '`{"kind": "leveling", "screw": 1|2|3, "turns": ±5}` (+ raises the screw) or '
        '`{"kind": "barrel", "degrees": ±360}` (+ clockwise seen from above), with an '
        "optional `note`. Any signed-in role."
    ),
)
def post_adjustment(
    bench_id: BenchId,
    body: Annotated[LevelingAdjustment | BarrelAdjustment, Body(discriminator="kind")],
    user: ApiUser,
    session: SessionDep,
) -> AdjustmentPublic:
    return svc.record_adjustment(session, bench_id, body, actor=user.username)


@router.get(
    "/benches/{bench_id}/adjustments",
    response_model=AdjustmentsPublic,
    summary="This bench's adjustments, oldest first",
    responses=_CSV,
)
def get_bench_adjustments(
    bench_id: BenchId,
    _user: ApiUser,
    session: SessionDep,
    limit: Limit = None,
    cursor: Cursor = None,
    format: Format = None,
) -> Any:
    return _listing(
        lambda after, size: svc.list_adjustments(
            session, bench_id=bench_id, cursor=after, limit=size
        ),
        format,
        cursor,
        limit,
        list(AdjustmentPublic.model_fields),
        f"bench-{bench_id}-adjustments.csv",
    )


@router.get(
    "/exclusions",
    response_model=ExclusionsPublic,
    summary="Exclusions from the running average, oldest first",
    responses=_CSV,
)
def get_exclusions(
    _user: ApiUser,
    session: SessionDep,
    bench_id: BenchFilter = None,
    limit: Limit = None,
    cursor: Cursor = None,
    format: Format = None,
) -> Any:
    return _listing(
        lambda after, size: svc.list_exclusions(
            session, bench_id=bench_id, cursor=after, limit=size
        ),
        format,
        cursor,
        limit,
        list(ExclusionPublic.model_fields),
        "exclusions.csv",
    )


__all__ = ["router"]
