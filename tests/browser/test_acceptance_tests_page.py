"""The VII.A acceptance-test controls in a real browser: each test through its generated form,
the card's readings with their senses and verdicts.
Screenshot: test-artifacts/acceptance-tests.png."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

pytestmark = pytest.mark.browser


def _act(page, name: str) -> None:  # type: ignore[no-untyped-def]
    form = page.locator(f"#form-{name}")
    form.get_by_role("button").click()
    form.locator(".action-feedback [role=status], .action-feedback [role=alert]").wait_for()


def test_acceptance_test_controls_and_card(admin_page, live_server: str, artifacts: Path) -> None:  # type: ignore[no-untyped-def]
    page = admin_page
    page.goto(f"{live_server}/benches")
    page.get_by_label("Bench name").fill("VII.A")
    page.get_by_label("Latitude (degrees, north positive)").fill("40")
    page.get_by_label("Seed").fill("12")
    page.get_by_role("button", name="Create bench").click()
    page.wait_for_url(re.compile(r".*/benches/\d+$"))
    # an in-spec unit from the shelf (the admin's shelf panel shows which are)
    serial = page.locator("#shelf tbody tr:has(.shelf-in-spec)").first.get_attribute("data-serial")
    page.locator("#mount_platform-serial").select_option(serial)
    _act(page, "mount_platform")
    page.locator("#accel_scale_factor_test-tilt_deg").fill("30")
    page.locator("#accel_scale_factor_test-azimuth_deg").fill("0")
    _act(page, "accel_scale_factor_test")
    assert "Done" in page.locator("#fb-accel_scale_factor_test").inner_text()
    page.reload()
    card = page.locator("section[aria-labelledby=h-acceptance]")
    text = card.inner_text()
    assert "tilted 30° (0° side down)" in text
    north = card.locator("tbody tr").first.inner_text()
    assert north.startswith("north") and "-0.50" in north  # pitched down: −g sin 30°
    page.locator("#set_table-tilt_deg").fill("0")
    _act(page, "set_table")
    page.locator("#align-duration_s").fill("10800")
    _act(page, "align")
    _act(page, "synchro_null_test")
    _act(page, "synchro_linearity_test")  # prefilled: 0° tilt, 90° rotation
    _act(page, "navigate")
    page.locator("#gyro_drift_test-duration_s").fill("600")
    _act(page, "gyro_drift_test")
    page.reload()
    card = page.locator("section[aria-labelledby=h-acceptance]")
    text = card.inner_text()
    assert "case clockwise of the stable element +" in text
    assert "+5400.00′" in text  # the linearity point's expected azimuth pickoff
    assert "east of north" in text and "Earth rate let in" in text
    assert card.locator(".verdict").count() == 3 + 3 + 3 + 1
    card.screenshot(path=str(artifacts / "acceptance-tests.png"))
