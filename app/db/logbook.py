"""Rows and queries of the maintenance logbook: gyrocompass results, realignment epochs,
exclusions and corrections (thesis VIII; DESIGN.md §4, §5, §9).

Append-only: every function here inserts or reads; nothing is updated or deleted. Each insert
appends an audit entry whose content is exactly ``canonical_<record>(row)`` of the stored row,
so a verifier can recompute it from the row itself (:data:`AUDITED`).

The running average is aggregated here, in SQL, over one bench's epoch: ``COUNT``, ``SUM(x)``
and ``SUM(x²)`` of all its results read from the covering index
``(bench_id, epoch, id, azimuth_difference_arcmin)``, minus the same sums over the few results
that have left the average (excluded, or superseded by a correction). A correction keeps the
epoch of the result it corrects and takes its place (``position``) in the series.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime
from typing import Any

from sqlalchemy import Select, func, select, union
from sqlalchemy.orm import Session, aliased

from app.db.audit import add_record, iso, register_audited
from app.db.base import utcnow
from app.db.bench_models import PlatformRecord
from app.db.logbook_models import Adjustment, Exclusion, GyrocompassResult, Realignment

__all__ = [
    "AUDITED",
    "EpochStamp",
    "EpochSums",
    "ResultFilters",
    "ResultRow",
    "canonical_adjustment",
    "canonical_exclusion",
    "canonical_realignment",
    "canonical_result",
    "correction_of",
    "current_epoch",
    "epoch_stamp",
    "epoch_sums",
    "epoch_values",
    "exclusion_of",
    "first_result_at",
    "get_realignment",
    "get_result",
    "insert_adjustment",
    "insert_exclusion",
    "insert_realignment",
    "insert_result",
    "last_realignment",
    "list_adjustments",
    "list_exclusions",
    "list_realignments",
    "list_results",
    "models_mounted",
    "result_chain",
]


# --- canonical content (what the audit entry of each row covers) ---------------------------


def canonical_result(row: GyrocompassResult) -> dict[str, Any]:
    """The audited content of a gyrocompass result: every stored column."""
    return {
        "id": row.id,
        "bench_id": row.bench_id,
        "epoch": row.epoch,
        "platform_model": row.platform_model,
        "platform_serial": row.platform_serial,
        "azimuth_difference_arcmin": row.azimuth_difference_arcmin,
        "level_north_south_arcmin": row.level_north_south_arcmin,
        "level_east_west_arcmin": row.level_east_west_arcmin,
        "azimuth_limit_arcmin": row.azimuth_limit_arcmin,
        "level_limit_arcmin": row.level_limit_arcmin,
        "accepted": bool(row.accepted),
        "source": row.source,
        "note": row.note,
        "corrects_id": row.corrects_id,
        "position": row.position,
        "reason": row.reason,
        "epoch_count": row.epoch_count,
        "epoch_sum_arcmin": row.epoch_sum_arcmin,
        "epoch_sum_sq_arcmin2": row.epoch_sum_sq_arcmin2,
        "recorded_at": iso(row.recorded_at),
        "recorded_by": row.recorded_by,
    }


def canonical_realignment(row: Realignment) -> dict[str, Any]:
    """The audited content of a realignment epoch: every stored column."""
    return {
        "id": row.id,
        "bench_id": row.bench_id,
        "epoch": row.epoch,
        "azimuth_correction_arcmin": row.azimuth_correction_arcmin,
        "platforms_averaged": row.platforms_averaged,
        "note": row.note,
        "recorded_at": iso(row.recorded_at),
        "recorded_by": row.recorded_by,
    }


def canonical_exclusion(row: Exclusion) -> dict[str, Any]:
    """The audited content of an exclusion: every stored column."""
    return {
        "id": row.id,
        "bench_id": row.bench_id,
        "epoch": row.epoch,
        "result_id": row.result_id,
        "reason": row.reason,
        "recorded_at": iso(row.recorded_at),
        "recorded_by": row.recorded_by,
    }


def canonical_adjustment(row: Adjustment) -> dict[str, Any]:
    """The audited content of an adjustment: every stored column."""
    return {
        "id": row.id,
        "bench_id": row.bench_id,
        "kind": row.kind,
        "screw": row.screw,
        "amount": row.amount,
        "unit": row.unit,
        "note": row.note,
        "recorded_at": iso(row.recorded_at),
        "recorded_by": row.recorded_by,
    }


#: Every logbook table with its model and canonical-content function, for the audit verifier.
AUDITED: dict[str, tuple[type[Any], Callable[[Any], dict[str, Any]]]] = {
    "gyrocompass_results": (GyrocompassResult, canonical_result),
    "realignments": (Realignment, canonical_realignment),
    "logbook_exclusions": (Exclusion, canonical_exclusion),
    "logbook_adjustments": (Adjustment, canonical_adjustment),
}
for _entity, (_model, _canonical) in AUDITED.items():
    # verification recomputes each entry from the row itself (app.db.audit)
    register_audited(_entity, _model, _canonical)


# --- writes -----------------------------------------------------------------------------------


def models_mounted(session: Session, bench_id: int, serial: str) -> list[str]:
    """The platform models a unit of this serial was mounted on the bench as."""
    return list(
        session.execute(
            select(PlatformRecord.model).where(
                PlatformRecord.bench_id == bench_id, PlatformRecord.serial == serial
            )
        ).scalars()
    )


def current_epoch(session: Session, bench_id: int) -> int:
    """The bench's epoch: how many realignments it has had (0 before the first)."""
    value = session.execute(
        select(func.max(Realignment.epoch)).where(Realignment.bench_id == bench_id)
    ).scalar_one()
    return int(value or 0)


