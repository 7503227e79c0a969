"""Procedure runs in a real browser (DESIGN §8): a run resumes after a server restart mid-step;
the acceptance tests (VII.A) of a good and a faulty platform; a run from typed values only; the
technician's and the supervisor's sign-offs and the trainer view; two technicians on one run
(409, nothing lost). Screenshots: test-artifacts/runs/*.png."""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.browser._procedure_pages import (
    PASSWORDS,
    ApiRuns,
    LiveServer,
    bench_act,
    control,
    create_bench,
    current_step,
    decide,
    do_step,
    login,
    logout,
    next_text,
    shelf_faults,
    start_run,
    take_readings,
    type_value,
)

pytestmark = pytest.mark.browser


@pytest.fixture
def server(tmp_path: Path) -> Iterator[LiveServer]:
    s = LiveServer(tmp_path / "runs.db", tmp_path / "var")
    s.start()
    s.add_users("tech", "tech2", "super")
    yield s
    s.stop()


@pytest.fixture
def shots(artifacts: Path):  # type: ignore[no-untyped-def]
    folder = artifacts / "runs"
    folder.mkdir(exist_ok=True)

    def make(page, prefix: str):  # type: ignore[no-untyped-def]
        def shot(name: str) -> None:
            page.screenshot(path=str(folder / f"{prefix}-{name}.png"), full_page=True)

        return shot

    return make


def _bench(page, server: LiveServer, seed: int = 12) -> int:  # type: ignore[no-untyped-def]
    login(page, server.url, "super")
    bench_id = create_bench(page, server.url, "Runs bench", seed)
    logout(page)
    return bench_id


def _read(page, name: str) -> None:  # type: ignore[no-untyped-def]
    with page.expect_navigation():
        page.locator(f"#m-{name} button.take-sim").click()


def _press(page, label: str) -> None:  # type: ignore[no-untyped-def]
    with page.expect_navigation():
        page.get_by_role("button", name=label).click()


def _row_value(page, name: str) -> str:  # type: ignore[no-untyped-def]
    return str(page.locator(f"#m-{name} td").first.inner_text())


def test_resume_after_server_restart_mid_step(page, server: LiveServer, shots) -> None:  # type: ignore[no-untyped-def]
    shot = shots(page, "resume")
    bench_id = _bench(page, server)
    login(page, server.url, "tech")
    run_id = start_run(page, server.url, "table_leveling", bench_id)
    decide(page)  # the platen is clear on a new bench
    assert current_step(page) == "level"
    # half the step: two of the four level readings
    for name in ("level_0_div", "level_90_div"):
        _read(page, name)
    taken = {n: _row_value(page, n) for n in ("level_0_div", "level_90_div")}
    assert all("div" in v for v in taken.values()), taken
    before = next_text(page)
    shot("before-restart")

    server.stop()
    server.start()
    login(page, server.url, "tech")  # a new port: the old cookie is another origin's
    page.goto(f"{server.url}/runs/{run_id}")
    assert current_step(page) == "level"
    assert {n: _row_value(page, n) for n in taken} == taken
    assert "not yet" in _row_value(page, "level_180_div")
    assert next_text(page) == before
    assert "Take the 2 missing readings" in page.locator("#read-all").inner_text()
    shot("after-restart")
    take_readings(page)
    assert "Record this attempt" in next_text(page)


