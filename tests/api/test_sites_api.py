"""Sites over REST: every user lists them; a supervisor adds one; bad input is a clear 422."""

from __future__ import annotations

import csv
import io

from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import User
from tests.conftest import bearer

SITE = {"name": "Van 3", "latitude_deg": 37.7, "readout_device": "angle_indicator"}


def test_supervisor_adds_a_site_and_everyone_lists_it(
    client: TestClient, db: Session, technician: User, supervisor: User
) -> None:
    tech, sup = bearer(db, technician), bearer(db, supervisor)
    created = client.post("/api/v1/sites", json=SITE, headers=sup)
    assert created.status_code == 201, created.text
    body = created.json()
    assert body["readout_device"] == "angle_indicator"
    assert body["latitude_uncertainty_arcmin"] == 1.0
    assert body["table_model"] == "Société Genevoise PI-2"
    listing = client.get("/api/v1/sites", headers=tech).json()
    assert listing["count"] == 1 and listing["data"][0]["id"] == body["id"]
    rows = list(
        csv.DictReader(io.StringIO(client.get("/api/v1/sites?format=csv", headers=tech).text))
    )
    assert rows[0]["name"] == "Van 3" and rows[0]["readout_device"] == "angle_indicator"


def test_site_errors(client: TestClient, db: Session, technician: User, supervisor: User) -> None:
    tech, sup = bearer(db, technician), bearer(db, supervisor)
    assert client.post("/api/v1/sites", json=SITE, headers=tech).status_code == 403
    assert client.post("/api/v1/sites", json=SITE, headers=sup).status_code == 201
    again = client.post("/api/v1/sites", json=SITE, headers=sup)
    assert again.status_code == 409 and "already exists" in again.json()["message"]
    polar = client.post(
        "/api/v1/sites", json={**SITE, "name": "Pole", "latitude_deg": 89}, headers=sup
    )
    assert polar.status_code == 422
    assert "latitude_deg" in polar.json()["message"] and "85" in polar.json()["message"]
    device = client.post(
        "/api/v1/sites", json={**SITE, "name": "X", "readout_device": "theodolite"}, headers=sup
    )
    assert device.status_code == 422 and "readout_device" in device.json()["message"]


def test_a_bench_at_a_site_takes_the_site_latitude_when_none_is_given(
    client: TestClient, db: Session, technician: User, supervisor: User
) -> None:
    tech, sup = bearer(db, technician), bearer(db, supervisor)
    site = client.post("/api/v1/sites", json=SITE, headers=sup).json()
    r = client.post(
        "/api/v1/benches", json={"name": "At Van 3", "site_id": site["id"]}, headers=tech
    )
    assert r.status_code == 201, r.text
    bench = client.get(f"/api/v1/benches/{r.json()['id']}", headers=tech).json()
    assert bench["latitude_deg"] == site["latitude_deg"] and bench["site_id"] == site["id"]
    given = client.post(
        "/api/v1/benches",
        json={"name": "Own latitude", "site_id": site["id"], "latitude_deg": 12.5},
        headers=tech,
    )
    assert (
        client.get(f"/api/v1/benches/{given.json()['id']}", headers=tech).json()["latitude_deg"]
        == 12.5
    )
    neither = client.post("/api/v1/benches", json={"name": "Nowhere"}, headers=tech)
    assert neither.status_code == 422
    assert "latitude_deg" in neither.text and "85" in neither.text
