"""Listing cursors are opaque, tamper-evident and bound to their query: the logbook's listings
and the runs listing answer a cursor altered, forged or used with other filters with a clear
422 naming ``cursor`` — on SQLite and PostgreSQL."""

from __future__ import annotations

import base64
import json
from typing import Any

import pytest
from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import User
from app.services import logbook as svc
from tests.conftest import bearer

BENCH = {"name": "Cursor bench", "latitude_deg": 40.0, "seed": 7, "shelf_size": 4}


@pytest.fixture
def tech(db: Session, technician: User) -> dict[str, str]:
    return bearer(db, technician)


@pytest.fixture
def sup(db: Session, supervisor: User) -> dict[str, str]:
    return bearer(db, supervisor)


@pytest.fixture
def bench(client: TestClient, sup: dict[str, str]) -> dict[str, Any]:
    svc.clear_caches()
    r = client.post("/api/v1/benches", json=BENCH, headers=sup)
    assert r.status_code == 201, r.text
    bench_id = int(r.json()["id"])
    shelf = client.get(f"/api/v1/benches/{bench_id}/shelf", headers=sup).json()["data"]
    return {"id": bench_id, "serial": shelf[0]["serial"]}


def _flip(cursor: str) -> str:
    """The cursor with one bit of its position changed."""
    raw = bytearray(base64.urlsafe_b64decode(cursor + "=" * (-len(cursor) % 4)))
    raw[8] ^= 1
    return base64.urlsafe_b64encode(bytes(raw)).decode().rstrip("=")


def _rejected(r: Any, says: str) -> None:
    assert r.status_code == 422, r.text
    body = r.json()
    assert "cursor" in body["message"] and says in body["message"], body
    assert body.get("field", "cursor") == "cursor"


def _results(client: TestClient, bench: dict[str, Any], tech: dict[str, str]) -> str:
    for i in range(4):
        body = {
            "platform_serial": "S-1" if i % 2 else "S-2",
            "azimuth_difference_arcmin": float(i),
            "level_north_south_arcmin": 0.5,
            "level_east_west_arcmin": 0.5,
        }
        r = client.post(
            f"/api/v1/benches/{bench['id']}/gyrocompass-results", json=body, headers=tech
        )
        assert r.status_code == 201, r.text
    url = f"/api/v1/gyrocompass-results?bench_id={bench['id']}&limit=1"
    cursor = client.get(url, headers=tech).json()["next_cursor"]
    assert cursor
    return str(cursor)


def test_results_cursor_is_opaque_and_bound_to_its_filters(
    client: TestClient, bench: dict[str, Any], tech: dict[str, str]
) -> None:
    cursor = _results(client, bench, tech)
    with pytest.raises(ValueError):  # not the old base64 JSON naming the id in the clear
        json.loads(base64.urlsafe_b64decode(cursor + "=" * (-len(cursor) % 4)))
    base = f"/api/v1/gyrocompass-results?bench_id={bench['id']}&limit=1"
    same = client.get(f"{base}&cursor={cursor}", headers=tech)
    assert same.status_code == 200 and same.json()["count"] == 1
    _rejected(client.get(f"{base}&accepted=true&cursor={cursor}", headers=tech), "another query")
    _rejected(client.get(f"{base}&serial=S-1&cursor={cursor}", headers=tech), "another query")
    _rejected(client.get(f"{base}&order=oldest&cursor={cursor}", headers=tech), "another query")
    csv = client.get(f"{base}&serial=S-1&format=csv&cursor={cursor}", headers=tech)
    _rejected(csv, "another query")
    _rejected(client.get(f"{base}&cursor={_flip(cursor)}", headers=tech), "not a valid cursor")
    forged = base64.urlsafe_b64encode(json.dumps({"after": 1}).encode()).decode().rstrip("=")
    _rejected(client.get(f"{base}&cursor={forged}", headers=tech), "not a valid cursor")
    # another listing's cursor is not this one's
    _rejected(
        client.get(f"/api/v1/realignments?bench_id={bench['id']}&cursor={cursor}", headers=tech),
        "another query",
    )


def test_runs_cursor_is_opaque_and_bound_to_its_filters(
    client: TestClient, bench: dict[str, Any], tech: dict[str, str]
) -> None:
    for _ in range(3):
        r = client.post(
            "/api/v1/runs",
            json={
                "procedure": "accelerometer_bias_nulling",
                "bench_id": bench["id"],
                "platform_serial": bench["serial"],
            },
            headers=tech,
        )
        assert r.status_code == 201, r.text
    base = f"/api/v1/runs?bench_id={bench['id']}&limit=1"
    seen: list[int] = []
    url = base
    while True:
        page = client.get(url, headers=tech)
        assert page.status_code == 200, page.text
        seen += [d["id"] for d in page.json()["data"]]
        nxt = page.json()["next_cursor"]
        if nxt is None:
            break
        assert not nxt.startswith("r") or len(nxt) > 20  # not a plain id any more
        cursor, url = nxt, f"{base}&cursor={nxt}"
    assert len(seen) == 3 and seen == sorted(seen, reverse=True)
    _rejected(client.get(f"{base}&status=signed&cursor={cursor}", headers=tech), "another query")
    _rejected(client.get(f"/api/v1/runs?limit=1&cursor={cursor}", headers=tech), "another query")
    _rejected(client.get(f"{base}&cursor={_flip(cursor)}", headers=tech), "not a valid cursor")
    _rejected(client.get(f"{base}&cursor=r{seen[0]}", headers=tech), "not a valid cursor")