def insert_result(
    session: Session,
    *,
    bench_id: int,
    epoch: int,
    platform_model: str,
    platform_serial: str,
    azimuth_difference_arcmin: float,
    level_north_south_arcmin: float,
    level_east_west_arcmin: float,
    azimuth_limit_arcmin: float,
    level_limit_arcmin: float,
    accepted: bool,
    source: str,
    recorded_by: str,
    note: str = "",
    corrects: GyrocompassResult | None = None,
    reason: str = "",
) -> GyrocompassResult:
    """Insert a result (an original, or the correction of ``corrects``) with its audit entry.

    The caller holds the bench's lock (its rows' running sums are computed from the last one).
    """
    last = _last_row(session, bench_id, epoch)
    x = azimuth_difference_arcmin
    row = GyrocompassResult(
        epoch_count=(last[1] if last else 0) + 1,
        epoch_sum_arcmin=(last[2] if last else 0.0) + x,
        epoch_sum_sq_arcmin2=(last[3] if last else 0.0) + x * x,
        bench_id=bench_id,
        epoch=epoch,
        platform_model=platform_model,
        platform_serial=platform_serial,
        azimuth_difference_arcmin=azimuth_difference_arcmin,
        level_north_south_arcmin=level_north_south_arcmin,
        level_east_west_arcmin=level_east_west_arcmin,
        azimuth_limit_arcmin=azimuth_limit_arcmin,
        level_limit_arcmin=level_limit_arcmin,
        accepted=accepted,
        source=source,
        note=note,
        corrects_id=None if corrects is None else corrects.id,
        position=None if corrects is None else (corrects.position or corrects.id),
        reason=reason,
        recorded_at=utcnow(),
        recorded_by=recorded_by,
    )
    add_record(
        session,
        actor=recorded_by,
        action="gyrocompass_result.correct"
        if corrects is not None
        else "gyrocompass_result.record",
        entity="gyrocompass_results",
        record=row,
    )
    return row


def insert_realignment(
    session: Session,
    *,
    bench_id: int,
    epoch: int,
    azimuth_correction_arcmin: float,
    platforms_averaged: int,
    note: str,
    recorded_by: str,
) -> Realignment:
    """Insert the realignment that starts ``epoch`` (with its audit entry)."""
    row = Realignment(
        bench_id=bench_id,
        epoch=epoch,
        azimuth_correction_arcmin=azimuth_correction_arcmin,
        platforms_averaged=platforms_averaged,
        note=note,
        recorded_at=utcnow(),
        recorded_by=recorded_by,
    )
    add_record(
        session,
        actor=recorded_by,
        action="realignment.record",
        entity="realignments",
        record=row,
    )
    return row


def insert_exclusion(
    session: Session, *, result: GyrocompassResult, reason: str, recorded_by: str
) -> Exclusion:
    """Insert the exclusion of ``result`` from the running average (with its audit entry)."""
    row = Exclusion(
        bench_id=result.bench_id,
        epoch=result.epoch,
        result_id=result.id,
        reason=reason,
        recorded_at=utcnow(),
        recorded_by=recorded_by,
    )
    add_record(
        session,
        actor=recorded_by,
        action="gyrocompass_result.exclude",
        entity="logbook_exclusions",
        record=row,
    )
    return row


