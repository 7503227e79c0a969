"""The bench page in a real browser: create a bench, mount, align, navigate, run a drift run,
see the whole strip chart and replay it (progress advances, fast-forward, show all); errors next
to the controls. Screenshots go to test-artifacts/ (bench.png, strip-chart.png)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.browser.conftest import wait_js

pytestmark = pytest.mark.browser


def _played(page) -> float:  # type: ignore[no-untyped-def]
    return float(page.locator("figure[data-strip-chart]").get_attribute("data-played-s") or 0)


def _act(page, name: str) -> None:  # type: ignore[no-untyped-def]
    form = page.locator(f"#form-{name}")
    form.get_by_role("button").click()
    form.locator(".action-feedback [role=status], .action-feedback [role=alert]").wait_for()


def test_bench_flow_and_strip_chart(admin_page, live_server: str, artifacts: Path) -> None:  # type: ignore[no-untyped-def]
    page = admin_page
    page.goto(f"{live_server}/benches")
    page.get_by_label("Bench name").fill("Van 3")
    page.get_by_label("Latitude (degrees, north positive)").fill("40")
    page.get_by_label("Seed").fill("7")
    page.get_by_role("button", name="Create bench").click()
    page.wait_for_url(re.compile(r".*/benches/\d+$"))
    assert page.get_by_role("heading", name="Van 3", exact=True).is_visible()
    assert page.locator("#sim-clock").inner_text() == "0:00:00"

    # A 409 is shown next to its control, in an alert.
    _act(page, "align")
    alert = page.locator("#fb-align [role=alert]")
    assert "“Mount platform” first" in alert.inner_text()  # the control's title

    page.locator("#mount_platform-serial").select_option(index=0)  # a unit on the shelf
    _act(page, "mount_platform")
    assert "Done" in page.locator("#fb-mount_platform").inner_text()
    assert page.locator("#fb-align").inner_text() == ""  # old messages cleared
    assert page.locator("#bench-mode").inner_text() == "caged"
    assert page.locator("#sim-clock").inner_text() == "0:10:00"
    assert page.locator("svg .svg-platform").count() == 2  # outline from above and the side
    # every form now sends the new sequence
    assert page.locator("#form-navigate input[name=expected_sequence]").input_value() == "1"

    _act(page, "align")  # 3600 s by default
    _act(page, "navigate")
    assert page.locator("#bench-mode").inner_text() == "navigate"
    assert page.locator("#bench-sequence").inner_text() == "3"

    page.locator("#drift_run-gyro").select_option("north")
    page.locator("#drift_run-duration_s").fill("600")
    _act(page, "drift_run")
    figure = page.locator("figure[data-strip-chart]")
    figure.locator("canvas").first.wait_for()
    wait_js(page, "document.querySelector('figure[data-strip-chart]').dataset.ready === 'true'")
    # the whole run is shown at once; replaying it is an option
    assert figure.get_attribute("data-playing") == "false" and _played(page) == 600
    assert figure.get_by_role("button", name="Replay").is_visible()
    result = figure.locator(".drift-result").inner_text()
    assert result.endswith("°/h")
    progress = figure.locator("progress")
    assert progress.get_attribute("max") == "600"
    figure.get_by_role("button", name="Replay").click()
    wait_js(page, "document.querySelector('figure[data-strip-chart]').dataset.playing === 'true'")
    # the progress bar advances in simulated time
    wait_js(page, "Number(document.querySelector('figure[data-strip-chart] progress').value) > 0")
    first = _played(page)
    wait_js(
        page,
        f"Number(document.querySelector('figure[data-strip-chart]').dataset.playedS) > {first}",
    )
    # fast-forward ×10 for a partial screenshot, then ×60 to the end
    figure.get_by_role("button", name="×10").click()
    assert figure.get_attribute("data-rate") == "10"
    assert figure.get_by_role("button", name="×10").get_attribute("aria-pressed") == "true"
    wait_js(page, "Number(document.querySelector('figure[data-strip-chart]').dataset.playedS) > 60")
    assert figure.locator(".drift-result").inner_text() == result  # never depends on playback
    page.locator("#strip-chart").screenshot(path=str(artifacts / "strip-chart.png"))
    figure.get_by_role("button", name="×60").click()
    assert figure.get_attribute("data-rate") == "60"
    wait_js(
        page,
        "document.querySelector('figure[data-strip-chart]').dataset.playing === 'false'",
        timeout=60000,
    )
    assert _played(page) == 600
    assert float(progress.evaluate("p => p.value")) == 600
    assert figure.get_by_role("button", name="Replay").is_visible()
    assert figure.locator(".drift-result").inner_text() == result

    # replay and "show all" jumps to the end at once
    figure.get_by_role("button", name="Replay").click()
    assert _played(page) < 600
    figure.get_by_role("button", name="Show all").click()
    assert _played(page) == 600

    # the log has the run, newest first, and the supervisor sees the truth
    first_row = page.locator(".event-log tbody tr").first
    assert "drift run" in first_row.inner_text()
    assert page.locator("#truth-panel").is_visible()
    assert page.locator("#truth-panel .verdict-pass, #truth-panel .verdict-fail").count() == 10

    # a stale page is told so
    other = page.context.new_page()
    other.goto(page.url)
    other.locator("#form-read_compass").get_by_role("button").click()
    other.locator("#fb-read_compass [role=status]").wait_for()
    other.close()
    _act(page, "read_synchros")
    assert "out of date" in page.locator("#fb-read_synchros [role=alert]").inner_text()
    page.goto(page.url)
    _act(page, "read_synchros")
    assert "AZ" in page.locator(".instrument").nth(1).inner_text()
    page.screenshot(path=str(artifacts / "bench.png"), full_page=True)

    # the shelf: the mounted unit marked, the supervisor adds one and may mount it next
    shelf = page.locator("#shelf")
    mounted_row = shelf.locator("tbody tr", has_text="mounted")
    assert mounted_row.count() == 1
    options = page.locator("#mount_platform-serial option")
    before = options.count()
    page.locator("#add_shelf_unit-serial").fill("12-0042")
    _act(page, "add_shelf_unit")
    assert "Done" in page.locator("#fb-add_shelf_unit").inner_text()
    assert page.locator("#shelf tbody tr[data-serial='12-0042']").is_visible()
    assert page.locator("#mount_platform-serial option").count() == before + 1
    page.locator("#shelf").screenshot(path=str(artifacts / "shelf.png"))
    # the data sheets, as the API gives them
    sheet = page.locator("#data-sheet")
    for summary in sheet.locator("details summary").all():
        summary.click()
    assert "a positive turn raises" in sheet.inner_text()
    sheet.screenshot(path=str(artifacts / "data-sheet.png"))


def test_controls_are_labelled_and_keyboard_reachable(admin_page, live_server: str) -> None:  # type: ignore[no-untyped-def]
    page = admin_page
    page.goto(f"{live_server}/benches")
    page.get_by_label("Bench name").fill("Keys")
    page.get_by_label("Latitude (degrees, north positive)").fill("40")
    page.get_by_role("button", name="Create bench").click()
    page.wait_for_url(re.compile(r".*/benches/\d+$"))
    unlabelled = page.evaluate(
        """() => [...document.querySelectorAll('.bench-controls input:not([type=hidden]), .bench-controls select')]
              .filter(el => !el.labels || el.labels.length === 0).map(el => el.id)"""
    )
    assert unlabelled == []
    # keyboard: focus the compass button, press Enter; focus stays on the control
    button = page.locator("#form-read_compass button")
    button.focus()
    page.keyboard.press("Enter")
    page.locator("#fb-read_compass [role=status]").wait_for()
    assert (
        page.evaluate(
            "document.activeElement.closest('form') && document.activeElement.closest('form').id"
        )
        == "form-read_compass"
    )
    assert "Heading" in page.locator("#fb-read_compass").inner_text()
