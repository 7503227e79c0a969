"""Bench pages: list and create form, the bench page and its controls, actions through the
form (htmx and plain), 409/422 messages, the supervisor-only truth, the CSV log, CSRF."""

from __future__ import annotations

import csv
import html
import io
import json
import math
import re
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import Engine, event, select
from sqlalchemy.orm import Session

from app.db.bench_models import BenchEvent, BenchRecord
from app.db.models import ReadoutDevice, User
from app.db.sites import insert_site
from app.schemas.benches import BenchCreate
from app.services import benches as svc
from app.services.bench_views import INSTRUMENT_ACTIONS
from app.services.grading import grade
from app.sim import ACTIONS, Bench, BenchConfig
from app.web.benches import format_hms, parse_action_form, table_drawing
from app.web.benches.drawing import SCREW_EXAGGERATION, SCREW_RADIUS_IN
from tests.conftest import bearer, csrf_from, login

HX = {"HX-Request": "true"}


#: The action forms on a technician's page (a supervisor's action has none there).
TECH_FORMS = sum(1 for spec in ACTIONS.values() if spec.role != "supervisor")


def _serial(seed: int = 11, index: int = 0) -> str:
    """A unit on the shelf of a bench with this seed (drawn from the seed)."""
    return str(Bench.new(BenchConfig(latitude_deg=40.0, seed=seed)).shelf()[index]["serial"])


def _bench(db: Session, name: str = "Van 3", seed: int = 11) -> BenchRecord:
    return svc.create_bench(db, BenchCreate(name=name, latitude_deg=40.0, seed=seed), actor="tech")


def _act(
    client: TestClient,
    bench_id: int,
    token: str,
    action: str,
    *,
    htmx: bool = True,
    **params: object,
) -> object:
    data = {"action": action, "csrf_token": token, **{k: str(v) for k, v in params.items()}}
    return client.post(f"/benches/{bench_id}/actions", data=data, headers=HX if htmx else {})


# --- the list and the create form -----------------------------------------------------------


def test_list_page_shows_benches_and_form(
    client: TestClient, technician: User, db: Session
) -> None:
    record = _bench(db)
    login(client, "tech")
    page = client.get("/benches")
    assert page.status_code == 200
    assert page.headers["vary"] == "HX-Request"
    assert f'href="/benches/{record.id}"' in page.text
    assert "Van 3" in page.text and "40.0000°" in page.text
    assert "Synchro bridge" in page.text
    for name in ("name", "latitude_deg", "readout_device", "earth_preset", "site_id"):
        assert f'name="{name}"' in page.text
    assert 'name="seed"' not in page.text, "the seed is a supervisor's"


def test_create_bench_via_form(client: TestClient, supervisor: User, db: Session) -> None:
    login(client, "super")
    token = csrf_from(client.get("/benches").text)
    response = client.post(
        "/benches",
        data={
            "name": "Trailer 1",
            "latitude_deg": "37.95",
            "seed": "123",
            "readout_device": "angle_indicator",
            "earth_preset": "bott1971",
            "csrf_token": token,
        },
    )
    assert response.status_code == 303
    record = db.execute(select(BenchRecord).where(BenchRecord.name == "Trailer 1")).scalar_one()
    assert response.headers["location"] == f"/benches/{record.id}"
    assert (record.latitude_deg, record.seed, record.readout_device, record.earth_preset) == (
        37.95,
        123,
        "angle_indicator",
        "bott1971",
    )
    assert record.created_by == "super"
    assert client.get(response.headers["location"]).status_code == 200


