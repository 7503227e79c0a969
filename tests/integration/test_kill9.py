"""``kill -9`` in the middle of a burst of writes loses nothing acknowledged (issue 11, "Faults").

A server subprocess (one uvicorn worker, on SQLite and on PostgreSQL) takes concurrent writes
of the three kinds the app keeps: logbook results (``POST …/gyrocompass-results``), procedure
run steps (``POST /api/v1/runs``, typed ``entered`` measurements and decisions of
``table_leveling`` runs) and bench actions. Once enough writes have been acknowledged, and
while the clients go on sending, the server's process group gets ``SIGKILL``. A new server on
the same database must then show:

* every write a client got 201/200 for (each result id, each run at least at the sequence its
  last acknowledged write answered, each bench event id), and at most one write per client
  that was in flight at the kill beyond them (committed, its answer lost);
* nothing half-written: every run replays (``GET /api/v1/runs/{id}`` 200) and every bench
  loads, and each takes a new write;
* the audit chain verifies (``GET /api/v1/audit/verify`` is ok, and so is the walk
  ``surveyless audit verify`` makes, run here with the server's key); on SQLite
  ``PRAGMA integrity_check`` answers ``ok``, before and after the restart.

On PostgreSQL it needs ``SURVEYLESS_TEST_POSTGRES_URL`` (skips without it, fails under
``CI=true``). Nothing is timed; the kill comes after a count of acknowledgements.
"""

from __future__ import annotations

import sqlite3
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import httpx
import pytest

from app.db.audit import AuditKey, verify_audit
from app.db.session import make_engine, make_session_factory
from tests.integration.restartable import Installation, installation

LOGBOOK_THREADS = 3
RUN_THREADS = 3
ACTION_THREADS = 3
#: Kill once this many writes are acknowledged (the clients keep sending meanwhile).
KILL_AFTER_ACKS = 45
#: A client stops after this many writes if the kill has not come (it always has by then).
MAX_WRITES_PER_CLIENT = 400


@dataclass
class Acks:
    """What the clients were told (their 201/200 answers)."""

    lock: threading.Lock = field(default_factory=threading.Lock)
    results: dict[int, int] = field(default_factory=dict)  # result id -> bench id
    events: dict[int, set[int]] = field(default_factory=dict)  # bench id -> event ids
    runs: dict[int, int] = field(default_factory=dict)  # run id -> last acknowledged sequence
    in_flight_at_kill: int = 0
    unexpected: list[Any] = field(default_factory=list)
    count: int = 0

    def add(self) -> None:
        with self.lock:
            self.count += 1


@pytest.fixture(params=["sqlite", pytest.param("postgresql", marks=pytest.mark.postgres)])
def inst(request: pytest.FixtureRequest) -> Iterator[Installation]:
    with installation(request.param, "kill9") as it:
        yield it


def _new_bench(client: httpx.Client, name: str) -> int:
    r = client.post("/api/v1/benches", json={"name": name, "latitude_deg": 40.0})
    assert r.status_code == 201, r.text
    return int(r.json()["id"])


def _logbook(client: httpx.Client, bench_id: int, k: int, acks: Acks) -> None:
    for j in range(MAX_WRITES_PER_CLIENT):
        body = {
            "platform_serial": f"K9-{k}",
            "azimuth_difference_arcmin": round(0.25 * (j % 17) - 2.0, 2),
            "level_north_south_arcmin": 1.0,
            "level_east_west_arcmin": -1.0,
        }
        r = client.post(f"/api/v1/benches/{bench_id}/gyrocompass-results", json=body)
        if r.status_code != 201:
            acks.unexpected.append(("result", r.status_code, r.text[:300]))
            return
        with acks.lock:
            acks.results[int(r.json()["id"])] = bench_id
        acks.add()


def _actions(client: httpx.Client, bench_id: int, acks: Acks) -> None:
    moves = (
        {"action": "read_compass"},
        {"action": "tap_barrel", "direction": "cw"},
        {"action": "set_table", "azimuth_deg": 10.0},
    )
    for j in range(MAX_WRITES_PER_CLIENT):
        r = client.post(f"/api/v1/benches/{bench_id}/actions", json=moves[j % len(moves)])
        if r.status_code not in (200, 201):
            acks.unexpected.append(("action", r.status_code, r.text[:300]))
            return
        with acks.lock:
            acks.events.setdefault(bench_id, set()).add(int(r.json()["event_id"]))
        acks.add()


def _runs(client: httpx.Client, bench_id: int, acks: Acks) -> None:
    """table_leveling runs, one after another: start, decide the first step, type the four
    level readings, decide; every answer is the run with its ``sequence``."""
    writes = 0
    while writes < MAX_WRITES_PER_CLIENT:
        r = client.post("/api/v1/runs", json={"procedure": "table_leveling", "bench_id": bench_id})
        steps: list[tuple[str, dict[str, Any]]] = [("decisions", {"step": "clear_platen"})]
        steps += [
            (
                "measurements",
                {"step": "level", "name": f"level_{a}_div", "source": "entered", "value": 0.5},
            )
            for a in (0, 90, 180, 270)
        ]
        steps.append(("decisions", {"step": "level"}))
        while True:
            writes += 1
            if r.status_code != 201:
                acks.unexpected.append(("run", r.status_code, r.text[:300]))
                return
            run = r.json()
            with acks.lock:
                acks.runs[int(run["id"])] = int(run["sequence"])
            acks.add()
            if not steps:
                break
            path, body = steps.pop(0)
            r = client.post(
                f"/api/v1/runs/{run['id']}/{path}",
                json={**body, "expected_sequence": run["sequence"]},
            )


