"""The login throttle (issue 11): forwarded headers are trusted only when configured, a global
failure budget holds back password spraying across usernames, and the login page says plainly
when and why a login is held back (the right password included: a hold that let the right
password through would tell an attacker when a guess was right).

The forwarded-header tests run a live uvicorn server with the options ``surveyless serve``
passes (:func:`app.cli.uvicorn_options`), since the trust is the server's, not the app's.
"""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import timedelta
from pathlib import Path

import httpx
import pytest
import uvicorn
from fastapi.testclient import TestClient
from sqlalchemy import Engine
from sqlalchemy.orm import Session

from app.cli import uvicorn_options
from app.config import Settings
from app.db.base import utcnow
from app.db.models import LoginAttempt, Role, User
from app.main import create_app
from app.services.accounts import _duration, add_user
from tests.conftest import PASSWORD, SECRET_KEY, csrf_from, make_user

# --- forwarded headers: a live server with the CLI's options -------------------------------


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@contextmanager
def _live_server(settings: Settings, engine: Engine) -> Iterator[str]:
    """A uvicorn server on 127.0.0.1 with exactly the options ``surveyless serve`` passes."""
    port = _free_port()
    options = uvicorn_options(settings, host="127.0.0.1", port=port, workers=1)
    config = uvicorn.Config(create_app(settings, engine=engine), log_level="warning", **options)
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    try:
        for _ in range(500):
            if server.started:
                break
            time.sleep(0.01)
        assert server.started, "the server did not start"
        yield f"http://127.0.0.1:{port}"
    finally:
        server.should_exit = True
        thread.join(timeout=10)


def _server_settings(engine: Engine, tmp_path: Path, **changes: object) -> Settings:
    return Settings(
        database_url=engine.url.render_as_string(hide_password=False),
        var_dir=tmp_path / "var",
        secret_key=SECRET_KEY,
        environment="test",
        **changes,  # type: ignore[arg-type]
    )


def _committed_user(engine: Engine, username: str) -> None:
    with Session(engine) as session:
        add_user(session, username=username, password=PASSWORD, role=Role.technician)
        session.commit()


def _post_login(
    client: httpx.Client, username: str, password: str, **headers: str
) -> httpx.Response:
    token = csrf_from(client.get("/login").text)
    return client.post(
        "/login",
        data={"username": username, "password": password, "csrf_token": token},
        headers=headers,
    )


def test_default_options_trust_no_forwarded_headers() -> None:
    options = uvicorn_options(Settings(), host="127.0.0.1", port=8000, workers=1)
    assert options["proxy_headers"] is False
    assert "forwarded_allow_ips" not in options
    trusted = Settings(forwarded_allow_ips="10.0.0.5, 192.168.1.0/24")
    options = uvicorn_options(trusted, host="0.0.0.0", port=8000, workers=2)
    assert options["proxy_headers"] is True
    assert options["forwarded_allow_ips"] == "10.0.0.5,192.168.1.0/24"


def test_forwarded_allow_ips_must_be_addresses() -> None:
    with pytest.raises(ValueError, match="FORWARDED_ALLOW_IPS"):
        Settings(forwarded_allow_ips="proxy.example")
    assert Settings(forwarded_allow_ips="  ").forwarded_allow_ips is None
    assert Settings(forwarded_allow_ips="*").forwarded_allow_ips == "*"


def test_rotating_x_forwarded_for_is_still_throttled(own_engine: Engine, tmp_path: Path) -> None:
    _committed_user(own_engine, "rotated")
    settings = _server_settings(own_engine, tmp_path)
    with (
        _live_server(settings, own_engine) as url,
        httpx.Client(base_url=url, follow_redirects=False) as client,
    ):
        statuses = [
            _post_login(
                client, "rotated", "wrong", **{"X-Forwarded-For": f"203.0.113.{i}"}
            ).status_code
            for i in range(settings.login_max_failures + 1)
        ]
        assert statuses == [401] * settings.login_max_failures + [429]
        # x-forwarded-proto from an untrusted peer does not make the cookies https-only
        page = client.get("/login", headers={"X-Forwarded-Proto": "https"})
        assert "Secure" not in page.headers.get("set-cookie", "")


def test_configured_proxy_is_trusted(own_engine: Engine, tmp_path: Path) -> None:
    _committed_user(own_engine, "proxied")
    settings = _server_settings(own_engine, tmp_path, forwarded_allow_ips="127.0.0.1")
    with (
        _live_server(settings, own_engine) as url,
        httpx.Client(base_url=url, follow_redirects=False) as client,
    ):
        statuses = [
            _post_login(
                client, "proxied", "wrong", **{"X-Forwarded-For": f"198.51.100.{i}"}
            ).status_code
            for i in range(settings.login_max_failures + 1)
        ]
        assert statuses == [401] * (settings.login_max_failures + 1)  # each its own address
        ok = _post_login(
            client,
            "proxied",
            PASSWORD,
            **{"X-Forwarded-For": "198.51.100.200", "X-Forwarded-Proto": "https"},
        )
        assert ok.status_code == 303
        assert "Secure" in ok.headers["set-cookie"]
    # a proxy that appends the peer's address: what the client wrote before it is not believed
    _committed_user(own_engine, "appended")
    with (
        _live_server(settings, own_engine) as url,
        httpx.Client(base_url=url, follow_redirects=False) as client,
    ):
        statuses = [
            _post_login(
                client, "appended", "wrong", **{"X-Forwarded-For": f"10.9.9.{i}, 203.0.113.7"}
            ).status_code
            for i in range(settings.login_max_failures + 1)
        ]
        assert statuses == [401] * settings.login_max_failures + [429]