def test_create_bench_from_site_latitude(client: TestClient, supervisor: User, db: Session) -> None:
    site = insert_site(
        db, name="Rolla", latitude_deg=37.95, readout_device=ReadoutDevice.synchro_bridge
    )
    db.commit()
    login(client, "super")
    token = csrf_from(client.get("/benches").text)
    response = client.post(
        "/benches",
        data={"name": "At Rolla", "seed": "5", "site_id": str(site.id), "csrf_token": token},
    )
    assert response.status_code == 303
    record = db.execute(select(BenchRecord).where(BenchRecord.name == "At Rolla")).scalar_one()
    assert record.site_id == site.id and record.latitude_deg == 37.95


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("latitude_deg", "86", "Must be from -85 to 85"),
        ("latitude_deg", "north", "latitude_deg"),
        ("latitude_deg", "nan", "latitude_deg"),
        ("latitude_deg", "", "Enter the latitude"),
        ("seed", "-1", "seed"),
        ("seed", "1.5", "seed"),
        ("name", "  ", "name"),
        ("readout_device", "theodolite", "readout_device"),
        ("site_id", "999", "Choose a site"),
    ],
)
def test_create_bench_validation(
    client: TestClient, supervisor: User, db: Session, field: str, value: str, message: str
) -> None:
    login(client, "super")
    token = csrf_from(client.get("/benches").text)
    data = {"name": "Bad", "latitude_deg": "40", "seed": "1", "csrf_token": token, field: value}
    response = client.post("/benches", data=data)
    assert response.status_code == 422
    assert message in response.text
    assert 'role="alert"' in response.text
    assert f'id="b-{field}-error"' in response.text
    assert db.execute(select(BenchRecord)).scalars().all() == []


def test_create_requires_csrf(client: TestClient, technician: User, db: Session) -> None:
    login(client, "tech")
    response = client.post("/benches", data={"name": "X", "latitude_deg": "40", "seed": "1"})
    assert response.status_code == 403
    assert db.execute(select(BenchRecord)).scalars().all() == []


# --- the bench page -------------------------------------------------------------------------


def test_bench_page_has_every_action_control(
    client: TestClient, technician: User, db: Session
) -> None:
    record = _bench(db)
    login(client, "tech")
    page = client.get(f"/benches/{record.id}")
    assert page.status_code == 200
    text = page.text
    assert "https://" not in text and "http://" not in text
    assert "/static/js/bench.js" in text
    assert "Tilt table from above" in text and "Tilt table from the side" in text
    assert "0:00:00" in text
    for name, spec in ACTIONS.items():
        if spec.role == "supervisor":  # a technician's page has no control for it
            assert f'id="form-{name}"' not in text, name
            continue
        assert f'id="form-{name}"' in text, name
        assert f'<input type="hidden" name="action" value="{name}">' in text
        assert f'id="fb-{name}"' in text
        for p in spec.params:
            input_id = f"{name}-{p.name}"
            assert f'<label for="{input_id}">' in text, input_id
            control = re.search(rf'<(input|select) id="{input_id}"[^>]*>', text, re.S)
            assert control, input_id
            if p.kind == "number":
                assert f'min="{p.minimum:g}"' in control.group(0)
                assert f'max="{p.maximum:g}"' in control.group(0)
                assert "step=" in control.group(0)
            if p.kind == "choice":
                assert control.group(1) == "select"
                for c in p.choices:
                    assert f'<option value="{c}"' in text
    assert text.count('name="expected_sequence" value="0"') == TECH_FORMS


def test_bench_page_404(client: TestClient, technician: User) -> None:
    login(client, "tech")
    response = client.get("/benches/999")
    assert response.status_code == 404
    assert "no bench with id 999" in response.text


def test_action_via_htmx_form_updates_log(
    client: TestClient, technician: User, db: Session
) -> None:
    record = _bench(db)
    login(client, "tech")
    token = csrf_from(client.get(f"/benches/{record.id}").text)
    response = _act(
        client,
        record.id,
        token,
        "mount_platform",
        model="LN-12",
        serial=_serial(11, 1),
        expected_sequence=0,
    )
    assert response.status_code == 200
    text = response.text
    assert "<html" not in text
    assert text.lstrip().startswith('<div id="bench-live"')
    assert 'data-sequence="1"' in text
    assert "mount platform" in text  # the log row, its parameters as a key: value list
    assert (
        f"<dt>Serial</dt><dd>{_serial(11, 1)}</dd>" in text
        and "<dt>Model</dt><dd>LN-12</dd>" in text
    )
    assert 'id="fb-mount_platform" class="action-feedback" hx-swap-oob="true"' in text
    assert "Done" in text and "event #1" in text
    assert "0:10:00" in text  # mounting takes 600 s of sim time
    assert "caged" in text
    db.refresh(record)
    assert record.last_sequence == 1
    # the page itself now shows the platform and the new sequence everywhere
    page = client.get(f"/benches/{record.id}").text
    assert _serial(11, 1) in page
    assert page.count('name="expected_sequence" value="1"') == TECH_FORMS