def _burst(inst: Installation, url: str, benches: dict[str, list[int]], acks: Acks) -> None:
    """Every client thread until its connection drops; the kill comes from the main thread."""
    killed = threading.Event()

    def client_thread(target: Any, *args: Any) -> None:
        with httpx.Client(
            base_url=url, headers={"Authorization": f"Bearer {inst.token}"}, timeout=60
        ) as client:
            try:
                target(client, *args, acks)
            except httpx.TransportError:
                with acks.lock:
                    acks.in_flight_at_kill += 1
                if not killed.is_set():
                    acks.unexpected.append(("dropped before the kill",))

    threads = [
        threading.Thread(target=client_thread, args=(_logbook, b, k))
        for k, b in enumerate(benches["logbook"])
    ]
    threads += [threading.Thread(target=client_thread, args=(_runs, b)) for b in benches["runs"]]
    threads += [
        threading.Thread(target=client_thread, args=(_actions, b)) for b in benches["actions"]
    ]
    for t in threads:
        t.start()
    _kill_when_acked(inst, acks, killed, threads)


def _kill_when_acked(
    inst: Installation, acks: Acks, killed: threading.Event, threads: list[threading.Thread]
) -> None:
    deadline = time.monotonic() + 60  # a bound for a broken server, not a timing assertion
    while acks.count < KILL_AFTER_ACKS and time.monotonic() < deadline:
        if acks.unexpected or not any(t.is_alive() for t in threads):
            break
        time.sleep(0.01)
    killed.set()
    inst.started[-1].kill9()
    for t in threads:
        t.join(timeout=60)


def test_kill9_mid_burst_loses_nothing_acknowledged(inst: Installation) -> None:
    first = inst.start("before-kill")
    with inst.client(first) as client:
        benches = {
            "logbook": [_new_bench(client, f"logbook-{k}") for k in range(LOGBOOK_THREADS)],
            "runs": [_new_bench(client, f"runs-{k}") for k in range(RUN_THREADS)],
            "actions": [_new_bench(client, f"actions-{k}") for k in range(ACTION_THREADS)],
        }
    acks = Acks()
    _burst(inst, first.url, benches, acks)
    assert not acks.unexpected, acks.unexpected[:5]
    assert acks.count >= KILL_AFTER_ACKS
    # the kill came mid-burst: every client was sending and lost its connection to it
    assert acks.in_flight_at_kill == LOGBOOK_THREADS + RUN_THREADS + ACTION_THREADS
    assert "Traceback" not in first.log_text(), first.log_text()[-3000:]

    if inst.backend == "sqlite":  # the file as the kill left it (WAL not checkpointed)
        with sqlite3.connect(inst.sqlite_path) as conn:
            assert conn.execute("PRAGMA integrity_check").fetchall() == [("ok",)]

    second = inst.start("after-kill")
    with inst.client(second) as client:
        # every acknowledged logbook result, and at most one unacknowledged per client
        for bench_id in benches["logbook"]:
            listed = client.get(f"/api/v1/benches/{bench_id}/gyrocompass-results")
            assert listed.status_code == 200, listed.text
            ids = {int(row["id"]) for row in listed.json()["data"]}
            acked = {i for i, b in acks.results.items() if b == bench_id}
            assert acked <= ids, f"acknowledged results lost: {sorted(acked - ids)}"
            assert len(ids - acked) <= 1, f"results nobody was told about: {ids - acked}"
        # every acknowledged bench event; each bench loads and takes a new action
        for bench_id in benches["actions"] + benches["runs"] + benches["logbook"]:
            bench = client.get(f"/api/v1/benches/{bench_id}")
            assert bench.status_code == 200, bench.text
            events = client.get(f"/api/v1/benches/{bench_id}/events")
            assert events.status_code == 200, events.text
            ids = {int(e["id"]) for e in events.json()["data"]}
            acked = acks.events.get(bench_id, set())
            assert acked <= ids, f"acknowledged bench events lost: {sorted(acked - ids)}"
            if bench_id in benches["actions"]:
                assert len(ids - acked) <= 1, f"events nobody was told about: {ids - acked}"
            again = client.post(
                f"/api/v1/benches/{bench_id}/actions", json={"action": "read_compass"}
            )
            assert again.status_code in (200, 201), again.text
        # every run replays, at least as far as its last acknowledged write
        for run_id, sequence in acks.runs.items():
            run = client.get(f"/api/v1/runs/{run_id}")
            assert run.status_code == 200, run.text
            assert run.json()["sequence"] >= sequence, (run_id, sequence, run.json()["sequence"])
        listed_runs = client.get(
            "/api/v1/runs", params={"procedure": "table_leveling", "limit": 1000}
        )
        assert listed_runs.status_code == 200, listed_runs.text
        all_runs = {int(r["id"]) for r in listed_runs.json()["data"]}
        assert set(acks.runs) <= all_runs
        assert len(all_runs - set(acks.runs)) <= RUN_THREADS
        for run_id in all_runs - set(acks.runs):  # created, its answer lost: replays too
            assert client.get(f"/api/v1/runs/{run_id}").status_code == 200
        verdict = client.get("/api/v1/audit/verify")
        assert verdict.status_code == 200 and verdict.json()["ok"] is True, verdict.text
    assert "Traceback" not in second.log_text(), second.log_text()[-3000:]
    second.stop()

    # and independently of the server, with its key (what `surveyless audit verify` runs)
    engine = make_engine(inst.database_url)
    try:
        with make_session_factory(engine)() as session:
            result = verify_audit(
                session, key=AuditKey.from_secret(inst.env["SURVEYLESS_SECRET_KEY"])
            )
        assert result.ok, result
    finally:
        engine.dispose()
    if inst.backend == "sqlite":
        with sqlite3.connect(inst.sqlite_path) as conn:
            assert conn.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
