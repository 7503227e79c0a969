"""The audit page: a supervisor verifies the chain (with or without a checkpoint) and downloads
a checkpoint from the pages alone; a technician may not; tampering shows as not intact with the
entry named and what to do."""

from __future__ import annotations

import json

from fastapi.testclient import TestClient
from sqlalchemy import text
from sqlalchemy.orm import Session

from app.db.models import User
from app.schemas.benches import BenchCreate
from app.services import benches as bench_svc
from tests.conftest import csrf_from, login


def _verify(client: TestClient, checkpoint: str = "") -> str:
    page = client.get("/logbook/audit")
    assert page.status_code == 200
    response = client.post(
        "/logbook/audit/verify", data={"checkpoint": checkpoint, "csrf_token": csrf_from(page.text)}
    )
    return (
        response.text if response.status_code == 200 else f"{response.status_code}:{response.text}"
    )


def test_supervisor_verifies_and_keeps_a_checkpoint(
    client: TestClient, supervisor: User, db: Session
) -> None:
    bench_svc.create_bench(db, BenchCreate(name="audited", latitude_deg=40.0, seed=3), actor="t")
    login(client, supervisor.username)
    assert "Intact" in _verify(client)
    download = client.get("/logbook/audit/checkpoint.json")
    assert download.status_code == 200 and "attachment" in download.headers["content-disposition"]
    assert download.headers["cache-control"] == "no-store"
    cp = download.json()
    assert set(cp) == {"entries", "head", "issued_at", "key_id", "signature"}
    assert "still reaches the checkpoint" in _verify(client, json.dumps(cp))
    forged = dict(cp, entries=cp["entries"] + 5)
    assert "Not intact" in _verify(client, json.dumps(forged))
    bad = _verify(client, "{not json")
    assert bad.startswith("422:") and "not JSON" in bad


def test_tampering_shows_the_entry_and_what_to_do(
    client: TestClient, supervisor: User, db: Session
) -> None:
    record = bench_svc.create_bench(
        db, BenchCreate(name="tampered", latitude_deg=40.0, seed=3), actor="t"
    )
    # the benches table is not append-only (a bench is renamed): only the chain catches this
    db.execute(text("UPDATE benches SET latitude_deg = 12.0 WHERE id = :id"), {"id": record.id})
    login(client, supervisor.username)
    page = _verify(client)
    assert "Not intact" in page and "entry" in page and "tell the administrator" in page


def test_a_technician_may_not(client: TestClient, technician: User) -> None:
    login(client, technician.username)
    assert client.get("/logbook/audit").status_code == 403
    assert client.get("/logbook/audit/checkpoint.json").status_code == 403
    page = client.get("/logbook")
    assert "/logbook/audit" not in page.text


def test_no_checkpoint_for_a_chain_that_does_not_verify(
    client: TestClient, supervisor: User, db: Session
) -> None:
    from tests.conftest import bearer

    record = bench_svc.create_bench(
        db, BenchCreate(name="blessed?", latitude_deg=40.0, seed=3), actor="t"
    )
    auth = bearer(db, supervisor)
    assert client.get("/api/v1/audit/checkpoint", headers=auth).status_code == 200
    db.execute(text("UPDATE benches SET seed = 7 WHERE id = :id"), {"id": record.id})
    refused = client.get("/api/v1/audit/checkpoint", headers=auth)
    assert refused.status_code == 409 and "does not verify" in refused.text
    login(client, supervisor.username)
    page = client.get("/logbook/audit/checkpoint.json")
    assert page.status_code == 409 and "text/html" in page.headers["content-type"]
    assert "does not verify" in page.text and "tell the administrator" in page.text
