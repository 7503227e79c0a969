"""The seed of a bench is a supervisor's (API.md "Benches", issue 8 "Hidden truth stays hidden").

With the open simulation, a bench's seed and its event log rebuild its hidden truth; so a
technician may not set a seed (403) and never sees one, in any response, page, CSV or message.
Supervisors and admins set and see seeds (training replays). Without one the server draws it
from ``secrets``, a different seed per bench.
"""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.bench_models import BenchRecord
from app.db.models import User
from app.schemas.benches import MAX_SEED
from app.sim import ActionNotAllowed, Bench, BenchConfig, InvalidAction
from tests.conftest import bearer, csrf_from, login

#: A seed long enough (19 digits) that its digits appear in a body only if the seed does.
SEED = 8_734_120_987_612_345_679
assert SEED <= MAX_SEED

SESSION = [
    {"action": "read_compass"},
    {"action": "mount_platform", "model": "LN-12", "serial": "SHELF"},  # the shelf's first unit
    {"action": "set_mode", "mode": "align"},
    {"action": "align", "duration_s": 1800},
    {"action": "read_synchros"},
    {"action": "navigate"},
    {"action": "drift_run", "gyro": "north", "duration_s": 300},
    {"action": "read_control_transformer"},
    {"action": "teleport"},  # 422
    {"action": "slew_azimuth", "degrees": 45},  # 409
    {"action": "unmount_platform"},
]


def _post(client: TestClient, headers: dict[str, str], **body: object):  # type: ignore[no-untyped-def]
    return client.post("/api/v1/benches", json={"latitude_deg": 40.0, **body}, headers=headers)


def _steps(client: TestClient, tech: dict[str, str], bench_id: int) -> list[dict[str, object]]:
    """SESSION with the serial of the first unit on the bench's shelf."""
    shelf = client.get(f"/api/v1/benches/{bench_id}/shelf", headers=tech).json()["data"]
    serial = shelf[0]["serial"]
    return [{**s, "serial": serial} if s.get("serial") == "SHELF" else s for s in SESSION]


def _technician_bodies(client: TestClient, tech: dict[str, str], bench_id: int) -> list[str]:
    """Every body a technician gets while working a bench: API, CSV, pages, fragments, errors."""
    bodies = []
    for step in _steps(client, tech, bench_id):
        r = client.post(f"/api/v1/benches/{bench_id}/actions", json=step, headers=tech)
        assert r.status_code in (200, 409, 422), r.text
        bodies.append(r.text)
    for path in (
        "/api/v1/benches",
        "/api/v1/benches?format=csv",
        f"/api/v1/benches/{bench_id}",
        f"/api/v1/benches/{bench_id}/events",
        f"/api/v1/benches/{bench_id}/events?format=csv",
        f"/api/v1/benches/{bench_id}/truth",  # 403
        "/api/v1/benches/999999",  # 404
    ):
        bodies.append(client.get(path, headers=tech).text)
    login(client, "tech")
    for path in (
        "/benches",
        f"/benches/{bench_id}",
        f"/benches/{bench_id}/events.csv",
        f"/benches/{bench_id}/strip-chart",
        f"/benches/{bench_id}/truth",  # 403
    ):
        bodies.append(client.get(path).text)
    token = csrf_from(client.get(f"/benches/{bench_id}").text)
    for data in ({"action": "read_compass"}, {"action": "navigate"}, {"action": "align"}):
        r = client.post(f"/benches/{bench_id}/actions", data={**data, "csrf_token": token})
        bodies.append(r.text)
    return bodies


def test_a_technician_may_not_set_a_seed(client: TestClient, db: Session, technician: User) -> None:
    tech = bearer(db, technician)
    r = _post(client, tech, name="mine", seed=SEED)
    assert r.status_code == 403
    assert "seed" in r.json()["message"] and str(SEED) not in r.text
    assert db.execute(select(BenchRecord)).scalars().all() == []
    # the page: no seed field, and a crafted post is refused the same way
    login(client, "tech")
    page = client.get("/benches")
    assert 'name="seed"' not in page.text
    token = csrf_from(page.text)
    form = {"name": "crafted", "latitude_deg": "40", "seed": str(SEED), "csrf_token": token}
    refused = client.post("/benches", data=form)
    assert refused.status_code == 403
    assert "supervisor" in refused.text and str(SEED) not in refused.text
    assert db.execute(select(BenchRecord)).scalars().all() == []


def test_a_technician_never_sees_the_seed(
    client: TestClient, db: Session, technician: User, supervisor: User
) -> None:
    sup = bearer(db, supervisor)
    tech = bearer(db, technician)
    created = _post(client, sup, name="trainer's", seed=SEED)
    assert created.status_code == 201 and created.json()["seed"] == SEED
    bodies = _technician_bodies(client, tech, created.json()["id"])
    assert len(bodies) > 20
    leaks = [b[:120] for b in bodies if str(SEED) in b]
    assert not leaks, leaks


