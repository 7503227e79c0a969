"""Procedure runs through the API (API.md "Procedures"): a whole run on the simulated bench,
a run from typed values, conflicts between two writers, sign-offs, the grade, listings, and the
clear 4xx of bad requests — on SQLite and PostgreSQL."""

from __future__ import annotations

from typing import Any

import pytest
from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import User
from app.procedures.catalog import PROCEDURES
from tests.conftest import PASSWORD, bearer

BENCH = {"name": "Runs bench", "latitude_deg": 40.0, "seed": 2, "shelf_size": 4}


@pytest.fixture
def tech(db: Session, technician: User) -> dict[str, str]:
    return bearer(db, technician)


@pytest.fixture
def sup(db: Session, supervisor: User) -> dict[str, str]:
    return bearer(db, supervisor)


@pytest.fixture
def bench(client: TestClient, sup: dict[str, str]) -> dict[str, Any]:
    r = client.post("/api/v1/benches", json=BENCH, headers=sup)
    assert r.status_code == 201, r.text
    bench_id = int(r.json()["id"])
    shelf = client.get(f"/api/v1/benches/{bench_id}/shelf", headers=sup).json()["data"]
    good = next(u for u in shelf if not u.get("faults"))
    return {"id": bench_id, "serial": good["serial"], "model": good["model"]}


def _post(client: TestClient, path: str, headers: dict[str, str], **body: Any) -> Any:
    return client.post(f"/api/v1{path}", json=body, headers=headers)


def _act(
    client: TestClient, run: dict[str, Any], h: dict[str, str], action: str, **params: Any
) -> dict[str, Any]:
    r = _post(client, f"/runs/{run['id']}/actions", h, action=action, params=params)
    assert r.status_code == 200, r.text
    return dict(r.json()["run"])


def test_procedures_listed_with_steps(client: TestClient, tech: dict[str, str]) -> None:
    r = client.get("/api/v1/procedures", headers=tech)
    assert r.status_code == 200
    names = [p["name"] for p in r.json()["data"]]
    assert names == list(PROCEDURES)
    first = r.json()["data"][0]
    assert {"name", "title", "steps"} <= first.keys() and first["steps"][0].keys() == {
        "key",
        "title",
    }
    detail = client.get("/api/v1/procedures/table_leveling", headers=tech).json()
    level = detail["step_details"][1]
    assert level["measurements"][0]["unit"] == "div" and level["repeat_until_pass"] is True
    assert client.get("/api/v1/procedures/nope", headers=tech).status_code == 404


