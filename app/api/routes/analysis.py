"""The analysis calculators (API.md): loop gains, error budget, alignment response, acceptance
risks and platforms required. The same services back the Analysis pages."""

from __future__ import annotations

from fastapi import APIRouter
from starlette.concurrency import run_in_threadpool

from app.deps import ApiUser
from app.schemas.analysis import (
    AcceptanceIn,
    AcceptanceOut,
    AlignmentResponseIn,
    AlignmentResponseOut,
    ErrorBudgetIn,
    ErrorBudgetOut,
    LoopGainsIn,
    LoopGainsOut,
    PlatformsRequiredIn,
    PlatformsRequiredOut,
)
from app.services import analysis as svc

router = APIRouter(prefix="/analysis", tags=["analysis"])


@router.post("/loop-gains", response_model=LoopGainsOut, summary="Loop gains (5.65–5.70)")
def loop_gains(_user: ApiUser, body: LoopGainsIn | None = None) -> LoopGainsOut:
    return svc.compute_loop_gains(body or LoopGainsIn())


@router.post(
    "/error-budget",
    response_model=ErrorBudgetOut,
    summary="Steady-state alignment error budget (5.18–5.91)",
)
def error_budget(_user: ApiUser, body: ErrorBudgetIn) -> ErrorBudgetOut:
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
def acceptance(_user: ApiUser, body: AcceptanceIn | None = None) -> AcceptanceOut:
    return svc.compute_acceptance(body or AcceptanceIn())


@router.post(
    "/platforms-required",
    response_model=PlatformsRequiredOut,
    summary="Platforms to average, n = (cσ/k)² (6.5)",
)
def platforms_required(
    _user: ApiUser, body: PlatformsRequiredIn | None = None
) -> PlatformsRequiredOut:
    return svc.compute_platforms_required(body or PlatformsRequiredIn())