def test_choice_and_number_params_are_converted(
    client: TestClient, technician: User, db: Session
) -> None:
    record = _bench(db)
    login(client, "tech")
    token = csrf_from(client.get(f"/benches/{record.id}").text)
    screw = _act(client, record.id, token, "turn_leveling_screw", screw="2", turns="1.5")
    assert screw.status_code == 200, screw.text
    barrel = _act(client, record.id, token, "rotate_barrel", degrees="-2.5")
    assert barrel.status_code == 200
    state = svc.load(db, db.get(BenchRecord, record.id)).bench.public_state()  # type: ignore[arg-type]
    assert state["table"]["leveling_screw_turns"]["2"] == 1.5
    assert state["table"]["barrel_scale_deg"] == pytest.approx(357.5)
    assert parse_action_form({"action": "slew_azimuth", "degrees": "-90"})[1] == {"degrees": -90}
    assert parse_action_form({"action": "set_table", "tilt_deg": "30", "azimuth_deg": ""})[1] == {
        "tilt_deg": 30.0
    }


def test_409_says_what_comes_first(client: TestClient, technician: User, db: Session) -> None:
    record = _bench(db)
    login(client, "tech")
    token = csrf_from(client.get(f"/benches/{record.id}").text)
    response = _act(client, record.id, token, "align", duration_s=3600)
    assert response.status_code == 409
    assert response.headers["hx-retarget"] == "#fb-align"
    assert response.headers["hx-reswap"] == "innerHTML"
    assert 'role="alert"' in response.text
    # the action named as its control's title, not the API's name (the API's text is unchanged)
    assert "“Mount platform” first" in response.text and "mount_platform" not in response.text
    assert "bench-live" not in response.text
    plain = _act(client, record.id, token, "align", htmx=False, duration_s=3600)
    assert plain.status_code == 409
    assert "<html" in plain.text and "“Mount platform” first" in plain.text
    api = client.post(
        f"/api/v1/benches/{record.id}/actions",
        json={"action": "align", "duration_s": 3600},
        headers=bearer(db, technician),
    )
    assert api.status_code == 409 and "mount_platform first" in api.text
    db.refresh(record)
    assert record.last_sequence == 0


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"duration_s": "0"}, "duration_s must be a number in [1, 172800] s"),
        ({"duration_s": "soon"}, "duration_s must be a number in [1, 172800] s"),
        ({}, "parameter duration_s is required"),
    ],
)
def test_422_bad_params(
    client: TestClient, technician: User, db: Session, params: dict[str, str], message: str
) -> None:
    record = _bench(db)
    login(client, "tech")
    token = csrf_from(client.get(f"/benches/{record.id}").text)
    response = _act(client, record.id, token, "align", **params)
    assert response.status_code == 422
    assert response.headers["hx-retarget"] == "#fb-align"
    assert 'role="alert"' in response.text and message in response.text


def test_422_bad_choice_and_unknown_action(
    client: TestClient, technician: User, db: Session
) -> None:
    record = _bench(db)
    login(client, "tech")
    token = csrf_from(client.get(f"/benches/{record.id}").text)
    bad = _act(client, record.id, token, "tap_barrel", direction="up")
    assert bad.status_code == 422
    assert "direction must be one of 'cw', 'ccw'" in html.unescape(bad.text)
    unknown = _act(client, record.id, token, "levitate")
    assert unknown.status_code == 422
    assert unknown.headers["hx-retarget"] == "#fb-general"
    assert "unknown action" in unknown.text


def test_stale_expected_sequence(client: TestClient, technician: User, db: Session) -> None:
    record = _bench(db)
    login(client, "tech")
    token = csrf_from(client.get(f"/benches/{record.id}").text)
    assert _act(client, record.id, token, "read_compass", expected_sequence=0).status_code == 200
    stale = _act(client, record.id, token, "read_compass", expected_sequence=0)
    assert stale.status_code == 409
    # says what happened in words, and refreshes the live region (the new sequence)
    assert "Someone else acted on this bench since you loaded it" in stale.text
    assert "expected_sequence" not in stale.text
    assert stale.text.lstrip().startswith('<div id="bench-live" data-sequence="1"')
    assert 'id="fb-read_compass" class="action-feedback" hx-swap-oob="true"' in stale.text
    assert f'href="/benches/{record.id}"' in stale.text
    bad = _act(client, record.id, token, "read_compass", expected_sequence="x")
    assert bad.status_code == 422 and "expected_sequence" in bad.text


