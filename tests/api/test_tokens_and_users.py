"""Tokens and users (issue 11, "Tokens"): a token may not mint tokens, every token expires
(90 days by default, at most 365), and an administrator lists and revokes any user's tokens
and sessions, deactivates a user and changes a role — from the API and the CLI, audited, each
taking effect at once."""

from __future__ import annotations

from collections.abc import Iterator
from datetime import timedelta
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import func, select, update
from sqlalchemy.orm import Session

from app.cli import main
from app.config import get_settings
from app.db.audit import verify_audit
from app.db.base import utcnow
from app.db.models import ApiToken, AuditEntry, Role, User, WebSession
from app.db.session import make_engine, make_session_factory
from app.db.users import create_token, resolve_token
from app.services import accounts
from tests.conftest import PASSWORD, bearer, login, make_user

NOT_FROM_TOKENS = "a token may not issue tokens"


def _token(db: Session, user: User, *, days: int | None = None) -> tuple[int, dict[str, str]]:
    expires = utcnow() + timedelta(days=days) if days else None
    issued = create_token(db, user=user, label="parent", expires_at=expires)
    db.commit()
    return issued.record.id, {"Authorization": f"Bearer {issued.token}"}


def _token_count(db: Session, user: User) -> int:
    query = select(func.count()).select_from(ApiToken).where(ApiToken.user_id == user.id)
    return int(db.execute(query).scalar_one())


def _actions(db: Session, entity: str, entity_id: int) -> list[tuple[str, str]]:
    rows = db.execute(
        select(AuditEntry.action, AuditEntry.actor)
        .where(AuditEntry.entity == entity, AuditEntry.entity_id == str(entity_id))
        .order_by(AuditEntry.id)
    )
    return [(a, b) for a, b in rows]


# --- a token may not mint tokens; every token expires --------------------------------------


def test_a_one_day_token_cannot_mint_a_child(
    client: TestClient, db: Session, technician: User
) -> None:
    """The probe's hole: a 1-day token minted a child with no expiry that outlived the
    parent's revocation. Now the mint is a 403 that says where tokens come from."""
    parent_id, headers = _token(db, technician, days=1)
    before = _token_count(db, technician)
    r = client.post("/api/v1/me/tokens", json={"label": "child"}, headers=headers)
    assert r.status_code == 403, r.text
    assert NOT_FROM_TOKENS in r.json()["detail"]
    assert "browser session" in r.json()["detail"] and "CLI" in r.json()["detail"]
    assert _token_count(db, technician) == before  # no child
    # the parent still dies at once when revoked
    assert client.delete(f"/api/v1/me/tokens/{parent_id}", headers=headers).status_code == 200
    assert client.get("/api/v1/me", headers=headers).status_code == 401


def test_a_bad_mint_request_is_still_a_422_naming_its_field(
    client: TestClient, db: Session, technician: User
) -> None:
    r = client.post(
        "/api/v1/me/tokens", json={"expires_in_days": 366}, headers=bearer(db, technician)
    )
    assert r.status_code == 422 and "expires_in_days" in r.json()["message"]


def test_tokens_expire_after_90_days_by_default(db: Session, technician: User) -> None:
    issued = accounts.issue_token(db, technician, label="default")
    assert issued.record.expires_at is not None
    days = (issued.record.expires_at - issued.record.created_at).total_seconds() / 86400
    assert days == pytest.approx(accounts.TOKEN_DEFAULT_DAYS, abs=1e-3)
    short = accounts.issue_token(db, technician, expires_in_days=7).record
    assert short.expires_at is not None
    assert (short.expires_at - short.created_at).total_seconds() == pytest.approx(7 * 86400, abs=5)
    for bad in (0, accounts.TOKEN_MAX_DAYS + 1):
        with pytest.raises(accounts.Invalid, match="expires_in_days"):
            accounts.issue_token(db, technician, expires_in_days=bad)


