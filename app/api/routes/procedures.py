"""Procedures and their runs (API.md "Procedures"; DESIGN §8).

``GET /procedures`` lists them; a run is started with ``POST /runs`` and worked by recording
measurements (read on the simulated bench or typed from a real instrument), deciding each
step, doing the step's bench actions, and finally signing it. Every write takes
``expected_sequence`` (the run's record count the client saw): a run that has moved on since
gives 409, so of two technicians on one run the second is told, and nothing is lost.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, Path, Query, status
from pydantic import BaseModel

from app.db.models import Role
from app.db.users import Principal
from app.deps import ApiUser, SessionDep, require_api_role
from app.schemas.base import MAX_ID
from app.schemas.runs import (
    ActionCreate,
    DecisionCreate,
    MeasurementCreate,
    ProcedureDetail,
    ProcedurePublic,
    RunAbort,
    RunCorrectionCreate,
    RunCreate,
    RunGradePublic,
    RunPublic,
    RunsPublic,
    SignoffCreate,
    SignoffPublic,
)
from app.services import run_grading
from app.services import runs as svc

router = APIRouter(tags=["procedures"])

SupervisorUser = Annotated[Principal, Depends(require_api_role(Role.supervisor))]
RunId = Annotated[int, Path(ge=1, le=MAX_ID, description="the run's id")]
ProcedureName = Annotated[str, Path(max_length=64, pattern=r"^[a-z_]+$")]
Serial = Annotated[
    str | None, Query(max_length=64, pattern=r"^[^\x00-\x1f\x7f]+$", description="only this serial")
]


class ProceduresPublic(BaseModel):
    data: list[ProcedurePublic]


class ActionResultPublic(BaseModel):
    readings: dict[str, Any]
    run: RunPublic


@router.get("/procedures", response_model=ProceduresPublic, summary="Every procedure")
def get_procedures(_user: ApiUser) -> ProceduresPublic:
    return ProceduresPublic(data=svc.list_procedures())


@router.get(
    "/procedures/{name}",
    response_model=ProcedureDetail,
    summary="One procedure with its steps' instructions, measurements and limits",
)
def get_procedure(name: ProcedureName, _user: ApiUser) -> ProcedureDetail:
    return svc.procedure_detail(name)


@router.post(
    "/runs",
    response_model=RunPublic,
    status_code=status.HTTP_201_CREATED,
    summary="Start a run of a procedure on a bench",
    description=(
        "`platform_serial` where the procedure needs a platform (a unit on the bench's shelf); "
        "a procedure that aligns the table needs one that passed `platform_validation` on the "
        "bench (409 otherwise)."
    ),
)
def post_run(body: RunCreate, user: ApiUser, session: SessionDep) -> RunPublic:
    return svc.start_run(session, body, actor=user)


@router.get("/runs", response_model=RunsPublic, summary="Runs, newest first")
def get_runs(
    _user: ApiUser,
    session: SessionDep,
    bench_id: Annotated[int | None, Query(ge=1, le=MAX_ID)] = None,
    platform_serial: Serial = None,
    procedure: Annotated[str | None, Query(max_length=64, pattern=r"^[a-z_]+$")] = None,
    status: Literal["in_progress", "completed", "signed", "aborted"] | None = None,
    cursor: Annotated[
        str | None,
        Query(
            max_length=40,
            description="the previous page's next_cursor",
            json_schema_extra={"x-rules": {"cursor": "a runs listing's next_cursor"}},
        ),
    ] = None,
    limit: Annotated[int, Query(ge=1, le=1000)] = 100,
) -> RunsPublic:
    return svc.list_runs(
        session,
        bench_id=bench_id,
        platform_serial=platform_serial,
        procedure=procedure,
        status=status,
        cursor=cursor,
        limit=limit,
    )


@router.get("/runs/{run_id}", response_model=RunPublic, summary="A run as it stands")
def get_run(run_id: RunId, _user: ApiUser, session: SessionDep) -> RunPublic:
    return svc.get_run(session, run_id)


@router.post(
    "/runs/{run_id}/measurements",
    response_model=RunPublic,
    status_code=status.HTTP_201_CREATED,
    summary="Record a measurement of the current step",
    description=(
        '`source: "simulated"` takes the reading on the bench now; `"entered"` records the '
        "`value` (or, for a strip chart, the `series`) typed from a real instrument, within "
        "the measurement's entry range. Measuring again within an attempt replaces the value "
        "(both are kept in the record)."
    ),
)
def post_measurement(
    run_id: RunId, body: MeasurementCreate, user: ApiUser, session: SessionDep
) -> RunPublic:
    return svc.take_measurement(session, run_id, body, actor=user)


@router.post(
    "/runs/{run_id}/bench-readings",
    response_model=RunPublic,
    status_code=status.HTTP_201_CREATED,
    summary="Take every bench reading of the current step still missing, each action done once",
    description=(
        "The readings the simulated bench gives for the step, in their declared order; "
        "measurements from one action with the same parameters come from one performance (a "
        "scale factor position gives all its accelerometers). 422 when none is missing."
    ),
)
def post_bench_readings(
    run_id: RunId, body: DecisionCreate, user: ApiUser, session: SessionDep
) -> RunPublic:
    return svc.take_bench_readings(
        session, run_id, body.step, expected_sequence=body.expected_sequence, actor=user
    )


@router.post(
    "/runs/{run_id}/decisions",
    response_model=RunPublic,
    status_code=status.HTTP_201_CREATED,
    summary="Decide the current step: its analysis, verdict and how the run goes on",
)
def post_decision(
    run_id: RunId, body: DecisionCreate, user: ApiUser, session: SessionDep
) -> RunPublic:
    return svc.decide_step(session, run_id, body, actor=user)


@router.post(
    "/runs/{run_id}/actions",
    response_model=ActionResultPublic,
    summary="Do one of the current step's bench actions (or one its analysis suggests)",
)
def post_action(
    run_id: RunId, body: ActionCreate, user: ApiUser, session: SessionDep
) -> ActionResultPublic:
    readings, run = svc.bench_action(session, run_id, body, actor=user)
    return ActionResultPublic(readings=readings, run=run)


@router.post("/runs/{run_id}/abort", response_model=RunPublic, summary="Abandon a run")
def post_abort(run_id: RunId, body: RunAbort, user: ApiUser, session: SessionDep) -> RunPublic:
    return svc.abort_run(session, run_id, body, actor=user)


@router.post(
    "/runs/{run_id}/signoffs",
    response_model=SignoffPublic,
    status_code=status.HTTP_201_CREATED,
    summary="Sign a completed run: performed (its technician), then reviewed (a supervisor)",
    description=(
        "The password is entered again. The signature binds the signer, the meaning, the time "
        "and `content_sha256` of the run as signed; a signed run never changes."
    ),
)
def post_signoff(
    run_id: RunId, body: SignoffCreate, user: ApiUser, session: SessionDep
) -> SignoffPublic:
    return svc.sign_run(session, run_id, body, actor=user)


@router.post(
    "/runs/{run_id}/corrections",
    response_model=RunPublic,
    status_code=status.HTTP_201_CREATED,
    summary="Correct a signed run: a new run that names it, with the reason",
)
def post_correction(
    run_id: RunId, body: RunCorrectionCreate, user: ApiUser, session: SessionDep
) -> RunPublic:
    return svc.correct_run(session, run_id, body, actor=user)


@router.get(
    "/runs/{run_id}/grade",
    response_model=RunGradePublic,
    summary="The trainer's grade of a run against the bench's hidden truth (supervisor)",
)
def get_grade(run_id: RunId, _user: SupervisorUser, session: SessionDep) -> RunGradePublic:
    return run_grading.grade_run(session, run_id)
