"""The bench page's VII.A acceptance tests: controls generated from the specs, and the card's
numbers and verdicts equal to what the analysis endpoints answer for the same readings."""

from __future__ import annotations

import html
import re

from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import User
from app.schemas.benches import BenchCreate
from app.services import benches as svc
from tests.conftest import bearer, login

TESTS = (
    "accel_scale_factor_test",
    "synchro_null_test",
    "synchro_linearity_test",
    "gyro_drift_test",
)


def _card(page: str) -> str:
    start = page.index('id="h-acceptance"')
    return page[start : page.index("</section>", start)]


def test_acceptance_controls_and_card(client: TestClient, technician: User, db: Session) -> None:
    record = svc.create_bench(
        db, BenchCreate(name="VII.A", latitude_deg=40.0, seed=12), actor="tech"
    )
    login(client, "tech")
    empty = client.get(f"/benches/{record.id}").text
    assert "Acceptance tests (VII.A)" in empty
    for name in TESTS:
        assert f'id="form-{name}"' in empty, name
    assert "Not run yet" in _card(empty)

    def act(action: str, **params: object) -> dict:
        return svc.act(db, record.id, action=action, params=params, actor="tech").readings

    serial = next(u["serial"] for u in svc.truth(db, record)["shelf"] if not u["faults"])
    act("mount_platform", model="LN-12", serial=serial)
    acc = act("accel_scale_factor_test", tilt_deg=30.0, azimuth_deg=0.0)
    act("set_table", tilt_deg=0.0, azimuth_deg=0.0)
    act("align", duration_s=3 * 3600)
    null = act("synchro_null_test")
    lin = act("synchro_linearity_test", tilt_deg=20.0, azimuth_deg=90.0)
    act("navigate")
    # the drift test compares the heading with a level table: level it, keep the rotation
    act("set_table", tilt_deg=0.0, azimuth_deg=90.0)
    run = act("gyro_drift_test", gyro="north", duration_s=300.0)
    card = html.unescape(_card(client.get(f"/benches/{record.id}").text))
    auth = bearer(db, technician)

    sf = client.post(
        "/api/v1/analysis/accel-scale-factor-test",
        json={
            "readings": [
                {"axis": a, "tilt_deg": 30.0, "azimuth_deg": 0.0, "accel_g": acc[f"{a}_accel_g"]}
                for a in ("north", "east", "vertical")
            ]
        },
        headers=auth,
    ).json()
    for x in sf["readings"]:
        assert f"{x['accel_g']:+.6f} g" in card
        assert f"{x['expected_g']:+.6f} g" in card and f"{x['deviation_g']:+.6f} g" in card
    assert "-0.500000 g" in card  # the north accelerometer pitched down reads −g sin 30°
    assert "tilted 30° (0° side down)" in card

    keys = ("azimuth_arcmin", "level_north_south_arcmin", "level_east_west_arcmin")
    nt = client.post(
        "/api/v1/analysis/synchro-null-test", json={k: null[k] for k in keys}, headers=auth
    ).json()
    for c in nt["channels"]:
        assert f"{c['errors_arcmin'][0]:+.2f}′" in card
    assert "case clockwise of the stable element +" in card and "case east side down +" in card

    lt = client.post(
        "/api/v1/analysis/synchro-linearity-test",
        json={
            "points": [
                {"table_tilt_deg": 20.0, "table_azimuth_deg": 90.0, **{k: lin[k] for k in keys}}
            ]
        },
        headers=auth,
    ).json()
    assert f"{lt['expected'][0]['azimuth_arcmin']:+.2f}′" in card  # +5400.00′
    assert f"{lt['expected'][0]['level_north_south_arcmin']:+.2f}′" in card  # −1200.00′
    for c in lt["channels"]:
        assert f"{c['errors_arcmin'][0]:+.2f}′" in card

    dt = client.post(
        "/api/v1/analysis/gyro-drift-test",
        json={
            "gyro": "north",
            "drift_estimate_deg_per_h": run["drift_estimate_deg_per_h"],
            "drift_estimate_std_error_deg_per_h": run["drift_estimate_std_error_deg_per_h"],
            "slewed_deg": run["slewed_deg"],
            "table_azimuth_deg": run["table_azimuth_deg"],
            "azimuth_synchro_start_arcmin": run["azimuth_synchro_start_arcmin"],
            "azimuth_synchro_end_arcmin": run["azimuth_synchro_end_arcmin"],
            "table_tilt_deg": run["table_tilt_deg"],
            "drift_wander_std_error_deg_per_h": run["drift_wander_std_error_deg_per_h"],
            "latitude_deg": 40.0,
        },
        headers=auth,
    ).json()
    assert f"{dt['heading_error_arcmin']:+.2f}′ east of north" in card
    assert f"{dt['drift_deg_per_h']:+.4f} ±" in card
    verdicts = re.findall(r"[✓✗?] (pass|fail|inconclusive)", card)
    expected = [x["verdict"] for x in sf["readings"]]
    expected += [c["verdict"] for c in nt["channels"]] + [c["verdict"] for c in lt["channels"]]
    assert verdicts == [*expected, dt["verdict"]]