# --- the global failure budget --------------------------------------------------------------


def _spray(client: TestClient, count: int, prefix: str = "nobody") -> list[int]:
    token = csrf_from(client.get("/login").text)
    return [
        client.post(
            "/login",
            data={"username": f"{prefix}{i}", "password": "guess", "csrf_token": token},
        ).status_code
        for i in range(count)
    ]


def test_spraying_across_usernames_meets_the_global_budget(
    client: TestClient, settings: Settings, db: Session
) -> None:
    settings.login_global_max_failures = 4
    make_user(db, "tech")
    assert _spray(client, 6) == [401] * 4 + [429] * 2
    # Held back for everyone who has not logged in from here recently: the right password too,
    # and the page says why and for how long.
    token = csrf_from(client.get("/login").text)
    held = client.post(
        "/login", data={"username": "tech", "password": PASSWORD, "csrf_token": token}
    )
    assert held.status_code == 429
    assert "Too many failed logins on this server" in held.text
    assert "Try again in" in held.text
    assert 0 < int(held.headers["retry-after"]) <= settings.login_global_window_s


def test_a_user_known_at_an_address_passes_the_global_hold(
    client: TestClient, settings: Settings, db: Session
) -> None:
    settings.login_global_max_failures = 4
    make_user(db, "tech")
    token = csrf_from(client.get("/login").text)
    first = client.post(
        "/login", data={"username": "tech", "password": PASSWORD, "csrf_token": token}
    )
    assert first.status_code == 303
    fresh = TestClient(client.app, follow_redirects=False)
    assert _spray(fresh, 5)[-1] == 429
    again = TestClient(client.app, follow_redirects=False)
    token = csrf_from(again.get("/login").text)
    # a wrong password is still refused (and counted), the right one let in
    wrong = again.post("/login", data={"username": "tech", "password": "x", "csrf_token": token})
    assert wrong.status_code == 401
    right = again.post(
        "/login", data={"username": "tech", "password": PASSWORD, "csrf_token": token}
    )
    assert right.status_code == 303
    # a user known at another address only is held back here
    make_user(db, "elsewhere")
    db.add(LoginAttempt(username="elsewhere", address="192.0.2.9", succeeded=True))
    db.commit()
    third = TestClient(client.app, follow_redirects=False)
    token = csrf_from(third.get("/login").text)
    other = third.post(
        "/login", data={"username": "elsewhere", "password": PASSWORD, "csrf_token": token}
    )
    assert other.status_code == 429


def test_old_failures_and_held_attempts_do_not_extend_the_hold(
    client: TestClient, settings: Settings, db: Session
) -> None:
    settings.login_global_max_failures = 4
    make_user(db, "tech")
    old = utcnow() - timedelta(seconds=settings.login_global_window_s + 5)
    for i in range(10):
        db.add(LoginAttempt(username=f"old{i}", address="192.0.2.1", at=old, succeeded=False))
    db.commit()
    assert _spray(client, 3) == [401] * 3  # the old ones are outside the window
    assert _spray(client, 5, prefix="more") == [401] + [429] * 4
    failures = (
        db.query(LoginAttempt)
        .filter(LoginAttempt.succeeded.is_(False), LoginAttempt.at > old)
        .count()
    )
    assert failures == 4  # the held-back attempts were not recorded


# --- the per-user hold, said plainly --------------------------------------------------------


def test_per_user_hold_says_why_and_when(
    client: TestClient, technician: User, settings: Settings
) -> None:
    token = csrf_from(client.get("/login").text)
    for _ in range(settings.login_max_failures):
        client.post("/login", data={"username": "tech", "password": "bad", "csrf_token": token})
    held = client.post(
        "/login", data={"username": "tech", "password": PASSWORD, "csrf_token": token}
    )
    assert held.status_code == 429
    text = held.text
    assert "Too many failed logins for user" in text and "from this address" in text
    assert "Try again in" in text and " UTC" in text
    assert "Login held back" in text
    assert 0 < int(held.headers["retry-after"]) <= settings.login_window_s


def test_durations_in_plain_words() -> None:
    assert _duration(250) == "4 min 10 s"
    assert _duration(900) == "15 min"
    assert _duration(3700) == "1 h 1 min 40 s"
    assert _duration(1) == "1 s"
    assert _duration(86400) == "1 day"
    assert _duration(30 * 86400) == "30 days"