def insert_adjustment(
    session: Session,
    *,
    bench_id: int,
    kind: str,
    screw: int | None,
    amount: float,
    unit: str,
    note: str,
    recorded_by: str,
) -> Adjustment:
    """Insert an adjustment record (with its audit entry)."""
    row = Adjustment(
        bench_id=bench_id,
        kind=kind,
        screw=screw,
        amount=amount,
        unit=unit,
        note=note,
        recorded_at=utcnow(),
        recorded_by=recorded_by,
    )
    add_record(
        session,
        actor=recorded_by,
        action="adjustment.record",
        entity="logbook_adjustments",
        record=row,
    )
    return row


def list_adjustments(
    session: Session, *, bench_id: int | None, after: int | None, limit: int
) -> list[Adjustment]:
    query = select(Adjustment)
    if bench_id is not None:
        query = query.where(Adjustment.bench_id == bench_id)
    if after is not None:
        query = query.where(Adjustment.id > after)
    return list(session.execute(query.order_by(Adjustment.id).limit(limit)).scalars())


# --- single records ---------------------------------------------------------------------------


def get_result(session: Session, result_id: int) -> GyrocompassResult | None:
    return session.get(GyrocompassResult, result_id)


def get_realignment(session: Session, realignment_id: int) -> Realignment | None:
    return session.get(Realignment, realignment_id)


def correction_of(session: Session, result_id: int) -> GyrocompassResult | None:
    """The result that corrects ``result_id``, if any (at most one)."""
    return session.execute(
        select(GyrocompassResult).where(GyrocompassResult.corrects_id == result_id)
    ).scalar_one_or_none()


def exclusion_of(session: Session, result_id: int) -> Exclusion | None:
    return session.execute(
        select(Exclusion).where(Exclusion.result_id == result_id)
    ).scalar_one_or_none()


def result_chain(session: Session, result: GyrocompassResult) -> list[GyrocompassResult]:
    """The original and every correction of it, oldest first (the record's history)."""
    root = result.position or result.id
    return list(
        session.execute(
            select(GyrocompassResult)
            .where((GyrocompassResult.id == root) | (GyrocompassResult.position == root))
            .order_by(GyrocompassResult.id)
        ).scalars()
    )


def last_realignment(session: Session, bench_id: int) -> Realignment | None:
    return session.execute(
        select(Realignment)
        .where(Realignment.bench_id == bench_id)
        .order_by(Realignment.epoch.desc())
        .limit(1)
    ).scalar_one_or_none()


def first_result_at(session: Session, bench_id: int) -> datetime | None:
    """When the bench's first result was recorded (None before any)."""
    first = session.execute(
        select(GyrocompassResult.recorded_at)
        .where(GyrocompassResult.bench_id == bench_id)
        .order_by(GyrocompassResult.id)
        .limit(1)
    ).scalar_one_or_none()
    return first


# --- the running average's aggregates ---------------------------------------------------------


@dataclass(frozen=True)
class EpochSums:
    """COUNT, Σx, Σx² of the azimuth differences in the running average."""

    n: int
    total: float
    total_sq: float


@dataclass(frozen=True)
class EpochStamp:
    """What identifies an epoch's series: its last row (with the running sums stored on it)
    and (count, max id) of its exclusions and of its corrections."""

    last_id: int
    sums: EpochSums
    removed: tuple[int, int, int, int]


def _last_row(session: Session, bench_id: int, epoch: int) -> tuple[int, int, float, float] | None:
    """(id, count, Σx, Σx²) of the epoch's newest row: one step down the covering index."""
    row = session.execute(
        select(
            GyrocompassResult.id,
            GyrocompassResult.epoch_count,
            GyrocompassResult.epoch_sum_arcmin,
            GyrocompassResult.epoch_sum_sq_arcmin2,
        )
        .where(GyrocompassResult.bench_id == bench_id, GyrocompassResult.epoch == epoch)
        .order_by(GyrocompassResult.id.desc())
        .limit(1)
    ).one_or_none()
    if row is None:
        return None
    return int(row[0]), int(row[1]), float(row[2]), float(row[3])


def _removed_ids(bench_id: int, epoch: int, stamp: EpochStamp | None) -> Any:
    excluded = select(Exclusion.result_id.label("rid")).where(
        Exclusion.bench_id == bench_id, Exclusion.epoch == epoch
    )
    superseded = select(GyrocompassResult.corrects_id.label("rid")).where(
        GyrocompassResult.bench_id == bench_id,
        GyrocompassResult.epoch == epoch,
        GyrocompassResult.corrects_id.is_not(None),
    )
    if stamp is not None:
        excluded = excluded.where(Exclusion.id <= stamp.removed[1])
        superseded = superseded.where(GyrocompassResult.id <= stamp.removed[3])
    return union(excluded, superseded).subquery()


