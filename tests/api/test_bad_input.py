"""Malformed or oversized input gets a clear 4xx, never a 500, and changes nothing."""

from __future__ import annotations

from fastapi.testclient import TestClient
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.db.models import ApiToken, User
from tests.conftest import bearer, csrf_from, login


def test_malformed_json(client: TestClient, db: Session, technician: User) -> None:
    headers = {**bearer(db, technician), "content-type": "application/json"}
    r = client.post("/api/v1/me/tokens", content=b"{not json", headers=headers)
    assert r.status_code == 422
    assert "JSON" in r.json()["message"]


def test_unknown_field_and_range(client: TestClient, db: Session, technician: User) -> None:
    headers = bearer(db, technician)
    before = db.execute(select(func.count()).select_from(ApiToken)).scalar_one()
    r = client.post("/api/v1/me/tokens", json={"label": "x", "colour": "red"}, headers=headers)
    assert r.status_code == 422
    assert "colour" in r.json()["message"]
    r = client.post("/api/v1/me/tokens", json={"expires_in_days": 0}, headers=headers)
    assert r.status_code == 422
    assert "expires_in_days" in r.json()["message"]
    assert "greater than or equal to 1" in r.json()["message"]
    assert db.execute(select(func.count()).select_from(ApiToken)).scalar_one() == before


def test_oversized_body(client: TestClient, db: Session, technician: User) -> None:
    headers = {**bearer(db, technician), "content-type": "application/json"}
    r = client.post("/api/v1/me/tokens", content=b"x" * 2_000_000, headers=headers)
    assert r.status_code == 413
    page = client.get("/login")
    r = client.post(
        "/login",
        data={"username": "tech", "password": "p" * 1_500_000, "csrf_token": csrf_from(page.text)},
    )
    assert r.status_code == 413


def test_oversized_form_field(client: TestClient, technician: User) -> None:
    page = client.get("/login")
    r = client.post(
        "/login",
        data={"username": "t" * 5000, "password": "x", "csrf_token": csrf_from(page.text)},
    )
    assert r.status_code == 422
    assert "username" in r.text


def test_not_found(client: TestClient, db: Session, technician: User) -> None:
    r = client.delete("/api/v1/me/tokens/999999", headers=bearer(db, technician))
    assert r.status_code == 404
    login(client, "tech")
    page = client.get("/no/such/page")
    assert page.status_code == 404
    assert db.execute(select(func.count()).select_from(User)).scalar_one() == 1


def test_streamed_oversized_body_is_413_like_a_declared_one(
    client: TestClient, db: Session, technician: User
) -> None:
    headers = {**bearer(db, technician), "content-type": "application/json"}

    def chunks():  # type: ignore[no-untyped-def]
        yield b'{"x": "'
        for _ in range(40):
            yield b"y" * 65536  # 2.6 MB, no Content-Length: sent chunked
        yield b'"}'

    r = client.post("/api/v1/analysis/acceptance", content=chunks(), headers=headers)
    assert r.status_code == 413, r.text
    assert "larger than" in r.json()["message"]


def test_a_lone_surrogate_is_a_422_naming_its_field(
    client: TestClient, db: Session, technician: User
) -> None:
    headers = {**bearer(db, technician), "content-type": "application/json"}
    body = b'{"name": "bench \\ud800 one", "latitude_deg": 40.0}'
    r = client.post("/api/v1/benches", content=body, headers=headers)
    assert r.status_code == 422, r.text
    assert "name" in r.json()["message"] and "surrogate" in r.json()["message"]
    assert "codec" not in r.text and "position" not in r.text


def test_a_422_echoes_only_an_excerpt_of_the_input(
    client: TestClient, db: Session, technician: User
) -> None:
    headers = bearer(db, technician)
    r = client.post(
        "/api/v1/analysis/acceptance", json={"azimuth_limit_arcmin": "9" * 500_000}, headers=headers
    )
    assert r.status_code == 422
    assert len(r.content) < 5_000, len(r.content)


def test_head_is_answered_like_get_without_a_body(
    client: TestClient, db: Session, technician: User
) -> None:
    headers = bearer(db, technician)
    r = client.head("/api/v1/benches", headers=headers)
    assert r.status_code == 200 and r.content == b""
    assert r.headers["content-type"].startswith("application/json")
    assert client.head("/health").status_code == 200


def test_a_number_too_long_to_read_says_so(
    client: TestClient, db: Session, technician: User
) -> None:
    headers = {**bearer(db, technician), "content-type": "application/json"}
    body = b'{"azimuth_limit_arcmin": ' + b"9" * 5000 + b"}"
    r = client.post("/api/v1/analysis/acceptance", content=body, headers=headers)
    assert r.status_code == 400
    assert "body" in r.json()["message"] and "4300 digits" in r.json()["message"]


def test_a_period_that_ends_before_it_starts_is_refused(
    client: TestClient, db: Session, technician: User
) -> None:
    r = client.get(
        "/api/v1/gyrocompass-results",
        params={"recorded_from": "2026-12-31T00:00:00Z", "recorded_to": "2026-01-01T00:00:00Z"},
        headers=bearer(db, technician),
    )
    assert r.status_code == 422 and "recorded_from" in r.json()["message"]


def test_an_unknown_query_parameter_is_refused_naming_it(
    client: TestClient, db: Session, technician: User
) -> None:
    headers = bearer(db, technician)
    r = client.get("/api/v1/gyrocompass-results?bench=3", headers=headers)  # bench_id meant
    assert r.status_code == 422
    assert r.json()["message"].startswith("bench: not a query parameter") and "bench_id" in r.text
    assert client.get("/api/v1/gyrocompass-results?bench_id=1", headers=headers).status_code in (
        200,
        404,
    )
    assert client.get("/api/v1/benches", headers=headers).status_code == 200
