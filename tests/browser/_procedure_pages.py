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

import httpx
import uvicorn
from sqlalchemy import select
from sqlalchemy.orm import Session

from app.config import Settings
from app.db.migrate import upgrade
from app.db.models import Role, User
from app.db.session import make_engine
from app.db.users import create_token
from app.main import create_app
from app.procedures.catalog import PROCEDURES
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

    def token(self, name: str) -> str:
        """An API bearer token of user ``name``, issued in the server's database (as the CLI's
        ``surveyless token add`` does)."""
        engine = make_engine(self.db_url)
        try:
            with Session(engine) as session:
                user = session.scalars(select(User).where(User.username == name)).one()
                issued = create_token(session, user=user, label="browser test set-up")
                session.commit()
                return issued.token
        finally:
            engine.dispose()


# --- set-up through the API ---------------------------------------------------------------


class ApiRuns:
    """Runs driven through the API with the simulated bench's readings (the calls the run page
    makes: ``bench-readings`` is its "Take the N missing readings", the suggestions its
    buttons): for a test's set-up, where the pages are not what the test is about."""

    def __init__(self, server: LiveServer, username: str, bench_id: int) -> None:
        self.client = httpx.Client(
            base_url=server.url + "/api/v1",
            headers={"Authorization": f"Bearer {server.token(username)}"},
            timeout=60.0,
        )
        self.bench_id = bench_id
        self.run: dict[str, Any] = {}

    def close(self) -> None:
        self.client.close()

    def _post(self, path: str, body: dict[str, Any]) -> Any:
        r = self.client.post(path, json=body)
        assert r.status_code in (200, 201), (path, body, r.text)
        return r.json()

    @property
    def step(self) -> str | None:
        return self.run["current_step"]

    def start(self, procedure: str, serial: str) -> None:
        body = {"procedure": procedure, "bench_id": self.bench_id, "platform_serial": serial}
        self.run = self._post("/runs", body)

    def act(self, action: str, **params: Any) -> None:
        body = {"action": action, "params": params}
        self.run = self._post(f"/runs/{self.run['id']}/actions", body)["run"]

    def decide(self) -> None:
        body = {"step": self.step, "expected_sequence": self.run["sequence"]}
        self.run = self._post(f"/runs/{self.run['id']}/decisions", body)

    def read(self) -> None:
        """Every bench reading of the current attempt still missing."""
        spec = PROCEDURES[self.run["procedure"]].step(str(self.step))
        step = next(s for s in self.run["steps"] if s["key"] == self.step)
        last = step["attempts"][-1] if step["attempts"] else None
        taken = {m["name"] for m in last["measurements"]} if last and not last["outcome"] else set()
        if any(m.name not in taken and m.reading is not None for m in spec.measurements):
            body = {"step": self.step, "expected_sequence": self.run["sequence"]}
            self.run = self._post(f"/runs/{self.run['id']}/bench-readings", body)

    def do_step(self, after: Callable[[ApiRuns], None] | None = None) -> None:
        """The current step to its end: the suggestions of the last attempt, the readings,
        ``after``, the decision; again while the step repeats."""
        key = self.step
        for _ in range(12):
            for s in self.run["suggestions"]:
                self.act(s["action"], **s["params"])
            self.read()
            if after is not None:
                after(self)
            self.decide()
            if self.step != key:
                return
        raise AssertionError(f"step {key} still repeating")

    def finish(self) -> None:
        while self.step is not None:
            self.do_step()
        assert self.run["status"] == "completed" and self.run["verdict"] == "pass", self.run

    def null_and_trim(self, serial: str, *, unmount: bool = False) -> None:
        """:func:`null_and_trim` through the API: bias nulling and drift trimming of
        ``serial``, the unit on the platen unmounted first when ``unmount``."""
        self.start("accelerometer_bias_nulling", serial)
        if unmount:
            self.act("unmount_platform")
        self.act("mount_platform", model="LN-12", serial=serial)
        self.act("set_mode", mode="manual")
        self.decide()
        self.finish()
        self.start("gyro_drift_trimming", serial)
        self.do_step(after=lambda x: x.act("navigate"))
        self.finish()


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


