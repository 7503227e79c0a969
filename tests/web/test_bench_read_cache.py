"""The bench read caches never answer stale or someone else's data (issue 7 §1).

``GET /api/v1/benches/{id}`` and the bench page are answered from per-process caches keyed on
the bench's stored stamp (its ``last_sequence`` and row) and, for the page, the viewer. Here
another server process is played by an action stored with caches of its own (so this
process's caches still hold the old view, as they would), and the next read must show it; a
role change, another user and another session each get their own page.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from typing import Any

import pytest
from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import Role, User
from app.schemas.benches import BenchCreate
from app.services import benches as svc
from app.services.caching import LRU, StampedLRU
from app.web import page_cache
from tests.conftest import bearer, csrf_from, login, make_user


@pytest.fixture(autouse=True)
def _fresh_caches() -> Iterator[None]:
    # bench ids recur across rolled-back tests: start and end with empty caches
    svc.clear_caches()
    page_cache.pages.clear()
    yield
    svc.clear_caches()
    page_cache.pages.clear()


def _bench(db: Session) -> int:
    record = svc.create_bench(
        db, BenchCreate(name="Cached", latitude_deg=40.0, seed=21), actor="tech"
    )
    return record.id


def _act_elsewhere(
    db: Session, monkeypatch: pytest.MonkeyPatch, bench_id: int, action: str, **params: Any
) -> int:
    """Store an action as another server process would: with its own (empty) caches, so this
    process's caches are left exactly as they were. Returns the new sequence."""
    with monkeypatch.context() as other:
        other.setattr(svc, "state_cache", LRU(4))
        other.setattr(svc, "_public_views", StampedLRU(4))
        other.setattr(page_cache, "pages", StampedLRU(4))
        applied = svc.act(db, bench_id, action=action, params=params, actor="other")
    db.expire_all()  # this process's session would not have the other's rows either
    return applied.event.sequence


def _sequence(page: str) -> int:
    match = re.search(r'<strong id="bench-sequence">(\d+)<', page)
    assert match, "page shows no sequence"
    return int(match.group(1))


def test_api_bench_shows_another_process_event(
    client: TestClient, technician: User, db: Session, monkeypatch: pytest.MonkeyPatch
) -> None:
    bench_id = _bench(db)
    headers = bearer(db, technician)
    first = client.get(f"/api/v1/benches/{bench_id}", headers=headers)
    assert first.status_code == 200
    assert first.json()["sequence"] == 0 and first.json()["platform"] is None
    again = client.get(f"/api/v1/benches/{bench_id}", headers=headers)
    assert again.content == first.content  # answered from the cache
    unit = first.json()["shelf"][0]  # a unit on the bench's shelf
    sequence = _act_elsewhere(
        db, monkeypatch, bench_id, "mount_platform", model=unit["model"], serial=unit["serial"]
    )
    after = client.get(f"/api/v1/benches/{bench_id}", headers=headers).json()
    assert after["sequence"] == sequence == 1
    assert after["last_action"] == "mount_platform"
    assert after["platform"] is not None and after["platform"]["serial"] == unit["serial"]
    assert [p["serial"] for p in after["platforms_on_hand"]] == [unit["serial"]]


def test_api_cached_answer_equals_the_computed_view(
    client: TestClient, technician: User, db: Session
) -> None:
    bench_id = _bench(db)
    svc.act(db, bench_id, action="read_compass", params={}, actor="tech")
    headers = bearer(db, technician)
    client.get(f"/api/v1/benches/{bench_id}", headers=headers)  # fills the cache
    cached = client.get(f"/api/v1/benches/{bench_id}", headers=headers).json()
    svc.clear_caches()
    computed = svc.bench_public(db, svc.get_bench(db, bench_id)).model_dump(mode="json")
    assert cached == computed
    assert cached["sequence"] == 1 and cached["last_action"] == "read_compass"


def test_api_seed_only_in_a_supervisors_cached_view(
    client: TestClient, technician: User, supervisor: User, db: Session
) -> None:
    bench_id = _bench(db)
    as_supervisor, as_technician = bearer(db, supervisor), bearer(db, technician)
    for _ in range(2):  # the second time both come from the cache
        seen = client.get(f"/api/v1/benches/{bench_id}", headers=as_supervisor).json()
        assert seen["seed"] == 21
        hidden = client.get(f"/api/v1/benches/{bench_id}", headers=as_technician).json()
        assert hidden["seed"] is None
    assert {k: v for k, v in seen.items() if k != "seed"} == {
        k: v for k, v in hidden.items() if k != "seed"
    }


def test_api_unknown_bench_is_404(client: TestClient, technician: User, db: Session) -> None:
    answer = client.get("/api/v1/benches/987654", headers=bearer(db, technician))
    assert answer.status_code == 404
    assert "987654" in answer.json()["detail"]


