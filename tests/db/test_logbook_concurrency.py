"""Results and realignments written at once from several sessions (as several workers or server
processes would) on SQLite and PostgreSQL: every row's epoch and running sums are those of the
order the writes were committed in, and the running average agrees with the rows.

These tests commit for real, so they remove the bench's rows afterwards.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator

import numpy as np
import pytest
from sqlalchemy import Engine, select
from sqlalchemy.orm import Session, sessionmaker

from app.db import benches as bench_store
from app.db.logbook_models import GyrocompassResult, Realignment
from app.db.models import AuditEntry, Role
from app.schemas.logbook import GyrocompassResultCreate, RealignmentCreate, RunningAverageParams
from app.services import logbook as svc


@pytest.fixture
def factory(own_engine: Engine) -> sessionmaker[Session]:
    """Sessions on the module's own database: these tests commit (``own_engine``)."""
    return sessionmaker(bind=own_engine, expire_on_commit=False)


@pytest.fixture
def bench_id(factory: sessionmaker[Session]) -> Iterator[int]:
    with factory() as session:
        bench = bench_store.insert_bench(
            session,
            name="concurrent logbook",
            latitude_deg=40.0,
            seed=2,
            readout_device="synchro_bridge",
            earth_preset="wgs84",
            site_id=None,
            actor="t",
            simulation_version=1,
        )
        session.commit()
        bid = bench.id
    svc.clear_caches()
    yield bid  # kept: the logbook's tables are append-only and the audit chain covers them
    svc.clear_caches()


def test_parallel_writes_keep_epochs_and_sums(
    factory: sessionmaker[Session], bench_id: int
) -> None:
    threads, per_thread = 4, 8
    errors: list[BaseException] = []
    barrier = threading.Barrier(threads + 1)

    def recorder(k: int) -> None:
        try:
            barrier.wait()
            for i in range(per_thread):
                with factory() as session:
                    body = GyrocompassResultCreate(
                        platform_serial=f"T{k}",
                        platform_model="LN-12",
                        azimuth_difference_arcmin=float(k * 10 + i) / 4,
                        level_north_south_arcmin=0.0,
                        level_east_west_arcmin=0.0,
                    )
                    svc.record_result(session, bench_id, body, actor=f"user{k}")
        except BaseException as exc:
            errors.append(exc)

    def realigner() -> None:
        try:
            barrier.wait()
            for _ in range(2):
                with factory() as session:
                    svc.record_realignment(
                        session,
                        bench_id,
                        RealignmentCreate(azimuth_correction_arcmin=0.5, platforms_averaged=4),
                        actor="sup",
                        role=Role.supervisor,
                    )
        except BaseException as exc:
            errors.append(exc)

    pool = [threading.Thread(target=recorder, args=(k,)) for k in range(threads)]
    pool.append(threading.Thread(target=realigner))
    for t in pool:
        t.start()
    for t in pool:
        t.join(timeout=120)
    assert not errors, errors

    with factory() as session:
        results = list(
            session.execute(
                select(GyrocompassResult)
                .where(GyrocompassResult.bench_id == bench_id)
                .order_by(GyrocompassResult.id)
            ).scalars()
        )
        epochs = list(
            session.execute(
                select(Realignment)
                .where(Realignment.bench_id == bench_id)
                .order_by(Realignment.epoch)
            ).scalars()
        )
        audit = {
            (entity, entity_id): entry_id
            for entity, entity_id, entry_id in session.execute(
                select(AuditEntry.entity, AuditEntry.entity_id, AuditEntry.id).where(
                    AuditEntry.entity.in_(["gyrocompass_results", "realignments"])
                )
            ).all()
        }
        # the audit chain orders every write: a result's epoch counts the realignments before it
        realigned_at = [audit[("realignments", str(e.id))] for e in epochs]
        assert len(results) == threads * per_thread and [e.epoch for e in epochs] == [1, 2]
        for r in results:
            assert r.epoch == sum(
                1 for a in realigned_at if a < audit[("gyrocompass_results", str(r.id))]
            ), r.id
        for epoch in (0, 1, 2):
            rows = [r for r in results if r.epoch == epoch]
            x = np.array([r.azimuth_difference_arcmin for r in rows])
            assert [r.epoch_count for r in rows] == list(range(1, len(rows) + 1))
            assert [r.epoch_sum_arcmin for r in rows] == pytest.approx(np.cumsum(x).tolist())
        ra = svc.running_average(session, bench_id, RunningAverageParams())
        last = [r.azimuth_difference_arcmin for r in results if r.epoch == 2]
        assert ra.epoch == 2 and ra.n == len(last)
        if last:
            assert ra.mean_arcmin == pytest.approx(float(np.mean(last)))
