"""The running-average realignment in a real browser (thesis VIII): a table knocked off north
since its installation, the gyrocompass results of the shelf's platforms in the logbook (each
measured on the simulated bench: aligned, synchros read, posted through the API as another tool
would), the logbook recommends a realignment, and a supervisor follows it step by step through
the pages from the logbook's button: the barrel turned by the mean, the table confirmed on
north, the realignment recorded — a new epoch, and the table's true error within the interval
the run stated. Screenshots: test-artifacts/realignment/*.png."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from sqlalchemy.orm import Session

from app.db.session import make_engine
from app.db.users import get_user_by_username
from app.services.accounts import issue_token
from tests.browser._procedure_pages import (
    LiveServer,
    control,
    current_step,
    do_step,
    login,
    next_text,
)

pytestmark = pytest.mark.browser


@pytest.fixture
def server(tmp_path: Path) -> Iterator[LiveServer]:
    s = LiveServer(tmp_path / "realign.db", tmp_path / "var")
    s.start()
    s.add_users("super")
    yield s
    s.stop()


def _api(server: LiveServer) -> httpx.Client:
    engine = make_engine(server.db_url)
    try:
        with Session(engine) as session:
            user = get_user_by_username(session, "super")
            assert user is not None
            token = issue_token(session, user, label="results").token
            session.commit()
    finally:
        engine.dispose()
    return httpx.Client(
        base_url=server.url + "/api/v1", headers={"Authorization": f"Bearer {token}"}, timeout=60
    )


def _act(api: httpx.Client, bench_id: int, action: str, **params: Any) -> dict[str, Any]:
    r = api.post(f"/benches/{bench_id}/actions", json={"action": action, **params})
    assert r.status_code == 200, r.text
    return dict(r.json()["readings"])


def _truth_azimuth(api: httpx.Client, bench_id: int) -> float:
    return float(api.get(f"/benches/{bench_id}/truth").json()["table_azimuth_misalignment_arcmin"])


def test_realignment_by_the_running_average(page, server: LiveServer, artifacts: Path) -> None:  # type: ignore[no-untyped-def]
    folder = artifacts / "realignment"
    folder.mkdir(exist_ok=True)

    def shot(name: str) -> None:
        page.screenshot(path=str(folder / f"{name}.png"), full_page=True)

    api = _api(server)
    bench = api.post(
        "/benches",
        json={"name": "Realignment bench", "latitude_deg": 40.0, "seed": 7, "shelf_size": 12},
    )
    assert bench.status_code == 201, bench.text
    bench_id = bench.json()["id"]
    shelf = api.get(f"/benches/{bench_id}/shelf").json()["data"]
    in_spec = [u["serial"] for u in shelf if not u.get("faults")]
    assert len(in_spec) >= 6
    _act(api, bench_id, "set_table", azimuth_deg=0.0, tilt_deg=0.0)
    _act(api, bench_id, "mount_platform", model="LN-12", serial=in_spec[0])
    # an installed table (a training set-up: put on north by the truth), then knocked about
    # 12′ east since, recorded nowhere
    _act(api, bench_id, "rotate_barrel", degrees=round(-_truth_azimuth(api, bench_id) / 60.0, 4))
    _act(api, bench_id, "rotate_barrel", degrees=0.2)
    knocked = _truth_azimuth(api, bench_id)  # the truth grades the table with a unit mounted
    assert abs(knocked) > 6.0
    deltas: dict[str, float] = {}
    for serial in in_spec:  # each platform's gyrocompass result, measured on the bench
        _act(api, bench_id, "unmount_platform")
        _act(api, bench_id, "mount_platform", model="LN-12", serial=serial)
        _act(api, bench_id, "set_mode", mode="align")
        _act(api, bench_id, "align", duration_s=10800)
        r = _act(api, bench_id, "read_synchros")
        posted = api.post(
            f"/benches/{bench_id}/gyrocompass-results",
            json={
                "platform_serial": serial,
                "azimuth_difference_arcmin": r["azimuth_arcmin"],
                "level_north_south_arcmin": r["level_north_south_arcmin"],
                "level_east_west_arcmin": r["level_east_west_arcmin"],
                "source": "simulated",
            },
        )
        assert posted.status_code == 201, posted.text
        deltas[serial] = float(r["azimuth_arcmin"])
    _act(api, bench_id, "unmount_platform")
    ra = api.get(f"/benches/{bench_id}/running-average").json()
    assert ra["realignment_recommended"], ra["reason"]
    # the installed platform that shows the turn: the one whose result sat nearest the mean
    # (its own gyrocompass error smallest, as an accepted platform's is; VIII)
    installed = min(deltas, key=lambda s: abs(deltas[s] - ra["mean_arcmin"]))

    login(page, server.url, "super")
    page.goto(f"{server.url}/logbook/benches/{bench_id}")
    shot("01-logbook-recommends")
    with page.expect_navigation():
        page.locator("#start-realignment").click()
    assert current_step(page) == "review"
    shot("02-review")
    do_step(page, shot)  # the review: the mean, its interval, why now
    assert current_step(page) == "mount"
    control(page, "set_table", azimuth_deg=0, tilt_deg=0)
    control(page, "mount_platform", serial=installed)
    control(page, "set_mode", mode="align")
    control(page, "align", duration_s=10800)
    shot("03-mount")
    do_step(page, shot)
    assert current_step(page) == "turn"
    do_step(page, shot)  # the reading before; the turn by −mean is the next thing to do
    assert current_step(page) == "on_north"
    assert "first" in next_text(page) and "barrel" in next_text(page), next_text(page)
    shot("04-turn-pending")
    do_step(page, shot, before=_press_pending, max_attempts=25)
    assert current_step(page) == "record"
    do_step(page, shot)  # the supervisor records the realignment
    assert current_step(page) is None and "The run passed" in next_text(page), next_text(page)
    shot("05-done")

    after = api.get(f"/benches/{bench_id}/running-average").json()
    assert after["epoch"] == ra["epoch"] + 1 and after["n"] == 0
    run_id = int(page.url.split("/runs/")[1].split("#")[0].split("?")[0])
    grade = api.get(f"/runs/{run_id}/grade").json()
    assert grade["grade"] == "A", grade
    true_after = _truth_azimuth(api, bench_id)
    assert abs(true_after) < abs(knocked) / 2, (knocked, true_after)


def _press_pending(page, key: str, attempt: int) -> None:  # type: ignore[no-untyped-def]
    """Before the first reading of a step, the turn the step before asked for."""
    if attempt == 1:
        buttons = page.locator(".suggestions form button")
        for i in range(buttons.count()):
            with page.expect_navigation():
                page.locator(".suggestions form button").nth(i).click()
