"""The logbook's records (thesis VIII): record, correct and exclude gyrocompass results, record
realignments and adjustments, and read a record with its history. Who may do what is in the
package's docstring."""

from __future__ import annotations

from sqlalchemy.orm import Session

from app.db import benches as bench_store
from app.db import logbook as store
from app.db import sites as site_store
from app.db.bench_models import BenchRecord
from app.db.models import Role
from app.db.session import end_read, writing
from app.schemas.logbook import (
    AdjustmentPublic,
    BarrelAdjustment,
    ExclusionCreate,
    ExclusionPublic,
    GyrocompassCorrectionCreate,
    GyrocompassResultCreate,
    GyrocompassResultPublic,
    LevelingAdjustment,
    RealignmentCreate,
    RealignmentPublic,
    ResultHistoryPublic,
)
from app.services.errors import Conflict, Forbidden, Invalid, NotFound
from app.services.logbook._common import _result, public_result
from app.sim.platform import PLATFORM_MODELS

__all__ = [
    "LogbookBody",
    "correct_result",
    "exclude_result",
    "get_result",
    "insert_logbook_record",
    "record_adjustment",
    "record_realignment",
    "record_result",
    "result_history",
]


def _verdict(
    azimuth: float, ns: float, ew: float, azimuth_limit: float, level_limit: float
) -> bool:
    """Accepted when the azimuth and both levels are within their limits (thesis VII.A.1)."""
    return abs(azimuth) <= azimuth_limit and abs(ns) <= level_limit and abs(ew) <= level_limit


def _platform_model(session: Session, bench: BenchRecord, serial: str) -> str:
    models = store.models_mounted(session, bench.id, serial)
    if len(models) == 1:
        return models[0]
    if len(models) > 1:
        raise Invalid(
            f"platform_model is required: serial {serial!r} was mounted on this bench as "
            f"{', '.join(sorted(models))}",
            field="platform_model",
        )
    if bench.site_id is not None:
        site = site_store.get_site(session, bench.site_id)
        if site is not None and site.platform_model in PLATFORM_MODELS:
            return site.platform_model
    return ""


# --- writes -----------------------------------------------------------------------------------


def _insert_result(
    session: Session, bench: BenchRecord, body: GyrocompassResultCreate, *, actor: str
) -> GyrocompassResultPublic:
    """The result's row, inside the caller's write transaction with the bench locked."""
    accepted = _verdict(
        body.azimuth_difference_arcmin,
        body.level_north_south_arcmin,
        body.level_east_west_arcmin,
        body.azimuth_limit_arcmin,
        body.level_limit_arcmin,
    )
    model = body.platform_model or _platform_model(session, bench, body.platform_serial)
    row = store.insert_result(
        session,
        bench_id=bench.id,
        epoch=store.current_epoch(session, bench.id),
        platform_model=model,
        platform_serial=body.platform_serial,
        azimuth_difference_arcmin=body.azimuth_difference_arcmin,
        level_north_south_arcmin=body.level_north_south_arcmin,
        level_east_west_arcmin=body.level_east_west_arcmin,
        azimuth_limit_arcmin=body.azimuth_limit_arcmin,
        level_limit_arcmin=body.level_limit_arcmin,
        accepted=accepted,
        source=body.source,
        note=body.note,
        recorded_by=actor,
    )
    return public_result(row)


def record_result(
    session: Session, bench_id: int, body: GyrocompassResultCreate, *, actor: str
) -> GyrocompassResultPublic:
    """Record a gyrocompass result on a bench (API.md: POST …/gyrocompass-results).

    Raises
    ------
    NotFound
        No such bench.
    """
    with writing(session):
        bench = bench_store.lock_bench(session, bench_id)
        if bench is None:
            raise NotFound(f"no bench with id {bench_id}")
        return _insert_result(session, bench, body, actor=actor)


