"""A bench's shelf of units and the data sheets (platform models, a bench's table)."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, Query, status

from app.csvout import csv_response
from app.deps import ApiUser, BenchIdPath, SessionDep
from app.schemas.benches import (
    ActionOut,
    BenchDataSheet,
    DataSheet,
    PlatformModelsPublic,
    ShelfPublic,
    ShelfUnitCreate,
    ShelfUnitView,
)
from app.services import shelf as svc

router = APIRouter(tags=["benches"])


@router.get(
    "/benches/{bench_id}/shelf",
    response_model=ShelfPublic,
    summary="The units on hand: the only ones mount_platform accepts",
    description=(
        "Each unit's model, serial, where it is (`shelf` or `mounted`), whether it was stocked "
        "with the bench or added by a supervisor, and the pot settings left on it. `faults` "
        "(the hidden truth) is filled only for a supervisor or admin."
    ),
    responses={200: {"content": {"text/csv": {}}}},
)
def get_shelf(
    bench_id: BenchIdPath,
    user: ApiUser,
    session: SessionDep,
    format: Annotated[Literal["json", "csv"], Query()] = "json",
) -> Any:
    shelf = svc.list_shelf(session, bench_id, role=user.role)
    if format == "csv":
        return csv_response(
            shelf.data, list(ShelfUnitView.model_fields), f"bench-{bench_id}-shelf.csv"
        )
    return shelf


@router.post(
    "/benches/{bench_id}/shelf",
    response_model=ActionOut,
    status_code=status.HTTP_201_CREATED,
    summary="Add a unit to the shelf (supervisor or admin): an add_shelf_unit bench event",
    description=(
        "403 for a technician; 409 when the unit is already on the shelf. The unit's hidden "
        "truth is drawn from the bench's seed and the serial, its faults at the model's rates."
    ),
)
def post_shelf(
    bench_id: BenchIdPath, body: ShelfUnitCreate, user: ApiUser, session: SessionDep
) -> ActionOut:
    applied = svc.add_unit(session, bench_id, body, actor=user.username, role=user.role)
    return ActionOut.of(applied.event, applied.readings)


@router.get(
    "/benches/{bench_id}/data-sheet",
    response_model=BenchDataSheet,
    summary="The bench's data sheets: its tilt table's and every platform model's",
)
def get_bench_data_sheet(
    bench_id: BenchIdPath, _user: ApiUser, session: SessionDep
) -> BenchDataSheet:
    return svc.bench_sheet(session, bench_id)


@router.get(
    "/platform-models",
    response_model=PlatformModelsPublic,
    summary="Every platform model with its data sheet",
)
def get_platform_models(_user: ApiUser) -> PlatformModelsPublic:
    data = svc.platform_models()
    return PlatformModelsPublic(data=data, count=len(data))


@router.get(
    "/platform-models/{model}",
    response_model=DataSheet,
    summary="One platform model's data sheet (pots' sense, sensitivity, backlash, limits, "
    "fault rates)",
)
def get_platform_model(model: str, _user: ApiUser) -> DataSheet:
    return svc.platform_model(model)


__all__ = ["router"]
