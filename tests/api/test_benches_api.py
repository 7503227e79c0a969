"""Bench endpoints (API.md): create, act, 409/422, events replay, truth, CSV, restart."""

from __future__ import annotations

import csv
import io

import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import User
from app.services.benches import clear_caches
from app.sim import Bench, BenchConfig
from tests.conftest import bearer

BENCH = {"name": "Bench A", "latitude_deg": 40.0, "seed": 11}
#: The serials on that bench's shelf (drawn from its seed).
SHELF = [u["serial"] for u in Bench.new(BenchConfig(latitude_deg=40.0, seed=11)).shelf()]


@pytest.fixture
def tech(db: Session, technician: User) -> dict[str, str]:
    return bearer(db, technician)


@pytest.fixture
def sup(db: Session, supervisor: User) -> dict[str, str]:
    return bearer(db, supervisor)


@pytest.fixture
def bench_id(client: TestClient, sup: dict[str, str]) -> int:
    """A bench of known seed: only a supervisor may set one (technicians act on it)."""
    r = client.post("/api/v1/benches", json=BENCH, headers=sup)
    assert r.status_code == 201, r.text
    return int(r.json()["id"])


def _act(client: TestClient, headers: dict[str, str], bench_id: int, **body: object):  # type: ignore[no-untyped-def]
    return client.post(f"/api/v1/benches/{bench_id}/actions", json=body, headers=headers)


def test_create_list_and_view(client: TestClient, tech: dict[str, str], bench_id: int) -> None:
    listing = client.get("/api/v1/benches", headers=tech).json()
    assert listing["count"] == 1
    assert listing["data"][0]["name"] == "Bench A"
    assert "seed" not in listing["data"][0]  # with the open simulation it reveals the truth
    view = client.get(f"/api/v1/benches/{bench_id}", headers=tech).json()
    assert view["sim_time_s"] == 0
    assert view["platform"] is None
    assert view["sequence"] == 0
    text = str(view)
    for hidden in ("accel_bias_g", "table_azimuth_misalignment_arcmin", "vial_zero"):
        assert hidden not in text


def test_create_validation(client: TestClient, tech: dict[str, str], sup: dict[str, str]) -> None:
    r = client.post("/api/v1/benches", json={**BENCH, "latitude_deg": 89}, headers=sup)
    assert r.status_code == 422
    assert "latitude_deg" in r.json()["message"] and "85" in r.json()["message"]
    for seed in (-1, 2**63):
        r = client.post("/api/v1/benches", json={**BENCH, "seed": seed}, headers=sup)
        assert r.status_code == 422 and "seed" in r.json()["message"]
    r = client.post("/api/v1/benches", json={**BENCH, "seed": None, "site_id": 999}, headers=tech)
    assert r.status_code == 422 and "site_id" in r.json()["message"]
    assert client.get("/api/v1/benches/9999", headers=tech).status_code == 404


def test_actions_and_errors(client: TestClient, tech: dict[str, str], bench_id: int) -> None:
    early = _act(client, tech, bench_id, action="align", duration_s=60)
    assert early.status_code == 409
    assert "mount_platform first" in early.json()["detail"]
    unknown = _act(client, tech, bench_id, action="teleport")
    assert unknown.status_code == 422
    assert "mount_platform" in unknown.json()["message"]  # lists what is allowed
    bad = _act(client, tech, bench_id, action="mount_platform", model="XX-9", serial="1")
    assert bad.status_code == 422 and "LN-12" in bad.json()["message"]
    missing = client.post(f"/api/v1/benches/{bench_id}/actions", json={}, headers=tech)
    assert missing.status_code == 422 and "action" in missing.json()["message"]
    mounted = _act(client, tech, bench_id, action="mount_platform", model="LN-12", serial=SHELF[0])
    assert mounted.status_code == 200, mounted.text
    body = mounted.json()
    assert body["sequence"] == 1 and body["readings"]["serial"] == SHELF[0]
    assert body["sim_time_s"] > 0
    view = client.get(f"/api/v1/benches/{bench_id}", headers=tech).json()
    assert view["platform"]["serial"] == SHELF[0]
    assert [p["serial"] for p in view["platforms_on_hand"]] == [SHELF[0]]
    assert view["sequence"] == 1  # failed actions stored nothing


def test_expected_sequence(client: TestClient, tech: dict[str, str], bench_id: int) -> None:
    ok = _act(client, tech, bench_id, action="read_compass", expected_sequence=0)
    assert ok.status_code == 200
    stale = _act(client, tech, bench_id, action="read_compass", expected_sequence=0)
    assert stale.status_code == 409
    assert "stale" in stale.json()["detail"]
    wrong = _act(client, tech, bench_id, action="read_compass", expected_sequence="one")
    assert wrong.status_code == 422


def _session_of_actions(client: TestClient, tech: dict[str, str], bench_id: int) -> None:
    steps = [
        {"action": "mount_platform", "model": "LN-12", "serial": SHELF[1]},
        {"action": "read_compass"},
        {"action": "set_mode", "mode": "align"},
        {"action": "align", "duration_s": 3600},
        {"action": "read_synchros"},
        {"action": "navigate"},
        {"action": "drift_run", "gyro": "north", "duration_s": 600},
        {"action": "tap_barrel", "direction": "cw"},
        {"action": "unmount_platform"},
        {"action": "read_spirit_level", "azimuth_deg": 0},
    ]
    for step in steps:
        r = client.post(f"/api/v1/benches/{bench_id}/actions", json=step, headers=tech)
        assert r.status_code == 200, (step, r.text)


