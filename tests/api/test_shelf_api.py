"""The shelf and data-sheet endpoints: who sees what, who may add, mount only from the shelf."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import User
from app.physics.units import DEG_PER_H_RAD_S, STANDARD_GRAVITY_M_S2
from app.sim import PLATFORM_MODELS
from app.sim.faults import in_spec_fraction
from tests.conftest import bearer

BENCH = {"name": "Shelf bench", "latitude_deg": 40.0, "seed": 21, "shelf_size": 6}


@pytest.fixture
def tech(db: Session, technician: User) -> dict[str, str]:
    return bearer(db, technician)


@pytest.fixture
def sup(db: Session, supervisor: User) -> dict[str, str]:
    return bearer(db, supervisor)


@pytest.fixture
def bench_id(client: TestClient, sup: dict[str, str]) -> int:
    r = client.post("/api/v1/benches", json=BENCH, headers=sup)
    assert r.status_code == 201, r.text
    return int(r.json()["id"])


def test_shelf_views_and_mounting(
    client: TestClient, tech: dict[str, str], sup: dict[str, str], bench_id: int
) -> None:
    shelf = client.get(f"/api/v1/benches/{bench_id}/shelf", headers=tech).json()
    assert shelf["count"] == 6
    assert all(u["faults"] is None and u["location"] == "shelf" for u in shelf["data"])
    serials = [u["serial"] for u in shelf["data"]]
    r = client.post(
        f"/api/v1/benches/{bench_id}/actions",
        json={"action": "mount_platform", "model": "LN-12", "serial": "12-0000"},
        headers=tech,
    )
    assert r.status_code == 422
    assert "serial" in r.json()["message"] and all(s in r.json()["message"] for s in serials)
    ok = client.post(
        f"/api/v1/benches/{bench_id}/actions",
        json={"action": "mount_platform", "model": "LN-12", "serial": serials[2]},
        headers=tech,
    )
    assert ok.status_code == 200, ok.text
    supervised = client.get(f"/api/v1/benches/{bench_id}/shelf", headers=sup).json()["data"]
    assert all(isinstance(u["faults"], list) for u in supervised)
    assert [u["location"] for u in supervised].count("mounted") == 1
    truth = client.get(f"/api/v1/benches/{bench_id}/truth", headers=sup).json()
    mounted = next(u for u in supervised if u["location"] == "mounted")
    assert truth["platform"]["faults"] == mounted["faults"]
    csv_text = client.get(f"/api/v1/benches/{bench_id}/shelf?format=csv", headers=tech).text
    assert csv_text.splitlines()[0].startswith("model,serial,location")
    assert "fault" not in client.get(f"/api/v1/benches/{bench_id}", headers=tech).text


def test_only_a_supervisor_adds_units(
    client: TestClient, tech: dict[str, str], sup: dict[str, str], bench_id: int
) -> None:
    unit = {"model": "LN-12", "serial": "SN-7"}
    url = f"/api/v1/benches/{bench_id}/shelf"
    assert client.post(url, json=unit, headers=tech).status_code == 403
    via_actions = client.post(
        f"/api/v1/benches/{bench_id}/actions",
        json={"action": "add_shelf_unit", **unit},
        headers=tech,
    )
    assert via_actions.status_code == 403
    added = client.post(url, json=unit, headers=sup)
    assert added.status_code == 201, added.text
    assert added.json()["action"] == "add_shelf_unit" and added.json()["sequence"] == 1
    assert client.post(url, json=unit, headers=sup).status_code == 409
    assert client.post(url, json={"model": "XX", "serial": "1"}, headers=sup).status_code == 422
    shelf = client.get(url, headers=tech).json()["data"]
    assert shelf[-1]["serial"] == "SN-7" and shelf[-1]["origin"] == "added"
    mounted = client.post(
        f"/api/v1/benches/{bench_id}/actions",
        json={"action": "mount_platform", **unit},
        headers=tech,
    )
    assert mounted.status_code == 200
    events = client.get(f"/api/v1/benches/{bench_id}/events", headers=tech).json()["data"]
    assert [e["action"] for e in events] == ["add_shelf_unit", "mount_platform"]


def test_data_sheets_come_from_the_spec_fields(
    client: TestClient, tech: dict[str, str], bench_id: int
) -> None:
    spec = PLATFORM_MODELS["LN-12"]
    models = client.get("/api/v1/platform-models", headers=tech).json()
    assert models["count"] == len(PLATFORM_MODELS)
    sheet = client.get("/api/v1/platform-models/LN-12", headers=tech).json()
    assert sheet == models["data"][0]
    rows = {(s["key"], r["key"]): r for s in sheet["sections"] for r in s["rows"]}
    g_per_turn = spec.bias_pot_m_s2_per_turn / STANDARD_GRAVITY_M_S2
    assert rows["potentiometers", "bias_pot_g_per_turn"]["value"] == pytest.approx(g_per_turn)
    assert rows["potentiometers", "drift_pot_deg_per_h_per_turn"]["value"] == pytest.approx(
        spec.drift_pot_rad_s_per_turn / DEG_PER_H_RAD_S
    )
    assert (
        rows["potentiometers", "bias_pot_backlash_turns"]["value"] == spec.bias_pot_backlash_turns
    )
    assert "positive turn" in rows["potentiometers", "bias_pot_sense_north"]["value"]
    # the north gyro's pot lowers its drift (the sense comes from the spec, per pot)
    north = rows["potentiometers", "drift_pot_sense_north"]["value"]
    assert north.startswith("a positive turn lowers the north gyro's drift rate")
    assert rows["faults", "in_spec_fraction"]["value"] == pytest.approx(
        in_spec_fraction(spec), rel=1e-5
    )
    assert client.get("/api/v1/platform-models/XX-9", headers=tech).status_code == 404
    bench = client.get(f"/api/v1/benches/{bench_id}/data-sheet", headers=tech).json()
    assert bench["table"]["model"] == "PI-2" and bench["platforms"] == models["data"]
    screws = next(s for s in bench["table"]["sections"] if s["key"] == "leveling_screws")
    assert screws["rows"][0]["value"] == "a positive turn raises the screw"
