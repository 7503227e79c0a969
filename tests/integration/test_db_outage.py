"""A PostgreSQL outage (issue 11): with the database unreachable, pages and the API answer a
clear 503 (an HTML page on pages), ``/health/ready`` says so while ``/health`` stays up, the log
gets one line for the outage rather than a traceback per request, and everything answers again
when the database is back, without a restart. At start-up, an unreachable database is a
one-line error.

The outage is made by a TCP relay between the app and the test database that the test stops
(dropping every connection) and starts again.
"""

from __future__ import annotations

import contextlib
import logging
import os
import secrets
import socket
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import Engine

from app.config import Settings
from app.db import lookups
from app.db.models import Role
from app.db.session import make_engine
from app.main import create_app
from app.services.accounts import add_user, issue_token
from tests.conftest import PASSWORD, csrf_from

ROOT = Path(__file__).resolve().parents[2]


class Relay:
    """Forwards 127.0.0.1:<port> to the database's host and port, until stopped."""

    def __init__(self, target: tuple[str, int]) -> None:
        self.target = target
        probe = socket.socket()
        probe.bind(("127.0.0.1", 0))
        self.port = int(probe.getsockname()[1])
        probe.close()
        self._sockets: list[socket.socket] = []
        self._listener: socket.socket | None = None
        self._lock = threading.Lock()

    def start(self) -> None:
        listener = socket.socket()
        listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        listener.bind(("127.0.0.1", self.port))
        listener.listen(64)
        self._listener = listener
        threading.Thread(target=self._accept, args=(listener,), daemon=True).start()

    def _accept(self, listener: socket.socket) -> None:
        while True:
            try:
                client, _ = listener.accept()
            except OSError:
                return
            try:
                upstream = socket.create_connection(self.target, timeout=5)
            except OSError:
                client.close()
                continue
            upstream.settimeout(None)
            with self._lock:
                self._sockets += [client, upstream]
            for a, b in ((client, upstream), (upstream, client)):
                threading.Thread(target=self._pump, args=(a, b), daemon=True).start()

    @staticmethod
    def _pump(a: socket.socket, b: socket.socket) -> None:
        try:
            while data := a.recv(65536):
                b.sendall(data)
        except OSError:
            pass
        finally:
            for s in (a, b):
                with contextlib.suppress(OSError):
                    s.shutdown(socket.SHUT_RDWR)

    def stop(self) -> None:
        if self._listener is not None:
            self._listener.close()
            self._listener = None
        with self._lock:
            for s in self._sockets:
                with contextlib.suppress(OSError):
                    s.shutdown(socket.SHUT_RDWR)
                s.close()
            self._sockets.clear()


@pytest.fixture
def outage_app(
    database_url: str, own_engine: Engine, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> Iterator[tuple[TestClient, Relay, str]]:
    if not database_url.startswith("postgresql"):
        pytest.skip("an outage is a PostgreSQL matter (SQLite is a local file)")
    monkeypatch.setattr(lookups, "ASYNC_LOOKUP_TIMEOUT_S", 1.0)
    url = own_engine.url  # the module's own database: its rows stay out of other tests
    relay = Relay((url.host or "127.0.0.1", url.port or 5432))
    relay.start()
    relayed = url.set(host="127.0.0.1", port=relay.port).render_as_string(hide_password=False)
    engine = make_engine(relayed)
    monkeypatch.setattr("app.db.session.POOL_TIMEOUT_S", 1.0)
    with engine.connect() as conn:  # migrated by own_engine
        conn.exec_driver_sql("SELECT 1")
    from sqlalchemy.orm import Session

    name = f"outage{secrets.token_hex(4)}"
    with Session(engine) as session:
        user = add_user(session, username=name, password=PASSWORD, role=Role.technician)
        token = issue_token(session, user, label="outage").token
        session.commit()
    settings = Settings(database_url=relayed, var_dir=tmp_path / "var", secret_key="o" * 48)
    app = create_app(settings, engine=engine)
    with TestClient(app, follow_redirects=False) as client:
        page = client.get("/login")
        client.post(
            "/login",
            data={"username": name, "password": PASSWORD, "csrf_token": csrf_from(page.text)},
        )
        yield client, relay, token
    relay.stop()
    engine.dispose()


def test_an_outage_is_a_clear_503_and_recovers(
    outage_app: tuple[TestClient, Relay, str], caplog: pytest.LogCaptureFixture
) -> None:
    client, relay, token = outage_app
    api = {"Authorization": f"Bearer {token}"}
    assert client.get("/api/v1/me", headers=api).status_code == 200
    assert client.get("/health/ready").json() == {"status": "ready", "database": "ok"}
    assert client.get("/benches").status_code == 200

    relay.stop()
    caplog.clear()
    with caplog.at_level(logging.WARNING):
        for _ in range(3):
            r = client.get("/api/v1/benches", headers=api)
            assert r.status_code == 503, r.text
            assert "cannot be reached" in r.json()["message"] and r.headers["retry-after"]
            page = client.get("/benches")
            assert page.status_code == 503
            assert page.headers["content-type"].startswith("text/html")
            assert "cannot be reached" in page.text
        ready = client.get("/health/ready")
        assert ready.status_code == 503 and ready.json()["database"] == "unreachable"
        assert client.get("/health").status_code == 200
    ours = [r for r in caplog.records if r.name == "surveyless"]
    assert len([r for r in ours if "database unreachable" in r.getMessage()]) == 1, [
        r.getMessage() for r in ours
    ]
    assert not any(r.exc_info for r in ours)  # no tracebacks

    relay.start()  # the database is back: no restart needed
    assert client.get("/api/v1/benches", headers=api).status_code == 200
    assert client.get("/benches").status_code == 200
    assert client.get("/health/ready").status_code == 200


def test_an_unreachable_database_at_start_is_one_line() -> None:
    env = {
        **os.environ,
        "SURVEYLESS_DATABASE_URL": "postgresql://nobody:secret@127.0.0.1:1/surveyless",
        "SURVEYLESS_VAR_DIR": str(ROOT / "var-test-outage"),
    }
    done = subprocess.run(
        [sys.executable, "-m", "app.cli", "migrate"],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
    )
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert "cannot reach the database at postgresql://nobody:***@127.0.0.1:1/surveyless" in lines[0]
    assert "secret" not in done.stderr