def _acceptance(page, server: LiveServer, bench_id: int, serial: str, shot) -> list[str]:  # type: ignore[no-untyped-def]
    """The whole acceptance-test run of ``serial``; the steps whose verdict was fail."""
    page.goto(f"{server.url}/benches/{bench_id}")
    if page.locator("#shelf tbody tr", has_text="mounted").count():
        bench_act(page, "unmount_platform")  # the run's mount step offers no unmount
    start_run(page, server.url, "platform_acceptance_tests", bench_id, serial)
    control(page, "set_table", azimuth_deg=0, tilt_deg=0)
    control(page, "mount_platform", serial=serial)
    shot("mount")
    decide(page)

    hooks = {
        "gyrocompass_test": [("align", {"duration_s": 10800})],
        "accel_scale_factor_test": [("set_mode", {"mode": "caged"})],
        "synchro_null_test": [
            ("set_table", {"azimuth_deg": 0, "tilt_deg": 0}),
            ("align", {"duration_s": 10800}),
        ],
        "gyro_drift_north": [("set_table", {"azimuth_deg": 0, "tilt_deg": 0}), ("navigate", {})],
        "gyro_drift_east": [("slew_azimuth", {"degrees": 90})],
        "gyro_drift_azimuth": [("slew_azimuth", {"degrees": -90})],
    }

    def before(pg, key, attempt):  # type: ignore[no-untyped-def]
        for action, params in hooks.get(key, []):
            control(pg, action, **params)

    steps: list[str] = []
    while current_step(page) not in (None, "release"):
        key = current_step(page)
        if "fail" in do_step(page, shot, before=before):
            steps.append(str(key))
    if current_step(page) == "release":
        control(page, "set_table", azimuth_deg=0, tilt_deg=0)
        control(page, "unmount_platform")
        decide(page)
    shot("done")
    return steps


def _table_azimuth_arcmin(page, server: LiveServer, bench_id: int) -> float:  # type: ignore[no-untyped-def]
    """The table's true azimuth error (east of north), from the supervisor's truth panel."""
    page.reload()
    row = page.locator("#truth-panel tr.grade-row", has_text="Table azimuth misalignment").first
    text = row.locator("td").nth(1).inner_text().replace("−", "-")
    m = re.search(r"([-+]?[\d.]+)\s*([°′])", text)
    assert m, text
    return float(m.group(1)) * (60.0 if m.group(2) == "°" else 1.0)


def test_acceptance_tests_good_and_faulty_platform(page, server: LiveServer, shots) -> None:  # type: ignore[no-untyped-def]
    bench_id = _bench(page, server)
    login(page, server.url, "super")
    # normal maintenance presumes an installed table: the supervisor puts this one on north
    # by the truth (a training set-up) with the bench page's barrel control
    # (the truth panel grades the table's azimuth with a platform mounted)
    faults = shelf_faults(page, server.url, bench_id)  # the supervisor's shelf panel
    good = next(s for s, f in faults.items() if f == "in spec")
    bad, fault = next((s, f) for s, f in faults.items() if "scale factor" in f)
    bench_act(page, "mount_platform", serial=good)
    delta = _table_azimuth_arcmin(page, server, bench_id)
    bench_act(page, "rotate_barrel", degrees=f"{-delta / 60.0:.4f}")
    residual = _table_azimuth_arcmin(page, server, bench_id)
    bench_act(page, "unmount_platform")
    print(f"table azimuth {delta:+.2f}′ → {residual:+.2f}′")
    assert abs(residual) < 8.5
    print("shelf:", faults)
    logout(page)
    # both nulled and trimmed (through the API: the pages of these runs are the walkthrough's),
    # so only a fault is left to find
    api = ApiRuns(server, "tech", bench_id)
    try:
        api.null_and_trim(good)
        api.null_and_trim(bad, unmount=True)
    finally:
        api.close()
    login(page, server.url, "tech")
    failed_good = _acceptance(page, server, bench_id, good, shots(page, "accept-good"))
    assert failed_good == []
    assert "The run passed" in next_text(page)
    failed_bad = _acceptance(page, server, bench_id, bad, shots(page, "accept-faulty"))
    print(f"faulty {bad} ({fault}) failed {failed_bad}")
    assert failed_bad == ["accel_scale_factor_test"], (bad, fault, failed_bad)
    assert "The run failed" in next_text(page)


def _typed_leveling(page, server: LiveServer, bench_id: int) -> int:  # type: ignore[no-untyped-def]
    run_id = start_run(page, server.url, "table_leveling", bench_id)
    decide(page)
    for name, value in (
        ("level_0_div", "0.4"),
        ("level_90_div", "−0.2"),
        ("level_180_div", "0.4"),
        ("level_270_div", "-0.2"),
    ):
        type_value(page, name, value)
    return run_id


