"""The bench page's layout at 1280 px after a trainee's findings: the event log and the
supervisor's shelf fit their cards (no column off-screen, no word broken), the leveling screws are
drawn over the base, the tilt-axis label clears the platform outline, a fractional pot turn
passes the browser's validation, and a gyro drift test's strip chart is shown whole.
Screenshot: test-artifacts/bench-layout.png."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.browser.conftest import wait_js

pytestmark = pytest.mark.browser


def _act(page, name: str, **fields: object) -> None:  # type: ignore[no-untyped-def]
    form = page.locator(f"#form-{name}")
    for key, value in fields.items():
        field = form.locator(f"[name={key}]")
        if field.evaluate("e => e.tagName") == "SELECT":
            field.select_option(str(value))
        else:
            field.fill(str(value))
    form.get_by_role("button").click()
    form.locator(".action-feedback [role=status], .action-feedback [role=alert]").wait_for()


def _fits(page, selector: str) -> tuple[int, int]:  # type: ignore[no-untyped-def]
    """(the table's scroll width, its wrapper's width)."""
    return tuple(
        page.evaluate(
            """s => { const t = document.querySelector(s);
                      const w = t.closest('.table-scroll') || t.parentElement;
                      return [t.scrollWidth, w.clientWidth]; }""",
            selector,
        )
    )


def test_tables_fit_and_drawing_order(admin_page, live_server: str, artifacts: Path) -> None:  # type: ignore[no-untyped-def]
    page = admin_page
    page.goto(f"{live_server}/benches")
    page.get_by_label("Bench name").fill("Layout")
    page.get_by_label("Latitude (degrees, north positive)").fill("40")
    page.get_by_label("Seed").fill("9")
    page.get_by_role("button", name="Create bench").click()
    page.wait_for_url(re.compile(r".*/benches/\d+$"))

    _act(page, "mount_platform")
    # a fractional turn the API accepts passes the browser's own validation too
    turns = page.locator("#adjust_bias_pot-turns")
    turns.fill("-0.274")
    assert turns.evaluate("e => e.checkValidity()")
    _act(page, "adjust_bias_pot", axis="north", turns="-0.274")
    assert "Done" in page.locator("#fb-adjust_bias_pot").inner_text()
    assert page.locator("#set_mode-mode").input_value() == "caged"  # the current mode
    _act(page, "set_mode", mode="align")
    assert page.locator("#set_mode-mode").input_value() == "align"
    _act(page, "align", duration_s=600)
    _act(page, "navigate")  # with its long warning in the log
    _act(page, "gyro_drift_test", gyro="azimuth", duration_s=300)

    # the gyro drift test's chart, the whole run shown without pressing anything
    figure = page.locator("figure[data-strip-chart]")
    wait_js(page, "document.querySelector('figure[data-strip-chart]').dataset.ready === 'true'")
    assert "Gyro drift test #" in figure.inner_text()
    assert float(figure.get_attribute("data-played-s") or 0) == 300
    assert figure.get_attribute("data-playing") == "false"

    # the log and the shelf (with the supervisor's Faults column) fit their cards
    for selector in ("table.event-log", "table.shelf"):
        width, box = _fits(page, selector)
        assert width <= box, (selector, width, box)
    for header in ("User", "Sim time"):
        cell = page.locator("table.event-log thead th", has_text=header)
        assert cell.is_visible()
        right = cell.evaluate("e => e.getBoundingClientRect().right")
        card = page.locator("table.event-log").evaluate(
            "e => e.closest('.card').getBoundingClientRect().right"
        )
        assert right <= card
    faults = page.locator("table.shelf thead th", has_text="Faults")
    assert faults.evaluate(
        "e => e.getBoundingClientRect().right <= e.closest('.card').getBoundingClientRect().right"
    )
    # no word is broken: the log's lists wrap between words and pairs only
    breaks = page.evaluate(
        """() => [...document.querySelectorAll('.event-log dd, .event-log dt')]
              .map(e => getComputedStyle(e))
              .filter(s => s.wordBreak !== 'normal' || s.overflowWrap === 'anywhere').length"""
    )
    assert breaks == 0
    warning = page.locator(".event-log .reading-warning dd").first
    assert warning.is_visible()

    # the screws are drawn over the base and the platen (after them in the SVG)
    order = page.evaluate(
        """() => { const svg = document.querySelector('svg.table-svg');
                   const all = [...svg.querySelectorAll('*')];
                   const i = s => all.indexOf(svg.querySelector(s));
                   return [i('.svg-base'), i('.svg-platen'), i('.svg-screws')]; }"""
    )
    assert 0 <= order[0] < order[2] and order[1] < order[2]
    # the tilt-axis label clears the platform outline
    overlap = page.evaluate(
        """() => { const svg = document.querySelector('svg.table-svg');
                   const a = svg.querySelector('.svg-axis-label').getBoundingClientRect();
                   const b = svg.querySelector('.svg-platform').getBoundingClientRect();
                   return !(a.right <= b.left || b.right <= a.left ||
                            a.bottom <= b.top || b.bottom <= a.top); }"""
    )
    assert overlap is False
    page.screenshot(path=str(artifacts / "bench-layout.png"), full_page=True)
