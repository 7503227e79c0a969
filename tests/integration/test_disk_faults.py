"""Disk faults (issue 11, "Faults"): a database that cannot store a write answers a clear error,
keeps everything acknowledged, and goes on answering reads.

* **Read-only.** A server whose database is read-only — on SQLite an engine opened
  ``mode=ro`` (what a read-only file, folder or file system gives; the tests run as root in
  CI, for whom ``chmod 0400`` changes nothing), on PostgreSQL ``default_transaction_read_only``
  set on the database — answers every write 503 with a message saying nothing was stored, never
  a 500 or a traceback; reads answer 200 with everything written before.
* **Disk full.** Without root a disk cannot be filled on purpose; a file-size limit
  (``RLIMIT_FSIZE``, which CPython meets with ``EFBIG`` rather than a signal) on the server
  process makes SQLite's writes fail as on a full disk (its "disk I/O error"; ``ENOSPC`` gives
  "database or disk is full", classified the same way, checked on the classification below).
  Writes then answer 507 with a message; reads go on; after a restart without the limit every
  acknowledged write is there, the file passes ``PRAGMA integrity_check`` and the chain
  verifies.

A token's use is recorded (a write) at most once per ten minutes: each test makes its first
request while the database is writable, as a running installation has.
"""

from __future__ import annotations

import resource
import sqlite3
from collections.abc import Iterator
from typing import Any

import httpx
import pytest
from sqlalchemy import create_engine, text
from sqlalchemy.engine import make_url
from sqlalchemy.exc import InternalError, OperationalError

from app.db.audit import AuditKey, verify_audit
from app.db.session import make_engine, make_session_factory, storage_fault
from tests.integration.restartable import Installation, installation

RESULT = {
    "platform_serial": "DF-1",
    "azimuth_difference_arcmin": 1.5,
    "level_north_south_arcmin": 0.5,
    "level_east_west_arcmin": -0.5,
}


@pytest.fixture(params=["sqlite", pytest.param("postgresql", marks=pytest.mark.postgres)])
def inst(request: pytest.FixtureRequest) -> Iterator[Installation]:
    with installation(request.param, "diskfault") as it:
        yield it


def _bench(client: httpx.Client) -> int:
    r = client.post("/api/v1/benches", json={"name": "disk faults", "latitude_deg": 40.0})
    assert r.status_code == 201, r.text
    return int(r.json()["id"])


def _result_ids(client: httpx.Client, bench_id: int) -> set[int]:
    r = client.get(f"/api/v1/benches/{bench_id}/gyrocompass-results")
    assert r.status_code == 200, r.text
    return {int(row["id"]) for row in r.json()["data"]}


def _writes(client: httpx.Client, bench_id: int) -> list[httpx.Response]:
    return [
        client.post(f"/api/v1/benches/{bench_id}/gyrocompass-results", json=RESULT),
        client.post(f"/api/v1/benches/{bench_id}/actions", json={"action": "read_compass"}),
        client.post("/api/v1/runs", json={"procedure": "table_leveling", "bench_id": bench_id}),
        client.post("/api/v1/benches", json={"name": "another", "latitude_deg": 10.0}),
    ]


def _set_read_only(url: str, on: bool) -> None:
    base = make_url(url).set(drivername="postgresql+psycopg")
    engine = create_engine(base, isolation_level="AUTOCOMMIT")
    try:
        with engine.connect() as conn:
            value = "on" if on else "off"
            conn.execute(text("SET default_transaction_read_only = off"))  # this session's
            conn.execute(
                text(
                    f'ALTER DATABASE "{base.database}" SET default_transaction_read_only = {value}'
                )
            )
    finally:
        engine.dispose()


def test_read_only_database_refuses_writes_clearly(inst: Installation) -> None:
    first = inst.start("writable")
    with inst.client(first) as client:
        bench_id = _bench(client)
        acked = {
            int(
                client.post(f"/api/v1/benches/{bench_id}/gyrocompass-results", json=RESULT).json()[
                    "id"
                ]
            )
            for _ in range(3)
        }
    first.stop()

    if inst.backend == "sqlite":
        read_only = {
            "SURVEYLESS_DATABASE_URL": f"sqlite:///file:{inst.sqlite_path}?mode=ro&uri=true"
        }
    else:
        _set_read_only(inst.database_url, True)
        read_only = {}
    try:
        server = inst.start("read-only", env=read_only)
        with inst.client(server) as client:
            for answer in _writes(client, bench_id):
                assert answer.status_code == 503, (answer.request.url, answer.text)
                body = answer.json()
                assert "read-only" in body["message"] and "nothing" in body["message"], body
                assert answer.headers["retry-after"]
            # reads still work, and everything acknowledged is there
            assert _result_ids(client, bench_id) == acked
            assert client.get(f"/api/v1/benches/{bench_id}").status_code == 200
            assert client.get("/api/v1/audit/verify").json()["ok"] is True
            assert client.get("/health/ready").status_code == 200
        log = server.log_text()
        assert "Traceback" not in log and "unhandled error" not in log, log[-3000:]
        assert log.count("database read-only") == 1, log  # one line for the fault
    finally:
        if inst.backend == "postgresql":
            _set_read_only(inst.database_url, False)


