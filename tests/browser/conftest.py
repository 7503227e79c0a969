"""Browser tests: a live server on a fresh SQLite database, driven by Debian's Chromium.

They skip with a clear message when ``/usr/bin/chromium`` is missing, except in CI, where they
must run.
"""

from __future__ import annotations

import os
import shutil
import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import uvicorn

from app.config import Settings
from app.db.migrate import upgrade
from app.main import create_app
from tests.conftest import IN_CI

CHROMIUM = os.environ.get("SURVEYLESS_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="session")
def artifacts() -> Path:
    ARTIFACTS.mkdir(exist_ok=True)
    return ARTIFACTS


@pytest.fixture
def live_server(tmp_path: Path) -> Iterator[str]:
    url = f"sqlite:///{tmp_path / 'browser.db'}"
    upgrade(url)
    settings = Settings(database_url=url, var_dir=tmp_path / "var", secret_key="b" * 48)
    port = _free_port()
    config = uvicorn.Config(create_app(settings), host="127.0.0.1", port=port, log_level="warning")
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 30
    while not server.started:
        if time.monotonic() > deadline:
            raise RuntimeError("live server did not start")
        time.sleep(0.05)
    yield f"http://127.0.0.1:{port}"
    server.should_exit = True
    thread.join(timeout=10)


@pytest.fixture(scope="session")
def browser():  # type: ignore[no-untyped-def]
    if not (Path(CHROMIUM).exists() or shutil.which(CHROMIUM)):
        message = f"Chromium not found at {CHROMIUM}: apt-get install -y chromium"
        if IN_CI:
            pytest.fail(message + " (browser tests may not skip in CI)")
        pytest.skip(message)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        instance = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield instance
        instance.close()


@pytest.fixture
def page(browser):  # type: ignore[no-untyped-def]
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    pg = context.new_page()
    failed: list[str] = []
    # A request cut short by the next navigation (net::ERR_ABORTED) is not a failure.
    pg.on(
        "requestfailed",
        lambda req: None if "ERR_ABORTED" in (req.failure or "") else failed.append(req.url),
    )
    pg.on("request", lambda req: failed.append(req.url) if "127.0.0.1" not in req.url else None)
    console_errors: list[str] = []
    pg.on(
        "console",
        lambda msg: console_errors.append(msg.text) if msg.type == "error" else None,
    )
    pg.on("pageerror", lambda exc: console_errors.append(str(exc)))
    yield pg
    context.close()
    assert not failed, f"requests failed or left the machine: {failed}"
    # 4xx answers htmx reports are expected in some tests; script errors and CSP blocks are not.
    bad = [m for m in console_errors if "status of 4" not in m]
    assert not bad, f"browser console errors: {bad}"


@pytest.fixture
def admin_page(page, live_server: str):  # type: ignore[no-untyped-def]
    """A page logged in as a freshly created first admin."""
    page.goto(live_server + "/setup")
    page.get_by_label("Username").fill("chief")
    page.get_by_label("Password (at least 8 characters)").fill("install-day-1")
    page.get_by_label("Repeat the password").fill("install-day-1")
    page.get_by_role("button", name="Create administrator").click()
    page.wait_for_url(live_server + "/")
    return page


def wait_js(page, expression: str, timeout: float = 30000) -> None:  # type: ignore[no-untyped-def]
    """Wait until a JavaScript expression is truthy.

    Like ``page.wait_for_function``, but evaluated through the DevTools protocol, which the
    pages' strict Content-Security-Policy (no eval) does not block.
    """
    deadline = time.monotonic() + timeout / 1000
    while not page.evaluate(f"() => Boolean({expression})"):
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for: {expression}")
        page.wait_for_timeout(50)