#: What the helpers read off a run page after each navigation, in one round trip to the
#: browser (each locator query is one): the current step (the decide form's hidden field), the
#: refusal alert, the live verdict, the "Take the N missing readings" button, and the index
#: among ``button.take-sim`` of the first "Read on the bench" button (-1: none).
_STATE_JS = """() => {
  const step = document.querySelector('.decide-form input[name=step]');
  const error = document.querySelector('#run-error');
  const v = document.querySelector('#live-h .verdict');
  let verdict = null;
  if (v) {
    const cls = v.getAttribute('class') || '';
    verdict = v.getAttribute('data-verdict')
      || ['pass', 'marginal', 'fail'].find((x) => cls.includes('verdict-' + x)) || null;
  }
  const sims = Array.from(document.querySelectorAll('button.take-sim'));
  const missing = sims.findIndex(
    (b) => b.textContent.replace(/\\s+/g, ' ').trim().startsWith('Read on the bench'));
  return {
    step: step ? step.value : null,
    error: error ? error.innerText : null,
    verdict: verdict,
    readAll: document.querySelector('#read-all') !== null,
    missing: missing,
  };
}"""


def run_state(page) -> dict[str, Any]:  # type: ignore[no-untyped-def]
    """The run page as the helpers need it (:data:`_STATE_JS`), read in one evaluation."""
    return dict(page.evaluate(_STATE_JS))


def current_step(page) -> str | None:  # type: ignore[no-untyped-def]
    step = run_state(page)["step"]
    return None if step is None else str(step)


def next_text(page) -> str:  # type: ignore[no-untyped-def]
    return str(page.locator("#next-text").inner_text())


def live_verdict(page) -> str | None:  # type: ignore[no-untyped-def]
    """The live verdict's ``data-verdict`` (a fail the step repeats reads "not yet"), else the
    verdict its class names."""
    verdict = run_state(page)["verdict"]
    return None if verdict is None else str(verdict)


def _submit(page, button, what: str = "") -> dict[str, Any]:  # type: ignore[no-untyped-def]
    """Click a form's submit button and wait for the page it leads to; with ``what``, assert
    the page shows no refusal. The new page's :func:`run_state`."""
    with page.expect_navigation():
        button.click()
    state = run_state(page)
    if what:
        assert state["error"] is None, f"{what} refused: {state['error']}"
    return state


def take_readings(page) -> None:  # type: ignore[no-untyped-def]
    """Take every missing bench reading of the current attempt: the "Take the N missing
    readings" button when there are several, else the one "Read on the bench" button."""
    state = run_state(page)
    for _ in range(100):
        if state["readAll"]:
            state = _submit(page, page.locator("#read-all"), "readings")
        elif state["missing"] >= 0:
            button = page.locator("button.take-sim").nth(state["missing"])
            state = _submit(page, button, "reading")
        else:
            return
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
    selector = f"form.control:has(input[name=action][value={action}])"
    # open the step's controls and count the forms, and the tags of the fields to fill
    found = page.evaluate(
        """([names, action]) => {
          document.querySelectorAll('details.step-controls').forEach((d) => { d.open = true; });
          const forms = Array.from(document.querySelectorAll('form.control')).filter(
            (f) => f.querySelector(`input[name=action][value="${action}"]`) !== null);
          const tags = forms.length === 1
            ? names.map((n) => (forms[0].querySelector(`[name="${n}"]`) || {}).tagName || null)
            : [];
          return {count: forms.length, tags: tags};
        }""",
        [list(params), action],
    )
    assert found["count"] == 1, f"no control {action} on step {current_step(page)}"
    form = page.locator(selector)
    for (key, value), tag in zip(params.items(), found["tags"], strict=True):
        field = form.locator(f"[name={key}]")
        if tag == "SELECT":
            field.select_option(str(value))
        else:
            field.fill(str(value))
    _submit(page, form.locator("button[type=submit]"), action)


def decide(page) -> str | None:  # type: ignore[no-untyped-def]
    """Record the attempt (or the decision); the step the run is on afterwards."""
    state = _submit(page, page.locator(".decide-form button"), "decision")
    return None if state["step"] is None else str(state["step"])


def press_suggestions(page) -> int:  # type: ignore[no-untyped-def]
    """Press every suggestion button the failed attempt shows, in order; how many."""
    n = page.locator(".suggestions form button").count()
    for i in range(n):
        _submit(page, page.locator(".suggestions form button").nth(i), "suggestion")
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
        if decide(page) != key:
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
