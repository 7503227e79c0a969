"""The maintenance logbook's use cases (thesis VIII; DESIGN.md §4, §5, §9): record gyrocompass
results, correct and exclude them, record realignments, and the running average with its
realignment recommendation, floor, shift detector and acceptance statistics.

Who may do what (the API and the pages both go through here):

- record a result: any signed-in user (technician and up);
- correct a result: the user who recorded it, or a supervisor or admin;
- exclude a result from the running average, record a realignment: supervisor or admin.

The running average is aggregated in SQL (``app/db/logbook.py``). The shift detector needs
the epoch's series in order, but only through a state of a few numbers
(:class:`~app.stats.control.ShiftDetectorState`): the state is kept per process, keyed by the
epoch and the detector's parameters, and checked against the epoch's stamp (its last result and
what has left the average) on every request; new results are fed to it, anything else rebuilds
it from the stored series.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import special
from sqlalchemy.orm import Session

from app.db import benches as bench_store
from app.db import logbook as store
from app.db import sites as site_store
from app.db.bench_models import BenchRecord, PlatformRecord
from app.db.logbook_models import Exclusion, GyrocompassResult
from app.db.models import Role
from app.db.session import end_read, writing
from app.physics.budget import error_budget
from app.physics.earth import earth_model
from app.physics.loops import ErrorSources, design_loop_gains
from app.physics.readout import readout_error_budget
from app.schemas.logbook import (
    MAX_LIMIT,
    AcceptancePublic,
    AdjustmentPublic,
    AdjustmentsPublic,
    BarrelAdjustment,
    ChartsPublic,
    ControlChartPublic,
    DetectorPublic,
    ExclusionCreate,
    ExclusionPublic,
    ExclusionsPublic,
    FloorPublic,
    GyrocompassCorrectionCreate,
    GyrocompassResultCreate,
    GyrocompassResultPublic,
    GyrocompassResultsPublic,
    HistogramPublic,
    LevelingAdjustment,
    RealignmentCreate,
    RealignmentPublic,
    RealignmentsPublic,
    ResultHistoryPublic,
    RunningAverageParams,
    RunningAveragePublic,
)
from app.services.caching import LRU
from app.services.errors import Conflict, Forbidden, Invalid, NotFound
from app.stats.acceptance import acceptance_given_table_offset, acceptance_probabilities
from app.stats.averaging import half_interval_with_floor, mean_interval_from_sums
from app.stats.control import (
    ShiftDetectorState,
    advance_shift_detector,
    cusum,
    ewma,
    realignment_decision,
    shift_detector_start,
)

__all__ = [
    "EXPORT_CHUNK",
    "ResultQuery",
    "charts",
    "clear_caches",
    "correct_result",
    "exclude_result",
    "export_results",
    "get_result",
    "list_adjustments",
    "list_exclusions",
    "list_realignments",
    "list_results",
    "public_result",
    "record_adjustment",
    "record_realignment",
    "record_result",
    "result_history",
    "running_average",
]

#: Rows read per short read transaction while an export streams.
EXPORT_CHUNK = 1000
_CONFIDENCE = 0.95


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


def _verdict(
    azimuth: float, ns: float, ew: float, azimuth_limit: float, level_limit: float
) -> bool:
    """Accepted when the azimuth and both levels are within their limits (thesis VII.A.1)."""
    return abs(azimuth) <= azimuth_limit and abs(ns) <= level_limit and abs(ew) <= level_limit


def _platform_model(session: Session, bench: BenchRecord, serial: str) -> str:
    from sqlalchemy import select

    models = list(
        session.execute(
            select(PlatformRecord.model).where(
                PlatformRecord.bench_id == bench.id, PlatformRecord.serial == serial
            )
        ).scalars()
    )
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
        if site is not None and site.platform_model:
            return site.platform_model[:64]
    return ""


# --- writes -----------------------------------------------------------------------------------


def record_result(
    session: Session, bench_id: int, body: GyrocompassResultCreate, *, actor: str
) -> GyrocompassResultPublic:
    """Record a gyrocompass result on a bench (API.md: POST …/gyrocompass-results).

    Raises
    ------
    NotFound
        No such bench.
    """
    accepted = _verdict(
        body.azimuth_difference_arcmin,
        body.level_north_south_arcmin,
        body.level_east_west_arcmin,
        body.azimuth_limit_arcmin,
        body.level_limit_arcmin,
    )
    with writing(session):
        bench = bench_store.lock_bench(session, bench_id)
        if bench is None:
            raise NotFound(f"no bench with id {bench_id}")
        model = body.platform_model or _platform_model(session, bench, body.platform_serial)
        row = store.insert_result(
            session,
            bench_id=bench_id,
            epoch=store.current_epoch(session, bench_id),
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
    if isinstance(body, LevelingAdjustment):
        kind, screw, amount, unit = "leveling", int(body.screw), body.turns, "turn"
    else:
        kind, screw, amount, unit = "barrel", None, body.degrees, "deg"
    with writing(session):
        if bench_store.lock_bench(session, bench_id) is None:
            raise NotFound(f"no bench with id {bench_id}")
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


def list_adjustments(
    session: Session, *, bench_id: int | None, cursor: str | None, limit: int
) -> AdjustmentsPublic:
    limit = _check_limit(limit)
    after = _after(cursor)
    if bench_id is not None:
        _bench(session, bench_id)
    rows = store.list_adjustments(session, bench_id=bench_id, after=after, limit=limit + 1)
    end_read(session)
    more = len(rows) > limit
    rows = rows[:limit]
    data = [AdjustmentPublic.model_validate(r) for r in rows]
    return AdjustmentsPublic(
        data=data, count=len(data), next_cursor=store.encode_cursor(rows[-1].id) if more else None
    )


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


@dataclass(frozen=True)
class ResultQuery:
    """A results listing: its filters, the cursor and the page size."""

    filters: store.ResultFilters
    cursor: str | None = None
    limit: int = 100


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


def list_results(session: Session, query: ResultQuery) -> GyrocompassResultsPublic:
    """One page of results (keyset pagination: ``next_cursor`` continues after the last)."""
    limit = _check_limit(query.limit)
    after = _after(query.cursor)
    if query.filters.bench_id is not None:
        _bench(session, query.filters.bench_id)
    rows = store.list_results(session, query.filters, after=after, limit=limit + 1)
    end_read(session)
    more = len(rows) > limit
    rows = rows[:limit]
    data = [public_result(r.result, r.exclusion, r.superseded_by) for r in rows]
    cursor = store.encode_cursor(rows[-1].result.id) if more and rows else None
    return GyrocompassResultsPublic(data=data, count=len(data), next_cursor=cursor)


def export_results(
    session: Session, query: ResultQuery, *, everything: bool
) -> Iterator[GyrocompassResultPublic]:
    """Every result of the listing from the cursor on (or one page when not ``everything``),
    read :data:`EXPORT_CHUNK` rows at a time, each chunk in its own short read transaction:
    constant memory, and no transaction held while the rows are sent."""
    after = _after(query.cursor)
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
    _after(query.cursor)
    _check_limit(query.limit)
    if query.filters.bench_id is not None:
        _bench(session, query.filters.bench_id)
    end_read(session)


def list_realignments(
    session: Session, *, bench_id: int | None, cursor: str | None, limit: int
) -> RealignmentsPublic:
    limit = _check_limit(limit)
    after = _after(cursor)
    if bench_id is not None:
        _bench(session, bench_id)
    rows = store.list_realignments(session, bench_id=bench_id, after=after, limit=limit + 1)
    end_read(session)
    more = len(rows) > limit
    rows = rows[:limit]
    data = [RealignmentPublic.model_validate(r) for r in rows]
    return RealignmentsPublic(
        data=data, count=len(data), next_cursor=store.encode_cursor(rows[-1].id) if more else None
    )


def list_exclusions(
    session: Session, *, bench_id: int | None, cursor: str | None, limit: int
) -> ExclusionsPublic:
    limit = _check_limit(limit)
    after = _after(cursor)
    if bench_id is not None:
        _bench(session, bench_id)
    rows = store.list_exclusions(session, bench_id=bench_id, after=after, limit=limit + 1)
    end_read(session)
    more = len(rows) > limit
    rows = rows[:limit]
    data = [ExclusionPublic.model_validate(r) for r in rows]
    return ExclusionsPublic(
        data=data, count=len(data), next_cursor=store.encode_cursor(rows[-1].id) if more else None
    )


# --- the running average ----------------------------------------------------------------------

#: Per-process detector states: (bench, epoch, detector parameters) → (stamp, state).
_STATES: LRU[tuple[object, ...], tuple[store.EpochStamp, ShiftDetectorState]] = LRU(256)


def clear_caches() -> None:
    _STATES.clear()
    _floor.cache_clear()


def _detector_key(params: RunningAverageParams) -> tuple[object, ...]:
    return (
        params.detector,
        params.platform_sigma_arcmin,
        params.cusum_k_sigma,
        params.cusum_h_sigma,
        params.ewma_lambda,
        params.ewma_l_sigma,
    )


def _fresh_state(params: RunningAverageParams) -> ShiftDetectorState:
    return shift_detector_start(
        params.platform_sigma_arcmin,
        detector=params.detector,
        reference_k_sigma=params.cusum_k_sigma,
        decision_h_sigma=params.cusum_h_sigma,
        smoothing=params.ewma_lambda,
        limit_width_sigma=params.ewma_l_sigma,
    )


def _detector_state(
    session: Session, bench_id: int, epoch: int, params: RunningAverageParams
) -> tuple[store.EpochStamp, ShiftDetectorState]:
    """The detectors after the epoch's series (as of its stamp), fed only what is new since
    the last request."""
    stamp = store.epoch_stamp(session, bench_id, epoch)
    key = (bench_id, epoch, *_detector_key(params))
    cached = _STATES.get(key)
    if cached is not None and cached[0] == stamp:
        return stamp, cached[1]
    seen = cached[0] if cached is not None else None
    if (
        cached is not None
        and seen is not None
        and seen.removed == stamp.removed
        and (seen.last_id < stamp.last_id)
    ):
        values = store.epoch_values(session, bench_id, epoch, after_id=seen.last_id, stamp=stamp)
        state = advance_shift_detector(cached[1], [v for _, v in values])
    else:
        values = store.epoch_values(session, bench_id, epoch, stamp=stamp)
        state = advance_shift_detector(_fresh_state(params), [v for _, v in values])
    _STATES.put(key, (stamp, state))
    return stamp, state


@lru_cache(maxsize=128)
def _floor(
    latitude_deg: float, latitude_error_arcmin: float, readout_device: str, earth_preset: str
) -> tuple[float, float, float]:
    """(device σ, latitude term, fixed floor σ) of the azimuth, arc minutes (thesis VI.E)."""
    sources = ErrorSources.from_api_units(latitude_error_arcmin=latitude_error_arcmin)
    budget = error_budget(latitude_deg, sources, design_loop_gains(earth_model(earth_preset)))
    axis = readout_error_budget(budget, readout_device).azimuth
    return axis.readout_device_arcmin, axis.latitude_error_arcmin, axis.fixed_floor_arcmin


def _latitude_error(session: Session, bench: BenchRecord) -> float:
    if bench.site_id is not None:
        site = site_store.get_site(session, bench.site_id)
        if site is not None:
            return float(site.latitude_uncertainty_arcmin)
    return 1.0


def running_average(
    session: Session, bench_id: int, params: RunningAverageParams
) -> RunningAveragePublic:
    """The running average since the last realignment (API.md; thesis VIII, DESIGN §4).

    ``n``, mean, sample σ and the Student-t 95 % half width h_t of the epoch's results
    (excluded and superseded ones left out); beside it the half width including the fixed
    floor, ``√(h_t² + (c σ_f)²)`` with c = 1.96 (VI.E; never narrower than h_t); the recommendation with its reason; the shift detector's
    limits; P(A|G), P(A|Ḡ) for the table's σy and the risk given its estimated offset.

    Raises
    ------
    NotFound
        No such bench.
    """
    bench = _bench(session, bench_id)
    epoch = store.current_epoch(session, bench_id)
    stamp, state = _detector_state(session, bench_id, epoch, params)
    sums = store.epoch_sums(session, bench_id, epoch, stamp)
    last = store.last_realignment(session, bench_id)
    since = last.recorded_at if last is not None else store.first_result_at(session, bench_id)
    latitude_error = _latitude_error(session, bench)
    end_read(session)

    interval = mean_interval_from_sums(sums.n, sums.total, sums.total_sq, _CONFIDENCE)
    decision = realignment_decision(
        interval,
        state,
        params.realign_every,
        offset_tolerance_arcmin=params.offset_tolerance_arcmin,
    )
    device_arcmin, latitude_arcmin, fixed = _floor(
        bench.latitude_deg, latitude_error, bench.readout_device, bench.earth_preset
    )
    floor_half = float(half_interval_with_floor(1.0, fixed, 1, _CONFIDENCE).floor_arcmin)
    with_floor = None
    if interval.half_width is not None:
        # the Student-t interval of the random part combined with the floor c σ_f (VI.E)
        with_floor = math.hypot(interval.half_width, floor_half)
    floor = FloorPublic(
        readout_device=bench.readout_device,
        readout_device_arcmin=device_arcmin,
        latitude_error_arcmin=latitude_arcmin,
        fixed_floor_arcmin=fixed,
        floor_half_width_arcmin=floor_half,
        ci95_half_width_with_floor_arcmin=with_floor,
    )
    sigma = params.platform_sigma_arcmin
    detector = DetectorPublic(
        detector=params.detector,
        platform_sigma_arcmin=sigma,
        cusum_k_sigma=params.cusum_k_sigma,
        cusum_h_sigma=params.cusum_h_sigma,
        cusum_limit_arcmin=params.cusum_h_sigma * sigma,
        cusum_upper_sigma=state.cusum_upper_sigma,
        cusum_lower_sigma=state.cusum_lower_sigma,
        ewma_lambda=params.ewma_lambda,
        ewma_l_sigma=params.ewma_l_sigma,
        ewma_arcmin=state.ewma_arcmin,
        ewma_limit_arcmin=state.ewma_limit_half_width_arcmin(max(state.n, 1)),
        alarm_index=state.alarm_index,
        alarm_direction=state.alarm_direction,
        change_index=state.change_index,
    )
    averaged = last.platforms_averaged if last is not None else params.initial_platforms_averaged
    acceptance = _acceptance(params, averaged, last is not None, interval.mean, interval.n)
    return RunningAveragePublic(
        bench_id=bench_id,
        epoch=epoch,
        n=interval.n,
        mean_arcmin=interval.mean,
        std_arcmin=interval.std,
        ci95_half_width_arcmin=interval.half_width,
        since=since,
        realignment_recommended=decision.recommended,
        reason=decision.reason,
        trigger=decision.trigger,
        readjust_by_arcmin=decision.readjust_by_arcmin,
        results_until_due=decision.results_until_due,
        realign_every=params.realign_every,
        offset_tolerance_arcmin=params.offset_tolerance_arcmin,
        floor=floor,
        shift_detector=detector,
        acceptance=acceptance,
    )


def _acceptance(
    params: RunningAverageParams,
    averaged: int,
    from_realignment: bool,
    mean: float | None,
    n: int,
) -> AcceptancePublic:
    sx = params.platform_sigma_arcmin
    a = params.acceptance_limit_arcmin
    sy = sx / math.sqrt(averaged)
    avg = acceptance_probabilities(sx, a, sy)
    given = None
    offset_sigma = None
    if mean is not None and n >= 1:
        offset_sigma = sx / math.sqrt(n)
        given = acceptance_given_table_offset(sx, a, mean, offset_sigma)
    source = (
        f"σx/√{averaged}: the last realignment averaged {averaged} platform(s)"
        if from_realignment
        else f"σx/√{averaged}: the initial alignment averaged {averaged} platform(s)"
    )
    return AcceptancePublic(
        acceptance_limit_arcmin=a,
        platform_sigma_arcmin=sx,
        platforms_averaged=averaged,
        table_sigma_arcmin=sy,
        table_sigma_source=source,
        p_accept_given_good=avg.p_accept_given_good,
        p_accept_given_bad=avg.p_accept_given_bad,
        false_accept=avg.false_accept,
        false_reject=avg.false_reject,
        table_offset_arcmin=mean,
        offset_sigma_arcmin=offset_sigma,
        given_offset_p_accept_given_good=None if given is None else given.p_accept_given_good,
        given_offset_p_accept_given_bad=None if given is None else given.p_accept_given_bad,
        given_offset_false_accept=None if given is None else given.false_accept,
        note=(
            "P(A|G) and P(A|Ḡ) are averages over tables aligned this way; the 'given offset' "
            "figures are for this table, whose offset the running mean estimates."
        ),
    )


# --- charts -----------------------------------------------------------------------------------


def charts(
    session: Session, bench_id: int, params: RunningAverageParams, *, points: int = 200
) -> ChartsPublic:
    """The bench logbook's plots: the control chart of the epoch's last ``points`` results with
    the detector's statistic and limits, and the histogram against N(mean, σx²)."""
    if not 1 <= points <= 5000:
        raise Invalid(f"points must be between 1 and 5000, got {points}", field="points")
    _bench(session, bench_id)
    epoch = store.current_epoch(session, bench_id)
    series = store.epoch_values(session, bench_id, epoch)
    end_read(session)
    ids = [i for i, _ in series]
    x = np.asarray([v for _, v in series], dtype=float)
    sigma = params.platform_sigma_arcmin
    c = cusum(
        x, sigma, reference_k_sigma=params.cusum_k_sigma, decision_h_sigma=params.cusum_h_sigma
    )
    e = ewma(x, sigma, smoothing=params.ewma_lambda, limit_width_sigma=params.ewma_l_sigma)
    n = x.size
    running = np.cumsum(x) / np.arange(1, n + 1) if n else np.zeros(0)
    start = max(n - points, 0)
    chart = ControlChartPublic(
        first_index=start,
        positions=list(range(start + 1, n + 1)),
        result_ids=ids[start:],
        azimuth_difference_arcmin=x[start:].tolist(),
        cusum_upper_sigma=c.upper_sigma[start:].tolist(),
        cusum_lower_sigma=c.lower_sigma[start:].tolist(),
        cusum_h_sigma=params.cusum_h_sigma,
        ewma_arcmin=e.statistic_arcmin[start:].tolist(),
        ewma_upper_limit_arcmin=e.upper_limit_arcmin[start:].tolist(),
        ewma_lower_limit_arcmin=e.lower_limit_arcmin[start:].tolist(),
        running_mean_arcmin=running[start:].tolist(),
    )
    return ChartsPublic(
        bench_id=bench_id, epoch=epoch, n=n, control_chart=chart, histogram=_histogram(x, sigma)
    )