def test_a_drawn_seed_is_never_shown_to_the_technician_who_made_the_bench(
    client: TestClient, db: Session, technician: User
) -> None:
    tech = bearer(db, technician)
    created = _post(client, tech, name="tech's own")
    assert created.status_code == 201
    assert created.json()["seed"] is None
    bench_id = created.json()["id"]
    seed = db.get(BenchRecord, bench_id).seed  # type: ignore[union-attr]
    assert len(str(seed)) >= 12  # shorter only once in 10⁸ draws of 63 bits
    bodies = [created.text, *_technician_bodies(client, tech, bench_id)]
    assert not [b[:120] for b in bodies if str(seed) in b]


def test_supervisors_and_admins_set_and_see_the_seed(
    client: TestClient, db: Session, supervisor: User, admin: User
) -> None:
    for user in (supervisor, admin):
        headers = bearer(db, user)
        created = _post(client, headers, name=f"replay {user.username}", seed=SEED)
        assert created.status_code == 201, created.text
        assert created.json()["seed"] == SEED
        bench_id = created.json()["id"]
        assert client.get(f"/api/v1/benches/{bench_id}", headers=headers).json()["seed"] == SEED
        truth = client.get(f"/api/v1/benches/{bench_id}/truth", headers=headers).json()
        assert truth["seed"] == SEED
    login(client, "super")
    page = client.get(f"/benches/{bench_id}")
    assert f"seed {SEED}" in page.text  # the trainer panel
    form = client.get("/benches")
    assert 'name="seed"' in form.text and 'value=""' in form.text  # blank: drawn at random
    token = csrf_from(form.text)
    made = client.post(
        "/benches",
        data={"name": "by form", "latitude_deg": "40", "seed": "42", "csrf_token": token},
    )
    assert made.status_code == 303
    blank = client.post(
        "/benches",
        data={"name": "drawn by form", "latitude_deg": "40", "seed": "", "csrf_token": token},
    )
    assert blank.status_code == 303
    seeds = {
        r.name: r.seed
        for r in db.execute(select(BenchRecord).where(BenchRecord.name.like("%by form"))).scalars()
    }
    assert seeds["by form"] == 42 and 0 <= seeds["drawn by form"] <= MAX_SEED


def test_without_a_seed_each_bench_draws_its_own(
    client: TestClient, db: Session, technician: User
) -> None:
    tech = bearer(db, technician)
    ids = [_post(client, tech, name=f"b{k}").json()["id"] for k in range(4)]
    seeds = [db.get(BenchRecord, i).seed for i in ids]  # type: ignore[union-attr]
    assert len(set(seeds)) == 4
    assert all(0 <= s <= MAX_SEED for s in seeds)
    # 63 bits: a bench seed beyond 2³¹ must survive the database (BigInteger on both)
    sup_seed = 2**63 - 2
    db.add(BenchRecord(name="big", latitude_deg=40.0, seed=sup_seed, readout_device="x"))
    db.flush()
    db.expire_all()
    stored = db.execute(select(BenchRecord).where(BenchRecord.name == "big")).scalar_one()
    assert stored.seed == sup_seed


@pytest.mark.parametrize("guess", [0, 11, 1971])
def test_replaying_the_log_with_a_guessed_seed_does_not_rebuild_the_truth(
    client: TestClient, db: Session, technician: User, supervisor: User, guess: int
) -> None:
    """What a technician can do offline with /events and the open simulation: guess seeds."""
    tech = bearer(db, technician)
    bench_id = _post(client, tech, name="guess me").json()["id"]
    for step in _steps(client, tech, bench_id)[:7]:
        r = client.post(f"/api/v1/benches/{bench_id}/actions", json=step, headers=tech)
        assert r.status_code == 200, r.text
    events = client.get(f"/api/v1/benches/{bench_id}/events", headers=tech).json()["data"]
    truth = client.get(f"/api/v1/benches/{bench_id}/truth", headers=bearer(db, supervisor)).json()

    def replay(seed: int) -> tuple[dict[str, object], bool]:
        bench = Bench.new(BenchConfig(latitude_deg=40.0, seed=seed))
        same = True
        for e in events:
            try:
                out = bench.apply(e["action"], e["params"], e["sequence"]).readings
            except (InvalidAction, ActionNotAllowed):  # e.g. the unit is not on that shelf
                same = False
                continue
            same &= out == e["readings"]
        return bench.truth(), same

    guessed, readings_match = replay(guess)
    assert not readings_match
    assert (
        guessed["table_azimuth_misalignment_arcmin"] != truth["table_azimuth_misalignment_arcmin"]
    )
    assert guessed["gyro_drift_deg_per_h"] != truth["gyro_drift_deg_per_h"]
    # sanity: the supervisor's seed does rebuild it (so the guess is what fails)
    real, real_match = replay(truth["seed"])
    assert real_match
    assert real["table_azimuth_misalignment_arcmin"] == truth["table_azimuth_misalignment_arcmin"]
