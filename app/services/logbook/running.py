"""The running average since the last realignment (thesis VIII; DESIGN §4): its Student-t and
floor intervals, the shift detector kept per process, the realignment decision, the acceptance
statistics for the table now, and the bench logbook's charts."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy import special
from sqlalchemy.orm import Session

from app.db import benches as bench_store
from app.db import logbook as store
from app.db import sites as site_store
from app.db.bench_models import BenchRecord
from app.db.session import end_read
from app.physics.budget import error_budget
from app.physics.earth import earth_model
from app.physics.loops import ErrorSources, design_loop_gains
from app.physics.readout import readout_error_budget
from app.schemas.logbook import (
    AcceptancePublic,
    ChartsPublic,
    ControlChartPublic,
    DetectorPublic,
    FloorPublic,
    HistogramPublic,
    RunningAverageParams,
    RunningAveragePublic,
)
from app.services.caching import LRU
from app.services.errors import Invalid, NotFound
from app.services.logbook._common import _bench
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
    "cached_running_average_json",
    "charts",
    "clear_caches",
    "running_average",
    "running_average_json",
]

_CONFIDENCE = 0.95


# --- the running average ----------------------------------------------------------------------

#: Per-process detector states: (bench, epoch, detector parameters) → (stamp, state).
_STATES: LRU[tuple[object, ...], tuple[store.EpochStamp, ShiftDetectorState]] = LRU(256)


def clear_caches() -> None:
    _STATES.clear()
    _ANSWERS.clear()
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


#: Per-process answers: (bench, parameters) → (the bench's audited stamp, the answer, its JSON).
#: A warm request costs the one stamp lookup; any audited write (a result, a correction, an
#: exclusion, a realignment, anywhere) or a change to the bench's row makes a new stamp.
_ANSWERS: LRU[tuple[object, ...], tuple[tuple[object, ...], RunningAveragePublic, bytes]] = LRU(256)


def _key(bench_id: int, params: RunningAverageParams) -> tuple[object, ...]:
    return (bench_id, params.model_dump_json())


def running_average(
    session: Session, bench_id: int, params: RunningAverageParams
) -> RunningAveragePublic:
    """The running average since the last realignment, as :func:`_running_average` computes
    it, answered from the one computed at the same stamp when there is one.

    The stamp (:func:`app.db.benches.audited_bench_stamp`: the audit chain's head and the
    bench's row) is read before anything the answer is computed from, so an answer is never
    older than the stamp it is kept under.

    Raises
    ------
    NotFound
        No such bench.
    """
    return _answer(session, bench_id, params)[0]


def running_average_json(
    session: Session,
    bench_id: int,
    params: RunningAverageParams,
    stamp: tuple[object, ...] | None = None,
) -> bytes:
    """:func:`running_average` as the API's JSON (made once per stamp); ``stamp`` the bench's
    audited stamp when the caller has just read it (else it is read here)."""
    return _answer(session, bench_id, params, stamp)[1]


async def cached_running_average_json(
    session: Session, bench_id: int, params: RunningAverageParams
) -> tuple[tuple[object, ...], bytes | None]:
    """The bench's audited stamp as stored now (the lookup awaited on the event loop) and the
    JSON of the answer computed at it, or None when there is none yet
    (:func:`running_average_json` makes it, given the stamp).

    Raises
    ------
    NotFound
        No such bench.
    """
    stamp = await bench_store.audited_bench_stamp_async(session, bench_id)
    end_read(session)
    if stamp is None:
        raise NotFound(f"no bench with id {bench_id}")
    cached = _ANSWERS.get(_key(bench_id, params))
    return stamp, (cached[2] if cached is not None and cached[0] == stamp else None)


def _answer(
    session: Session,
    bench_id: int,
    params: RunningAverageParams,
    stamp: tuple[object, ...] | None = None,
) -> tuple[RunningAveragePublic, bytes]:
    if stamp is None:
        stamp = bench_store.audited_bench_stamp(session, bench_id)
    key = _key(bench_id, params)
    if stamp is not None:
        cached = _ANSWERS.get(key)
        if cached is not None and cached[0] == stamp:
            end_read(session)
            return cached[1], cached[2]
    answer = _running_average(session, bench_id, params)
    body = answer.model_dump_json().encode()
    if stamp is not None:
        _ANSWERS.put(key, (stamp, answer, body))
    return answer, body


def _running_average(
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
    platforms = f"{averaged} platform{'' if averaged == 1 else 's'}"
    source = (
        f"σx/√{averaged}: the last realignment averaged {platforms}"
        if from_realignment
        else f"σx/√{averaged}: the initial alignment averaged {platforms}"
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
