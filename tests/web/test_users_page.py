"""The users page (admin only, issue 11 "Tokens"): list users, change a role, deactivate and
activate, see and revoke a user's tokens and sessions — CSRF-protected forms, every control
labelled, each change audited and at once."""

from __future__ import annotations

import re

from fastapi.testclient import TestClient
from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.audit import verify_audit
from app.db.models import AuditEntry, Role, User
from tests.conftest import bearer, csrf_from, login


def _actions(db: Session, user: User) -> list[str]:
    rows = db.execute(
        select(AuditEntry.action).where(
            AuditEntry.entity == "users", AuditEntry.entity_id == str(user.id)
        )
    )
    return list(rows.scalars())


def test_only_admins_see_and_reach_the_users_page(
    client: TestClient, technician: User, admin: User
) -> None:
    login(client, "tech")
    assert 'href="/users"' not in client.get("/").text
    assert client.get("/users").status_code == 403
    assert client.get("/users/root").status_code == 403
    page = client.get("/account")
    r = client.post("/users/tech/role", data={"role": "admin", "csrf_token": csrf_from(page.text)})
    assert r.status_code == 403
    login(client, "root")
    assert 'href="/users"' in client.get("/").text
    page = client.get("/users")
    assert page.status_code == 200
    assert "tech" in page.text and "root" in page.text


def test_every_control_is_labelled(
    client: TestClient, db: Session, technician: User, admin: User
) -> None:
    bearer(db, technician)
    login(client, "tech")
    login(client, "root")
    for path in ("/users", "/users/tech"):
        html = client.get(path).text
        for select_id in re.findall(r'<select id="([^"]+)"', html):
            assert f'<label for="{select_id}"' in html, select_id
        assert "<select name" not in html  # every select has an id and its label
        for button in re.findall(r"<button[^>]*>([^<]*)</button>", html):
            assert button.strip(), path
        visible = re.findall(r'<input (?![^>]*type="hidden")[^>]*>', html)
        assert visible == [], visible


def test_forms_need_the_csrf_token(client: TestClient, technician: User, admin: User) -> None:
    login(client, "root")
    r = client.post("/users/tech/active", data={"active": "0"})
    assert r.status_code == 403 and "security token" in r.text
    r = client.post("/users/tech/active", data={"active": "0", "csrf_token": "x" * 40})
    assert r.status_code == 403


def test_role_change_and_deactivation_from_the_page(
    client: TestClient, db: Session, technician: User, admin: User
) -> None:
    tech_headers = bearer(db, technician)
    login(client, "root")
    token = csrf_from(client.get("/users").text)
    r = client.post("/users/tech/role", data={"role": "supervisor", "csrf_token": token})
    assert r.status_code == 303 and r.headers["location"] == "/users"
    db.refresh(technician)
    assert technician.role is Role.supervisor
    assert "user.role" in _actions(db, technician)
    r = client.post("/users/tech/active", data={"active": "0", "csrf_token": token})
    assert r.status_code == 303
    assert client.get("/api/v1/me", headers=tech_headers).status_code == 401
    page = client.get("/users").text
    assert "deactivated" in page and 'aria-label="Activate tech"' in page
    r = client.post("/users/tech/active", data={"active": "1", "csrf_token": token})
    assert r.status_code == 303
    assert "user.deactivate" in _actions(db, technician)
    assert "user.activate" in _actions(db, technician)
    r = client.post("/users/root/role", data={"role": "technician", "csrf_token": token})
    assert r.status_code == 409 and "only active administrator" in r.text
    r = client.post("/users/tech/role", data={"role": "wizard", "csrf_token": token})
    assert r.status_code == 422
    assert verify_audit(db).ok


def test_revoking_a_users_token_and_sessions_from_the_page(
    client: TestClient, db: Session, technician: User, admin: User
) -> None:
    tech_headers = bearer(db, technician)
    tech = TestClient(client.app, base_url="http://testserver", follow_redirects=False)
    login(tech, "tech")
    assert tech.get("/account").status_code == 200
    login(client, "root")
    page = client.get("/users/tech")
    assert page.status_code == 200 and "API tokens of tech" in page.text
    token_id = re.search(r"/users/tech/tokens/(\d+)/revoke", page.text)
    assert token_id
    token = csrf_from(page.text)
    r = client.post(f"/users/tech/tokens/{token_id.group(1)}/revoke", data={"csrf_token": token})
    assert r.status_code == 303 and r.headers["location"] == "/users/tech"
    assert client.get("/api/v1/me", headers=tech_headers).status_code == 401
    page = client.get("/users/tech").text
    session_id = re.search(r"/users/tech/sessions/(\d+)/revoke", page)
    assert session_id
    r = client.post(
        f"/users/tech/sessions/{session_id.group(1)}/revoke", data={"csrf_token": token}
    )
    assert r.status_code == 303
    assert tech.get("/account").status_code == 303  # signed out at once
    login(tech, "tech")
    r = client.post("/users/tech/sessions/revoke", data={"csrf_token": token})
    assert r.status_code == 303
    assert tech.get("/account").status_code == 303
    assert client.get("/users/nobody").status_code == 404