def test_page_shows_another_process_event(
    client: TestClient, technician: User, db: Session, monkeypatch: pytest.MonkeyPatch
) -> None:
    bench_id = _bench(db)
    login(client, "tech")
    first = client.get(f"/benches/{bench_id}").text
    assert _sequence(first) == 0
    assert client.get(f"/benches/{bench_id}").text == first  # answered from the cache
    sequence = _act_elsewhere(db, monkeypatch, bench_id, "read_compass")
    after = client.get(f"/benches/{bench_id}").text
    assert _sequence(after) == sequence == 1
    log = after[after.index('class="event-log"') :]
    assert '<td class="num">1</td>' in log and "<td>other</td>" in log  # its row, by its user
    # and the htmx form of the same page (its content block) is its own entry, also fresh
    block = client.get(f"/benches/{bench_id}", headers={"HX-Request": "true"}).text
    assert _sequence(block) == 1 and "<html" not in block


def test_technician_never_gets_the_supervisors_render(
    client: TestClient, supervisor: User, technician: User, db: Session
) -> None:
    bench_id = _bench(db)
    login(client, "super")
    supervisor_page = client.get(f"/benches/{bench_id}").text
    assert 'id="truth-panel"' in supervisor_page
    client.cookies.clear()
    login(client, "tech")
    technician_page = client.get(f"/benches/{bench_id}").text
    assert 'id="truth-panel"' not in technician_page
    assert "seed 21" not in technician_page
    assert ">tech</a>" in technician_page and ">super</a>" not in technician_page


def test_each_user_sees_their_own_page(client: TestClient, technician: User, db: Session) -> None:
    make_user(db, "tech2", Role.technician)
    bench_id = _bench(db)
    login(client, "tech")
    mine = client.get(f"/benches/{bench_id}").text
    client.cookies.clear()
    login(client, "tech2")
    theirs = client.get(f"/benches/{bench_id}").text
    assert ">tech</a>" in mine and ">tech2</a>" not in mine
    assert ">tech2</a>" in theirs and ">tech</a>" not in theirs


def test_a_role_change_shows_at_once(client: TestClient, technician: User, db: Session) -> None:
    bench_id = _bench(db)
    login(client, "tech")
    assert 'id="truth-panel"' not in client.get(f"/benches/{bench_id}").text
    technician.role = Role.supervisor
    db.commit()
    assert 'id="truth-panel"' in client.get(f"/benches/{bench_id}").text
    technician.role = Role.technician
    db.commit()
    assert 'id="truth-panel"' not in client.get(f"/benches/{bench_id}").text


def test_each_session_gets_its_own_csrf_token(
    client: TestClient, technician: User, db: Session
) -> None:
    bench_id = _bench(db)
    login(client, "tech")
    first = client.get(f"/benches/{bench_id}").text
    first_token = csrf_from(first)
    client.cookies.clear()
    login(client, "tech")  # a new session of the same user, answered from the same render
    second = client.get(f"/benches/{bench_id}").text
    second_token = csrf_from(second)
    assert first_token != second_token
    assert page_cache.CSRF_PLACEHOLDER not in first + second
    assert first.count(first_token) == second.count(second_token) >= 2  # body header, forms
    # the token served works: an action through the page's form is accepted
    answer = client.post(
        f"/benches/{bench_id}/actions",
        data={"action": "read_compass", "csrf_token": second_token},
        headers={"HX-Request": "true"},
    )
    assert answer.status_code == 200


def test_lru_is_bounded_and_keeps_the_recently_used() -> None:
    cache: LRU[int, str] = LRU(2)
    cache.put(1, "a")
    cache.put(2, "b")
    assert cache.get(1) == "a"  # 1 is now the most recently used
    cache.put(3, "c")
    assert len(cache) == 2
    assert cache.get(2) is None and cache.get(1) == "a" and cache.get(3) == "c"
    with pytest.raises(ValueError):
        LRU(0)


def test_a_stamped_cache_keeps_one_entry_a_key_and_answers_only_its_stamp() -> None:
    cache: StampedLRU[str, str] = StampedLRU(8)
    cache.put("bench 1", ("s", 1), "one")
    assert cache.get("bench 1", ("s", 1)) == "one"
    assert cache.get("bench 1", ("s", 2)) is None  # another stamp: not answered
    cache.put("bench 1", ("s", 2), "two")  # the newer stamp replaces it
    assert len(cache) == 1 and cache.get("bench 1", ("s", 1)) is None
    assert cache.get("bench 1", ("s", 2)) == "two"


def test_a_bench_under_a_stream_of_events_holds_one_render(
    client: TestClient, db: Session, technician: User
) -> None:
    """Memory stays flat while a bench takes events: each view and page is kept once, at its
    newest stamp (the soak grew 39 MB in ten minutes when every stamp kept its own render)."""
    bench_id = _bench(db)
    login(client, "tech")
    page_cache.pages.clear()
    svc.clear_caches()
    for _ in range(6):
        svc.act(db, bench_id, action="read_compass", params={}, actor="tech")
        assert client.get(f"/benches/{bench_id}").status_code == 200
        assert client.get(f"/api/v1/benches/{bench_id}", headers=bearer(db, technician)).is_success
    assert len(page_cache.pages) == 1
    assert len(svc._public_views) == 1
