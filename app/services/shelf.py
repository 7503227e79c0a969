"""The shelf and data-sheet use cases: list a bench's units on hand, add one (a supervisor),
read the platform models' and the bench's data sheets.

The shelf is part of the simulated bench (``app.sim.shelf``): its stock comes from the bench's
configuration, each addition is an ``add_shelf_unit`` bench event stored through
:func:`app.services.benches.act`, so replaying the events rebuilds it. A technician's view of
the shelf never holds a unit's faults; a supervisor's or admin's does.
"""

from __future__ import annotations

from typing import Any

from sqlalchemy.orm import Session

from app.db import benches as store
from app.db.models import Role
from app.db.session import end_read
from app.schemas.benches import (
    BenchDataSheet,
    DataSheet,
    ShelfPublic,
    ShelfUnitCreate,
    ShelfUnitView,
)
from app.services import benches as bench_service
from app.services.errors import Forbidden, NotFound
from app.sim import PLATFORM_MODELS
from app.sim.datasheet import bench_data_sheet, platform_data_sheet

__all__ = ["add_unit", "bench_sheet", "list_shelf", "platform_model", "platform_models"]


def list_shelf(session: Session, bench_id: int, *, role: Role) -> ShelfPublic:
    """The units on a bench's shelf (with their hidden faults for a supervisor or admin).

    Raises
    ------
    NotFound
        No such bench.
    """
    record = bench_service.get_bench(session, bench_id)
    if role.at_least(Role.supervisor):
        rows: list[dict[str, Any]] = bench_service.truth(session, record)["shelf"]
    else:
        rows = bench_service.bench_public(session, record).model_dump()["shelf"]
    data = [ShelfUnitView.model_validate(r) for r in rows]
    return ShelfPublic(data=data, count=len(data))


def add_unit(
    session: Session,
    bench_id: int,
    body: ShelfUnitCreate,
    *,
    actor: str | None,
    role: Role,
    expected_sequence: int | None = None,
) -> bench_service.AppliedAction:
    """Put a unit on a bench's shelf: an ``add_shelf_unit`` event (supervisor or admin).

    Raises
    ------
    Forbidden
        A technician.
    NotFound
        No such bench.
    NotAllowedNow
        The unit is already on the shelf.
    """
    if not role.at_least(Role.supervisor):
        raise Forbidden("only a supervisor or an admin may add a unit to a bench's shelf")
    return bench_service.act(
        session,
        bench_id,
        action="add_shelf_unit",
        params={"model": body.model, "serial": body.serial},
        actor=actor,
        expected_sequence=expected_sequence,
        role=role,
    )


def platform_models() -> list[DataSheet]:
    """The data sheet of every platform model a bench can mount."""
    return [
        DataSheet.model_validate(platform_data_sheet(spec)) for spec in PLATFORM_MODELS.values()
    ]


def platform_model(model: str) -> DataSheet:
    """One platform model's data sheet.

    Raises
    ------
    NotFound
        No such model.
    """
    spec = PLATFORM_MODELS.get(model)
    if spec is None:
        raise NotFound(f"no platform model {model!r}; models: {', '.join(PLATFORM_MODELS)}")
    return DataSheet.model_validate(platform_data_sheet(spec))


def bench_sheet(session: Session, bench_id: int) -> BenchDataSheet:
    """The data sheets of a bench: its table's and every platform model's.

    Raises
    ------
    NotFound
        No such bench.
    """
    record = bench_service.get_bench(session, bench_id)
    table_model = store.bench_config(record).table_model
    end_read(session)
    return BenchDataSheet.model_validate(bench_data_sheet(table_model))
