"""The bench page after a trainee's findings: readings labelled in words with the unit in the
value, number inputs that take what the API takes, the current mode preselected, results that
name their unit (and say when it is no longer mounted), the gyro drift test's strip chart,
hints that say what a test presupposes, refusals in the controls' words, the whole strip chart
shown at once, and a synchro display that says its senses and goes blank when unmounted."""

from __future__ import annotations

import html
import json
import re

from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import User
from app.schemas.benches import BenchCreate
from app.services import benches as svc
from app.sim import ACTIONS
from app.web.benches.controls import action_title, page_message
from app.web.benches.formatting import format_value, key_readings, reading_label
from tests.conftest import csrf_from, login

HX = {"HX-Request": "true"}


def _bench(db: Session, seed: int = 21) -> int:
    record = svc.create_bench(
        db, BenchCreate(name="Trainee", latitude_deg=40.0, seed=seed), actor="tech"
    )
    return record.id


def _act(client: TestClient, bench_id: int, token: str, action: str, **params: object) -> str:
    data = {"action": action, "csrf_token": token, **{k: str(v) for k, v in params.items()}}
    response = client.post(f"/benches/{bench_id}/actions", data=data, headers=HX)
    assert response.status_code == 200, response.text
    return response.text


def _shelf(client: TestClient, bench_id: int) -> list[str]:
    page = client.get(f"/benches/{bench_id}").text
    return re.findall(r'<tr data-serial="([^"]+)">', page)


def _section(page: str, heading_id: str) -> str:
    start = page.index(f'id="{heading_id}"')
    return page[start : page.index("</section>", start)]


# --- 1: labels ----------------------------------------------------------------------------------


def test_reading_labels_are_words_and_values_carry_the_unit() -> None:
    readings = {
        "duration_s": 600.0,
        "aligned_time_s": 610.0,
        "time_in_align_s": 610.0,
        "ready_after_s": 6978.0,
        "slope_v_per_s": -2.2e-6,
        "drift_estimate_deg_per_h": 0.0931,
        "drift_estimate_std_error_deg_per_h": 2.3e-5,
        "drift_wander_std_error_deg_per_h": 0.026,
        "slope_std_error_v_per_s": 5.5e-10,
        "accel_g": 1.0000889,
        "turns": -0.274,
        "knob_turns": -1.617,
        "readout_device": "synchro_bridge",
        "samples": {"time_s": [0.0], "volts": [0.0]},
    }
    shown = dict(key_readings(readings))
    for label in ("Duration", "Aligned for", "Time in align", "Ready after", "Slope"):
        assert label in shown, label
    assert shown["Drift estimate"] == format_value("drift_estimate_deg_per_h", 0.0931)
    assert shown["Drift estimate"].endswith("°/h")
    assert shown["Duration"] == "0:10:00" and shown["Ready after"] == "1:56:18"
    assert shown["Acceleration"].endswith(" g")
    assert shown["Turned by"] == "-0.274 turn" and shown["Knob at"] == "-1.617 turn"
    assert shown["Readout device"] == "synchro bridge"  # a choice in words
    # no key spelled as a key, no unit suffix in a label, no samples
    for label in shown:
        assert "_" not in label and not re.search(r"\b(s|deg per h|v per s|g)$", label), label
    assert "Samples" not in shown
    # standard errors and spreads are magnitudes: no sign
    for key in ("drift_estimate_std_error_deg_per_h", "drift_wander_std_error_deg_per_h"):
        value = shown[reading_label(key)]
        assert not value.startswith(("+", "-", "−")), value
        assert value.endswith("°/h")
    assert not shown[reading_label("slope_std_error_v_per_s")].startswith("+")
    # a signed reading keeps its sign
    assert format_value("azimuth_arcmin", 1.5).startswith("+")


def test_log_and_feedback_use_the_labels(client: TestClient, technician: User, db: Session) -> None:
    bench_id = _bench(db)
    login(client, "tech")
    token = csrf_from(client.get(f"/benches/{bench_id}").text)
    serial = _shelf(client, bench_id)[0]
    text = _act(client, bench_id, token, "mount_platform", model="LN-12", serial=serial)
    text = _act(client, bench_id, token, "set_mode", mode="align", expected_sequence=1)
    text = _act(client, bench_id, token, "align", duration_s=600)
    feedback = html.unescape(text[text.index('id="fb-align"') :])
    assert "<dt>Time in align</dt>" in feedback and "<dt>Ready after</dt>" in feedback
    assert "time in align s" not in feedback and "ready after s" not in feedback
    log = html.unescape(_section(client.get(f"/benches/{bench_id}").text, "h-log"))
    assert "<dt>Duration</dt><dd>0:10:00</dd>" in log  # the align's parameter in the log
    assert "duration_s" not in log and "duration s" not in log


# --- 2, 3: inputs -------------------------------------------------------------------------------


