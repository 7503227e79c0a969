"""Logbook benchmarks (issue 9): the running average at 100 000 results on one bench, and the
CSV export's peak memory from 10 000 to 100 000 rows.

A temporary SQLite database (and a PostgreSQL one when ``SURVEYLESS_BENCH_POSTGRES_URL`` names
a server: a database is created beside it and dropped afterwards) gets one bench with N
gyrocompass results, inserted in bulk with Core ``executemany`` (the rows the service would
store, without their audit entries, which the running average never reads), 20 exclusions and
10 corrections through the service. Then:

* ``GET /api/v1/benches/{id}/running-average`` through the app (TestClient: routing, the token
  check, the service, JSON), p50 and p99 over repeated requests — warm (nothing changed since
  the last request), and after each new result (the detector state is fed the one new result);
  and the first request of a process (cold: the state rebuilt from the whole series);
* the baseline in the same run: a bare indexed ``SELECT COUNT(*)`` of the bench's results on
  the same engine, and ``GET /api/v1/me`` (the HTTP stack and the token check alone). The goal
  is an absolute p50 ≤ 20 ms; the ratios say what the running average adds.

CSV export memory: the chunks ``GET …/gyrocompass-results?format=csv`` streams (the same
generators) are consumed and thrown away under ``tracemalloc``, at 10 000 and 100 000 rows; the
peak should not grow with the rows.

Run with ``python -m benchmarks logbook``.
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
import tracemalloc
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from sqlalchemy import Engine, func, insert, make_url, select, text
from sqlalchemy.orm import Session, sessionmaker

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.config import Settings
from app.csvout import _csv_chunks
from app.db import benches as bench_store
from app.db.base import utcnow
from app.db.logbook import ResultFilters
from app.db.logbook_models import GyrocompassResult
from app.db.migrate import upgrade
from app.db.models import Role
from app.db.session import make_engine
from app.db.users import create_token, insert_user
from app.schemas.logbook import (
    ExclusionCreate,
    GyrocompassCorrectionCreate,
    GyrocompassResultCreate,
    GyrocompassResultPublic,
)
from app.services import logbook as svc

N_RESULTS = 100_000


def _bulk_results(factory: sessionmaker[Session], bench_id: int, n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    values = rng.normal(1.5, 8.5, n)
    sums = np.cumsum(values)
    sums_sq = np.cumsum(values * values)
    now = utcnow()
    with factory() as session, session.begin():
        for start in range(0, n, 10_000):
            rows = [
                {
                    "bench_id": bench_id,
                    "epoch": 0,
                    "platform_model": "LN-12",
                    "platform_serial": f"12-{i % 500:04d}",
                    "azimuth_difference_arcmin": float(values[i]),
                    "level_north_south_arcmin": 0.5,
                    "level_east_west_arcmin": -0.5,
                    "azimuth_limit_arcmin": 17.0,
                    "level_limit_arcmin": 12.0,
                    "accepted": bool(abs(values[i]) <= 17.0),
                    "source": "entered",
                    "note": "",
                    "reason": "",
                    "epoch_count": i + 1,
                    "epoch_sum_arcmin": float(sums[i]),
                    "epoch_sum_sq_arcmin2": float(sums_sq[i]),
                    "recorded_at": now,
                    "recorded_by": "bench",
                }
                for i in range(start, min(start + 10_000, n))
            ]
            session.execute(insert(GyrocompassResult), rows)


def _setup(engine: Engine, n: int) -> tuple[sessionmaker[Session], int, str]:
    factory = sessionmaker(bind=engine, expire_on_commit=False)
    with factory() as session:
        bench = bench_store.insert_bench(
            session,
            name="logbook benchmark",
            latitude_deg=40.0,
            seed=1,
            readout_device="synchro_bridge",
            earth_preset="wgs84",
            site_id=None,
            actor="bench",
            simulation_version=1,
        )
        user = insert_user(
            session, username="sup", password_hash="x", role=Role.supervisor, full_name=""
        )
        token = create_token(session, user=user, label="bench").token
        session.commit()
        bench_id = bench.id
    _bulk_results(factory, bench_id, n, seed=9)
    with factory() as session:
        ids = list(
            session.execute(
                select(GyrocompassResult.id)
                .where(GyrocompassResult.bench_id == bench_id)
                .order_by(GyrocompassResult.id)
                .limit(30)
            ).scalars()
        )
        for rid in ids[:20]:
            svc.exclude_result(
                session, rid, ExclusionCreate(reason="benchmark"), actor="sup", role=Role.supervisor
            )
        for rid in ids[20:30]:
            svc.correct_result(
                session,
                rid,
                GyrocompassCorrectionCreate(
                    azimuth_difference_arcmin=0.5,
                    level_north_south_arcmin=0.0,
                    level_east_west_arcmin=0.0,
                    reason="benchmark",
                ),
                actor="sup",
                role=Role.supervisor,
            )
    return factory, bench_id, token


def _ms(samples: list[float]) -> tuple[float, float]:
    ordered = sorted(samples)
    p99 = ordered[min(len(ordered) - 1, int(0.99 * len(ordered)))]
    return statistics.median(ordered) * 1000, p99 * 1000


def _timed(fn, repeat: int) -> list[float]:  # type: ignore[no-untyped-def]
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def _running_average(label: str, engine: Engine, url: str) -> None:
    from fastapi.testclient import TestClient

    from app.main import create_app

    factory, bench_id, token = _setup(engine, N_RESULTS)
    settings = Settings(
        database_url=url,
        secret_key="benchmark-" + "k" * 40,
        environment="test",
        var_dir=Path(tempfile.mkdtemp()),
    )
    app = create_app(settings, engine=engine)
    headers = {"Authorization": f"Bearer {token}"}
    path = f"/api/v1/benches/{bench_id}/running-average"
    with TestClient(app) as client:
        svc.clear_caches()
        t0 = time.perf_counter()
        first = client.get(path, headers=headers)
        cold = (time.perf_counter() - t0) * 1000
        assert first.status_code == 200, first.text
        assert first.json()["n"] == N_RESULTS - 20, first.json()["n"]
        warm = _timed(lambda: client.get(path, headers=headers), 200)
        me = _timed(lambda: client.get("/api/v1/me", headers=headers), 200)
        after_new: list[float] = []
        for i in range(50):
            with factory() as session:
                body = GyrocompassResultCreate(
                    platform_serial="12-9999",
                    platform_model="LN-12",
                    azimuth_difference_arcmin=float(i % 7 - 3),
                    level_north_south_arcmin=0.0,
                    level_east_west_arcmin=0.0,
                )
                svc.record_result(session, bench_id, body, actor="sup")
            t0 = time.perf_counter()
            r = client.get(path, headers=headers)
            after_new.append(time.perf_counter() - t0)
            assert r.status_code == 200
        assert r.json()["n"] == N_RESULTS - 20 + 50

    def count() -> None:
        with factory() as session:
            session.execute(
                select(func.count())
                .select_from(GyrocompassResult)
                .where(GyrocompassResult.bench_id == bench_id)
            ).scalar_one()

    bare = _timed(count, 200)
    print(f"-- {label}: running average at {N_RESULTS} results on one bench")
    print(f"{'measure':58s} {'p50 ms':>8s} {'p99 ms':>8s} {'ratio':>7s}")
    base50, _ = _ms(bare)
    for name, samples in (
        ("baseline: bare indexed COUNT(*) of the bench's results", bare),
        ("baseline: GET /api/v1/me (HTTP + token)", me),
        ("GET running-average, warm (nothing new)", warm),
        ("GET running-average after each new result", after_new),
    ):
        p50, p99 = _ms(samples)
        print(f"{name:58s} {p50:8.2f} {p99:8.2f} {p50 / base50:7.2f}")
    print(f"{'GET running-average, first request of the process (cold)':58s} {cold:8.2f}")
    worst = max(_ms(warm)[0], _ms(after_new)[0])
    print(f"goal p50 ≤ 20 ms: {'PASS' if worst <= 20.0 else 'MISS'} ({worst:.2f} ms)")


def _export_peak(factory: sessionmaker[Session], bench_id: int) -> tuple[int, int]:
    query = svc.ResultQuery(filters=ResultFilters(bench_id=bench_id), limit=1000)
    columns = list(GyrocompassResultPublic.model_fields)
    with factory() as session:
        tracemalloc.start()
        size = 0
        rows = 0
        for chunk in _csv_chunks(svc.export_results(session, query, everything=True), columns):
            size += len(chunk)
            rows += chunk.count("\n")
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    return peak, rows - 1


def _export(label: str, make: callable) -> None:  # type: ignore[valid-type]
    print(f"-- {label}: CSV export peak memory (tracemalloc)")
    peaks = {}
    for n in (10_000, 100_000):
        with make() as engine:
            factory = sessionmaker(bind=engine, expire_on_commit=False)
            with factory() as session:
                bench = bench_store.insert_bench(
                    session,
                    name="export",
                    latitude_deg=40.0,
                    seed=1,
                    readout_device="synchro_bridge",
                    earth_preset="wgs84",
                    site_id=None,
                    actor="bench",
                    simulation_version=1,
                )
                session.commit()
                bench_id = bench.id
            _bulk_results(factory, bench_id, n, seed=3)
            peak, rows = _export_peak(factory, bench_id)
            assert rows == n, (rows, n)
            peaks[n] = peak
            print(f"{n:>7d} rows: peak {peak / 1e6:6.2f} MB")
    ratio = peaks[100_000] / peaks[10_000]
    print(f"peak ratio 100k/10k = {ratio:.2f} (flat: ≤ 1.5): {'PASS' if ratio <= 1.5 else 'MISS'}")


@contextmanager
def _sqlite() -> Iterator[Engine]:
    with tempfile.TemporaryDirectory() as tmp:
        url = f"sqlite:///{Path(tmp) / 'logbook.db'}"
        upgrade(url)
        engine = make_engine(url)
        engine.info_url = url  # type: ignore[attr-defined]
        try:
            yield engine
        finally:
            engine.dispose()


@contextmanager
def _postgres(server_url: str) -> Iterator[Engine]:
    name = f"surveyless_bench_{uuid.uuid4().hex[:8]}"
    base = make_url(server_url)
    admin = make_engine(base.set(database="postgres").render_as_string(hide_password=False))
    with admin.connect().execution_options(isolation_level="AUTOCOMMIT") as conn:
        conn.execute(text(f'CREATE DATABASE "{name}"'))
    url = base.set(database=name).render_as_string(hide_password=False)
    try:
        upgrade(url)
        engine = make_engine(url)
        engine.info_url = url  # type: ignore[attr-defined]
        try:
            yield engine
        finally:
            engine.dispose()
    finally:
        with admin.connect().execution_options(isolation_level="AUTOCOMMIT") as conn:
            conn.execute(text(f'DROP DATABASE IF EXISTS "{name}"'))
        admin.dispose()


def main() -> None:
    targets: list[tuple[str, callable]] = [("SQLite", _sqlite)]  # type: ignore[valid-type]
    pg = os.environ.get("SURVEYLESS_BENCH_POSTGRES_URL")
    if pg:
        targets.append(("PostgreSQL", lambda: _postgres(pg)))
    for label, make in targets:
        with make() as engine:
            _running_average(label, engine, engine.info_url)  # type: ignore[attr-defined]
        _export(label, make)


if __name__ == "__main__":
    main()
