"""Queries over many benches at once (the bench list page), so a page costs a fixed number of
statements however many benches and events there are."""

from __future__ import annotations

from collections.abc import Iterable

from sqlalchemy import and_, func, select
from sqlalchemy.orm import Session

from app.db.bench_models import BenchEvent

__all__ = ["latest_events_by_bench"]


def latest_events_by_bench(
    session: Session, actions: Iterable[str]
) -> dict[int, dict[str, BenchEvent]]:
    """bench id → {action: its newest event} for each of ``actions``, over every bench, in one
    statement (grouped on the ``(bench_id, action, sequence)`` index)."""
    names = sorted(set(actions))
    newest = (
        select(
            BenchEvent.bench_id.label("bench_id"),
            func.max(BenchEvent.sequence).label("sequence"),
        )
        .where(BenchEvent.action.in_(names))
        .group_by(BenchEvent.bench_id, BenchEvent.action)
        .subquery()
    )
    rows = session.execute(
        select(BenchEvent).join(
            newest,
            and_(
                BenchEvent.bench_id == newest.c.bench_id, BenchEvent.sequence == newest.c.sequence
            ),
        )
    ).scalars()
    out: dict[int, dict[str, BenchEvent]] = {}
    for event in rows:
        out.setdefault(event.bench_id, {})[event.action] = event
    return out