def _file_size_limit(limit: int) -> Any:
    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return apply


def test_full_disk_refuses_writes_clearly_and_loses_nothing() -> None:
    with installation("sqlite", "diskfull") as inst:
        files = [inst.sqlite_path.with_name(inst.sqlite_path.name + s) for s in ("", "-wal")]
        largest = max(f.stat().st_size for f in files if f.exists())
        # room for a few writes in the WAL, then every file is at the limit
        server = inst.start("full", preexec_fn=_file_size_limit(largest + 128 * 1024))
        acked: set[int] = set()
        with inst.client(server) as client:
            bench_id = _bench(client)  # and the token's use recorded: room for those first
            refused = None
            for _ in range(500):
                r = client.post(f"/api/v1/benches/{bench_id}/gyrocompass-results", json=RESULT)
                if r.status_code != 201:
                    refused = r
                    break
                acked.add(int(r.json()["id"]))
            assert refused is not None, "the file-size limit never refused a write"
            assert refused.status_code == 507, refused.text
            assert "nothing of this request was stored" in refused.json()["message"]
            for answer in _writes(client, bench_id):
                # a clear 507, or — when a refused write's rollback left room in the WAL for a
                # smaller one — a success; never a 500 (the bench, if created, is then listed)
                assert answer.status_code == 507 or answer.is_success, (
                    answer.request.url,
                    answer.text,
                )
                if answer.is_success and answer.request.url.path.endswith("/gyrocompass-results"):
                    acked.add(int(answer.json()["id"]))
            assert acked and _result_ids(client, bench_id) == acked  # reads go on
        log = server.log_text()
        assert "Traceback" not in log and "unhandled error" not in log, log[-3000:]
        server.stop()

        again = inst.start("room-again")
        with inst.client(again) as client:
            assert _result_ids(client, bench_id) == acked
            assert (
                client.post(
                    f"/api/v1/benches/{bench_id}/gyrocompass-results", json=RESULT
                ).status_code
                == 201
            )
        again.stop()
        with sqlite3.connect(inst.sqlite_path) as conn:
            assert conn.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
        engine = make_engine(inst.database_url)
        try:
            with make_session_factory(engine)() as session:
                key = AuditKey.from_secret(inst.env["SURVEYLESS_SECRET_KEY"])
                assert verify_audit(session, key=key).ok
        finally:
            engine.dispose()


class _PgError(Exception):
    """Stands in for a psycopg error: its ``sqlstate`` and message."""

    def __init__(self, message: str, sqlstate: str) -> None:
        super().__init__(message)
        self.sqlstate = sqlstate


@pytest.mark.parametrize(
    ("error", "fault"),
    [
        (
            OperationalError("INSERT", None, sqlite3.OperationalError("database or disk is full")),
            "full",
        ),
        (OperationalError("COMMIT", None, sqlite3.OperationalError("disk I/O error")), "io-error"),
        (
            OperationalError(
                "INSERT", None, sqlite3.OperationalError("attempt to write a readonly database")
            ),
            "read-only",
        ),
        (
            OperationalError(
                "INSERT",
                None,
                _PgError('could not extend file "base/1/2": No space left on device', "53100"),
            ),
            "full",
        ),
        (
            InternalError(
                "INSERT",
                None,
                _PgError("cannot execute INSERT in a read-only transaction", "25006"),
            ),
            "read-only",
        ),
        (sqlite3.OperationalError("database or disk is full"), "full"),
        (OperationalError("BEGIN", None, sqlite3.OperationalError("database is locked")), None),
        (OperationalError("SELECT", None, _PgError("connection refused", "08001")), None),
        (ValueError("database or disk is full"), None),  # not the database's error
    ],
)
def test_storage_faults_are_classified(error: BaseException, fault: str | None) -> None:
    assert storage_fault(error) == fault