def test_plain_form_post_renders_full_page(
    client: TestClient, technician: User, db: Session
) -> None:
    record = _bench(db)
    login(client, "tech")
    token = csrf_from(client.get(f"/benches/{record.id}").text)
    response = _act(client, record.id, token, "read_compass", htmx=False)
    assert response.status_code == 200
    assert "<html" in response.text and "<dt>Heading</dt>" in response.text
    assert "Magnetic compass" in response.text


def test_actions_require_csrf(client: TestClient, technician: User, db: Session) -> None:
    record = _bench(db)
    login(client, "tech")
    response = client.post(
        f"/benches/{record.id}/actions", data={"action": "read_compass"}, headers=HX
    )
    assert response.status_code == 403
    wrong = client.post(
        f"/benches/{record.id}/actions",
        data={"action": "read_compass", "csrf_token": "forged"},
        headers=HX,
    )
    assert wrong.status_code == 403
    db.refresh(record)
    assert record.last_sequence == 0


def test_header_csrf_works_like_htmx(client: TestClient, technician: User, db: Session) -> None:
    record = _bench(db)
    login(client, "tech")
    token = csrf_from(client.get(f"/benches/{record.id}").text)
    response = client.post(
        f"/benches/{record.id}/actions",
        data={"action": "read_compass"},
        headers={**HX, "X-CSRF-Token": token},
    )
    assert response.status_code == 200


def _drift_ready(client: TestClient, bench_id: int, token: str) -> None:
    for action, params in (
        ("mount_platform", {"model": "LN-12", "serial": _serial()}),
        ("align", {"duration_s": 3600}),
        ("navigate", {}),
    ):
        response = _act(client, bench_id, token, action, **params)
        assert response.status_code == 200, response.text


def test_drift_run_strip_chart(client: TestClient, technician: User, db: Session) -> None:
    record = _bench(db)
    login(client, "tech")
    token = csrf_from(client.get(f"/benches/{record.id}").text)
    _drift_ready(client, record.id, token)
    response = _act(client, record.id, token, "drift_run", gyro="north", duration_s=600)
    assert response.status_code == 200
    # the whole run is shown (replay is an option), not played from the start
    assert "data-strip-chart>" in response.text and "data-autoplay" not in response.text
    spec_text = re.search(
        r'<figure class="strip-figure".*?<script type="application/json">(.*?)</script>',
        response.text,
        re.S,
    )
    assert spec_text
    spec = json.loads(spec_text.group(1))
    assert spec["duration_s"] == 600 and len(spec["time_s"]) == len(spec["millivolts"]) == 601
    event = client.get(f"/benches/{record.id}/events.csv").text
    readings = json.loads(list(csv.DictReader(io.StringIO(event)))[-1]["readings"])
    shown = f"{readings['drift_estimate_deg_per_h']:+.4f} °/h"
    assert shown in response.text
    assert "<progress" in response.text
    # a run chosen from the log: the strip_chart block alone
    _act(client, record.id, token, "drift_run", gyro="azimuth", duration_s=300)
    chosen = client.get(f"/benches/{record.id}/strip-chart?sequence=4", headers=HX)
    assert chosen.status_code == 200
    assert chosen.text.lstrip().startswith('<section id="strip-chart"')
    assert "Drift run #4" in chosen.text and "north gyro" in chosen.text
    page = client.get(f"/benches/{record.id}")
    assert "Drift run #5" in page.text  # the newest by default
    assert "Drift run #4" in client.get(f"/benches/{record.id}?run=4").text
    assert client.get(f"/benches/{record.id}/strip-chart?sequence=2").status_code == 404


# --- truth: supervisors only -----------------------------------------------------------------


def _truth_markers(db: Session, record: BenchRecord) -> list[str]:
    truth = svc.load(db, record).bench.truth()
    return [
        "Hidden truth",
        'id="truth-panel"',
        f"{truth['table_azimuth_misalignment_arcmin']:+.2f}′",
        f"{truth['true_latitude_deg']:.5f}",
    ]


