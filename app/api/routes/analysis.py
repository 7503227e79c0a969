"""The analysis calculators (API.md): loop gains, error budget, alignment response, acceptance
risks and platforms required, plus the readout combination, the small-angle limits and the
curves the pages plot. The same services back the Analysis pages (docs/api.md, Analysis)."""

from __future__ import annotations

from fastapi import APIRouter
from starlette.concurrency import run_in_threadpool

from app.deps import ApiUser
from app.schemas.analysis import (
    AcceptanceCurveIn,
    AcceptanceCurveOut,
    AcceptanceIn,
    AcceptanceOut,
    AlignmentResponseIn,
    AlignmentResponseOut,
    ErrorBudgetIn,
    ErrorBudgetOut,
    LoopGainsIn,
    LoopGainsOut,
    PlatformsRequiredCurveIn,
    PlatformsRequiredCurveOut,
    PlatformsRequiredIn,
    PlatformsRequiredOut,
    ReadoutCombinationIn,
    ReadoutCombinationOut,
    SmallAngleIn,
    SmallAngleOut,
)
from app.schemas.installation import (
    BarrelCorrectionIn,
    BarrelCorrectionOut,
    BiasReversalIn,
    BiasReversalOut,
    DriftTrimIn,
    DriftTrimOut,
    TableLevelingIn,
    TableLevelingOut,
)
from app.schemas.platform_tests import (
    AccelScaleFactorIn,
    AccelScaleFactorOut,
    GyroDriftTestIn,
    GyroDriftTestOut,
    ShortTermDriftTestIn,
    ShortTermDriftTestOut,
    SynchroLinearityIn,
    SynchroLinearityOut,
    SynchroNullIn,
    SynchroNullOut,
)
from app.services import analysis as svc
from app.services import installation

router = APIRouter(prefix="/analysis", tags=["analysis"])

# Calculators whose work is bounded at about a millisecond whatever their input run on the
# event loop: a worker-thread hop (and a second one for serialising a synchronous handler's
# response) costs more than they do. Those whose cost grows with their input (time responses,
# the small-angle comparison, the curves) run in the thread pool, never holding up others.


@router.post("/loop-gains", response_model=LoopGainsOut, summary="Loop gains (5.65–5.70)")
async def loop_gains(_user: ApiUser, body: LoopGainsIn | None = None) -> LoopGainsOut:
    return svc.compute_loop_gains(body or LoopGainsIn())


@router.post(
    "/error-budget",
    response_model=ErrorBudgetOut,
    summary="Steady-state alignment error budget (5.18–5.91)",
)
async def error_budget(_user: ApiUser, body: ErrorBudgetIn) -> ErrorBudgetOut:
    return svc.compute_error_budget(body)


@router.post(
    "/alignment-response",
    response_model=AlignmentResponseOut,
    summary="Level and azimuth time response during alignment",
)
async def alignment_response(_user: ApiUser, body: AlignmentResponseIn) -> AlignmentResponseOut:
    return await run_in_threadpool(svc.compute_alignment_response, body)


@router.post(
    "/acceptance",
    response_model=AcceptanceOut,
    summary="Acceptance-test decision risks (7.1–7.12, Tables III–V)",
)
async def acceptance(_user: ApiUser, body: AcceptanceIn | None = None) -> AcceptanceOut:
    return svc.compute_acceptance(body or AcceptanceIn())


@router.post(
    "/platforms-required",
    response_model=PlatformsRequiredOut,
    summary="Platforms to average, n = (cσ/k)² (6.5)",
)
async def platforms_required(
    _user: ApiUser, body: PlatformsRequiredIn | None = None
) -> PlatformsRequiredOut:
    return svc.compute_platforms_required(body or PlatformsRequiredIn())


@router.post(
    "/readout-combination",
    response_model=ReadoutCombinationOut,
    summary="What a table aligned to one platform inherits, per readout device (6.3–6.4)",
)
async def readout_combination(_user: ApiUser, body: ReadoutCombinationIn) -> ReadoutCombinationOut:
    return svc.compute_readout_combination(body)


