"""Benches (simulated hardware, API.md): create, inspect, act, replayable event log, truth."""

from __future__ import annotations

from dataclasses import asdict
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Body, Depends, Query, Response, status
from sqlalchemy.orm import Session
from starlette.concurrency import run_in_threadpool

from app.csvout import csv_response
from app.db.models import Role
from app.db.users import Principal
from app.deps import ApiUser, BenchIdPath, SessionDep, require_api_role
from app.schemas.bench_actions import BenchActionRequest, to_call
from app.schemas.benches import (
    ActionOut,
    BenchCreate,
    BenchCreated,
    BenchesPublic,
    BenchEventsPublic,
    BenchPublic,
    BenchSummary,
)
from app.services import benches as svc
from app.services import grading
from app.sim import actions_table

router = APIRouter(tags=["benches"])

SupervisorUser = Annotated[Principal, Depends(require_api_role(Role.supervisor))]

ACTION_EXAMPLES = {
    "mount": {"value": {"action": "mount_platform", "model": "LN-12", "serial": "12-3714"}},
    "align": {"value": {"action": "align", "duration_s": 3600}},
    "drift run": {"value": {"action": "drift_run", "gyro": "north", "duration_s": 900}},
    "with version check": {
        "value": {"action": "read_synchros", "expected_sequence": 7},
    },
}


@router.get(
    "/benches",
    response_model=BenchesPublic,
    summary="All benches",
    responses={200: {"content": {"text/csv": {}}}},
)
def get_benches(
    _user: ApiUser,
    session: SessionDep,
    format: Annotated[Literal["json", "csv"], Query()] = "json",
) -> Any:
    data = svc.list_summaries(session)
    if format == "csv":
        return csv_response(data, list(BenchSummary.model_fields), "benches.csv")
    return BenchesPublic(data=data, count=len(data))


@router.post(
    "/benches",
    response_model=BenchCreated,
    status_code=status.HTTP_201_CREATED,
    summary="Create a bench (a simulated tilt table with its instruments)",
    description=(
        "The seed is a supervisor's or admin's (training replays): a technician who sends one "
        "gets 403, and never sees a bench's seed (with the open simulation it would rebuild the "
        "hidden truth). Without one the server draws it from a secure random source. The "
        "response carries the seed for a supervisor or admin, null for a technician."
    ),
)
def post_bench(body: BenchCreate, user: ApiUser, session: SessionDep) -> BenchCreated:
    record = svc.create_bench(session, body, actor=user.username, role=user.role)
    seed = record.seed if svc.may_see_seed(user.role) else None
    return BenchCreated(**svc.summary(record).model_dump(), seed=seed)


@router.get("/bench-actions", summary="Every bench action with its parameters and ranges")
def get_bench_actions(_user: ApiUser) -> list[dict[str, Any]]:
    return actions_table()


@router.get(
    "/benches/{bench_id}",
    response_model=BenchPublic,
    summary="What a technician can see on a bench (never the hidden truth)",
)
async def get_bench(bench_id: BenchIdPath, user: ApiUser, session: SessionDep) -> Response:
    # One indexed query for the bench's stored stamp (awaited on the loop, as the token
    # check); the view computed at that stamp (with the seed only for a supervisor or admin)
    # is answered as it is, else computed in a thread.
    with_seed = svc.may_see_seed(user.role)
    stamp = await svc.bench_stamp_async(session, bench_id)
    view = svc.cached_public_view(bench_id, stamp, with_seed=with_seed)
    if view is None:
        view = await run_in_threadpool(_public_view, session, bench_id, with_seed)
    return Response(view.json, media_type="application/json")


def _public_view(session: Session, bench_id: int, with_seed: bool) -> svc.PublicView:
    return svc.public_view(session, svc.get_bench(session, bench_id), with_seed=with_seed)


@router.get(
    "/benches/{bench_id}/truth",
    summary="The hidden true values now in effect (supervisor or admin)",
)
def get_truth(bench_id: BenchIdPath, _user: SupervisorUser, session: SessionDep) -> dict[str, Any]:
    truth = svc.truth(session, svc.get_bench(session, bench_id))
    # the supervisor's grade of the residual errors (the bench page's truth panel shows it)
    return {**truth, "grade": [asdict(row) for row in grading.grade(truth)]}


@router.post(
    "/benches/{bench_id}/actions",
    response_model=ActionOut,
    summary="Act on a bench: {action: NAME, ...params, expected_sequence?}",
    description=(
        "Actions are serialised per bench. Send `expected_sequence` (the bench's `sequence` you "
        "last saw) to get 409 instead of acting on a bench that changed meanwhile. 409 also "
        "when the bench is not in the state the action needs (the message says what must come "
        "first); 422 for an unknown action or a bad parameter (the message lists what is "
        "allowed). `GET /api/v1/bench-actions` lists every action and its parameters."
    ),
)
def post_action(
    bench_id: BenchIdPath,
    user: ApiUser,
    session: SessionDep,
    body: Annotated[BenchActionRequest, Body(openapi_examples=ACTION_EXAMPLES)],
) -> ActionOut:
    action, params, expected = to_call(body)
    applied = svc.act(
        session,
        bench_id,
        action=action,
        params=params,
        actor=user.username,
        expected_sequence=expected,
        role=user.role,
    )
    return ActionOut.of(applied.event, applied.readings)


@router.get(
    "/benches/{bench_id}/events",
    response_model=BenchEventsPublic,
    summary="The ordered event log (replaying it on a fresh bench gives the same readings)",
    responses={200: {"content": {"text/csv": {}}}},
)
def get_events(
    bench_id: BenchIdPath,
    _user: ApiUser,
    session: SessionDep,
    format: Annotated[Literal["json", "csv"], Query()] = "json",
    after_sequence: Annotated[int, Query(ge=0, le=2**31 - 1)] = 0,
    limit: Annotated[int | None, Query(ge=1, le=100_000)] = None,
) -> Any:
    events = svc.events_public(session, bench_id, after=after_sequence, limit=limit)
    if format == "csv":
        return csv_response(
            events,
            ["id", "sequence", "action", "params", "readings", "sim_time_s", "user", "at"],
            f"bench-{bench_id}-events.csv",
        )
    return BenchEventsPublic(data=events, count=len(events))


__all__ = ["router"]
