"""The audit endpoints (verify, checkpoint, verify against a checkpoint), read-only tokens, the
token-use record, and the clean answer to a write an append-only table refuses."""

from __future__ import annotations

from datetime import timedelta
from typing import Any

from fastapi import FastAPI
from fastapi.testclient import TestClient
from sqlalchemy import delete, func, select, text, update
from sqlalchemy.orm import Session

from app.db import append_only
from app.db.audit import append_audit
from app.db.base import utcnow
from app.db.models import ApiToken, AuditEntry, AuditHead, User
from app.db.session import writing
from app.db.users import create_token
from app.errors import install_error_handlers
from app.services.accounts import TOKEN_USE_EVERY_S
from tests.conftest import bearer

ENTRIES = AuditEntry.__table__


def _entries(db: Session, **where: str) -> int:
    query = select(func.count()).select_from(ENTRIES)
    for column, value in where.items():
        query = query.where(ENTRIES.c[column] == value)
    return int(db.execute(query).scalar_one())


def test_verify_answers_ok(client: TestClient, db: Session, technician: User) -> None:
    r = client.get("/api/v1/audit/verify", headers=bearer(db, technician))
    assert r.status_code == 200
    body = r.json()
    assert body["ok"] is True, body
    assert body["first_bad_entry"] is None and body["reason"] is None
    assert body["entries"] == _entries(db)


def test_checkpoint_needs_a_supervisor(
    client: TestClient, db: Session, technician: User, supervisor: User
) -> None:
    r = client.get("/api/v1/audit/checkpoint", headers=bearer(db, technician))
    assert r.status_code == 403
    assert "supervisor" in r.json()["message"]
    r = client.get("/api/v1/audit/checkpoint", headers=bearer(db, supervisor))
    assert r.status_code == 200
    cp = r.json()
    assert set(cp) == {"entries", "head", "issued_at", "key_id", "signature"}
    head = db.execute(select(AuditHead.__table__)).one()
    assert (cp["entries"], cp["head"]) == (head.last_id, head.last_hash)


def _checkpoint(client: TestClient, headers: dict[str, str]) -> dict[str, Any]:
    r = client.get("/api/v1/audit/checkpoint", headers=headers)
    assert r.status_code == 200
    return dict(r.json())


def test_verify_against_a_checkpoint(client: TestClient, db: Session, admin: User) -> None:
    headers = bearer(db, admin)
    cp = _checkpoint(client, headers)
    r = client.post("/api/v1/audit/verify", json={"checkpoint": cp}, headers=headers)
    assert r.status_code == 200
    assert r.json()["ok"] is True, r.json()


def test_forged_checkpoint_is_not_ok(client: TestClient, db: Session, admin: User) -> None:
    headers = bearer(db, admin)
    cp = _checkpoint(client, headers)
    for change in ({"entries": cp["entries"] + 3}, {"signature": "0" * 64}, {"key_id": "f" * 16}):
        r = client.post(
            "/api/v1/audit/verify", json={"checkpoint": {**cp, **change}}, headers=headers
        )
        assert r.status_code == 200, r.text
        body = r.json()
        assert body["ok"] is False
        assert "signature" in body["reason"]


def test_truncated_chain_fails_against_its_checkpoint(
    client: TestClient, db: Session, admin: User
) -> None:
    headers = bearer(db, admin)
    _checkpoint(client, headers)  # the token's first use is chained now, not among the removed
    old_head = db.execute(select(AuditHead.__table__)).one()
    with writing(db):
        for i in range(3):
            append_audit(
                db, actor="t", action="test.write", entity="things", entity_id=i, content={"i": i}
            )
    cp = _checkpoint(client, headers)
    with append_only.suspended(db.connection(), "audit_log"):  # the owner, restoring a backup
        db.execute(delete(AuditEntry).where(AuditEntry.id > old_head.last_id))
        db.execute(
            update(AuditHead).values(
                last_id=old_head.last_id, last_hash=old_head.last_hash, signature=old_head.signature
            )
        )
    assert client.get("/api/v1/audit/verify", headers=headers).json()["ok"] is True
    body = client.post("/api/v1/audit/verify", json={"checkpoint": cp}, headers=headers).json()
    assert body["ok"] is False
    assert body["first_bad_entry"] == old_head.last_id + 1