def test_the_account_page_issues_tokens_with_the_default_expiry(
    client: TestClient, db: Session, technician: User
) -> None:
    import re

    from tests.conftest import csrf_from

    login(client, "tech")
    page = client.get("/account")
    created = client.post(
        "/account/tokens", data={"label": "page", "csrf_token": csrf_from(page.text)}
    )
    assert created.status_code == 200
    token = re.search(r'<code class="token">([^<]+)</code>', created.text)
    assert token
    bearer_of = resolve_token(db, token.group(1))
    assert bearer_of is not None
    record = db.get(ApiToken, bearer_of.token_id)
    assert record is not None and record.expires_at is not None
    too_long = client.post(
        "/account/tokens",
        data={"expires_in_days": "366", "csrf_token": csrf_from(page.text)},
    )
    assert too_long.status_code == 422 and "1 to 365" in too_long.text


# --- administrators: users, tokens, sessions ------------------------------------------------


def test_only_an_admin_manages_users(
    client: TestClient, db: Session, technician: User, supervisor: User
) -> None:
    headers = bearer(db, supervisor)
    for method, path in [
        ("GET", "/api/v1/users/tech"),
        ("PATCH", "/api/v1/users/tech"),
        ("GET", "/api/v1/users/tech/tokens"),
        ("DELETE", "/api/v1/users/tech/tokens/1"),
        ("GET", "/api/v1/users/tech/sessions"),
        ("DELETE", "/api/v1/users/tech/sessions"),
        ("DELETE", "/api/v1/users/tech/sessions/1"),
    ]:
        body = {"role": "admin"} if method == "PATCH" else None
        r = client.request(method, path, json=body, headers=headers)
        assert r.status_code == 403, (method, path, r.text)
        assert "admin role" in r.json()["detail"]


def test_admin_lists_and_revokes_a_users_token_at_once(
    client: TestClient, db: Session, technician: User, admin: User
) -> None:
    admin_headers = bearer(db, admin)
    token_id, tech_headers = _token(db, technician)
    listed = client.get("/api/v1/users/tech/tokens", headers=admin_headers).json()
    assert [t["id"] for t in listed["data"]] == [token_id] and listed["count"] == 1
    assert "token" not in listed["data"][0] and "token_hash" not in listed["data"][0]
    assert client.get("/api/v1/me", headers=tech_headers).status_code == 200
    r = client.delete(f"/api/v1/users/tech/tokens/{token_id}", headers=admin_headers)
    assert r.status_code == 200 and r.json()["revoked_at"] is not None
    assert client.get("/api/v1/me", headers=tech_headers).status_code == 401
    assert ("token.revoke", "root") in _actions(db, "api_tokens", token_id)
    # another user's token is not found under this user's name
    own_id, _ = _token(db, admin)
    r = client.delete(f"/api/v1/users/tech/tokens/{own_id}", headers=admin_headers)
    assert r.status_code == 404 and "no token with id" in r.json()["detail"]
    assert client.get("/api/v1/users/nobody/tokens", headers=admin_headers).status_code == 404
    assert client.get("/api/v1/users/bad%20name/tokens", headers=admin_headers).status_code == 422


def test_admin_ends_a_users_sessions_at_once(
    app: object, client: TestClient, db: Session, technician: User, admin: User
) -> None:
    admin_headers = bearer(db, admin)
    login(client, "tech")
    assert client.get("/account").status_code == 200
    listed = client.get("/api/v1/users/tech/sessions", headers=admin_headers).json()
    assert listed["count"] == 1 and listed["data"][0]["revoked_at"] is None
    assert set(listed["data"][0]) == {"id", "created_at", "expires_at", "revoked_at"}
    session_id = listed["data"][0]["id"]
    r = client.delete(f"/api/v1/users/tech/sessions/{session_id}", headers=admin_headers)
    assert r.status_code == 200 and r.json()["revoked_at"] is not None
    assert client.get("/account").status_code == 303  # back to the login page
    assert ("session.revoke", "root") in _actions(db, "web_sessions", session_id)
    login(client, "tech")
    r = client.delete("/api/v1/users/tech/sessions", headers=admin_headers)
    assert r.json() == {"revoked": 1}
    assert client.get("/account").status_code == 303
    r = client.delete("/api/v1/users/tech/sessions/999999", headers=admin_headers)
    assert r.status_code == 404


