"""``Idempotency-Key`` on the API's writes (issue 11, "Retries"; ``app/idempotency.py``), on
SQLite and PostgreSQL.

A retried bench action, gyrocompass result and run measurement are applied once (counted in
the bench's events, the logbook, the run's records); another body with the same key is a 422
naming the header; a key still being handled is a 409 with ``Retry-After``; a first attempt
that died after its commit (its row left ``pending``) is a 409 "outcome unknown", never a second
write; concurrent same-key requests against a live server write once; another token's key is
its own; a request without the header is untouched; keys expire after 24 h.

The middleware uses the app's own sessions (not the suite's rolled-back one), so the module
works in a database of its own (``own_engine``) where its rows are committed.
"""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Iterator
from datetime import timedelta
from typing import Any

import httpx
import pytest
import uvicorn
from fastapi import FastAPI
from fastapi.testclient import TestClient
from sqlalchemy import Engine, func, select, update
from sqlalchemy.orm import Session

from app import idempotency
from app.config import Settings
from app.db import idempotency as store
from app.db.base import utcnow
from app.db.idempotency_models import IdempotencyKey
from app.db.models import Role
from app.db.users import create_token
from app.main import create_app
from app.services import accounts
from app.services import benches as bench_service
from benchmarks.servers import free_port
from tests.conftest import PASSWORD, SECRET_KEY

BENCH = {"name": "Retries bench", "latitude_deg": 40.0, "seed": 3, "shelf_size": 4}
ACTION = {"action": "read_compass"}
_names = itertools.count()


@pytest.fixture(scope="module")
def app(own_engine: Engine, tmp_path_factory: pytest.TempPathFactory) -> FastAPI:
    settings = Settings(
        database_url=own_engine.url.render_as_string(hide_password=False),
        var_dir=tmp_path_factory.mktemp("idem-var"),
        secret_key=SECRET_KEY,
        environment="test",
    )
    return create_app(settings, engine=own_engine)


@pytest.fixture
def client(app: FastAPI) -> TestClient:
    """Without its lifespan: the live server's own (``live``) opens PostgreSQL's lookup pool on
    its loop, and one engine's pool belongs to one loop at a time."""
    return TestClient(app, base_url="http://testserver")


def _token(engine: Engine, role: Role = Role.supervisor, *, read_only: bool = False) -> str:
    """A committed user (a fresh name) and a token of theirs."""
    with Session(engine, expire_on_commit=False) as session:
        user = accounts.add_user(
            session, username=f"idem{next(_names)}", password=PASSWORD, role=role
        )
        session.commit()
        issued = create_token(session, user=user, label="idem", read_only=read_only)
        session.commit()
        return issued.token


@pytest.fixture
def auth(own_engine: Engine) -> dict[str, str]:
    return {"Authorization": f"Bearer {_token(own_engine)}"}


@pytest.fixture
def bench_id(client: TestClient, auth: dict[str, str]) -> int:
    r = client.post(
        "/api/v1/benches", json={**BENCH, "name": f"bench {next(_names)}"}, headers=auth
    )
    assert r.status_code == 201, r.text
    return int(r.json()["id"])


def _key() -> str:
    return f"key-{next(_names)}-{time.monotonic_ns()}"


def _events(client: TestClient | httpx.Client, auth: dict[str, str], bench_id: int) -> int:
    r = client.get(f"/api/v1/benches/{bench_id}/events", headers=auth)
    assert r.status_code == 200, r.text
    return int(r.json()["count"])


def _act(
    client: TestClient, auth: dict[str, str], bench_id: int, key: str | None, body: Any = ACTION
) -> httpx.Response:
    headers = {**auth, **({"Idempotency-Key": key} if key is not None else {})}
    return client.post(f"/api/v1/benches/{bench_id}/actions", json=body, headers=headers)


