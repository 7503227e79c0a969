"""NUL and other control characters in names, serials, labels and the login username: a clear
422 (or a refused login) naming the field, never PostgreSQL's "cannot contain NUL" as a 500
(issue 11), and nothing stored."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.bench_models import BenchRecord
from app.db.models import ApiToken, LoginAttempt, Site, User
from tests.conftest import bearer, csrf_from, login

BAD = ["Bench\x00A", "tab\there", "line\nbreak", "bell\x07"]


@pytest.mark.parametrize("bad", BAD)
def test_bench_name(client: TestClient, db: Session, supervisor: User, bad: str) -> None:
    response = client.post(
        "/api/v1/benches", json={"name": bad, "latitude_deg": 40.0}, headers=bearer(db, supervisor)
    )
    assert response.status_code == 422
    assert "name" in response.text and "control characters" in response.text
    names = db.execute(select(BenchRecord.name)).scalars().all()  # no NUL in a query on PG
    assert bad not in names


@pytest.mark.parametrize("field", ["name", "table_model", "platform_model"])
def test_site_fields(client: TestClient, db: Session, supervisor: User, field: str) -> None:
    body: dict[str, object] = {"name": "Van 9", "latitude_deg": 40.0, field: "x\x00y"}
    response = client.post("/api/v1/sites", json=body, headers=bearer(db, supervisor))
    assert response.status_code == 422 and field in response.text
    assert db.execute(select(Site).where(Site.name == "Van 9")).first() is None


def test_shelf_serial(client: TestClient, db: Session, supervisor: User) -> None:
    auth = bearer(db, supervisor)
    bench = client.post(
        "/api/v1/benches", json={"name": "shelf", "latitude_deg": 40.0}, headers=auth
    )
    response = client.post(
        f"/api/v1/benches/{bench.json()['id']}/shelf",
        json={"model": "LN-12", "serial": "12-\x003"},
        headers=auth,
    )
    assert response.status_code == 422 and "serial" in response.text


def test_token_label_by_api_and_page(client: TestClient, db: Session, supervisor: User) -> None:
    response = client.post(
        "/api/v1/me/tokens", json={"label": "a\x00b"}, headers=bearer(db, supervisor)
    )
    assert response.status_code == 422 and "label" in response.text
    login(client, supervisor.username)
    page = client.get("/account")
    form = client.post(
        "/account/tokens", data={"label": "a\x00b", "csrf_token": csrf_from(page.text)}
    )
    assert form.status_code == 422 and "control characters" in form.text
    labels = db.execute(select(ApiToken.label).where(ApiToken.user_id == supervisor.id)).scalars()
    assert not any("\x00" in label for label in labels)


@pytest.mark.parametrize("username", ["tech\x00nician", "x" * 150, "new\nline"])
def test_login_with_an_impossible_username(
    client: TestClient, db: Session, technician: User, username: str
) -> None:
    page = client.get("/login")
    response = client.post(
        "/login",
        data={"username": username, "password": "whatever", "csrf_token": csrf_from(page.text)},
    )
    assert response.status_code == 401 and "Wrong username or password" in response.text
    attempts = db.execute(select(LoginAttempt.username)).scalars().all()
    assert not any("\x00" in a or "\n" in a for a in attempts)
    assert any(a.startswith("invalid:") for a in attempts)  # recorded, throttled like any other