def test_deactivation_stops_tokens_and_sessions_at_once(
    client: TestClient, db: Session, technician: User, admin: User
) -> None:
    admin_headers = bearer(db, admin)
    token_id, tech_headers = _token(db, technician)
    login(client, "tech")
    r = client.patch("/api/v1/users/tech", json={"is_active": False}, headers=admin_headers)
    assert r.status_code == 200 and r.json()["is_active"] is False
    assert client.get("/api/v1/me", headers=tech_headers).status_code == 401
    assert client.get("/account").status_code == 303
    # the tokens and sessions are revoked too: activating the user brings none back
    r = client.patch("/api/v1/users/tech", json={"is_active": True}, headers=admin_headers)
    assert r.json()["is_active"] is True
    assert client.get("/api/v1/me", headers=tech_headers).status_code == 401
    assert client.get("/account").status_code == 303
    actions = _actions(db, "users", technician.id)
    assert ("user.deactivate", "root") in actions and ("user.activate", "root") in actions
    assert ("token.revoke", "root") in _actions(db, "api_tokens", token_id)
    live = (
        select(func.count())
        .select_from(WebSession)
        .where(WebSession.user_id == technician.id, WebSession.revoked_at.is_(None))
    )
    assert db.execute(live).scalar_one() == 0
    assert verify_audit(db).ok
    listed = client.get("/api/v1/users", headers=admin_headers).json()["data"]
    assert {u["username"]: u["is_active"] for u in listed} == {"root": True, "tech": True}


def test_role_change_is_audited_and_applies_at_once(
    client: TestClient, db: Session, technician: User, admin: User
) -> None:
    admin_headers = bearer(db, admin)
    tech_headers = bearer(db, technician)
    assert client.get("/api/v1/users", headers=tech_headers).status_code == 403
    r = client.patch("/api/v1/users/tech", json={"role": "admin"}, headers=admin_headers)
    assert r.status_code == 200 and r.json()["role"] == "admin"
    assert client.get("/api/v1/users", headers=tech_headers).status_code == 200
    assert ("user.role", "root") in _actions(db, "users", technician.id)
    assert client.get("/api/v1/users/tech", headers=admin_headers).json()["role"] == "admin"
    r = client.patch("/api/v1/users/tech", json={"role": "wizard"}, headers=admin_headers)
    assert r.status_code == 422 and "role" in r.json()["message"]
    assert verify_audit(db).ok


def test_the_last_active_admin_stays(client: TestClient, db: Session, admin: User) -> None:
    headers = bearer(db, admin)
    for body in ({"role": "technician"}, {"is_active": False}):
        r = client.patch("/api/v1/users/root", json=body, headers=headers)
        assert r.status_code == 409, r.text
        assert "only active administrator" in r.json()["detail"]
    assert client.get("/api/v1/me", headers=headers).json()["role"] == "admin"


def test_a_tampered_active_flag_is_found(db: Session, admin: User) -> None:
    user = make_user(db, "gone", Role.technician)
    accounts.set_active(db, "gone", False, actor="root")
    assert verify_audit(db).ok
    db.execute(update(User).where(User.id == user.id).values(is_active=True))
    result = verify_audit(db)
    assert not result.ok


# --- the CLI -------------------------------------------------------------------------------