def test_events_replay_gives_same_readings(
    client: TestClient, tech: dict[str, str], bench_id: int
) -> None:
    _session_of_actions(client, tech, bench_id)
    events = client.get(f"/api/v1/benches/{bench_id}/events", headers=tech).json()
    assert [e["sequence"] for e in events["data"]] == list(range(1, 11))
    fresh = Bench.new(BenchConfig(latitude_deg=40.0, seed=11))
    for e in events["data"]:
        result = fresh.apply(e["action"], e["params"], e["sequence"])
        assert result.readings == e["readings"], e["action"]
        assert result.sim_time_s == e["sim_time_s"]
    drift = next(e for e in events["data"] if e["action"] == "drift_run")
    samples = drift["readings"]["samples"]
    assert len(samples["time_s"]) == len(samples["volts"]) > 10
    assert "drift_estimate_deg_per_h" in drift["readings"]


def test_restart_serves_same_state(
    client: TestClient, tech: dict[str, str], bench_id: int, app: FastAPI
) -> None:
    _session_of_actions(client, tech, bench_id)
    before = client.get(f"/api/v1/benches/{bench_id}", headers=tech).json()
    clear_caches()  # a new process has no cache: the state comes from the events
    after = client.get(f"/api/v1/benches/{bench_id}", headers=tech).json()
    assert after == before


def test_truth_for_supervisors_only(
    client: TestClient, db: Session, tech: dict[str, str], bench_id: int, supervisor: User
) -> None:
    assert client.get(f"/api/v1/benches/{bench_id}/truth", headers=tech).status_code == 403
    _act(client, tech, bench_id, action="mount_platform", model="LN-12", serial=SHELF[2])
    truth = client.get(f"/api/v1/benches/{bench_id}/truth", headers=bearer(db, supervisor)).json()
    assert truth["seed"] == 11
    assert set(truth["accel_bias_g"]) == {"north", "east", "vertical"}
    assert set(truth["gyro_drift_deg_per_h"]) == {"north", "east", "azimuth"}
    assert set(truth["table_level_error_arcsec"]) == {"north_south", "east_west"}
    assert isinstance(truth["table_azimuth_misalignment_arcmin"], float)
    assert all(isinstance(v, float) for v in truth["accel_bias_g"].values())


def test_csv_listings(client: TestClient, tech: dict[str, str], bench_id: int) -> None:
    _act(client, tech, bench_id, action="read_compass")
    r = client.get(f"/api/v1/benches/{bench_id}/events?format=csv", headers=tech)
    assert r.headers["content-type"].startswith("text/csv")
    rows = list(csv.DictReader(io.StringIO(r.text)))
    assert rows[0]["action"] == "read_compass" and rows[0]["sequence"] == "1"
    benches = list(
        csv.DictReader(io.StringIO(client.get("/api/v1/benches?format=csv", headers=tech).text))
    )
    assert benches[0]["name"] == "Bench A"
    assert client.get("/api/v1/benches?format=xml", headers=tech).status_code == 422


def test_action_catalogue(client: TestClient, tech: dict[str, str]) -> None:
    catalogue = client.get("/api/v1/bench-actions", headers=tech).json()
    names = {a["name"] for a in catalogue}
    required = {
        "mount_platform",
        "set_table",
        "read_accelerometer",
        "adjust_bias_pot",
        "align",
        "navigate",
        "drift_run",
        "adjust_drift_pot",
        "read_synchros",
        "rotate_barrel",
        "tap_barrel",
        "turn_leveling_screw",
        "read_spirit_level",
    }
    assert required <= names


def test_seed_is_optional_and_drawn_by_the_server(
    client: TestClient, tech: dict[str, str], sup: dict[str, str]
) -> None:
    """API.md: without a seed the server draws one from a secure random source; a supervisor
    sees it, a technician does not."""
    seeds = set()
    for k in range(3):
        r = client.post(
            "/api/v1/benches", json={"name": f"no seed {k}", "latitude_deg": 40.0}, headers=sup
        )
        assert r.status_code == 201, r.text
        seeds.add(r.json()["seed"])
    assert len(seeds) == 3 and all(0 <= s < 2**63 for s in seeds)
    r = client.post("/api/v1/benches", json={"name": "tech's", "latitude_deg": 40.0}, headers=tech)
    assert r.status_code == 201 and r.json()["seed"] is None


def test_action_errors_name_the_field_and_its_range(
    client: TestClient, tech: dict[str, str], bench_id: int
) -> None:
    """A typed action body's 422 names the parameter and its allowed range, as a flat body's."""
    r = _act(client, tech, bench_id, action="align", duration_s=-5)
    assert r.status_code == 422
    message = r.json()["message"]
    assert message.startswith("duration_s: ") and "(allowed: 1 ≤ duration_s ≤" in message
