"""Transactions say what they do (DESIGN.md §2), proved on a real SQLite file.

Another connection holds SQLite's write lock (as a long writer would). Reads — the token check,
an analysis, a bench and its page — must still be answered: they take no write lock. A write
must wait for the lock and, when it cannot get it within the busy timeout, answer 503 with
``Retry-After`` and store nothing; once the lock is free the same write succeeds.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from app.config import Settings
from app.db import session as db_session
from app.db.migrate import upgrade
from app.db.models import Role
from app.db.session import make_engine, make_session_factory
from app.main import create_app
from app.schemas.benches import BenchCreate
from app.services import accounts
from app.services import benches as bench_service
from tests.conftest import PASSWORD, csrf_from


@pytest.fixture
def sqlite_app(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[dict[str, object]]:
    monkeypatch.setattr(db_session, "SQLITE_BUSY_TIMEOUT_S", 0.3)
    path = tmp_path / "surveyless.db"
    url = f"sqlite:///{path}"
    upgrade(url)
    engine = make_engine(url)
    with make_session_factory(engine)() as session:
        user = accounts.add_user(session, username="tech", password=PASSWORD, role=Role.technician)
        token = accounts.issue_token(session, user, label="t").token
        bench_id = bench_service.create_bench(
            session, BenchCreate(name="locked", latitude_deg=40.0, seed=3), actor="tech"
        ).id
    settings = Settings(
        database_url=url, var_dir=tmp_path / "var", secret_key="t" * 48, environment="test"
    )
    app = create_app(settings, engine=engine)
    with TestClient(app, base_url="http://testserver", follow_redirects=False) as client:
        yield {
            "client": client,
            "path": path,
            "headers": {"Authorization": f"Bearer {token}"},
            "bench_id": bench_id,
        }
    engine.dispose()


class _WriteLock:
    """Another process's writer: holds SQLite's write lock until released."""

    def __init__(self, path: Path) -> None:
        self.conn = sqlite3.connect(path, isolation_level=None, timeout=0)

    def __enter__(self) -> _WriteLock:
        self.conn.execute("BEGIN IMMEDIATE")
        return self

    def __exit__(self, *_exc: object) -> None:
        self.conn.execute("ROLLBACK")
        self.conn.close()


def test_reads_take_no_write_lock(sqlite_app: dict[str, object]) -> None:
    client = sqlite_app["client"]
    headers = sqlite_app["headers"]
    bench_id = sqlite_app["bench_id"]
    assert isinstance(client, TestClient) and isinstance(headers, dict)
    login_page = client.get("/login")
    client.post(
        "/login",
        data={"username": "tech", "password": PASSWORD, "csrf_token": csrf_from(login_page.text)},
    )
    with _WriteLock(sqlite_app["path"]):  # type: ignore[arg-type]
        assert client.get("/api/v1/me", headers=headers).status_code == 200
        acceptance = client.post("/api/v1/analysis/acceptance", json={}, headers=headers)
        assert acceptance.status_code == 200, acceptance.text
        assert client.get(f"/api/v1/benches/{bench_id}", headers=headers).status_code == 200
        assert client.get(f"/api/v1/benches/{bench_id}/events", headers=headers).json() == {
            "data": [],
            "count": 0,
        }
        page = client.get(f"/benches/{bench_id}")
        assert page.status_code == 200 and "locked" in page.text


def test_a_write_waits_then_answers_503_and_stores_nothing(
    sqlite_app: dict[str, object],
) -> None:
    client = sqlite_app["client"]
    headers = sqlite_app["headers"]
    bench_id = sqlite_app["bench_id"]
    assert isinstance(client, TestClient) and isinstance(headers, dict)
    action = {"action": "read_compass"}
    with _WriteLock(sqlite_app["path"]):  # type: ignore[arg-type]
        busy = client.post(f"/api/v1/benches/{bench_id}/actions", json=action, headers=headers)
        assert busy.status_code == 503, busy.text
        assert busy.headers["retry-after"] == "1"
        assert "busy" in busy.json()["message"]
    events = client.get(f"/api/v1/benches/{bench_id}/events", headers=headers).json()
    assert events["count"] == 0  # nothing half-stored
    done = client.post(f"/api/v1/benches/{bench_id}/actions", json=action, headers=headers)
    assert done.status_code == 200, done.text
    assert done.json()["sequence"] == 1
    events = client.get(f"/api/v1/benches/{bench_id}/events", headers=headers).json()
    assert [e["sequence"] for e in events["data"]] == [1]


def test_a_busy_page_write_is_a_503_page(sqlite_app: dict[str, object]) -> None:
    client = sqlite_app["client"]
    assert isinstance(client, TestClient)
    login_page = client.get("/login")
    csrf = csrf_from(login_page.text)
    with _WriteLock(sqlite_app["path"]):  # type: ignore[arg-type]
        response = client.post(
            "/login", data={"username": "tech", "password": PASSWORD, "csrf_token": csrf}
        )
    assert response.status_code == 503
    assert response.headers["content-type"].startswith("text/html")
    assert "busy" in response.text