def test_number_inputs_take_any_step_and_mode_is_preselected(
    client: TestClient, technician: User, db: Session
) -> None:
    bench_id = _bench(db)
    login(client, "tech")
    page = client.get(f"/benches/{bench_id}").text
    numbers = re.findall(r'<input id="[^"]+" name="[^"]+" type="number"[^>]*>', page, re.S)
    assert numbers and all('step="any"' in n for n in numbers)
    # the API accepts −0.274 turn, and so does the form
    token = csrf_from(page)
    serial = _shelf(client, bench_id)[0]
    _act(client, bench_id, token, "mount_platform", model="LN-12", serial=serial)
    text = _act(client, bench_id, token, "adjust_bias_pot", axis="north", turns="-0.274")
    assert "-0.274 turn" in text

    def selected_mode(fragment: str) -> str:
        select = re.search(r'<select id="set_mode-mode".*?</select>', fragment, re.S)
        assert select
        chosen = re.findall(r'<option value="([^"]+)" selected>', select.group(0))
        assert len(chosen) == 1
        return chosen[0]

    assert selected_mode(client.get(f"/benches/{bench_id}").text) == "caged"  # after mounting
    response = _act(client, bench_id, token, "set_mode", mode="align")
    assert selected_mode(response) == "align"  # refreshed out of band with the action
    assert 'id="set_mode-mode" name="mode"' in response and 'hx-swap-oob="true"' in response
    assert selected_mode(client.get(f"/benches/{bench_id}").text) == "align"


# --- 4: the unit of each result, the gyro drift test's chart ---------------------------------


def test_results_name_their_unit_and_a_previous_unit_is_marked(
    client: TestClient, technician: User, db: Session
) -> None:
    bench_id = _bench(db)
    login(client, "tech")
    token = csrf_from(client.get(f"/benches/{bench_id}").text)
    first, second = _shelf(client, bench_id)[:2]
    _act(client, bench_id, token, "mount_platform", model="LN-12", serial=first)
    _act(client, bench_id, token, "accel_scale_factor_test", tilt_deg=30, azimuth_deg=0)
    _act(client, bench_id, token, "set_table", tilt_deg=0, azimuth_deg=0)
    _act(client, bench_id, token, "set_mode", mode="align")
    _act(client, bench_id, token, "align", duration_s=3600)
    _act(client, bench_id, token, "navigate")
    _act(client, bench_id, token, "read_synchros")
    _act(client, bench_id, token, "gyro_drift_test", gyro="north", duration_s=300)
    events = svc.events_public(db, bench_id)
    test_seq = next(e.sequence for e in events if e.action == "gyro_drift_test")
    page = client.get(f"/benches/{bench_id}").text
    card = _section(page, "h-acceptance")
    assert f"on LN-12 {first}" in card and "Previous unit" not in card
    # the gyro drift test is charted, and the log and the card link to its chart
    chart = _section(page, "h-strip")
    assert f"Gyro drift test #{test_seq}</strong> on LN-12 {first}" in chart
    spec = json.loads(re.search(r'type="application/json">(.*?)</script>', chart, re.S).group(1))
    samples = next(e for e in events if e.sequence == test_seq).readings["samples"]
    assert spec["time_s"] == samples["time_s"] and len(spec["millivolts"]) == len(samples["volts"])
    assert f"strip-chart?sequence={test_seq}" in card
    assert f"strip-chart?sequence={test_seq}" in _section(page, "h-log")
    fragment = client.get(f"/benches/{bench_id}/strip-chart?sequence={test_seq}", headers=HX)
    assert fragment.status_code == 200 and f"Gyro drift test #{test_seq}" in fragment.text

    # swap units: every result of the first is marked as the previous unit's
    _act(client, bench_id, token, "unmount_platform")
    unmounted = client.get(f"/benches/{bench_id}").text
    synchros = unmounted[unmounted.index("Synchro readout") :]
    synchros = synchros[: synchros.index("Spirit level")]
    assert 'id="synchros-blank"' in synchros and "No unit mounted" in synchros
    last = next(e for e in reversed(events) if e.action == "read_synchros").readings
    assert f"{last['azimuth_arcmin']:+.2f}′" not in synchros  # blank, not the old reading
    _act(client, bench_id, token, "mount_platform", model="LN-12", serial=second)
    page = client.get(f"/benches/{bench_id}").text
    card = _section(page, "h-acceptance")
    assert card.count(f'data-previous-unit="{first}"') == 2  # the scale factor and drift tests
    assert f"taken on LN-12 {first}" in card and "not the unit mounted now" in card
    assert f'data-previous-unit="{first}"' in _section(page, "h-strip")
    assert f'data-previous-unit="{first}"' in _section(page, "h-instruments")
    assert f'data-previous-unit="{second}"' not in page


# --- 5, 6: hints and refusals ------------------------------------------------------------------


def test_hints_say_what_the_tests_presuppose(
    client: TestClient, technician: User, db: Session
) -> None:
    bench_id = _bench(db)
    login(client, "tech")
    page = client.get(f"/benches/{bench_id}").text
    hints = re.findall(r'<p class="muted">Not run yet:(.*?)</p>', _section(page, "h-acceptance"))
    assert len(hints) == 4
    assert all("level the table and align it to north first" in h for h in hints)
    form = page[page.index('id="form-read_spirit_level"') :]
    form = form[: form.index("</form>")]
    assert "unmount the platform first" in form
    # the rule the hint states is the handler's: mounted, the spirit level is refused
    token = csrf_from(page)
    serial = _shelf(client, bench_id)[0]
    _act(client, bench_id, token, "mount_platform", model="LN-12", serial=serial)
    refused = client.post(
        f"/benches/{bench_id}/actions",
        data={"action": "read_spirit_level", "csrf_token": token, "azimuth_deg": "0"},
        headers=HX,
    )
    assert refused.status_code == 409
    assert "“Unmount platform” first" in html.unescape(refused.text)


def test_refusals_name_the_controls() -> None:
    assert page_message("align needs a platform: mount_platform first") == (
        "“Align” needs a platform: “Mount platform” first"
    )
    for name in ACTIONS:  # every action name becomes its control's title
        assert page_message(f"x {name} y") == f"x “{action_title(name)}” y"
    assert page_message("set_table_x is no action") == "set_table_x is no action"  # whole words