def _histogram(x: np.ndarray, sigma: float) -> HistogramPublic:
    if x.size == 0:
        return HistogramPublic(
            bin_edges_arcmin=[],
            bin_centers_arcmin=[],
            counts=[],
            normal_mean_arcmin=None,
            normal_sigma_arcmin=sigma,
            normal_expected_count=[],
        )
    mean = float(x.mean())
    width = max(sigma / 2.0, 0.5)
    lo = math.floor(min(x.min(), mean - 3 * sigma) / width) * width
    hi = math.ceil(max(x.max(), mean + 3 * sigma) / width) * width
    edges = np.arange(lo, hi + width / 2, width)
    if edges.size > 201:  # far outliers: fewer, wider bins
        edges = np.linspace(lo, hi, 201)
    counts, edges = np.histogram(x, bins=edges)
    centers = 0.5 * (edges[:-1] + edges[1:])
    # the expected count in each bin under N(mean, σx²): n (Φ(hi) − Φ(lo))
    cdf = 0.5 * (1.0 + special.erf((edges - mean) / (sigma * math.sqrt(2.0))))
    return HistogramPublic(
        bin_edges_arcmin=edges.tolist(),
        bin_centers_arcmin=centers.tolist(),
        counts=[int(c) for c in counts],
        normal_mean_arcmin=mean,
        normal_sigma_arcmin=sigma,
        normal_expected_count=(x.size * np.diff(cdf)).tolist(),
    )