def test_truth_panel_for_supervisor(client: TestClient, supervisor: User, db: Session) -> None:
    record = _bench(db)
    login(client, "super")
    page = client.get(f"/benches/{record.id}").text
    for marker in _truth_markers(db, record):
        assert marker in page, marker
    assert "no platform" in page  # unit items cannot be graded before a mount
    token = csrf_from(page)
    _drift_ready(client, record.id, token)
    after = _act(client, record.id, token, "read_synchros")
    assert 'id="truth-panel"' in after.text
    assert after.text.count("verdict-pass") + after.text.count("verdict-fail") == 10
    panel = client.get(f"/benches/{record.id}/truth")
    assert panel.status_code == 200
    assert panel.text.lstrip().startswith('<section id="truth-panel"')


def test_truth_absent_for_technician(client: TestClient, technician: User, db: Session) -> None:
    record = _bench(db)
    login(client, "tech")
    page = client.get(f"/benches/{record.id}").text
    token = csrf_from(page)
    responses = [page]
    for action, params in (
        ("mount_platform", {"model": "LN-12", "serial": _serial()}),
        ("align", {"duration_s": 3600}),
        ("navigate", {}),
        ("drift_run", {"gyro": "north", "duration_s": 120}),
    ):
        responses.append(_act(client, record.id, token, action, **params).text)
        responses.append(_act(client, record.id, token, action, htmx=False, **params).text)
    responses.append(client.get(f"/benches/{record.id}/strip-chart", headers=HX).text)
    responses.append(client.get(f"/benches/{record.id}/events.csv").text)
    responses.append(client.get(f"/benches/{record.id}", headers=HX).text)
    record = db.get(BenchRecord, record.id)  # type: ignore[assignment]
    markers = [*_truth_markers(db, record), "verdict-pass", "verdict-fail", "seed 11"]
    for text in responses:
        for marker in markers:
            assert marker not in text, marker
    forbidden = client.get(f"/benches/{record.id}/truth")
    assert forbidden.status_code == 403
    assert "Hidden truth" not in forbidden.text


# --- the CSV -----------------------------------------------------------------------------------


def test_events_csv(client: TestClient, technician: User, db: Session) -> None:
    record = _bench(db)
    login(client, "tech")
    token = csrf_from(client.get(f"/benches/{record.id}").text)
    _act(client, record.id, token, "read_compass")
    _act(client, record.id, token, "tap_barrel", direction="cw")
    response = client.get(f"/benches/{record.id}/events.csv")
    assert response.status_code == 200
    assert response.headers["content-type"].startswith("text/csv")
    assert f"bench-{record.id}-events.csv" in response.headers["content-disposition"]
    rows = list(csv.DictReader(io.StringIO(response.text)))
    assert [r["action"] for r in rows] == ["read_compass", "tap_barrel"]
    assert rows[1]["user"] == "tech" and json.loads(rows[1]["params"]) == {"direction": "cw"}
    assert f'href="/benches/{record.id}/events.csv"' in client.get(f"/benches/{record.id}").text


def test_bench_routes_need_login(client: TestClient, db: Session) -> None:
    record = _bench(db)
    for path in ("", "/events.csv", "/truth", "/strip-chart"):
        response = client.get(f"/benches/{record.id}{path}")
        assert response.status_code == 303
        assert response.headers["location"].startswith("/login")


# --- helpers ---------------------------------------------------------------------------------


def test_format_hms() -> None:
    assert format_hms(0) == "0:00:00"
    assert format_hms(3725.4) == "1:02:05"
    assert format_hms(172800) == "48:00:00"


def test_grade_limits() -> None:
    truth = {
        "accel_bias_g": {"north": 5e-6, "east": -2e-5, "vertical": None},
        "gyro_drift_deg_per_h": {"north": 0.019, "east": 0.021, "azimuth": -0.029},
        "table_azimuth_misalignment_arcmin": 0.75,
        "table_level_error_arcsec": {"north_south": 12.0, "east_west": -31.0},
    }
    verdicts = [(g.quantity, pytest.approx(g.limit), g.verdict) for g in grade(truth)]
    assert verdicts == [
        ("North accelerometer bias", 1e-5, "pass"),
        ("East accelerometer bias", 1e-5, "fail"),
        ("Vertical accelerometer bias", 1e-5, "not_measurable"),
        ("North gyro drift", 0.02, "pass"),
        ("East gyro drift", 0.02, "fail"),
        ("Azimuth gyro drift", 0.03, "pass"),
        ("Table azimuth misalignment", 0.5, "fail"),
        ("Table azimuth misalignment", 1.0, "pass"),
        ("Table level N/S", 30.0, "pass"),
        ("Table level E/W", 30.0, "fail"),
    ]