def correct_result(
    session: Session,
    result_id: int,
    body: GyrocompassCorrectionCreate,
    *,
    actor: str,
    role: Role,
) -> GyrocompassResultPublic:
    """Correct a result: a new record, with the reason, that takes its place.

    Raises
    ------
    NotFound
        No such result.
    Forbidden
        Neither the recorder nor a supervisor or admin.
    Conflict
        The result was already corrected (correct the current record) or is excluded.
    """
    accepted = _verdict(
        body.azimuth_difference_arcmin,
        body.level_north_south_arcmin,
        body.level_east_west_arcmin,
        body.azimuth_limit_arcmin,
        body.level_limit_arcmin,
    )
    with writing(session):
        original = _result(session, result_id)
        if original.recorded_by != actor and not role.at_least(Role.supervisor):
            raise Forbidden(
                f"only {original.recorded_by!r}, who recorded it, or a supervisor may correct "
                f"result {result_id}"
            )
        bench_store.lock_bench(session, original.bench_id)
        later = store.correction_of(session, result_id)
        if later is not None:
            raise Conflict(
                f"result {result_id} was already corrected by result {later.id}; correct that one"
            )
        if store.exclusion_of(session, result_id) is not None:
            raise Conflict(f"result {result_id} is excluded from the running average")
        row = store.insert_result(
            session,
            bench_id=original.bench_id,
            epoch=original.epoch,
            platform_model=original.platform_model,
            platform_serial=original.platform_serial,
            azimuth_difference_arcmin=body.azimuth_difference_arcmin,
            level_north_south_arcmin=body.level_north_south_arcmin,
            level_east_west_arcmin=body.level_east_west_arcmin,
            azimuth_limit_arcmin=body.azimuth_limit_arcmin,
            level_limit_arcmin=body.level_limit_arcmin,
            accepted=accepted,
            source=original.source,
            note=body.note,
            recorded_by=actor,
            corrects=original,
            reason=body.reason.strip(),
        )
    return public_result(row)


def exclude_result(
    session: Session, result_id: int, body: ExclusionCreate, *, actor: str, role: Role
) -> ExclusionPublic:
    """Exclude a result from the running average (supervisor or admin), with the reason.

    Raises
    ------
    NotFound, Forbidden, Conflict
        No such result; not a supervisor; already excluded or superseded by a correction.
    """
    if not role.at_least(Role.supervisor):
        raise Forbidden("only a supervisor or admin may exclude a result from the running average")
    with writing(session):
        result = _result(session, result_id)
        bench_store.lock_bench(session, result.bench_id)
        if store.exclusion_of(session, result_id) is not None:
            raise Conflict(f"result {result_id} is already excluded")
        later = store.correction_of(session, result_id)
        if later is not None:
            raise Conflict(
                f"result {result_id} was corrected by result {later.id}; exclude the current one"
            )
        row = store.insert_exclusion(
            session, result=result, reason=body.reason.strip(), recorded_by=actor
        )
    return ExclusionPublic.model_validate(row)


def record_realignment(
    session: Session, bench_id: int, body: RealignmentCreate, *, actor: str, role: Role
) -> RealignmentPublic:
    """Record a readjustment of the table azimuth: it starts a new epoch (thesis VIII).

    Raises
    ------
    NotFound, Forbidden
        No such bench; not a supervisor or admin.
    Invalid
        No result counts since the last realignment and no ``platforms_averaged``: the
        correction is the mean of none (a second submit of the same realignment, most often),
        so how well the table is now aligned (σy = σx/√n) would be a guess.
    """
    if not role.at_least(Role.supervisor):
        raise Forbidden("only a supervisor or admin may record a realignment")
    with writing(session):
        bench = bench_store.lock_bench(session, bench_id)
        if bench is None:
            raise NotFound(f"no bench with id {bench_id}")
        return _insert_realignment(session, bench_id, body, actor=actor)