def test_bias_nulling_run_on_the_simulated_bench(
    client: TestClient, tech: dict[str, str], sup: dict[str, str], bench: dict[str, Any]
) -> None:
    r = _post(
        client,
        "/runs",
        tech,
        procedure="accelerometer_bias_nulling",
        bench_id=bench["id"],
        platform_serial=bench["serial"],
    )
    assert r.status_code == 201, r.text
    run = r.json()
    assert run["status"] == "in_progress" and run["current_step"] == "manual_gimbals"
    assert run["platform_model"] == bench["model"]
    assert "Manual gimbals" in run["next"]
    run = _act(client, run, tech, "mount_platform", model=bench["model"], serial=bench["serial"])
    run = _act(client, run, tech, "set_mode", mode="manual")
    r = _post(
        client,
        f"/runs/{run['id']}/decisions",
        tech,
        step="manual_gimbals",
        expected_sequence=run["sequence"],
    )
    assert r.status_code == 201, r.text
    run = r.json()
    turned = 0
    for _ in range(30):
        if run["status"] != "in_progress":
            break
        step = run["current_step"]
        axis = step.removeprefix("null_")
        if axis == "east":  # both of a pair at once: one reading each, in order
            r = _post(client, f"/runs/{run['id']}/bench-readings", tech, step=step)
            assert r.status_code == 201, r.text
            run = r.json()
            again = _post(client, f"/runs/{run['id']}/bench-readings", tech, step=step)
            assert again.status_code == 422  # nothing left to take
        for orientation in ("up", "down") if axis != "east" else ():
            r = _post(
                client,
                f"/runs/{run['id']}/measurements",
                tech,
                step=step,
                name=f"{axis}_{orientation}_g",
                source="simulated",
                expected_sequence=run["sequence"],
            )
            assert r.status_code == 201, r.text
            run = r.json()
        measured = run["steps"][[s["key"] for s in run["steps"]].index(step)]["measurements"]
        assert {m["source"] for m in measured} == {"simulated"}
        assert all(m["bench_sequence"] for m in measured)
        assert run["live"] is not None and run["live"]["figures"][0]["unit"] == "µg"
        r = _post(
            client,
            f"/runs/{run['id']}/decisions",
            tech,
            step=step,
            expected_sequence=run["sequence"],
        )
        assert r.status_code == 201, r.text
        run = r.json()
        attempt = run["steps"][[s["key"] for s in run["steps"]].index(step)]["attempts"][-1]
        if attempt["verdict"] == "fail":
            assert attempt["outcome"] == "repeat"
            suggestion = attempt["analysis"]["suggestions"][0]
            run = _act(client, run, tech, suggestion["action"], **suggestion["params"])
            turned += 1
    assert run["status"] == "completed" and run["verdict"] == "pass", run["next"]
    assert turned >= 1  # the north axis of seed 2 is 26 µg off: it needed a turn

    # the trainer's grade agrees with the hidden truth; a technician may not see it
    assert client.get(f"/api/v1/runs/{run['id']}/grade", headers=tech).status_code == 403
    grade = client.get(f"/api/v1/runs/{run['id']}/grade", headers=sup).json()
    assert grade["grade"] == "A", grade
    assert {i["item"] for i in grade["items"]} >= {"North accelerometer bias"}

    # sign-offs: performed by the technician (password again), reviewed by another, a supervisor
    bad = _post(client, f"/runs/{run['id']}/signoffs", tech, meaning="performed", password="wrong")
    assert bad.status_code == 422 and "password" in bad.text
    early = _post(client, f"/runs/{run['id']}/signoffs", sup, meaning="reviewed", password=PASSWORD)
    assert early.status_code == 409
    signed = _post(
        client, f"/runs/{run['id']}/signoffs", tech, meaning="performed", password=PASSWORD
    )
    assert signed.status_code == 201, signed.text
    assert signed.json()["content_sha256"] == run["content_sha256"]
    waiting = client.get(f"/api/v1/runs/{run['id']}", headers=tech).json()
    assert waiting["next"].startswith("Signed as performed. A supervisor")  # not "nothing more"
    assert (
        _post(
            client, f"/runs/{run['id']}/signoffs", tech, meaning="reviewed", password=PASSWORD
        ).status_code
        == 403
    )
    reviewed = _post(
        client, f"/runs/{run['id']}/signoffs", sup, meaning="reviewed", password=PASSWORD
    )
    assert reviewed.status_code == 201
    final = client.get(f"/api/v1/runs/{run['id']}", headers=tech).json()
    assert final["status"] == "signed" and [s["meaning"] for s in final["signoffs"]] == [
        "performed",
        "reviewed",
    ]
    # a signed run never changes; a correction is a new linked run
    r = _post(client, f"/runs/{run['id']}/abort", tech, reason="oops")
    assert r.status_code == 409
    r = _post(client, f"/runs/{run['id']}/corrections", sup, reason="north pair misread")
    assert r.status_code == 201 and r.json()["corrects_id"] == run["id"]
    assert (
        client.get(f"/api/v1/runs/{run['id']}", headers=tech).json()["corrected_by"]
        == r.json()["id"]
    )

    listed = client.get(f"/api/v1/runs?bench_id={bench['id']}&status=signed", headers=tech).json()
    assert [x["id"] for x in listed["data"]] == [run["id"]]
    listed = client.get(f"/api/v1/runs?bench_id={bench['id']}&status=in_progress", headers=tech)
    assert [x["id"] for x in listed.json()["data"]] == [r.json()["id"]]