@router.post(
    "/small-angle",
    response_model=SmallAngleOut,
    summary="Linear against nonlinear gyrocompassing from rough alignments (thesis IV)",
)
async def small_angle(_user: ApiUser, body: SmallAngleIn) -> SmallAngleOut:
    return await run_in_threadpool(svc.compute_small_angle, body)


@router.post(
    "/acceptance-curve",
    response_model=AcceptanceCurveOut,
    summary="Acceptance risks against platforms averaged (VII.B)",
)
def acceptance_curve(_user: ApiUser, body: AcceptanceCurveIn | None = None) -> AcceptanceCurveOut:
    return svc.compute_acceptance_curve(body or AcceptanceCurveIn())


@router.post(
    "/platforms-required-curve",
    response_model=PlatformsRequiredCurveOut,
    summary="Half-interval of the mean against n per confidence (Figures 19–20)",
)
def platforms_required_curve(
    _user: ApiUser, body: PlatformsRequiredCurveIn | None = None
) -> PlatformsRequiredCurveOut:
    return svc.compute_platforms_required_curve(body or PlatformsRequiredCurveIn())


# The acceptance tests of a repaired platform (thesis VII.A): bounded (≤ 64 points), on the loop.


@router.post(
    "/accel-scale-factor-test",
    response_model=AccelScaleFactorOut,
    summary="Accelerometer scale factor test (VII.A.2)",
)
async def accel_scale_factor_test(_user: ApiUser, body: AccelScaleFactorIn) -> AccelScaleFactorOut:
    return svc.compute_accel_scale_factor_test(body)


@router.post(
    "/synchro-null-test", response_model=SynchroNullOut, summary="Synchro null test (VII.A.4)"
)
async def synchro_null_test(_user: ApiUser, body: SynchroNullIn) -> SynchroNullOut:
    return svc.compute_synchro_null_test(body)


@router.post(
    "/synchro-linearity-test",
    response_model=SynchroLinearityOut,
    summary="Synchro linearity test (VII.A.5)",
)
async def synchro_linearity_test(_user: ApiUser, body: SynchroLinearityIn) -> SynchroLinearityOut:
    return svc.compute_synchro_linearity_test(body)


@router.post(
    "/bias-reversal",
    response_model=BiasReversalOut,
    summary="Accelerometer bias from a ±1 g reversal, and the pot turn that nulls it (VI.A.1)",
)
async def bias_reversal(_user: ApiUser, body: BiasReversalIn) -> BiasReversalOut:
    return installation.compute_bias_reversal(body)


@router.post(
    "/table-leveling",
    response_model=TableLevelingOut,
    summary="Table tilt by spirit-level reversal, and the leveling-screw turns (II, VIII)",
)
async def table_leveling(_user: ApiUser, body: TableLevelingIn) -> TableLevelingOut:
    return installation.compute_table_leveling(body)


@router.post(
    "/barrel-correction",
    response_model=BarrelCorrectionOut,
    summary="Difference angle of an aligned platform, and the barrel turn onto north (VI.B–D)",
)
async def barrel_correction(_user: ApiUser, body: BarrelCorrectionIn) -> BarrelCorrectionOut:
    return installation.compute_barrel_correction(body)


@router.post(
    "/drift-trim",
    response_model=DriftTrimOut,
    summary="A drift run judged against Table II, and the drift-trim pot's turn (VI.A.2)",
)
async def drift_trim(_user: ApiUser, body: DriftTrimIn) -> DriftTrimOut:
    return installation.compute_drift_trim(body)


@router.post(
    "/gyro-drift-test",
    response_model=GyroDriftTestOut,
    summary="Gyro drift test, heading compared with the table (VII.A.3)",
)
async def gyro_drift_test(_user: ApiUser, body: GyroDriftTestIn) -> GyroDriftTestOut:
    return svc.compute_gyro_drift_test(body)


# Table II's footnote: its first request for a limit solves for the critical figure (quadrature,
# ~0.1 s; cached after), so it runs in the thread pool.


@router.post(
    "/short-term-drift-test",
    response_model=ShortTermDriftTestOut,
    summary="Short-term drift: std of consecutive drift readings vs Table II (VII.A.3)",
)
def short_term_drift_test(_user: ApiUser, body: ShortTermDriftTestIn) -> ShortTermDriftTestOut:
    return svc.compute_short_term_drift_test(body)
