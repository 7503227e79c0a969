"""The technician's bench page shows the consequence, never the truth (issue 8).

A technician rotates the table 25° off the compass north and aligns: the page does not refuse
(the old 409 told the true error), it shows the synchro readings of a platform that ended the
alignment degrees off — and none of the true values behind them.
"""

from __future__ import annotations

from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import User
from app.schemas.benches import BenchCreate
from app.services import benches as svc
from app.web.benches.formatting import format_value
from tests.conftest import csrf_from, login

HX = {"HX-Request": "true"}


def _act(client: TestClient, bench_id: int, token: str, action: str, **params: object):  # type: ignore[no-untyped-def]
    data = {"action": action, "csrf_token": token, **{k: str(v) for k, v in params.items()}}
    return client.post(f"/benches/{bench_id}/actions", data=data, headers=HX)


def test_a_technician_aligning_25_degrees_off_sees_readings_not_truth(
    client: TestClient, technician: User, db: Session
) -> None:
    record = svc.create_bench(db, BenchCreate(name="Far off", latitude_deg=40.0), actor="tech")
    login(client, "tech")
    token = csrf_from(client.get(f"/benches/{record.id}").text)
    heading = _act(client, record.id, token, "read_compass")
    assert heading.status_code == 200
    compass = svc.events_public(db, record.id)[-1].readings["heading_deg"]
    turn = round(-((compass + 180.0) % 360.0 - 180.0) + 25.0, 1)
    shelf = svc.truth(db, svc.get_bench(db, record.id))["shelf"]
    serial = next(u["serial"] for u in shelf if not u["faults"])  # an in-spec unit
    responses = []
    for action, params in (
        ("rotate_barrel", {"degrees": turn}),
        ("mount_platform", {"model": "LN-12", "serial": serial}),
        ("set_mode", {"mode": "align"}),
        ("align", {"duration_s": 3600}),
        ("read_synchros", {}),
    ):
        r = _act(client, record.id, token, action, **params)
        assert r.status_code == 200, (action, r.text)  # no refusal: the platform aligns
        responses.append(r.text)
    page = client.get(f"/benches/{record.id}").text
    responses.append(page)
    synchros = svc.events_public(db, record.id)[-1].readings
    shown = format_value("azimuth_arcmin", synchros["azimuth_arcmin"])
    assert shown in page  # the consequence: the synchro reading
    truth = svc.truth(db, record)
    misalignment = truth["table_azimuth_misalignment_arcmin"]
    assert abs(synchros["azimuth_arcmin"] - misalignment) > 120.0  # degrees off after an hour
    markers = [
        "Hidden truth",
        'id="truth-panel"',
        f"{misalignment:+.2f}′",
        f"{misalignment:.1f}",
        f"{misalignment / 60:.2f}°",
        f"{truth['true_latitude_deg']:.5f}",
        f"{truth['compass_error_deg']:+.2f}°",
        "off, beyond",
    ]
    for text in responses:
        for marker in markers:
            assert marker not in text, marker
