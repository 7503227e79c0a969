"""Simultaneous first-run forms (issue 11, "First run"): exactly one administrator.

Eight unauthenticated ``POST /setup`` at once against a live uvicorn server on a fresh
database (the module's own, both databases): one creates the first administrator and is
signed in, the seven others get a page saying the facility is already set up, with a link to
log in — never a second account, never a 500. Each race has a fresh database of its own.
"""

from __future__ import annotations

import re
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
import uvicorn
from sqlalchemy import Engine, create_engine, func, make_url, select, text
from sqlalchemy.orm import Session

from app.config import Settings
from app.db.audit import verify_audit
from app.db.migrate import upgrade
from app.db.models import Role, User
from app.db.session import make_engine
from app.main import create_app
from tests.conftest import SECRET_KEY

CONTENDERS = 8


@pytest.fixture
def fresh_engine(
    database_url: str, tmp_path: Path, request: pytest.FixtureRequest
) -> Iterator[Engine]:
    """A fresh, migrated database of this test's own (each race needs an empty one; the
    module's ``own_engine`` would hold the previous race's administrator)."""
    if database_url.startswith("sqlite"):
        url = f"sqlite:///{tmp_path / 'race.db'}"
        upgrade(url)
        eng = make_engine(url)
        yield eng
        eng.dispose()
        return
    base = make_url(database_url)
    name = f"{base.database}_race_{abs(hash(request.node.name)) % 10**8}".lower()
    admin = create_engine(base.set(drivername="postgresql+psycopg"), isolation_level="AUTOCOMMIT")
    drop = text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')
    try:
        with admin.connect() as conn:
            conn.execute(drop)
            conn.execute(text(f'CREATE DATABASE "{name}"'))
        url = base.set(database=name).render_as_string(hide_password=False)
        upgrade(url)
        eng = make_engine(url)
        try:
            yield eng
        finally:
            eng.dispose()
            with admin.connect() as conn:
                conn.execute(drop)
    finally:
        admin.dispose()


@pytest.fixture
def server(fresh_engine: Engine, tmp_path: Path) -> Iterator[str]:
    own_engine = fresh_engine
    settings = Settings(
        database_url=own_engine.url.render_as_string(hide_password=False),
        var_dir=tmp_path / "var",
        secret_key=SECRET_KEY,
        environment="test",
    )
    app = create_app(settings, engine=own_engine)
    config = uvicorn.Config(app, host="127.0.0.1", port=0, log_level="warning", lifespan="on")
    live = uvicorn.Server(config)
    thread = threading.Thread(target=live.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 30
    while not live.started:
        assert thread.is_alive() and time.monotonic() < deadline, "server did not start"
        time.sleep(0.01)
    port = live.servers[0].sockets[0].getsockname()[1]
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        live.should_exit = True
        thread.join(timeout=30)


def _csrf(html: str) -> str:
    match = re.search(r'name="csrf_token" value="([^"]+)"', html)
    assert match, html
    return match.group(1)


@pytest.mark.parametrize("same_name", [False, True], ids=["own-names", "one-name"])
def test_only_one_of_simultaneous_first_runs_wins(
    server: str, fresh_engine: Engine, same_name: bool
) -> None:
    """Each contender its own username, or all the same one (a unique-key race besides)."""
    clients = [httpx.Client(base_url=server, timeout=60) for _ in range(CONTENDERS)]
    forms = [c.get("/setup") for c in clients]
    assert all(f.status_code == 200 for f in forms), [f.status_code for f in forms]
    barrier = threading.Barrier(CONTENDERS)
    answers: list[httpx.Response | BaseException] = [RuntimeError("no answer")] * CONTENDERS

    def contend(k: int) -> None:
        data = {
            "username": "admin" if same_name else f"admin{k}",
            "full_name": f"Admin {k}",
            "password": "correct-horse-battery",
            "password_repeat": "correct-horse-battery",
            "csrf_token": _csrf(forms[k].text),
        }
        barrier.wait()
        try:
            answers[k] = clients[k].post("/setup", data=data)
        except BaseException as exc:
            answers[k] = exc

    threads = [threading.Thread(target=contend, args=(k,)) for k in range(CONTENDERS)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for c in clients:
        c.close()
    statuses = [
        (a.status_code, a.headers.get("location")) if isinstance(a, httpx.Response) else repr(a)
        for a in answers
    ]
    won = [a for a in answers if isinstance(a, httpx.Response) and a.status_code == 303]
    lost = [a for a in answers if isinstance(a, httpx.Response) and a.status_code == 409]
    assert len(won) == 1 and len(lost) == CONTENDERS - 1, statuses
    assert won[0].headers["location"] == "/"
    for answer in lost:
        assert "already set up" in answer.text
        assert 'href="/login"' in answer.text
    with Session(fresh_engine) as session:
        users = session.execute(select(User)).scalars().all()
        assert [u.role for u in users] == [Role.admin]
        assert session.execute(select(func.count()).select_from(User)).scalar_one() == 1
        assert verify_audit(session).ok