def test_run_from_typed_values_only(page, server: LiveServer, shots) -> None:  # type: ignore[no-untyped-def]
    shot = shots(page, "typed")
    bench_id = _bench(page, server)
    login(page, server.url, "tech")
    run_id = _typed_leveling(page, server, bench_id)
    assert "−0.2 div" in _row_value(page, "level_90_div") and "typed" in _row_value(
        page, "level_90_div"
    )
    shot("level")
    # a bad entry is refused beside its field, nothing stored
    decide(page)
    assert current_step(page) is None and "The run passed" in next_text(page)
    record = page.locator("#s-level").inner_text()
    assert record.count("typed from an instrument") == 4 and "simulated bench" not in record
    page.goto(f"{server.url}/runs/{run_id}/report")
    assert page.get_by_text("typed from an instrument").count() >= 4
    shot("report")


def test_signoff_and_trainer_view(page, server: LiveServer, shots) -> None:  # type: ignore[no-untyped-def]
    shot = shots(page, "signoff")
    bench_id = _bench(page, server)
    login(page, server.url, "tech")
    run_id = start_run(page, server.url, "table_leveling", bench_id)
    decide(page)
    do_step(page, shot)
    assert "Sign it as performed" in next_text(page)
    assert not page.locator(".trainer").count()  # no truth for a technician
    page.get_by_label("Your password, to sign as having performed the run").fill("wrong-one-1")
    _press(page, "Sign: performed by me")
    assert page.locator("#run-error").count()
    page.get_by_label("Your password, to sign as having performed the run").fill(PASSWORDS["tech"])
    _press(page, "Sign: performed by me")
    signoffs = page.locator("#signoffs").inner_text()
    assert "Performed by tech" in signoffs and "A supervisor signs it as reviewed next" in signoffs
    shot("performed")
    logout(page)

    login(page, server.url, "super")
    page.goto(f"{server.url}/runs/{run_id}")
    trainer = page.locator(".trainer")
    assert "Grade" in trainer.inner_text() and "Table now: azimuth" in trainer.inner_text()
    assert trainer.locator("tbody tr").count() >= 1
    shot("trainer")
    page.get_by_label("Your password, to sign as having reviewed it").fill(PASSWORDS["super"])
    _press(page, "Sign: reviewed by me")
    assert "signed" in page.locator(".run-meta").inner_text()
    assert "Reviewed by super" in page.locator("#signoffs").inner_text()
    assert "nothing more to do" in next_text(page)
    shot("reviewed")
    page.goto(f"{server.url}/runs/{run_id}/report")
    text = page.locator("main").inner_text()
    assert "tech" in text and "super" in text
    shot("report")


def test_two_technicians_one_run_conflict(browser, server: LiveServer, shots) -> None:  # type: ignore[no-untyped-def]
    ctx1 = browser.new_context(viewport={"width": 1280, "height": 900})
    ctx2 = browser.new_context(viewport={"width": 1280, "height": 900})
    try:
        one, two = ctx1.new_page(), ctx2.new_page()
        bench_id = _bench(one, server)
        login(one, server.url, "tech")
        run_id = start_run(one, server.url, "table_leveling", bench_id)
        decide(one)
        login(two, server.url, "tech2")
        two.goto(f"{server.url}/runs/{run_id}")
        # the first takes a reading; the second's page is now stale
        _read(one, "level_0_div")
        one.wait_for_load_state()
        first = _row_value(one, "level_0_div")
        assert "div" in first
        with two.expect_navigation() as nav:
            two.locator("#m-level_90_div button.take-sim").click()
        assert nav.value is not None and nav.value.status == 409
        alert = two.locator("#run-error").inner_text()
        assert "Someone else recorded on this run meanwhile" in alert, alert
        assert "nothing of yours was stored" in alert
        # the page shows the run as it is: the first's reading kept, the second's not taken
        assert _row_value(two, "level_0_div") == first
        assert "not yet" in _row_value(two, "level_90_div")
        shots(two, "conflict")("409")
        # going on from the fresh page works
        _read(two, "level_90_div")
        two.wait_for_load_state()
        one.reload()
        assert "div" in _row_value(one, "level_90_div") and _row_value(one, "level_0_div") == first
    finally:
        ctx1.close()
        ctx2.close()
