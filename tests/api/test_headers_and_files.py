"""Small holes of issue 11: responses that show tokens, the truth or the logbook are never
cached, HSTS over https, the SQLite file and the secret key file owner-only (0600)."""

from __future__ import annotations

import stat
from pathlib import Path

from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.config import Settings, resolve_secret_key
from app.db.models import User
from app.db.session import make_engine
from tests.conftest import bearer, login


def test_pages_and_api_answers_are_not_cached(
    client: TestClient, db: Session, technician: User
) -> None:
    created = client.post("/api/v1/me/tokens", json={"label": "x"}, headers=bearer(db, technician))
    assert created.headers["cache-control"] == "no-store"
    login(client, "tech")
    assert client.get("/account").headers["cache-control"] == "no-store"
    assert client.get("/procedures").headers["cache-control"] == "no-store"
    assert "no-store" not in client.get("/static/css/app.css").headers.get("cache-control", "")
    assert "strict-transport-security" not in client.get("/health").headers


def test_hsts_over_https(app) -> None:  # type: ignore[no-untyped-def]
    with TestClient(app, base_url="https://testserver") as secure:
        assert secure.get("/health").headers["strict-transport-security"].startswith("max-age=")


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_sqlite_file_and_secret_key_are_owner_only(tmp_path: Path) -> None:
    db_file = tmp_path / "data" / "s.db"
    engine = make_engine(f"sqlite:///{db_file}")
    with engine.connect() as conn:
        conn.exec_driver_sql("CREATE TABLE t (x INTEGER)")
        conn.exec_driver_sql("INSERT INTO t VALUES (1)")
        conn.commit()
    engine.dispose()
    assert _mode(db_file) == 0o600
    for companion in db_file.parent.glob("s.db-*"):
        assert _mode(companion) == 0o600, companion
    settings = Settings(database_url="sqlite://", var_dir=tmp_path / "var", environment="test")
    key = resolve_secret_key(settings)
    assert _mode(tmp_path / "var" / "secret_key") == 0o600
    assert resolve_secret_key(settings) == key  # read back, never overwritten
