"""Bearer tokens: valid, revoked, expired, malformed; role checks; OpenAPI errors documented."""

from __future__ import annotations

from datetime import timedelta

from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.base import utcnow
from app.db.models import User
from app.db.users import create_token
from tests.conftest import bearer


def test_token_works_and_is_stored_hashed(
    client: TestClient, db: Session, technician: User
) -> None:
    issued = create_token(db, user=technician, label="x")
    db.commit()
    assert issued.record.token_hash != issued.token
    assert issued.token not in issued.record.token_hash
    r = client.get("/api/v1/me", headers={"Authorization": f"Bearer {issued.token}"})
    assert r.status_code == 200
    assert r.json()["role"] == "technician"


def test_bad_tokens(client: TestClient, db: Session, technician: User) -> None:
    expired = create_token(db, user=technician, expires_at=utcnow() - timedelta(seconds=1))
    db.commit()
    cases = {
        "Bearer nonsense": "unknown, revoked or expired",
        f"Bearer {expired.token}": "unknown, revoked or expired",
        "Basic abc": "must be 'Bearer <token>'",
        "Bearer ": "must be 'Bearer <token>'",
    }
    for header, message in cases.items():
        r = client.get("/api/v1/benches", headers={"Authorization": header})
        assert r.status_code == 401, header
        assert message in r.json()["detail"]


def test_revoke_own_token(client: TestClient, db: Session, technician: User) -> None:
    headers = bearer(db, technician)
    tokens = client.get("/api/v1/me/tokens", headers=headers).json()
    assert tokens["count"] == 1
    token_id = tokens["data"][0]["id"]
    assert client.delete(f"/api/v1/me/tokens/{token_id}", headers=headers).status_code == 200
    assert client.get("/api/v1/me", headers=headers).status_code == 401


def test_role_forbidden(client: TestClient, db: Session, technician: User, admin: User) -> None:
    r = client.get("/api/v1/users", headers=bearer(db, technician))
    assert r.status_code == 403
    assert "admin role" in r.json()["detail"]
    ok = client.get("/api/v1/users", headers=bearer(db, admin))
    assert ok.status_code == 200
    assert {u["username"] for u in ok.json()["data"]} == {"tech", "root"}


def test_benches_list_empty(client: TestClient, db: Session, technician: User) -> None:
    r = client.get("/api/v1/benches", headers=bearer(db, technician))
    assert r.json() == {"data": [], "count": 0}


def test_openapi_documents_errors(client: TestClient, db: Session, technician: User) -> None:
    schema = client.get("/openapi.json", headers=bearer(db, technician)).json()
    operation = schema["paths"]["/api/v1/benches"]["get"]
    assert {"401", "403", "404", "409", "422"} <= set(operation["responses"])
    assert "/health" in schema["paths"]


def test_audit_verify_endpoint(client: TestClient, db: Session, technician: User) -> None:
    r = client.get("/api/v1/audit/verify", headers=bearer(db, technician))
    body = r.json()
    assert body["ok"] is True
    assert body["entries"] >= 2  # the user and the token
    assert body["first_bad_entry"] is None


def test_a_deactivated_users_token_and_session_are_refused_at_once(
    client: TestClient, db: Session, technician: User
) -> None:
    from tests.conftest import login

    headers = bearer(db, technician)
    login(client, "tech")
    assert client.get("/api/v1/me", headers=headers).status_code == 200
    assert client.get("/benches").status_code == 200
    technician.is_active = False
    db.commit()
    assert client.get("/api/v1/me", headers=headers).status_code == 401
    page = client.get("/benches")
    assert page.status_code == 303 and page.headers["location"].startswith("/login")
