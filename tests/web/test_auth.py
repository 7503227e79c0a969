"""Login, logout, first run, CSRF, throttling and session cookies."""

from __future__ import annotations

from fastapi.testclient import TestClient
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.db.models import Role, User, WebSession
from tests.conftest import PASSWORD, csrf_from, login, make_user


def test_first_run_offered_only_on_empty_database(client: TestClient, db: Session) -> None:
    assert client.get("/login").headers["location"] == "/setup"
    page = client.get("/setup")
    assert page.status_code == 200
    assert "Create administrator" in page.text
    response = client.post(
        "/setup",
        data={
            "username": "chief",
            "password": "long-enough-pw",
            "password_repeat": "long-enough-pw",
            "csrf_token": csrf_from(page.text),
        },
    )
    assert response.status_code == 303
    user = db.execute(select(User).where(User.username == "chief")).scalar_one()
    assert user.role is Role.admin
    # Logged in straight away; the first-run page is closed now.
    assert client.get("/").status_code == 200
    assert client.get("/setup").headers["location"] == "/login"
    fresh = TestClient(client.app, follow_redirects=False)
    assert fresh.get("/setup").headers["location"] == "/login"


def test_setup_rejects_bad_input_without_storing(client: TestClient, db: Session) -> None:
    page = client.get("/setup")
    response = client.post(
        "/setup",
        data={
            "username": "bad name!",
            "password": "short",
            "password_repeat": "short",
            "csrf_token": csrf_from(page.text),
        },
    )
    assert response.status_code == 422
    assert "letters, digits" in response.text
    assert "At least 8 characters" in response.text
    assert db.execute(select(func.count()).select_from(User)).scalar_one() == 0


def test_login_logout(client: TestClient, technician: User) -> None:
    login(client, "tech")
    cookie = client.cookies.get("surveyless_session")
    assert cookie
    home = client.get("/")
    assert home.status_code == 200
    assert "tech" in home.text
    response = client.post("/logout", data={"csrf_token": csrf_from(home.text)})
    assert response.status_code == 303
    assert client.get("/").status_code == 303


def test_session_cookie_flags(client: TestClient, technician: User) -> None:
    page = client.get("/login")
    response = client.post(
        "/login",
        data={"username": "tech", "password": PASSWORD, "csrf_token": csrf_from(page.text)},
    )
    set_cookie = [v for k, v in response.headers.multi_items() if k == "set-cookie"]
    session_cookie = next(c for c in set_cookie if c.startswith("surveyless_session="))
    assert "HttpOnly" in session_cookie
    assert "SameSite=lax" in session_cookie
    assert "Secure" not in session_cookie  # plain http here
    secure_client = TestClient(client.app, base_url="https://testserver", follow_redirects=False)
    secure_page = secure_client.get("/login")
    https = secure_client.post(
        "/login",
        data={"username": "tech", "password": PASSWORD, "csrf_token": csrf_from(secure_page.text)},
    )
    cookies = [v for k, v in https.headers.multi_items() if k == "set-cookie"]
    assert any("Secure" in c for c in cookies if c.startswith("surveyless_session="))


def test_new_session_id_at_login(client: TestClient, technician: User, db: Session) -> None:
    login(client, "tech")
    first = client.cookies.get("surveyless_session")
    login(client, "tech")
    second = client.cookies.get("surveyless_session")
    assert first != second
    sessions = db.execute(select(WebSession).order_by(WebSession.id)).scalars().all()
    assert sessions[0].revoked_at is not None  # the old session no longer works
    client.cookies.set("surveyless_session", first)
    assert client.get("/").status_code == 303


def test_wrong_password_and_unknown_user(client: TestClient, technician: User) -> None:
    page = client.get("/login")
    token = csrf_from(page.text)
    wrong = client.post(
        "/login", data={"username": "tech", "password": "nope", "csrf_token": token}
    )
    unknown = client.post(
        "/login", data={"username": "ghost", "password": "nope", "csrf_token": token}
    )
    for response in (wrong, unknown):
        assert response.status_code == 401
        assert "Wrong username or password." in response.text
        assert "surveyless_session" not in response.headers.get("set-cookie", "")


