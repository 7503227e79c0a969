"""Bench operations shared by the REST API and the bench pages."""

from __future__ import annotations

import json
from typing import Any

from fastapi import HTTPException
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from app.db.bench_models import BenchEvent, BenchRecord
from app.db.benches import (
    AppliedAction,
    StaleSequenceError,
    apply_action,
    create_bench,
    list_events,
    list_platforms,
    load_bench,
    lock_bench,
)
from app.schemas.benches import (
    BenchCreate,
    BenchEventPublic,
    BenchPublic,
    BenchSummary,
    PlatformPublic,
)
from app.sim import ActionNotAllowed, InvalidAction

__all__ = ["act", "bench_public", "create_from", "event_public", "get_bench_or_404", "summary"]


def create_from(session: Session, body: BenchCreate, *, actor: str | None) -> BenchRecord:
    """Create (and commit) a bench from the validated create request: the API and the page."""
    record = create_bench(
        session,
        name=body.name,
        latitude_deg=body.latitude_deg,
        seed=body.seed,
        readout_device=body.readout_device,
        earth_preset=body.earth_preset,
        site_id=body.site_id,
        actor=actor,
    )
    session.commit()
    return record


def get_bench_or_404(session: Session, bench_id: int) -> BenchRecord:
    record = session.get(BenchRecord, bench_id)
    if record is None:
        raise HTTPException(status_code=404, detail=f"no bench with id {bench_id}")
    return record


def summary(record: BenchRecord) -> BenchSummary:
    return BenchSummary(
        id=record.id,
        name=record.name,
        latitude_deg=record.latitude_deg,
        readout_device=record.readout_device,
        earth_preset=record.earth_preset,
        site_id=record.site_id,
        sequence=record.last_sequence,
        created_at=record.created_at,
        created_by=record.created_by,
    )


def bench_public(session: Session, record: BenchRecord) -> BenchPublic:
    state = load_bench(session, record).bench.public_state()
    return BenchPublic(
        **summary(record).model_dump(),
        sim_time_s=state["sim_time_s"],
        mode=state.get("mode"),
        platform=state.get("platform"),
        table=state.get("table") or {},
        last_action=state.get("last_action"),
        last_readings=state.get("last_readings"),
        platforms_on_hand=[
            PlatformPublic(id=p.id, model=p.model, serial=p.serial)
            for p in list_platforms(session, record.id)
        ],
    )


def event_public(event: BenchEvent) -> BenchEventPublic:
    return BenchEventPublic(
        id=event.id,
        sequence=event.sequence,
        action=event.action,
        params=json.loads(event.params),
        readings=json.loads(event.readings),
        sim_time_s=event.sim_time_s,
        user=event.user,
        at=event.at,
    )


def events_public(session: Session, bench_id: int) -> list[BenchEventPublic]:
    return [event_public(e) for e in list_events(session, bench_id)]


def act(
    session: Session,
    bench_id: int,
    *,
    action: Any,
    params: dict[str, Any],
    actor: str | None,
    expected_sequence: int | None = None,
) -> AppliedAction:
    """Apply one action under the bench's lock and commit it; map sim errors to HTTP errors.

    409: the bench is not in the state the action needs, or ``expected_sequence`` is stale.
    422: unknown action or bad parameter (the message lists what is allowed).
    """
    if not isinstance(action, str):
        raise HTTPException(status_code=422, detail="action: required, a string naming the action")
    record = lock_bench(session, bench_id)
    if record is None:
        raise HTTPException(status_code=404, detail=f"no bench with id {bench_id}")
    try:
        applied = apply_action(
            session,
            record,
            action=action,
            params=params,
            actor=actor,
            expected_sequence=expected_sequence,
        )
        session.commit()
    except InvalidAction as exc:
        session.rollback()
        raise HTTPException(status_code=422, detail=exc.message) from None
    except ActionNotAllowed as exc:
        session.rollback()
        raise HTTPException(status_code=409, detail=exc.message) from None
    except StaleSequenceError as exc:
        session.rollback()
        raise HTTPException(status_code=409, detail=str(exc)) from None
    except IntegrityError:
        session.rollback()
        raise HTTPException(
            status_code=409,
            detail="another action on this bench was stored at the same time; reload and retry",
        ) from None
    return applied