def test_drawing_screws_and_plate_tilt() -> None:
    r = SCREW_RADIUS_IN
    flat = table_drawing({}, False)
    for sc in flat["screws"]:  # every screw on the leveling-screw circle, screw 1 at north
        assert math.hypot(sc["x"], sc["y"]) == pytest.approx(r)
    assert (flat["screws"][0]["x"], flat["screws"][0]["y"]) == pytest.approx((0.0, -r))
    # seen from the 90° side at barrel 0, screws 2 and 3 stand one behind the other
    assert [sc["side_label"] for sc in flat["screws"]] == ["1", "2, 3", ""]
    # equal turns lift the plate without tilting it
    even = table_drawing({"leveling_screw_turns": {"1": 2.0, "2": 2.0, "3": 2.0}}, False)
    h = 2.0 * 0.5 / 25.4 * SCREW_EXAGGERATION  # 0.5 mm per turn, drawn exaggerated
    assert even["plate_tilt_deg"] == pytest.approx(0.0, abs=1e-12)
    assert even["plate_lift"] == pytest.approx(h)
    # screw 1 alone: the plate tilts about the line through screws 2 and 3, 1.5 r away
    one = {"1": 1.0, "2": 0.0, "3": 0.0}
    tilt = math.degrees(math.atan(h / 2 / (1.5 * r)))
    north = table_drawing({"leveling_screw_turns": one}, True)
    assert north["plate_tilt_deg"] == pytest.approx(tilt)
    south = table_drawing({"leveling_screw_turns": one, "barrel_scale_deg": 180.0}, True)
    assert south["plate_tilt_deg"] == pytest.approx(-tilt)
    east = table_drawing({"leveling_screw_turns": one, "barrel_scale_deg": 90.0}, True)
    assert east["plate_tilt_deg"] == pytest.approx(0.0, abs=1e-12)  # screw 1 on the view line
    # a tilted platen is foreshortened from above, pivoting at its 0° edge
    tilted = table_drawing({"tilt_deg": 60.0}, False)
    assert tilted["cos_tilt"] == pytest.approx(0.5)
    assert tilted["platen_shift"] == pytest.approx(-tilted["platen_r"] / 2)


# --- one grade behind the page and the API ----------------------------------------------------


def _page_grade(text: str) -> list[tuple[str, str, str, str]]:
    rows = re.findall(
        r'<tr class="grade-row" data-verdict="([a-z_]+)">\s*<td>(.*?)</td>\s*'
        r'<td class="num">(.*?)</td>\s*<td class="num">(.*?)</td>',
        text,
        re.S,
    )
    return [
        (html.unescape(q), verdict, html.unescape(v), html.unescape(lim))
        for verdict, q, v, lim in rows
    ]


def test_page_grade_equals_api_grade(client: TestClient, supervisor: User, db: Session) -> None:
    record = _bench(db)
    for action, params in (
        ("mount_platform", {"model": "LN-12", "serial": _serial()}),
        ("align", {"duration_s": 3600}),
        ("navigate", {}),
    ):
        svc.act(db, record.id, action=action, params=params, actor="super")
    login(client, "super")
    page = _page_grade(client.get(f"/benches/{record.id}").text)
    api = client.get(f"/api/v1/benches/{record.id}/truth", headers=bearer(db, supervisor)).json()
    assert len(page) == len(api["grade"]) == 10
    digits = {"g": None, "°/h": 5e-5, "′": 5e-3, "″": 5e-3}
    for (quantity, verdict, value, limit), row in zip(page, api["grade"], strict=True):
        assert (quantity, verdict) == (row["quantity"], row["verdict"])
        assert verdict in ("pass", "fail")
        shown = float(value.removesuffix(row["unit"]).strip())
        tol = digits[row["unit"]]
        assert shown == pytest.approx(row["value"], rel=6e-3 if tol is None else 0, abs=tol or 0)
        assert float(limit.removeprefix("±").removesuffix(row["unit"]).strip()) == pytest.approx(
            row["limit"]
        )
    # the truth the grade is computed from is the API's own (every truth field kept)
    assert set(svc.truth(db, record)) | {"grade"} == set(api)
    tech = client.get(f"/api/v1/benches/{record.id}/truth", headers=bearer(db, _tech(db)))
    assert tech.status_code == 403