def test_missing_or_wrong_csrf_is_refused(client: TestClient, technician: User) -> None:
    client.get("/login")
    missing = client.post("/login", data={"username": "tech", "password": PASSWORD})
    assert missing.status_code == 403
    assert "security token" in missing.text
    wrong = client.post(
        "/login", data={"username": "tech", "password": PASSWORD, "csrf_token": "x" * 40}
    )
    assert wrong.status_code == 403
    login(client, "tech")
    # Logged in: the session's token is required, the anonymous one no longer counts.
    assert client.post("/logout").status_code == 403
    assert client.post("/logout", headers={"X-CSRF-Token": "nope"}).status_code == 403
    assert client.get("/").status_code == 200  # still logged in


def test_htmx_header_carries_csrf(client: TestClient, technician: User) -> None:
    login(client, "tech")
    home = client.get("/")
    token = csrf_from(home.text)
    assert f'"X-CSRF-Token": "{token}"' in home.text
    response = client.post("/logout", headers={"X-CSRF-Token": token, "HX-Request": "true"})
    assert response.status_code == 303


def test_failed_logins_are_throttled(client: TestClient, technician: User, db: Session) -> None:
    page = client.get("/login")
    token = csrf_from(page.text)
    statuses = []
    for _ in range(6):
        r = client.post("/login", data={"username": "tech", "password": "bad", "csrf_token": token})
        statuses.append(r.status_code)
    assert statuses[:5] == [401] * 5
    assert statuses[5] == 429
    assert "Try again in" in r.text
    assert int(r.headers["retry-after"]) > 0
    # Even the right password waits, and another user is not affected.
    right = client.post(
        "/login", data={"username": "tech", "password": PASSWORD, "csrf_token": token}
    )
    assert right.status_code == 429
    make_user(db, "other")
    other = client.post(
        "/login", data={"username": "other", "password": PASSWORD, "csrf_token": token}
    )
    assert other.status_code == 303


def test_redirect_after_login_stays_local(client: TestClient, technician: User) -> None:
    page = client.get("/login?next=//evil.example/")
    assert 'value="/"' in page.text
    response = client.post(
        "/login",
        data={
            "username": "tech",
            "password": PASSWORD,
            "csrf_token": csrf_from(page.text),
            "next": "https://evil.example/",
        },
    )
    assert response.headers["location"] == "/"


def test_role_gate_on_pages(client: TestClient, technician: User) -> None:
    login(client, "tech")
    home = client.get("/sites")
    response = client.post(
        "/sites",
        data={"name": "X", "latitude_deg": "10", "csrf_token": csrf_from(home.text)},
    )
    assert response.status_code == 403
    assert "supervisor" in response.text


def _security_events(db: Session, since: int) -> list[tuple[str, str | None, str]]:
    from app.db.models import AuditEntry

    rows = db.execute(
        select(AuditEntry.action, AuditEntry.actor, AuditEntry.entity)
        .where(AuditEntry.id > since)
        .order_by(AuditEntry.id)
    ).all()
    return [tuple(r) for r in rows]  # type: ignore[misc]


def test_logins_failures_and_logouts_are_chained(
    client: TestClient, technician: User, db: Session
) -> None:
    from app.db.audit import verify_audit
    from app.db.models import AuditEntry

    since = int(db.execute(select(func.coalesce(func.max(AuditEntry.id), 0))).scalar_one())
    page = client.get("/login")
    client.post(
        "/login", data={"username": "tech", "password": "wrong", "csrf_token": csrf_from(page.text)}
    )
    login(client, "tech")
    login(client, "tech")  # a second login replaces the first session
    home = client.get("/")
    client.post("/logout", data={"csrf_token": csrf_from(home.text)})
    assert _security_events(db, since) == [
        ("user.login_failed", None, "login_attempts"),
        ("user.login", "tech", "web_sessions"),
        ("session.replace", "tech", "web_sessions"),
        ("user.login", "tech", "web_sessions"),
        ("user.logout", "tech", "web_sessions"),
    ]
    failed = db.execute(
        select(AuditEntry.content).where(
            AuditEntry.id > since, AuditEntry.action == "user.login_failed"
        )
    ).scalar_one()
    assert '"username":"tech"' in failed and "wrong" not in failed  # never the password
    assert verify_audit(db).ok
    # a logout undone behind the app's back is found
    db.execute(WebSession.__table__.update().values(revoked_at=None))
    assert not verify_audit(db).ok
