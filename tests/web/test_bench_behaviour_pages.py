"""The bench page shows the bench's behaviour (issue 8): the ready indication and an early
navigate's warning, the platen turned by the spirit level, the leveling screws' backlash and
resolution, the control transformer's over-range, and the generated ``wait`` control."""

from __future__ import annotations

import re

from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.bench_models import BenchRecord
from app.db.models import User
from app.schemas.benches import BenchCreate
from app.services import benches as svc
from tests.conftest import csrf_from, login

HX = {"HX-Request": "true"}


def _in_spec(db: Session, record: BenchRecord) -> str:
    """A unit on the bench's shelf that meets its spec (read from the truth)."""
    return str(next(u["serial"] for u in svc.truth(db, record)["shelf"] if not u["faults"]))


def _bench(db: Session, seed: int = 21) -> BenchRecord:
    return svc.create_bench(
        db, BenchCreate(name="Van 8", latitude_deg=40.0, seed=seed), actor="tech"
    )


def _act(client: TestClient, bench_id: int, token: str, action: str, **params: object) -> str:
    data = {"action": action, "csrf_token": token, **{k: str(v) for k, v in params.items()}}
    response = client.post(f"/benches/{bench_id}/actions", data=data, headers=HX)
    assert response.status_code == 200, response.text
    return response.text


def test_wait_control_and_screw_spec(client: TestClient, technician: User, db: Session) -> None:
    record = _bench(db)
    login(client, "tech")
    page = client.get(f"/benches/{record.id}").text
    assert 'id="form-wait"' in page and "<legend>Clock</legend>" in page
    control = re.search(r'<input id="wait-duration_s"[^>]*>', page, re.S)
    assert control and 'min="1"' in control.group(0) and 'max="172800"' in control.group(0)
    assert "backlash 0.02 turn" in page and "resolution 0.005 turn" in page
    token = csrf_from(page)
    text = _act(client, record.id, token, "turn_leveling_screw", screw="1", turns="0.002")
    assert "<dt>Below resolution</dt>" in text and "+0.000 turn" in text
    text = _act(client, record.id, token, "wait", duration_s="600")
    assert "0:10:00" in text


def test_platen_moved_by_the_spirit_level_is_shown(
    client: TestClient, technician: User, db: Session
) -> None:
    record = _bench(db)
    login(client, "tech")
    token = csrf_from(client.get(f"/benches/{record.id}").text)
    _act(client, record.id, token, "set_table", azimuth_deg="45")
    text = _act(client, record.id, token, "read_spirit_level", azimuth_deg="180")
    assert 'id="platen-moved"' in text
    assert "turned the platen from 45.0000° to 180.0000° and left it there" in text
    assert "the platen was turned there from 45.0000°" in text
    text = _act(client, record.id, token, "read_compass")
    assert 'id="platen-moved"' not in text  # the note is about the last action only


def test_ready_indication_and_early_navigate_warning(
    client: TestClient, technician: User, db: Session
) -> None:
    record = _bench(db)
    login(client, "tech")
    token = csrf_from(client.get(f"/benches/{record.id}").text)
    _act(client, record.id, token, "mount_platform", model="LN-12", serial=_in_spec(db, record))
    text = _act(client, record.id, token, "align", duration_s="11")
    assert 'id="platform-ready"' in text and "not ready" in text
    assert "0:00:11 in align of the 1:56:18 the loop design needs" in text
    text = _act(client, record.id, token, "navigate")
    assert 'class="reading-warning"' in text
    assert "before the platform&#39;s ready indication" in text
    _act(client, record.id, token, "align", duration_s="7000")
    page = client.get(f"/benches/{record.id}").text
    assert "READY" in page and "1:56:51 in align" in page


def test_control_transformer_over_range_is_shown(
    client: TestClient, technician: User, db: Session
) -> None:
    record = _bench(db)
    login(client, "tech")
    token = csrf_from(client.get(f"/benches/{record.id}").text)
    _act(client, record.id, token, "mount_platform", model="LN-12", serial=_in_spec(db, record))
    _act(client, record.id, token, "align", duration_s="600")
    text = _act(client, record.id, token, "read_control_transformer")
    assert 'id="ct-over-range"' not in text and "from the null (+: the case turned" in text
    _act(client, record.id, token, "rotate_barrel", degrees="20")
    text = _act(client, record.id, token, "read_control_transformer")
    assert 'id="ct-over-range"' in text and "OVER RANGE" in text
    assert "−12.00000 V" in text or "-12.00000 V" in text
    assert "more than 12° clockwise of the stable element" in text