def test_bench_action_retried_with_the_same_key_is_applied_once(
    client: TestClient, auth: dict[str, str], bench_id: int
) -> None:
    before = _events(client, auth, bench_id)
    key = _key()
    first = _act(client, auth, bench_id, key)
    assert first.status_code == 200, first.text
    assert "idempotent-replayed" not in first.headers
    for _ in range(3):
        again = _act(client, auth, bench_id, key)
        assert again.status_code == first.status_code
        assert again.content == first.content
        assert again.headers["content-type"] == first.headers["content-type"]
        assert again.headers["idempotent-replayed"] == "true"
    assert _events(client, auth, bench_id) == before + 1
    # a new key is a new request
    assert _act(client, auth, bench_id, _key()).status_code == 200
    assert _events(client, auth, bench_id) == before + 2


def test_no_header_is_unchanged(client: TestClient, auth: dict[str, str], bench_id: int) -> None:
    before = _events(client, auth, bench_id)
    for _ in range(2):
        r = _act(client, auth, bench_id, None)
        assert r.status_code == 200 and "idempotent-replayed" not in r.headers
    assert _events(client, auth, bench_id) == before + 2


def test_no_header_adds_no_database_work(
    client: TestClient, auth: dict[str, str], bench_id: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Without the header the middleware neither authenticates nor touches the table."""
    calls: list[str] = []

    def spy(name: str) -> Any:
        original = getattr(store, name)

        def wrapped(*args: Any, **kwargs: Any) -> Any:
            calls.append(name)
            return original(*args, **kwargs)

        return wrapped

    for name in ("claim", "finish", "release", "mark_unknown"):
        monkeypatch.setattr(store, name, spy(name))
    original_auth = accounts.authenticate_token_async
    counted = 0

    async def counting(*args: Any, **kwargs: Any) -> Any:
        nonlocal counted
        counted += 1
        return await original_auth(*args, **kwargs)

    monkeypatch.setattr(accounts, "authenticate_token_async", counting)
    assert _act(client, auth, bench_id, None).status_code == 200
    assert calls == [] and counted == 1  # the route's own token check only
    assert _act(client, auth, bench_id, _key()).status_code == 200
    assert calls == ["claim", "finish"] and counted == 3  # the middleware's check, the route's


def test_gyrocompass_result_posted_twice_is_recorded_once(
    client: TestClient, auth: dict[str, str], bench_id: int
) -> None:
    body = {
        "platform_serial": "12-0001",
        "azimuth_difference_arcmin": 4.0,
        "level_north_south_arcmin": 1.5,
        "level_east_west_arcmin": -0.5,
    }
    path = f"/api/v1/benches/{bench_id}/gyrocompass-results"
    key = _key()
    first = client.post(path, json=body, headers={**auth, "Idempotency-Key": key})
    assert first.status_code == 201, first.text
    second = client.post(path, json=body, headers={**auth, "Idempotency-Key": key})
    assert second.status_code == 201 and second.json() == first.json()
    listing = client.get(path, headers=auth).json()
    assert listing["count"] == 1 and listing["data"][0]["id"] == first.json()["id"]


def test_run_measurement_retried_is_recorded_once(
    client: TestClient, auth: dict[str, str], bench_id: int
) -> None:
    run = client.post(
        "/api/v1/runs", json={"procedure": "table_leveling", "bench_id": bench_id}, headers=auth
    ).json()
    r = client.post(
        f"/api/v1/runs/{run['id']}/decisions", json={"step": "clear_platen"}, headers=auth
    )
    assert r.status_code == 201, r.text
    sequence = r.json()["sequence"]
    path = f"/api/v1/runs/{run['id']}/measurements"
    body = {"step": "level", "name": "level_0_div", "source": "entered", "value": 2.0}
    key = _key()
    first = client.post(path, json=body, headers={**auth, "Idempotency-Key": key})
    assert first.status_code == 201, first.text
    assert first.json()["sequence"] == sequence + 1
    second = client.post(path, json=body, headers={**auth, "Idempotency-Key": key})
    assert second.status_code == 201 and second.json() == first.json()
    now = client.get(f"/api/v1/runs/{run['id']}", headers=auth).json()
    assert now["sequence"] == sequence + 1  # one record, not two


def test_same_key_other_body_is_422_naming_the_header(
    client: TestClient, auth: dict[str, str], bench_id: int
) -> None:
    before = _events(client, auth, bench_id)
    key = _key()
    assert _act(client, auth, bench_id, key).status_code == 200
    other = _act(client, auth, bench_id, key, {"action": "tap_barrel", "direction": "cw"})
    assert other.status_code == 422
    assert "Idempotency-Key" in other.json()["message"]
    assert other.json()["detail"][0]["loc"] == ["header", "Idempotency-Key"]
    # another path with the same key too
    elsewhere = client.post("/api/v1/benches", json=BENCH, headers={**auth, "Idempotency-Key": key})
    assert elsewhere.status_code == 422 and "Idempotency-Key" in elsewhere.json()["message"]
    assert _events(client, auth, bench_id) == before + 1


@pytest.mark.parametrize("bad", ["", "x" * 129, "naïve", "tab\there", "nul\x01"])
def test_bad_key_is_422_naming_the_header(
    client: TestClient, auth: dict[str, str], bench_id: int, bad: str
) -> None:
    before = _events(client, auth, bench_id)
    r = client.post(
        f"/api/v1/benches/{bench_id}/actions",
        json=ACTION,
        headers=[*auth.items(), ("Idempotency-Key", bad.encode("utf-8"))],
    )
    assert r.status_code == 422, r.text
    assert r.json()["message"].startswith("Idempotency-Key:")
    assert _events(client, auth, bench_id) == before


def test_longest_key_and_header_sent_twice(
    client: TestClient, auth: dict[str, str], bench_id: int
) -> None:
    longest = "~" * 64 + " " + "A" * 63
    assert _act(client, auth, bench_id, longest).status_code == 200
    twice = client.post(
        f"/api/v1/benches/{bench_id}/actions",
        json=ACTION,
        headers=[*auth.items(), ("Idempotency-Key", "a"), ("Idempotency-Key", "b")],
    )
    assert twice.status_code == 422 and "once" in twice.json()["message"]


def test_another_users_key_is_their_own(
    client: TestClient, own_engine: Engine, auth: dict[str, str], bench_id: int
) -> None:
    other = {"Authorization": f"Bearer {_token(own_engine, Role.technician)}"}
    before = _events(client, auth, bench_id)
    key = _key()
    mine = _act(client, auth, bench_id, key)
    theirs = _act(client, other, bench_id, key)
    assert mine.status_code == theirs.status_code == 200
    assert "idempotent-replayed" not in theirs.headers
    assert theirs.json()["event_id"] != mine.json()["event_id"]
    assert _events(client, auth, bench_id) == before + 2


def test_unauthenticated_and_read_only_requests_claim_nothing(
    client: TestClient, own_engine: Engine, bench_id: int
) -> None:
    key = _key()
    anonymous = client.post(
        f"/api/v1/benches/{bench_id}/actions", json=ACTION, headers={"Idempotency-Key": key}
    )
    assert anonymous.status_code == 401
    unknown = _act(client, {"Authorization": "Bearer nope"}, bench_id, key)
    assert unknown.status_code == 401
    reader = {"Authorization": f"Bearer {_token(own_engine, read_only=True)}"}
    assert _act(client, reader, bench_id, key).status_code == 403
    with Session(own_engine) as session:
        assert session.scalar(select(func.count()).where(IdempotencyKey.key == key)) == 0


def test_answers_below_500_are_stored_4xx_included(
    client: TestClient, auth: dict[str, str], bench_id: int
) -> None:
    key = _key()
    stale = {**ACTION, "expected_sequence": 10**6}
    first = _act(client, auth, bench_id, key, stale)
    assert first.status_code == 409
    again = _act(client, auth, bench_id, key, stale)
    assert again.status_code == 409 and again.content == first.content
    assert again.headers["idempotent-replayed"] == "true"


def test_a_503_releases_the_key(
    client: TestClient, auth: dict[str, str], bench_id: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A busy database answers 503 before anything is written: the retry does the write."""
    from sqlalchemy.exc import OperationalError

    before = _events(client, auth, bench_id)
    real = bench_service.act

    def busy(*args: Any, **kwargs: Any) -> Any:
        raise OperationalError("BEGIN IMMEDIATE", None, Exception("database is locked"))

    monkeypatch.setattr(bench_service, "act", busy)
    key = _key()
    assert _act(client, auth, bench_id, key).status_code == 503
    monkeypatch.setattr(bench_service, "act", real)
    retry = _act(client, auth, bench_id, key)
    assert retry.status_code == 200 and "idempotent-replayed" not in retry.headers
    assert _events(client, auth, bench_id) == before + 1


def test_a_500_makes_the_outcome_unknown(
    app: FastAPI,
    own_engine: Engine,
    auth: dict[str, str],
    bench_id: int,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A fault after the write's commit: the retry is told to look, not given a second write."""
    real = bench_service.act

    def commit_then_fail(*args: Any, **kwargs: Any) -> Any:
        real(*args, **kwargs)
        raise RuntimeError("after the commit")

    client = TestClient(app, raise_server_exceptions=False)
    before = _events(client, auth, bench_id)
    monkeypatch.setattr(bench_service, "act", commit_then_fail)
    key = _key()
    assert _act(client, auth, bench_id, key).status_code == 500
    monkeypatch.setattr(bench_service, "act", real)
    retry = _act(client, auth, bench_id, key)
    assert retry.status_code == 409 and "outcome is unknown" in retry.json()["message"]
    assert _events(client, auth, bench_id) == before + 1


def test_crash_between_commit_and_answer_is_409_outcome_unknown(
    client: TestClient,
    own_engine: Engine,
    auth: dict[str, str],
    bench_id: int,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The process dies after the write's commit, before its answer is stored: the row stays
    ``pending``; once it is older than any request takes, a retry gets 409 "outcome unknown"
    (before that, "still being handled"), and the write is never repeated."""

    def crash(*args: Any, **kwargs: Any) -> None:
        raise RuntimeError("the process died here")  # _quietly logs it; the row stays pending

    before = _events(client, auth, bench_id)
    monkeypatch.setattr(store, "finish", crash)
    key = _key()
    assert _act(client, auth, bench_id, key).status_code == 200  # committed, answer not stored
    monkeypatch.undo()
    young = _act(client, auth, bench_id, key)
    assert young.status_code == 409 and "still being handled" in young.json()["message"]
    assert young.headers["retry-after"] == "1"
    with Session(own_engine) as session:  # a minute later
        session.execute(
            update(IdempotencyKey)
            .where(IdempotencyKey.key == key)
            .values(created_at=utcnow() - timedelta(seconds=idempotency.PENDING_STALE_S + 1))
        )
        session.commit()
    old = _act(client, auth, bench_id, key)
    assert old.status_code == 409
    assert "outcome is unknown" in old.json()["message"] and "reload" in old.json()["message"]
    assert _events(client, auth, bench_id) == before + 1


@pytest.fixture
def live(app: FastAPI) -> Iterator[str]:
    """The app served by uvicorn in a thread (real concurrent connections)."""
    port = free_port()
    server = uvicorn.Server(
        uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning", lifespan="on")
    )
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    for _ in range(500):
        if server.started:
            break
        time.sleep(0.01)
    assert server.started, "the test server did not start"
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        server.should_exit = True
        thread.join(timeout=30)


def test_retry_while_the_first_is_handled_is_409_with_retry_after(
    live: str, auth: dict[str, str], bench_id: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    inside = threading.Event()
    release = threading.Event()
    real = bench_service.act

    def slow(*args: Any, **kwargs: Any) -> Any:
        inside.set()
        assert release.wait(30)
        return real(*args, **kwargs)

    monkeypatch.setattr(bench_service, "act", slow)
    key = _key()
    answers: list[httpx.Response] = []
    with httpx.Client(base_url=live, headers=auth, timeout=60) as http:
        before = _events(http, auth, bench_id)
        path = f"/api/v1/benches/{bench_id}/actions"
        first = threading.Thread(
            target=lambda: answers.append(
                http.post(path, json=ACTION, headers={"Idempotency-Key": key})
            )
        )
        first.start()
        assert inside.wait(30)
        during = http.post(path, json=ACTION, headers={"Idempotency-Key": key})
        assert during.status_code == 409 and during.headers["retry-after"] == "1"
        assert "still being handled" in during.json()["message"]
        release.set()
        first.join(60)
        assert answers[0].status_code == 200
        after = http.post(path, json=ACTION, headers={"Idempotency-Key": key})
        assert after.status_code == 200 and after.json() == answers[0].json()
        assert _events(http, auth, bench_id) == before + 1


def test_concurrent_same_key_requests_write_once(
    live: str, auth: dict[str, str], bench_id: int
) -> None:
    key = _key()
    path = f"/api/v1/benches/{bench_id}/actions"
    answers: list[httpx.Response] = []
    lock = threading.Lock()
    start = threading.Barrier(8)

    def send() -> None:
        with httpx.Client(base_url=live, headers=auth, timeout=60) as http:
            start.wait()
            r = http.post(path, json=ACTION, headers={"Idempotency-Key": key})
            with lock:
                answers.append(r)

    with httpx.Client(base_url=live, timeout=60) as http:
        before = _events(http, auth, bench_id)
    threads = [threading.Thread(target=send) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert len(answers) == 8
    assert {r.status_code for r in answers} <= {200, 409}
    done = [r for r in answers if r.status_code == 200]
    assert done and len({r.content for r in done}) == 1  # one answer, replayed
    assert sum("idempotent-replayed" not in r.headers for r in done) == 1
    with httpx.Client(base_url=live, timeout=60) as http:
        assert _events(http, auth, bench_id) == before + 1


def test_keys_expire_after_24_hours_and_are_pruned(
    own_engine: Engine, monkeypatch: pytest.MonkeyPatch
) -> None:
    caller = f"token:test{next(_names)}"
    now = utcnow()
    day = timedelta(seconds=store.KEY_LIFETIME_S)
    with Session(own_engine) as session:
        first = store.claim(session, caller=caller, key="k", fingerprint="a" * 64, now=now)
        assert isinstance(first, store.Claimed)
        store.finish(session, first.row_id, status_code=200, content_type=None, body=b"{}")
        held = store.claim(session, caller=caller, key="k", fingerprint="b" * 64, now=now + day)
        assert isinstance(held, store.Existing) and held.state == "done"
        # a moment past its lifetime the key is free again: the old row is ignored, replaced
        later = now + day + timedelta(seconds=1)
        again = store.claim(session, caller=caller, key="k", fingerprint="b" * 64, now=later)
        assert isinstance(again, store.Claimed)
        # and the writes prune what expired, now and then (at most every PRUNE_EVERY_S)
        stale = store.claim(session, caller=caller, key="old", fingerprint="c" * 64, now=now)
        assert isinstance(stale, store.Claimed)
        monkeypatch.setattr(store, "_last_prune", None)
        fresh = store.claim(session, caller=caller, key="new", fingerprint="d" * 64, now=later)
        assert isinstance(fresh, store.Claimed)
        keys = session.scalars(select(IdempotencyKey.key).where(IdempotencyKey.caller == caller))
        assert sorted(keys) == ["k", "new"]
        session.commit()
        # not again within PRUNE_EVERY_S
        assert isinstance(
            store.claim(session, caller=caller, key="old2", fingerprint="e" * 64, now=now),
            store.Claimed,
        )
        store.claim(session, caller=caller, key="new2", fingerprint="f" * 64, now=later)
        keys = session.scalars(select(IdempotencyKey.key).where(IdempotencyKey.caller == caller))
        assert "old2" in set(keys)