def test_leveling_from_typed_values_and_two_writers(
    client: TestClient, tech: dict[str, str], sup: dict[str, str], bench: dict[str, Any]
) -> None:
    run = _post(client, "/runs", tech, procedure="table_leveling", bench_id=bench["id"]).json()
    seq = run["sequence"]
    r = _post(
        client, f"/runs/{run['id']}/decisions", tech, step="clear_platen", expected_sequence=seq
    )
    assert r.status_code == 201
    # the second technician, who read the run before, is told and stores nothing
    stale = _post(
        client, f"/runs/{run['id']}/decisions", sup, step="clear_platen", expected_sequence=seq
    )
    assert stale.status_code == 409 and "reload" in stale.json()["detail"]
    run = r.json()
    assert run["sequence"] == 1 and run["current_step"] == "level"
    out_of_range = _post(
        client,
        f"/runs/{run['id']}/measurements",
        tech,
        step="level",
        name="level_0_div",
        source="entered",
        value=500.0,
    )
    assert out_of_range.status_code == 422 and "level_0_div" in out_of_range.text
    # first attempt: (2.0 − (−1.0))/2 × 5″ = 7.5″ along 0°, 0.5″ along 90°: 7.52″ > 7.15″
    for az, value in ((0, 2.0), (90, 0.6), (180, -1.0), (270, 0.4)):
        r = _post(
            client,
            f"/runs/{run['id']}/measurements",
            tech,
            step="level",
            name=f"level_{az}_div",
            source="entered",
            value=value,
        )
        assert r.status_code == 201, r.text
    run = r.json()
    tilt = run["live"]["figures"][0]
    assert tilt["unit"] == "″" and tilt["value"] == pytest.approx(7.5166, abs=1e-3)
    assert tilt["high"] == pytest.approx(7.1459, abs=1e-3) and tilt["verdict"] == "fail"
    assert run["live"]["suggestions"] and "screw" in run["next"]
    run = _post(client, f"/runs/{run['id']}/decisions", tech, step="level").json()
    assert run["current_step"] == "level" and run["current_attempt"] == 2
    # the next thing to do is the turn the failed attempt asked for, then the readings again
    assert run["next"].startswith("Step “Read, turn the screws, repeat”: first turn leveling screw")
    assert "then take attempt 2's readings" in run["next"]
    # second attempt, after the turns: 4.0″ and 0.5″, within the limit
    for az, value in ((0, 1.0), (90, 0.5), (180, -0.6), (270, 0.3)):
        r = _post(
            client,
            f"/runs/{run['id']}/measurements",
            tech,
            step="level",
            name=f"level_{az}_div",
            source="entered",
            value=value,
        )
    run = _post(client, f"/runs/{run['id']}/decisions", tech, step="level").json()
    assert run["status"] == "completed" and run["verdict"] == "pass"
    level = run["steps"][1]
    assert [a["verdict"] for a in level["attempts"]] == ["fail", "pass"]
    assert {m["source"] for m in level["measurements"]} == {"entered"}


@pytest.mark.parametrize(
    "body, field",
    [
        ({"procedure": "nope", "bench_id": 1}, "procedure"),
        ({"procedure": "table_leveling", "bench_id": 2**31}, "bench_id"),
        ({"procedure": "accelerometer_bias_nulling", "bench_id": 1}, "platform_serial"),
    ],
)
def test_bad_starts_name_their_field(
    client: TestClient,
    tech: dict[str, str],
    bench: dict[str, Any],
    body: dict[str, Any],
    field: str,
) -> None:
    body = {**body, "bench_id": bench["id"] if body["bench_id"] == 1 else body["bench_id"]}
    r = _post(client, "/runs", tech, **body)
    assert r.status_code == 422 and field in r.text, r.text


def test_wrong_step_and_unknown_run(
    client: TestClient, tech: dict[str, str], bench: dict[str, Any]
) -> None:
    run = _post(client, "/runs", tech, procedure="table_leveling", bench_id=bench["id"]).json()
    r = _post(client, f"/runs/{run['id']}/decisions", tech, step="level")
    assert r.status_code == 422 and "clear_platen" in r.text
    r = _post(client, f"/runs/{run['id']}/actions", tech, action="align", params={"duration_s": 60})
    assert r.status_code == 422 and "unmount_platform" in r.text
    assert client.get("/api/v1/runs/999999", headers=tech).status_code == 404
    r = _post(client, f"/runs/{run['id']}/abort", tech, reason="wrong bench")
    assert r.status_code == 200 and r.json()["status"] == "aborted"
    r = _post(client, f"/runs/{run['id']}/decisions", tech, step="clear_platen")
    assert r.status_code == 409