def test_malformed_checkpoint_is_a_422_naming_the_field(
    client: TestClient, db: Session, admin: User
) -> None:
    headers = bearer(db, admin)
    cp = _checkpoint(client, headers)
    cases: list[tuple[Any, str]] = [
        ({}, "checkpoint"),
        ({"checkpoint": {k: v for k, v in cp.items() if k != "head"}}, "head"),
        ({"checkpoint": {**cp, "head": "not hex"}}, "head"),
        ({"checkpoint": {**cp, "entries": -1}}, "entries"),
        ({"checkpoint": {**cp, "entries": "7"}}, "entries"),
        ({"checkpoint": {**cp, "extra": 1}}, "extra"),
        ({"checkpoint": "abc"}, "checkpoint"),
    ]
    for body, field in cases:
        r = client.post("/api/v1/audit/verify", json=body, headers=headers)
        assert r.status_code == 422, (body, r.text)
        assert field in r.json()["message"], (body, r.json()["message"])


def _read_only_headers(db: Session, user: User) -> dict[str, str]:
    issued = create_token(db, user=user, label="reader", read_only=True)
    db.commit()
    return {"Authorization": f"Bearer {issued.token}"}


def test_read_only_token_may_only_read(client: TestClient, db: Session, admin: User) -> None:
    headers = _read_only_headers(db, admin)
    assert client.get("/api/v1/me", headers=headers).status_code == 200
    assert client.head("/api/v1/me", headers=headers).status_code in (200, 405)
    writes = [
        ("POST", "/api/v1/sites", {"name": "x", "latitude_deg": 10.0}),
        ("POST", "/api/v1/me/tokens", {"label": "more"}),
        ("DELETE", "/api/v1/me/tokens/1", None),
        ("POST", "/api/v1/audit/verify", {"checkpoint": {}}),
        ("POST", "/api/v1/benches/1/actions", {"action": "read_compass"}),
    ]
    for method, path, body in writes:
        r = client.request(method, path, json=body, headers=headers)
        assert r.status_code == 403, (method, path, r.text)
        assert r.json()["message"] == "this token is read-only: it may only GET and HEAD"


def test_api_refuses_to_issue_tokens(client: TestClient, db: Session, technician: User) -> None:
    """Tokens come from the account page or the CLI (issue 11): a token may not mint one,
    read-only or not; a bad body is still a 422 naming its field."""
    r = client.post(
        "/api/v1/me/tokens",
        json={"label": "ro", "read_only": True},
        headers=bearer(db, technician),
    )
    assert r.status_code == 403 and "a token may not issue tokens" in r.json()["message"]
    r = client.post("/api/v1/me/tokens", json={}, headers=_read_only_headers(db, technician))
    assert r.status_code == 403
    r = client.post("/api/v1/me/tokens", json={"read_only": "yes"}, headers=bearer(db, technician))
    assert r.status_code == 422 and "read_only" in r.json()["message"]


def test_token_use_is_recorded_at_most_every_ten_minutes(
    client: TestClient, db: Session, technician: User
) -> None:
    issued = create_token(db, user=technician, label="used")
    db.commit()
    headers = {"Authorization": f"Bearer {issued.token}"}
    token_id = str(issued.record.id)
    assert _entries(db, action="token.use", entity_id=token_id) == 0
    for _ in range(3):
        assert client.get("/api/v1/me", headers=headers).status_code == 200
    assert _entries(db, action="token.use", entity_id=token_id) == 1
    used = db.execute(select(ApiToken.last_used_at).where(ApiToken.id == issued.record.id))
    first_use = used.scalar_one()
    assert first_use is not None
    earlier = utcnow() - timedelta(seconds=TOKEN_USE_EVERY_S + 1)
    with writing(db):
        db.execute(
            update(ApiToken).where(ApiToken.id == issued.record.id).values(last_used_at=earlier)
        )
    # (that change was behind the chain's back: the next recorded use chains the new state)
    assert client.get("/api/v1/me", headers=headers).status_code == 200
    assert _entries(db, action="token.use", entity_id=token_id) == 2
    assert client.get("/api/v1/audit/verify", headers=headers).json()["ok"] is True
    listed = client.get("/api/v1/me/tokens", headers=headers).json()["data"]
    mine = next(t for t in listed if t["id"] == issued.record.id)
    assert mine["last_used_at"] is not None and mine["read_only"] is False


def test_refused_append_only_write_is_a_clean_409(db: Session) -> None:
    with writing(db):  # a row for the row trigger to refuse
        append_audit(db, actor="t", action="test.write", entity="things", entity_id=0, content={})
    probe = FastAPI()
    install_error_handlers(probe)

    @probe.post("/api/v1/probe")
    def _probe() -> None:
        with db.begin_nested():
            db.execute(text("DELETE FROM audit_log"))

    with TestClient(probe) as client:
        r = client.post("/api/v1/probe")
    assert r.status_code == 409
    body = r.json()
    assert body["message"].startswith("this record is append-only")
    assert "DELETE" not in r.text and "audit_log" not in r.text
