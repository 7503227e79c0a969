"""Bench rebuild and action latency (issue: rebuild ≤ 100 ms, short action p99 ≤ 50 ms).

A temporary SQLite database gets a bench with 1 000 events (a realistic mix: mount, align,
navigate, drift runs, synchro reads, barrel taps, spirit-level reads). Then:

* rebuild from the database with snapshots (newest snapshot + the events after it), and without
  (a full replay of all 1 000 events), both with a cold in-process cache;
* the latency of a short action (``read_synchros``) through the same service the REST API uses
  (lock, rebuild from cache, apply, append event + audit entry, commit).

Baseline measured in the same run: reading the 1 000 event rows from the database alone, and an
empty write transaction — the ratios say how much the simulation adds to plain database work.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

from sqlalchemy import select, text
from sqlalchemy.orm import Session, sessionmaker

from app.db.bench_models import BenchEvent, BenchRecord
from app.db.migrate import upgrade
from app.db.session import make_engine
from app.schemas.benches import BenchCreate
from app.services.benches import act, create_bench, load, state_cache
from app.sim import Bench, BenchConfig

CYCLE = [
    ("read_synchros", {}),
    ("tap_barrel", {"direction": "cw"}),
    ("read_synchros", {}),
    ("tap_barrel", {"direction": "ccw"}),
    ("navigate", {}),
    ("drift_run", {"gyro": "north", "duration_s": 600}),
    ("set_mode", {"mode": "align"}),
    ("align", {"duration_s": 600}),
]


def _populate(factory: sessionmaker[Session], n_events: int) -> int:
    with factory() as session:
        body = BenchCreate(name="bench", latitude_deg=40.0, seed=3)
        bench_id = create_bench(session, body, actor="bench").id
    serial = Bench.new(BenchConfig(latitude_deg=40.0, seed=3)).shelf()[0]["serial"]
    setup = [
        ("mount_platform", {"model": "LN-12", "serial": serial}),
        ("set_mode", {"mode": "align"}),
        ("align", {"duration_s": 3600}),
    ]
    steps = setup + [CYCLE[i % len(CYCLE)] for i in range(n_events - len(setup))]
    for action, params in steps:
        with factory() as session:
            act(session, bench_id, action=action, params=params, actor="bench")
    return bench_id


def _time(fn, repeat: int) -> list[float]:  # type: ignore[no-untyped-def]
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def run(n_events: int = 1000) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        url = f"sqlite:///{Path(tmp) / 'bench.db'}"
        upgrade(url)
        engine = make_engine(url)
        factory = sessionmaker(bind=engine, expire_on_commit=False)
        bench_id = _populate(factory, n_events)

        def rebuild(use_snapshots: bool) -> None:
            state_cache.clear()
            with factory() as session:
                record = session.get(BenchRecord, bench_id)
                assert record is not None
                load(session, record, use_snapshots=use_snapshots)

        def read_rows() -> None:
            with factory() as session:
                session.execute(
                    select(BenchEvent).where(BenchEvent.bench_id == bench_id)
                ).scalars().all()

        def empty_write() -> None:
            with factory() as session:
                session.execute(text("SELECT 1"))
                session.commit()

        with_snap = _time(lambda: rebuild(True), 15)
        without = _time(lambda: rebuild(False), 5)
        rows = _time(read_rows, 15)
        rebuild(True)  # warm the cache, as a running server has it

        def short_action() -> None:
            with factory() as session:
                act(session, bench_id, action="read_synchros", params={}, actor="bench")

        latencies = sorted(_time(short_action, 300))
        writes = _time(empty_write, 100)
        engine.dispose()
    p99 = latencies[int(0.99 * (len(latencies) - 1))]
    return {
        "rebuild_snapshots_ms": 1e3 * statistics.median(with_snap),
        "rebuild_full_replay_ms": 1e3 * statistics.median(without),
        "read_rows_ms": 1e3 * statistics.median(rows),
        "short_action_p50_ms": 1e3 * statistics.median(latencies),
        "short_action_p99_ms": 1e3 * p99,
        "empty_write_ms": 1e3 * statistics.median(writes),
    }


def main() -> None:
    r = run()
    print("bench with 1000 events on SQLite (medians; machine is noisy, compare ratios)")
    print(
        f"  rebuild with snapshots : {r['rebuild_snapshots_ms']:7.1f} ms "
        f"= {r['rebuild_snapshots_ms'] / r['read_rows_ms']:5.1f}x reading the 1000 rows "
        "(goal <= 100 ms)"
    )
    print(
        f"  rebuild by full replay : {r['rebuild_full_replay_ms']:7.1f} ms "
        f"= {r['rebuild_full_replay_ms'] / r['read_rows_ms']:5.1f}x reading the rows"
    )
    print(f"  baseline: read 1000 rows {r['read_rows_ms']:7.1f} ms")
    print(
        f"  short action p50 {r['short_action_p50_ms']:.1f} ms, p99 {r['short_action_p99_ms']:.1f} ms "
        f"= {r['short_action_p99_ms'] / r['empty_write_ms']:.1f}x an empty write transaction "
        f"({r['empty_write_ms']:.2f} ms) (goal p99 <= 50 ms)"
    )


if __name__ == "__main__":
    main()
