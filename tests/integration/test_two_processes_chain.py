"""Two server processes writing at once land in one valid audit chain (issue 9, "Several
processes").

Two uvicorn processes share one fresh database and one secret key. Threads send writes to both
at once: actions on one shared bench and on a bench of each server's own, and new
benches, while a thread per server verifies the chain over and over (each verification must
be ok: it reads one snapshot) — every one of them appends to the one chain, whose head row both processes lock
(``FOR UPDATE`` on PostgreSQL; SQLite's ``BEGIN IMMEDIATE``). Afterwards the chain verifies (by
either server's ``GET /api/v1/audit/verify`` and, independently, in this process with the
servers' key), its entries are numbered 1…n without a gap, and every acknowledged write has
its entry. On PostgreSQL it needs ``SURVEYLESS_TEST_POSTGRES_URL`` (skips without it, except
under ``CI=true`` where it must run).
"""

from __future__ import annotations

import os
import threading
from collections.abc import Iterator
from typing import Any

import httpx
import pytest
from sqlalchemy import func, select

from app.db.audit import AuditKey, verify_audit
from app.db.models import AuditEntry
from app.db.session import make_engine, make_session_factory
from benchmarks.servers import Server, lock_error_lines, surveyless_servers
from tests.conftest import IN_CI, PG_URL_ENV

THREADS_PER_SERVER = 4
WRITES_PER_THREAD = 8


@pytest.fixture(params=["sqlite", pytest.param("postgresql", marks=pytest.mark.postgres)])
def servers(request: pytest.FixtureRequest) -> Iterator[list[Server]]:
    postgres_url = None
    if request.param == "postgresql":
        postgres_url = os.environ.get(PG_URL_ENV)
        if not postgres_url:
            if IN_CI:
                pytest.fail(f"{PG_URL_ENV} must be set in CI: PostgreSQL tests may not skip")
            pytest.skip(f"PostgreSQL tests skipped: set {PG_URL_ENV} to run them")
    with surveyless_servers(
        f"chain-{request.param}", count=2, postgres_url=postgres_url, database_label="chain"
    ) as running:
        yield running


def _client(server: Server) -> httpx.Client:
    return httpx.Client(
        base_url=server.url, headers={"Authorization": f"Bearer {server.token}"}, timeout=120
    )


def test_two_processes_write_one_valid_chain(servers: list[Server]) -> None:
    with _client(servers[0]) as client:
        shared = client.post("/api/v1/benches", json={"name": "shared", "latitude_deg": 40.0})
        assert shared.status_code == 201, shared.text
        shared_id = shared.json()["id"]
        before = client.get("/api/v1/audit/verify").json()
    assert before["ok"] is True, before
    acknowledged: list[str] = []
    failures: list[Any] = []
    lock = threading.Lock()
    barrier = threading.Barrier(THREADS_PER_SERVER * len(servers))

    def worker(server: Server, k: int) -> None:
        with _client(server) as client:
            own = client.post(
                "/api/v1/benches", json={"name": f"{server.name}-{k}", "latitude_deg": 35.0}
            )
            done = ["bench"] if own.status_code == 201 else []
            if own.status_code != 201:
                failures.append(("bench", own.status_code, own.text))
                return
            barrier.wait()
            for j in range(WRITES_PER_THREAD):
                kind = j % 4
                if kind == 0:
                    r = client.post(
                        f"/api/v1/benches/{shared_id}/actions", json={"action": "read_compass"}
                    )
                elif kind == 1:
                    r = client.post(
                        f"/api/v1/benches/{own.json()['id']}/actions",
                        json={"action": "tap_barrel", "direction": "cw"},
                    )
                elif kind == 2:
                    r = client.post(  # a bench: tokens no longer mint tokens (issue 11)
                        "/api/v1/benches",
                        json={"name": f"{server.name}-{k}-{j}", "latitude_deg": 35.0},
                    )
                else:
                    r = client.post(
                        f"/api/v1/benches/{shared_id}/actions",
                        json={"action": "set_table", "azimuth_deg": float(j)},
                    )
                if r.status_code in (200, 201):
                    done.append(str(kind))
                else:
                    failures.append((kind, r.status_code, r.text[:300]))
        with lock:
            acknowledged.extend(done)

    writing_done = threading.Event()
    verdicts: list[Any] = []

    def verifier(server: Server) -> None:
        """Verifies while both processes append: always ok (one snapshot per walk)."""
        with _client(server) as client:
            while not writing_done.is_set():
                verdicts.append(client.get("/api/v1/audit/verify").json())

    threads = [
        threading.Thread(target=worker, args=(server, k))
        for server in servers
        for k in range(THREADS_PER_SERVER)
    ]
    checkers = [threading.Thread(target=verifier, args=(server,)) for server in servers]
    for t in threads + checkers:
        t.start()
    for t in threads:
        t.join(timeout=300)
    writing_done.set()
    for t in checkers:
        t.join(timeout=300)
    assert not failures, failures[:5]
    assert verdicts and all(v.get("ok") is True for v in verdicts), [
        v for v in verdicts if v.get("ok") is not True
    ][:3]
    assert len(acknowledged) == len(servers) * THREADS_PER_SERVER * (1 + WRITES_PER_THREAD)
    for server in servers:
        assert not lock_error_lines(server), lock_error_lines(server)[:5]
        with _client(server) as client:
            after = client.get("/api/v1/audit/verify").json()
        assert after["ok"] is True, after
    # every write appended at least one entry (an action on a fresh bench may add a platform)
    assert after["entries"] >= before["entries"] + len(acknowledged)

    engine = make_engine(servers[0].database_url)
    try:
        with make_session_factory(engine)() as session:
            ids = list(session.execute(select(AuditEntry.id).order_by(AuditEntry.id)).scalars())
            assert ids == list(range(1, len(ids) + 1))
            assert len(ids) == after["entries"]
            result = verify_audit(session, key=AuditKey.from_secret(servers[0].secret_key))
            assert result.ok, result
            actors = session.execute(
                select(func.count())
                .select_from(AuditEntry)
                .where(AuditEntry.action == "bench.create")
            ).scalar_one()
            # each thread's own bench and its kind-2 benches
            assert actors >= len(servers) * THREADS_PER_SERVER * (1 + WRITES_PER_THREAD // 4)
    finally:
        engine.dispose()
