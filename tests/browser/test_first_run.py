"""First run in a real browser: create the admin, see the dashboard, log out, log in again."""

from __future__ import annotations

from pathlib import Path

import pytest

pytestmark = pytest.mark.browser


def test_first_run_login_logout(page, live_server: str, artifacts: Path) -> None:  # type: ignore[no-untyped-def]
    page.goto(live_server + "/")
    assert page.url.endswith("/setup")
    page.get_by_label("Username").fill("chief")
    page.get_by_label("Full name (optional)").fill("Chief Installer")
    page.get_by_label("Password (at least 8 characters)").fill("install-day-1")
    page.get_by_label("Repeat the password").fill("install-day-1")
    page.get_by_role("button", name="Create administrator").click()
    page.wait_for_url(live_server + "/")
    assert page.get_by_role("heading", name="Start here: set up your site").is_visible()
    assert page.evaluate("typeof htmx") == "object"  # vendored htmx loaded
    assert page.evaluate("typeof uPlot") == "function"  # vendored uPlot loaded
    page.screenshot(path=str(artifacts / "dashboard.png"), full_page=True)

    page.get_by_role("button", name="Log out").click()
    page.wait_for_url("**/login")
    page.get_by_label("Username").fill("chief")
    page.get_by_label("Password").fill("wrong-password")
    page.get_by_role("button", name="Log in").click()
    assert page.get_by_role("alert").inner_text() == "Wrong username or password."
    page.get_by_label("Password").fill("install-day-1")
    page.get_by_role("button", name="Log in").click()
    page.wait_for_url(live_server + "/")
    page.goto(live_server + "/sites")
    page.get_by_label("Site name").fill("Van 7")
    page.get_by_label("Latitude (degrees, north positive)").fill("40")
    page.get_by_role("button", name="Add site").click()
    page.wait_for_url(live_server + "/sites")
    assert page.get_by_role("cell", name="Van 7").is_visible()
    page.screenshot(path=str(artifacts / "sites.png"), full_page=True)
    page.goto(live_server + "/docs")
    page.wait_for_selector(".swagger-ui .information-container", timeout=15000)
    page.screenshot(path=str(artifacts / "docs.png"))