def _tech(db: Session) -> User:
    from tests.conftest import make_user

    return make_user(db, "tech2")


# --- page costs do not grow with history -------------------------------------------------------


@contextmanager
def _statements(engine: Engine) -> Iterator[list[str]]:
    seen: list[str] = []

    def before(*args: Any) -> None:
        seen.append(args[2])

    event.listen(engine, "before_cursor_execute", before)
    try:
        yield seen
    finally:
        event.remove(engine, "before_cursor_execute", before)


def _grow(db: Session, bench_id: int, until: int) -> None:
    record = db.get(BenchRecord, bench_id)
    assert record is not None
    if record.last_sequence == 0:
        svc.act(
            db,
            bench_id,
            action="mount_platform",
            params={"model": "LN-12", "serial": _serial(record.seed)},
            actor="t",
        )
    cycle = ("read_compass", "read_synchros", "tap_barrel", "rotate_barrel")
    params: dict[str, dict[str, Any]] = {
        "tap_barrel": {"direction": "cw"},
        "rotate_barrel": {"degrees": 1},
    }
    while db.get(BenchRecord, bench_id).last_sequence < until:  # type: ignore[union-attr]
        n = db.get(BenchRecord, bench_id).last_sequence  # type: ignore[union-attr]
        action = cycle[n % len(cycle)]
        svc.act(db, bench_id, action=action, params=params.get(action, {}), actor="t")


@dataclass
class _Cost:
    statements: int
    events_loaded: int


def _page_cost(client: TestClient, db: Session, engine: Engine, path: str) -> _Cost:
    """SQL statements of one GET, and event rows it loads (a warm state cache, as in use; the
    page rendered anew, not answered from the render cache)."""
    from app.web import page_cache

    client.get(path)
    page_cache.pages.clear()
    db.expunge_all()  # rows the test wrote are loaded again, and counted, when a page reads them
    loaded: list[object] = []

    def on_load(target: object, _context: object) -> None:
        loaded.append(target)

    event.listen(BenchEvent, "load", on_load)
    try:
        with _statements(engine) as seen:
            response = client.get(path)
    finally:
        event.remove(BenchEvent, "load", on_load)
    assert response.status_code == 200
    return _Cost(len(seen), len(loaded))