def epoch_stamp(session: Session, bench_id: int, epoch: int) -> EpochStamp:
    """The epoch's last row with its running sums, and (count, max id) of its exclusions and
    corrections: a few index lookups."""
    last = _last_row(session, bench_id, epoch)
    ex_n, ex_max = session.execute(
        select(func.count(), func.coalesce(func.max(Exclusion.id), 0)).where(
            Exclusion.bench_id == bench_id, Exclusion.epoch == epoch
        )
    ).one()
    co_n, co_max = session.execute(
        select(func.count(), func.coalesce(func.max(GyrocompassResult.id), 0)).where(
            GyrocompassResult.bench_id == bench_id,
            GyrocompassResult.epoch == epoch,
            GyrocompassResult.corrects_id.is_not(None),
        )
    ).one()
    sums = EpochSums(0, 0.0, 0.0) if last is None else EpochSums(last[1], last[2], last[3])
    return EpochStamp(
        last_id=0 if last is None else last[0],
        sums=sums,
        removed=(int(ex_n), int(ex_max), int(co_n), int(co_max)),
    )


def epoch_sums(
    session: Session, bench_id: int, epoch: int, stamp: EpochStamp | None = None
) -> EpochSums:
    """The running average's sums: the epoch's running sums on its last row minus the sums of
    the rows that have left the average (excluded, or superseded by a correction).

    With ``stamp``, exactly the records that stamp saw (a bench's writes are serialised on its
    row, so its ids grow in commit order): the sums and the detector state read in separate
    statements describe the same series, on PostgreSQL's read committed too.
    """
    if stamp is None:
        stamp = epoch_stamp(session, bench_id, epoch)
    x = GyrocompassResult.azimuth_difference_arcmin
    removed = _removed_ids(bench_id, epoch, stamp)
    rn, rtotal, rtotal_sq = session.execute(
        select(func.count(), func.coalesce(func.sum(x), 0.0), func.coalesce(func.sum(x * x), 0.0))
        .select_from(removed)
        .join(GyrocompassResult, removed.c.rid == GyrocompassResult.id)
        .where(GyrocompassResult.id <= stamp.last_id)
    ).one()
    return EpochSums(
        n=stamp.sums.n - int(rn),
        total=stamp.sums.total - float(rtotal),
        total_sq=stamp.sums.total_sq - float(rtotal_sq),
    )


def _fetch_plain(session: Session, query: Select[Any]) -> list[Any]:
    """All rows of a query of plain integer and float columns, fetched on the session's own
    DBAPI connection (in its transaction) without SQLAlchemy's per-row result objects: for an
    epoch's 100 000-value series that is ~50 ms instead of ~450 ms."""
    conn = session.connection()
    compiled = query.compile(dialect=conn.dialect)
    params = compiled.construct_params()
    args: Any = (
        tuple(params[name] for name in compiled.positiontup or ())
        if compiled.positional
        else params
    )
    cursor = conn.connection.dbapi_connection.cursor()  # type: ignore[union-attr]
    try:
        cursor.execute(str(compiled), args)
        return list(cursor.fetchall())
    finally:
        cursor.close()


