"""Helpers for the procedure-page browser tests: a live server on a file database that can be
stopped and started again, users made on it, and functions that click through a run's step
generically (take the readings, record the attempt, press the suggestions, repeat) through the
pages only."""

from __future__ import annotations

import re
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import uvicorn
from sqlalchemy.orm import Session

from app.config import Settings
from app.db.migrate import upgrade
from app.db.models import Role
from app.db.session import make_engine
from app.main import create_app
from app.services.accounts import add_user
from tests.browser.conftest import _free_port

PASSWORDS = {
    "tech": "technician-pass-1",
    "tech2": "technician-pass-2",
    "super": "supervisor-pass-1",
}
ROLES = {"tech": Role.technician, "tech2": Role.technician, "super": Role.supervisor}


class LiveServer:
    """A uvicorn server in a thread on a SQLite file; ``stop`` and ``start`` again on the same
    file is a server restart."""

    def __init__(self, db_path: Path, var_dir: Path) -> None:
        self.db_url = f"sqlite:///{db_path}"
        self.var_dir = var_dir
        self.url = ""
        self._server: uvicorn.Server | None = None
        self._thread: threading.Thread | None = None

    def start(self) -> str:
        upgrade(self.db_url)
        settings = Settings(database_url=self.db_url, var_dir=self.var_dir, secret_key="b" * 48)
        port = _free_port()
        config = uvicorn.Config(
            create_app(settings), host="127.0.0.1", port=port, log_level="warning"
        )
        self._server = uvicorn.Server(config)
        self._thread = threading.Thread(target=self._server.run, daemon=True)
        self._thread.start()
        deadline = time.monotonic() + 30
        while not self._server.started:
            if time.monotonic() > deadline:
                raise RuntimeError("live server did not start")
            time.sleep(0.05)
        self.url = f"http://127.0.0.1:{port}"
        return self.url

    def stop(self) -> None:
        if self._server is not None and self._thread is not None:
            self._server.should_exit = True
            self._thread.join(timeout=10)
        self._server = None
        self._thread = None

    def add_users(self, *names: str) -> None:
        """Create the named users (``tech``, ``tech2``, ``super``) in the server's database,
        as the CLI's ``surveyless user add`` does (the server's secret keys the audit chain)."""
        engine = make_engine(self.db_url)
        try:
            with Session(engine) as session:
                for name in names:
                    add_user(session, username=name, password=PASSWORDS[name], role=ROLES[name])
                session.commit()
        finally:
            engine.dispose()


# --- pages ----------------------------------------------------------------------------------


def login(page, url: str, username: str) -> None:  # type: ignore[no-untyped-def]
    page.goto(url + "/login")
    page.get_by_label("Username").fill(username)
    page.get_by_label("Password").fill(PASSWORDS[username])
    page.get_by_role("button", name="Log in").click()
    page.wait_for_url(url + "/")


def logout(page) -> None:  # type: ignore[no-untyped-def]
    page.get_by_role("button", name="Log out").click()
    page.wait_for_url("**/login")


def create_bench(page, url: str, name: str, seed: int) -> int:  # type: ignore[no-untyped-def]
    """Create a bench on the benches page (a supervisor may give the seed); its id."""
    page.goto(url + "/benches")
    page.get_by_label("Bench name").fill(name)
    page.get_by_label("Latitude (degrees, north positive)").fill("40")
    page.get_by_label("Seed (optional, supervisors)").fill(str(seed))
    page.get_by_role("button", name="Create bench").click()
    page.wait_for_url(re.compile(r".*/benches/\d+$"))
    return int(page.url.rsplit("/", 1)[1])


def shelf_faults(page, url: str, bench_id: int) -> dict[str, str]:  # type: ignore[no-untyped-def]
    """Serial → "in spec" or its faults, from the supervisor's shelf panel on the bench page."""
    page.goto(f"{url}/benches/{bench_id}")
    out: dict[str, str] = {}
    for row in page.locator("#shelf tbody tr").all():
        serial = row.get_attribute("data-serial") or ""
        out[serial] = row.locator("td").last.inner_text().strip()
    return out


def start_run(page, url: str, procedure: str, bench_id: int, serial: str = "") -> int:  # type: ignore[no-untyped-def]
    page.goto(url + "/procedures")
    page.locator("#procedure").select_option(procedure)
    page.locator("#bench_id").select_option(str(bench_id))
    page.locator("#platform_serial").select_option(serial)
    page.get_by_role("button", name="Start the run").click()
    page.wait_for_url(re.compile(r".*/runs/\d+"))
    return int(re.search(r"/runs/(\d+)", page.url).group(1))  # type: ignore[union-attr]


def current_step(page) -> str | None:  # type: ignore[no-untyped-def]
    field = page.locator(".decide-form input[name=step]")
    return field.input_value() if field.count() else None


def next_text(page) -> str:  # type: ignore[no-untyped-def]
    return str(page.locator("#next-text").inner_text())


def live_verdict(page) -> str | None:  # type: ignore[no-untyped-def]
    v = page.locator("#live-h .verdict")
    if not v.count():
        return None
    shown = v.get_attribute("data-verdict")  # a fail the step repeats reads "not yet"
    if shown:
        return str(shown)
    cls = v.get_attribute("class") or ""
    return next((x for x in ("pass", "marginal", "fail") if f"verdict-{x}" in cls), None)


def _submit(page, button) -> None:  # type: ignore[no-untyped-def]
    """Click a form's submit button and wait for the page it leads to."""
    with page.expect_navigation():
        button.click()