@pytest.fixture
def cli_db(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[str]:
    url = f"sqlite:///{tmp_path / 'cli.db'}"
    monkeypatch.setenv("SURVEYLESS_DATABASE_URL", url)
    monkeypatch.setenv("SURVEYLESS_VAR_DIR", str(tmp_path / "var"))
    monkeypatch.setenv("SURVEYLESS_PASSWORD", PASSWORD)
    get_settings.cache_clear()
    yield url
    get_settings.cache_clear()


def test_cli_manages_users_tokens_and_sessions(
    cli_db: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["user", "add", "boss", "--role", "admin"]) == 0
    assert main(["user", "add", "ann", "--role", "technician"]) == 0
    assert main(["token", "add", "ann", "--label", "x", "--expires-in-days", "7"]) == 0
    token = capsys.readouterr().out.strip().splitlines()[-1]
    session = make_session_factory(make_engine(cli_db))()
    with session:
        bearer_of = resolve_token(session, token)
        assert bearer_of is not None
        record = session.get(ApiToken, bearer_of.token_id)
        assert record is not None and record.expires_at is not None
        lifetime = (record.expires_at - record.created_at).total_seconds()
        assert lifetime == pytest.approx(7 * 86400, abs=5)
        session.rollback()
        assert main(["token", "add", "ann", "--expires-in-days", "366"]) == 2
        assert "1 to 365" in capsys.readouterr().err
        assert main(["user", "list"]) == 0
        out = capsys.readouterr().out
        assert "ann" in out and "technician" in out and "active" in out
        assert main(["user", "tokens", "ann"]) == 0
        assert f"{bearer_of.token_id}" in capsys.readouterr().out
        assert main(["user", "revoke-token", "ann", str(bearer_of.token_id)]) == 0
        assert resolve_token(session, token) is None
        session.rollback()
        assert main(["user", "sessions", "ann"]) == 0
        assert main(["user", "revoke-sessions", "ann"]) == 0
        assert "0 session(s)" in capsys.readouterr().out
        assert main(["user", "deactivate", "ann"]) == 0
        assert "deactivated" in capsys.readouterr().out
        assert main(["token", "add", "ann"]) == 2
        assert "deactivated" in capsys.readouterr().err
        assert main(["user", "activate", "ann"]) == 0
        assert main(["user", "deactivate", "boss"]) == 2
        assert "only active administrator" in capsys.readouterr().err
        assert main(["user", "tokens", "nobody"]) == 2
        assert main(["audit", "verify"]) == 0


def test_a_token_stored_without_expiry_expires_90_days_after_it_was_made(
    client: TestClient, db: Session, technician: User
) -> None:
    """Tokens from before every token had an expiry (such as the probe's child) are not
    immortal: the token check gives them the default lifetime from when they were made."""
    token_id, headers = _token(db, technician)  # stored with no expiry, as before
    record = db.get(ApiToken, token_id)
    assert record is not None and record.expires_at is None
    listed = client.get("/api/v1/me/tokens", headers=headers).json()["data"]
    shown = next(t for t in listed if t["id"] == token_id)
    assert shown["expires_at"] is not None
    made = utcnow() - timedelta(days=accounts.TOKEN_DEFAULT_DAYS, minutes=1)
    db.execute(update(ApiToken).where(ApiToken.id == token_id).values(created_at=made))
    db.commit()
    assert client.get("/api/v1/me", headers=headers).status_code == 401


def test_a_patch_of_both_fields_is_one_transaction(
    client: TestClient, db: Session, technician: User, admin: User, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Role and active flag change together or not at all: when the second change fails, the
    first is not left behind (they were two transactions)."""
    from app.db import users as user_store

    headers = bearer(db, admin)

    def failing(*_args: object, **_kwargs: object) -> None:
        raise RuntimeError("the disk went away")

    monkeypatch.setattr(user_store, "set_active", failing)
    with pytest.raises(RuntimeError):
        client.patch(
            "/api/v1/users/tech", json={"role": "supervisor", "is_active": False}, headers=headers
        )
    monkeypatch.undo()
    db.expire_all()
    assert client.get("/api/v1/users/tech", headers=headers).json()["role"] == "technician"
    r = client.patch(
        "/api/v1/users/tech", json={"role": "supervisor", "is_active": False}, headers=headers
    )
    assert r.status_code == 200 and r.json()["role"] == "supervisor"
    assert r.json()["is_active"] is False
    assert verify_audit(db).ok