def test_bench_page_cost_does_not_grow_with_events(
    client: TestClient,
    supervisor: User,
    db: Session,
    engine: Engine,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from app.web.benches import routes

    monkeypatch.setattr(routes, "LOG_ROWS", 4)
    svc.state_cache.clear()  # bench ids recur across rolled-back tests: no stale entry
    record = _bench(db)
    login(client, "super")
    _grow(db, record.id, 5)
    few = _page_cost(client, db, engine, f"/benches/{record.id}")
    assert few.statements > 3  # the listener sees the page's statements
    _grow(db, record.id, 60)
    many = _page_cost(client, db, engine, f"/benches/{record.id}")
    assert many.statements == few.statements
    # the 4 log rows and at most one event per instrument and the strip chart, not all 60
    assert many.events_loaded <= 4 + len(INSTRUMENT_ACTIONS) + 1
    assert many.events_loaded == few.events_loaded
    page = client.get(f"/benches/{record.id}").text
    assert 'Sequence</span> <strong id="bench-sequence">60<' in page
    assert "showing the 4 newest of 60 events" in page


def test_log_shows_newest_rows_and_the_total(
    client: TestClient, technician: User, db: Session, monkeypatch: pytest.MonkeyPatch
) -> None:
    from app.web.benches import routes

    monkeypatch.setattr(routes, "LOG_ROWS", 4)
    record = _bench(db)
    _grow(db, record.id, 9)
    login(client, "tech")
    page = client.get(f"/benches/{record.id}").text
    log = page[page.index('class="event-log"') :]
    shown = [int(n) for n in re.findall(r'<tr>\s*<td class="num">(\d+)</td>', log)]
    assert shown == [9, 8, 7, 6]
    assert "showing the 4 newest of 9 events" in page
    assert f'href="/benches/{record.id}/events.csv"' in page


def test_list_page_queries_do_not_grow_with_benches(
    client: TestClient, technician: User, db: Session, engine: Engine
) -> None:
    login(client, "tech")
    for i in range(2):
        _grow(db, _bench(db, name=f"B{i}", seed=i).id, 3)
    few = _page_cost(client, db, engine, "/benches")
    for i in range(2, 8):
        _grow(db, _bench(db, name=f"B{i}", seed=i).id, 3 + i)
    many = _page_cost(client, db, engine, "/benches")
    assert many.statements == few.statements
    # one mount event per bench (each has only mounted), not every event of every bench
    assert (few.events_loaded, many.events_loaded) == (2, 8)


def test_list_page_shows_the_mounted_platform_as_replayed(
    client: TestClient, technician: User, db: Session
) -> None:
    mounted, unmounted, bare = _bench(db, "M", 1), _bench(db, "U", 2), _bench(db, "N", 3)
    for bench_id, steps in (
        (
            mounted.id,
            (
                ("mount_platform", {"model": "LN-12", "serial": _serial(1)}),
                ("align", {"duration_s": 600}),
                ("read_compass", {}),
            ),
        ),
        (
            unmounted.id,
            (
                ("mount_platform", {"model": "LN-12", "serial": _serial(2)}),
                ("unmount_platform", {}),
                ("read_compass", {}),
            ),
        ),
    ):
        for action, params in steps:
            svc.act(db, bench_id, action=action, params=params, actor="t")
    login(client, "tech")
    page = client.get("/benches").text
    cells = dict(
        re.findall(
            r'<a href="/benches/(\d+)">.*?</a>.*?<td>(.*?)</td>\s*<td>[^<]*</td>\s*</tr>',
            page,
            re.S,
        )
    )
    for record in (mounted, unmounted, bare):
        state = svc.load(db, db.get(BenchRecord, record.id)).bench.public_state()  # type: ignore[arg-type]
        platform = state["platform"]
        cell = cells[str(record.id)]
        if platform is None:
            assert "none" in cell and "12-" not in cell, cell
        else:
            assert f"{platform['model']} {platform['serial']}" in cell
            assert f"mode-{platform['mode']}" in cell and platform["mode"] == "align"


# --- controls refreshed with the live region ----------------------------------------------------


def test_state_prefilled_inputs_refresh_out_of_band(
    client: TestClient, technician: User, db: Session
) -> None:
    record = _bench(db)
    login(client, "tech")
    page = client.get(f"/benches/{record.id}").text
    select = re.search(r'<select id="mount_platform-serial"[^>]*>(.*?)</select>', page, re.S)
    assert select, "the mount form chooses a serial from the shelf"
    shelf = [u["serial"] for u in Bench.new(BenchConfig(latitude_deg=40.0, seed=11)).shelf()]
    assert re.findall(r'<option value="([^"]+)"', select.group(1)) == shelf
    token = csrf_from(page)
    mount = _act(client, record.id, token, "mount_platform", model="LN-12", serial=shelf[1])
    oob = re.search(
        r'<select id="mount_platform-serial"[^>]*hx-swap-oob="true">(.*?)</select>',
        mount.text,
        re.S,
    )
    assert oob, "the select is refreshed out of band"
    assert re.findall(r'<option value="([^"]+)"', oob.group(1)) == [shelf[0], *shelf[2:]]
    assert (
        f'<tr data-serial="{shelf[1]}"><td>{shelf[1]}</td><td>LN-12</td><td><strong>mounted'
        in mount.text
    )
    moved = _act(client, record.id, token, "set_table", azimuth_deg="12.5", tilt_deg="30")
    assert moved.status_code == 200
    later = _act(client, record.id, token, "read_compass").text  # any action refreshes them
    for text in (moved.text, later):
        for name, value in (("azimuth_deg", "12.5"), ("tilt_deg", "30")):
            tag = re.search(rf'<input id="set_table-{name}"[^>]*>', text)
            assert (
                tag and 'hx-swap-oob="true"' in tag.group(0) and f'value="{value}"' in tag.group(0)
            )