def epoch_values(
    session: Session,
    bench_id: int,
    epoch: int,
    *,
    after_id: int = 0,
    stamp: EpochStamp | None = None,
) -> list[tuple[int, float]]:
    """The epoch's series in the running average, in order: ``(result id, azimuth)``.

    Read in id order from the covering index; the few removed rows are left out, and a
    correction in force takes the place of the original it replaces. With ``after_id`` only the
    results stored after it (the caller knows nothing else changed: the :func:`epoch_stamp`'s
    removed part is the same); with ``stamp`` only what it saw.
    """
    removed_q = _removed_ids(bench_id, epoch, stamp)
    removed = {int(r) for r in session.execute(select(removed_q.c.rid)).scalars()}
    corrections = select(GyrocompassResult.id, GyrocompassResult.position).where(
        GyrocompassResult.bench_id == bench_id,
        GyrocompassResult.epoch == epoch,
        GyrocompassResult.corrects_id.is_not(None),
    )
    if stamp is not None:
        corrections = corrections.where(GyrocompassResult.id <= stamp.removed[3])
    in_force = {
        int(cid): int(pos or cid)
        for cid, pos in session.execute(corrections).tuples()
        if int(cid) not in removed
    }
    query = (
        select(GyrocompassResult.id, GyrocompassResult.azimuth_difference_arcmin)
        .where(
            GyrocompassResult.bench_id == bench_id,
            GyrocompassResult.epoch == epoch,
            GyrocompassResult.id > after_id,
        )
        .order_by(GyrocompassResult.id)
    )
    if stamp is not None:
        query = query.where(GyrocompassResult.id <= stamp.last_id)
    rows = _fetch_plain(session, query)
    replacement_of = {pos: cid for cid, pos in in_force.items()}
    values = {int(i): float(v) for i, v in rows if int(i) in in_force}
    if len(values) < len(in_force):  # corrections stored before after_id (not re-read)
        missing = [cid for cid in in_force if cid not in values]
        values.update(
            (int(i), float(v))
            for i, v in session.execute(
                select(GyrocompassResult.id, GyrocompassResult.azimuth_difference_arcmin).where(
                    GyrocompassResult.id.in_(missing)
                )
            ).tuples()
        )
    out: list[tuple[int, float]] = []
    for i, v in rows:
        rid = int(i)
        if rid in in_force:
            continue  # placed at the original's position
        if rid in removed:
            cid = replacement_of.get(rid)
            if cid is not None:
                out.append((cid, values[cid]))
            continue
        out.append((rid, float(v)))
    return out


# --- listings (keyset pagination) -------------------------------------------------------------


@dataclass(frozen=True)
class ResultFilters:
    """Filters of the results listing; None means any."""

    bench_id: int | None = None
    serial: str | None = None
    accepted: bool | None = None
    recorded_from: datetime | None = None
    recorded_to: datetime | None = None
    current_only: bool = True
    corrections_only: bool = False
    newest_first: bool = False


@dataclass(frozen=True)
class ResultRow:
    """A result with what later records say of it."""

    result: GyrocompassResult
    exclusion: Exclusion | None
    superseded_by: int | None


def _results_query(filters: ResultFilters) -> Select[Any]:
    later = aliased(GyrocompassResult)
    query = (
        select(GyrocompassResult, Exclusion, later.id)
        .outerjoin(Exclusion, Exclusion.result_id == GyrocompassResult.id)
        .outerjoin(later, later.corrects_id == GyrocompassResult.id)
    )
    if filters.bench_id is not None:
        query = query.where(GyrocompassResult.bench_id == filters.bench_id)
    if filters.serial is not None:
        query = query.where(GyrocompassResult.platform_serial == filters.serial)
    if filters.accepted is not None:
        query = query.where(GyrocompassResult.accepted.is_(filters.accepted))
    if filters.recorded_from is not None:
        query = query.where(GyrocompassResult.recorded_at >= filters.recorded_from)
    if filters.recorded_to is not None:
        query = query.where(GyrocompassResult.recorded_at < filters.recorded_to)
    if filters.current_only:
        query = query.where(later.id.is_(None))
    if filters.corrections_only:
        query = query.where(GyrocompassResult.corrects_id.is_not(None))
    return query


def list_results(
    session: Session, filters: ResultFilters, *, after: int | None, limit: int
) -> list[ResultRow]:
    """One page of results: ``limit`` rows after the cursor position ``after`` (an id), in id
    order (or newest first)."""
    query = _results_query(filters)
    if filters.newest_first:
        if after is not None:
            query = query.where(GyrocompassResult.id < after)
        query = query.order_by(GyrocompassResult.id.desc())
    else:
        if after is not None:
            query = query.where(GyrocompassResult.id > after)
        query = query.order_by(GyrocompassResult.id)
    rows = session.execute(query.limit(limit)).tuples().all()
    return [ResultRow(result=r, exclusion=e, superseded_by=s) for r, e, s in rows]


def list_realignments(
    session: Session, *, bench_id: int | None, after: int | None, limit: int
) -> list[Realignment]:
    query = select(Realignment)
    if bench_id is not None:
        query = query.where(Realignment.bench_id == bench_id)
    if after is not None:
        query = query.where(Realignment.id > after)
    return list(session.execute(query.order_by(Realignment.id).limit(limit)).scalars())


def list_exclusions(
    session: Session, *, bench_id: int | None, after: int | None, limit: int
) -> list[Exclusion]:
    query = select(Exclusion)
    if bench_id is not None:
        query = query.where(Exclusion.bench_id == bench_id)
    if after is not None:
        query = query.where(Exclusion.id > after)
    return list(session.execute(query.order_by(Exclusion.id).limit(limit)).scalars())