def _insert_realignment(
    session: Session, bench_id: int, body: RealignmentCreate, *, actor: str
) -> RealignmentPublic:
    """The realignment's row, inside the caller's write transaction with the bench locked."""
    epoch = store.current_epoch(session, bench_id)
    averaged = body.platforms_averaged
    if averaged is None:
        averaged = store.epoch_sums(session, bench_id, epoch).n
        if averaged == 0:
            raise Invalid(
                "platforms_averaged: no result counts in the running average since the last "
                "realignment (none recorded, or all excluded or superseded), so the "
                "correction is the mean of none; give how many platforms' results it "
                "averages (1 to 100000), or record the results first",
                field="platforms_averaged",
            )
    row = store.insert_realignment(
        session,
        bench_id=bench_id,
        epoch=epoch + 1,
        azimuth_correction_arcmin=body.azimuth_correction_arcmin,
        platforms_averaged=averaged,
        note=body.note,
        recorded_by=actor,
    )
    return RealignmentPublic.model_validate(row)


def record_adjustment(
    session: Session,
    bench_id: int,
    body: LevelingAdjustment | BarrelAdjustment,
    *,
    actor: str,
) -> AdjustmentPublic:
    """Record a leveling or barrel adjustment of a bench's table (any signed-in role).

    Raises
    ------
    NotFound
        No such bench.
    """
    with writing(session):
        if bench_store.lock_bench(session, bench_id) is None:
            raise NotFound(f"no bench with id {bench_id}")
        return _insert_adjustment(session, bench_id, body, actor=actor)


def _insert_adjustment(
    session: Session, bench_id: int, body: LevelingAdjustment | BarrelAdjustment, *, actor: str
) -> AdjustmentPublic:
    """The adjustment's row, inside the caller's write transaction with the bench locked."""
    if isinstance(body, LevelingAdjustment):
        kind, screw, amount, unit = "leveling", int(body.screw), body.turns, "turn"
    else:
        kind, screw, amount, unit = "barrel", None, body.degrees, "deg"
    row = store.insert_adjustment(
        session,
        bench_id=bench_id,
        kind=kind,
        screw=screw,
        amount=amount,
        unit=unit,
        note=body.note,
        recorded_by=actor,
    )
    return AdjustmentPublic.model_validate(row)


LogbookBody = GyrocompassResultCreate | RealignmentCreate | LevelingAdjustment | BarrelAdjustment


def insert_logbook_record(
    session: Session, bench_id: int, body: LogbookBody, *, actor: str
) -> tuple[str, int]:
    """Write one logbook record inside the caller's write transaction (a procedure step's
    decision writes its records with it): the bench locked, the same rows and checks as the
    use cases above (a realignment's role is the caller's to check). Returns its kind
    (``gyrocompass_result``, ``realignment``, ``adjustment``) and id.

    Raises
    ------
    NotFound
        No such bench.
    Invalid
        A realignment with nothing to average (as :func:`record_realignment`).
    """
    bench = bench_store.lock_bench(session, bench_id)
    if bench is None:
        raise NotFound(f"no bench with id {bench_id}")
    if isinstance(body, GyrocompassResultCreate):
        return "gyrocompass_result", _insert_result(session, bench, body, actor=actor).id
    if isinstance(body, RealignmentCreate):
        return "realignment", _insert_realignment(session, bench_id, body, actor=actor).id
    return "adjustment", _insert_adjustment(session, bench_id, body, actor=actor).id


# --- reads: records ---------------------------------------------------------------------------


def get_result(session: Session, result_id: int) -> GyrocompassResultPublic:
    row = _result(session, result_id)
    later = store.correction_of(session, result_id)
    exclusion = store.exclusion_of(session, result_id)
    end_read(session)
    return public_result(row, exclusion, None if later is None else later.id)


def result_history(session: Session, result_id: int) -> ResultHistoryPublic:
    """A record with its history: the original and every correction, the current one last."""
    row = _result(session, result_id)
    chain = store.result_chain(session, row)
    exclusions = {r.id: store.exclusion_of(session, r.id) for r in chain}
    bench_epoch = store.current_epoch(session, row.bench_id)
    end_read(session)
    items = []
    for i, r in enumerate(chain):
        nxt = chain[i + 1].id if i + 1 < len(chain) else None
        items.append(public_result(r, exclusions[r.id], nxt))
    return ResultHistoryPublic(current=items[-1], history=items, bench_epoch=bench_epoch)