def take_readings(page) -> None:  # type: ignore[no-untyped-def]
    """Take every missing bench reading of the current attempt: the "Take the N missing
    readings" button when there are several, else the one "Read on the bench" button."""
    for _ in range(100):
        read_all = page.locator("#read-all")
        if read_all.count():
            _submit(page, read_all)
            error = page.locator("#run-error")
            assert not error.count(), f"readings refused: {error.inner_text()}"
            continue
        missing = page.locator("button.take-sim", has_text=re.compile(r"^Read on the bench"))
        if not missing.count():
            return
        _submit(page, missing.first)
        error = page.locator("#run-error")
        assert not error.count(), f"reading refused: {error.inner_text()}"
    raise AssertionError("readings never complete")


def type_value(page, name: str, value: float | str, serial: str | None = None) -> None:  # type: ignore[no-untyped-def]
    """Type a value "from an instrument" for measurement ``name``."""
    row = page.locator(f"#m-{name}")
    row.locator("summary").click()
    row.locator(f"#value-{name}").fill(str(value))
    if serial is not None:
        row.locator(f"#serial-{name}").fill(serial)
    _submit(page, row.get_by_role("button", name="Record the typed value"))


def control(page, action: str, **params: Any) -> None:  # type: ignore[no-untyped-def]
    """Use one of the step's bench controls (form.control with hidden ``action``)."""
    details = page.locator("details.step-controls")
    if details.count():
        details.evaluate("d => { d.open = true; }")
    form = page.locator(f"form.control:has(input[name=action][value={action}])")
    assert form.count() == 1, f"no control {action} on step {current_step(page)}"
    for key, value in params.items():
        field = form.locator(f"[name={key}]")
        if field.evaluate("e => e.tagName") == "SELECT":
            field.select_option(str(value))
        else:
            field.fill(str(value))
    _submit(page, form.locator("button[type=submit]"))
    error = page.locator("#run-error")
    assert not error.count(), f"{action} refused: {error.inner_text()}"


def decide(page) -> None:  # type: ignore[no-untyped-def]
    _submit(page, page.locator(".decide-form button"))
    error = page.locator("#run-error")
    assert not error.count(), f"decision refused: {error.inner_text()}"


def press_suggestions(page) -> int:  # type: ignore[no-untyped-def]
    """Press every suggestion button the failed attempt shows, in order; how many."""
    n = page.locator(".suggestions form button").count()
    for i in range(n):
        _submit(page, page.locator(".suggestions form button").nth(i))
        error = page.locator("#run-error")
        assert not error.count(), f"suggestion refused: {error.inner_text()}"
    return n


Shot = Callable[[str], None]
Hook = Callable[[Any, str, int], None]


def do_step(
    page,  # type: ignore[no-untyped-def]
    shot: Shot,
    *,
    before: Hook | None = None,
    after_readings: Hook | None = None,
    max_attempts: int = 12,
) -> list[str | None]:
    """Work the current step to its end: per attempt ``before`` (controls the step needs),
    the readings, ``after_readings``, the decision, and on a repeat the suggestions.

    Returns the live verdicts each attempt showed before it was recorded.
    """
    key = current_step(page)
    assert key is not None, "no current step"
    verdicts: list[str | None] = []
    for attempt in range(1, max_attempts + 1):
        if before is not None:
            before(page, key, attempt)
        take_readings(page)
        if after_readings is not None:
            after_readings(page, key, attempt)
        verdicts.append(live_verdict(page))
        if attempt == 1:
            shot(f"{key}")
        decide(page)
        if current_step(page) != key:
            return verdicts
        shot(f"{key}-repeat")
        press_suggestions(page)
    raise AssertionError(f"step {key} still repeating after {max_attempts} attempts")


def bench_act(page, action: str, **params: str) -> None:  # type: ignore[no-untyped-def]
    """One control of the bench page (its generated form), waiting for its feedback."""
    for key, value in params.items():
        field = page.locator(f"#{action}-{key}")
        if field.evaluate("e => e.tagName") == "SELECT":
            field.select_option(value)
        else:
            field.fill(value)
    page.locator(f"#form-{action}").get_by_role("button").click()
    page.locator(f"#fb-{action} [role=status], #fb-{action} [role=alert]").wait_for()


def finish(page, shot: Shot, expect: str = "passed") -> None:  # type: ignore[no-untyped-def]
    assert current_step(page) is None
    assert f"The run {expect}" in next_text(page), next_text(page)
    shot("done")


def null_and_trim(page, url: str, bench_id: int, serial: str, shot: Shot) -> None:  # type: ignore[no-untyped-def]
    """Accelerometer bias nulling and gyro drift trimming of ``serial`` (VI.A.1–3), the unit
    mounted first on the bench page if another is on the platen (the bias-nulling step offers
    no unmount)."""
    page.goto(f"{url}/benches/{bench_id}")
    mounted = page.locator("#shelf tbody tr", has_text="mounted")
    if mounted.count():
        bench_act(page, "unmount_platform")
    start_run(page, url, "accelerometer_bias_nulling", bench_id, serial)
    control(page, "mount_platform", serial=serial)
    control(page, "set_mode", mode="manual")
    shot("manual_gimbals")
    decide(page)
    for _ in range(3):
        do_step(page, shot)
    finish(page, shot)
    start_run(page, url, "gyro_drift_trimming", bench_id, serial)
    do_step(page, shot, after_readings=lambda pg, k, a: control(pg, "navigate"))
    while current_step(page) is not None:
        do_step(page, shot)
    finish(page, shot)
