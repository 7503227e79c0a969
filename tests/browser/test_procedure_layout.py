"""The run page at 1024×768 and on a tablet (768×1024), by keyboard, and its printed report
(issue 10: "Works at 1024×768 and on a tablet; every control reachable by keyboard and
labelled"; "a printable run report … check it with Chromium's print-to-PDF").

The step with the most measurements (the accelerometer scale factor test, 24 readings) must
fit its card: no page-wide horizontal scroll, its readings table within its box. Tabbing
through the current step reaches every control of it, and each has an accessible name. The
report prints without controls, with its tables and both signatures. Screenshots and the PDF:
test-artifacts/layout/."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.browser._procedure_pages import (
    PASSWORDS,
    LiveServer,
    control,
    create_bench,
    current_step,
    decide,
    login,
    logout,
    start_run,
    take_readings,
    type_value,
)

pytestmark = pytest.mark.browser

SIZES = {"desktop": (1024, 768), "tablet": (768, 1024)}

#: The accessible name of the focused element, as a screen reader would announce it (the
#: parts of the accessible-name computation these pages use: aria-label, aria-labelledby,
#: <label for>, the content of a button, link or summary).
_NAME = """() => {
  const el = document.activeElement;
  if (!el || el === document.body) return {tag: "", name: "", inStep: false};
  const text = (n) => (n ? n.textContent.replace(/\\s+/g, " ").trim() : "");
  let name = el.getAttribute("aria-label") || "";
  const by = el.getAttribute("aria-labelledby");
  if (!name && by) name = by.split(/\\s+/).map((i) => text(document.getElementById(i))).join(" ");
  if (!name && el.labels && el.labels.length) name = Array.from(el.labels).map(text).join(" ");
  if (!name && ["BUTTON", "A", "SUMMARY"].includes(el.tagName)) name = text(el);
  const step = document.getElementById("step");
  return {tag: el.tagName, id: el.id, name: name.trim(), inStep: !!(step && step.contains(el)),
          html: el.outerHTML.slice(0, 120), sw: el.scrollWidth, cw: el.clientWidth};
}"""

#: Every control of the current step a keyboard can reach (visible, not disabled).
_FOCUSABLE = """() => Array.from(document.querySelectorAll(
    '#step a[href], #step button, #step input:not([type=hidden]), #step select, '
    + '#step textarea, #step summary'))
  .filter((e) => !e.disabled && e.checkVisibility()).length"""


@pytest.fixture
def server(tmp_path: Path) -> Iterator[LiveServer]:
    s = LiveServer(tmp_path / "layout.db", tmp_path / "var")
    s.start()
    s.add_users("tech", "super")
    yield s
    s.stop()


@pytest.fixture
def folder(artifacts: Path) -> Path:
    out = artifacts / "layout"
    out.mkdir(exist_ok=True)
    return out


def _bench(page, server: LiveServer) -> tuple[int, str]:  # type: ignore[no-untyped-def]
    """A bench and an in-spec platform of its shelf (the supervisor's shelf panel)."""
    login(page, server.url, "super")
    bench_id = create_bench(page, server.url, "Layout bench", 12)
    rows = page.locator("#shelf tbody tr").all()
    serial = next(
        r.get_attribute("data-serial") or ""
        for r in rows
        if r.locator("td").last.inner_text().strip() == "in spec"
    )
    logout(page)
    return bench_id, serial


def _fits(page) -> None:  # type: ignore[no-untyped-def]
    width = page.evaluate("window.innerWidth")
    assert page.evaluate("document.documentElement.scrollWidth") <= width
    # the readings table fits its box: no control hidden behind a horizontal scroll
    box = page.evaluate(
        """() => { const t = document.querySelector('#step table.take');
                   const w = t.parentElement; return [t.scrollWidth, w.clientWidth]; }"""
    )
    assert box[0] <= box[1] + 1, box
    right = page.evaluate(
        """() => Math.max(...Array.from(document.querySelectorAll('#step button'))
                 .filter((b) => b.checkVisibility())
                 .map((b) => b.getBoundingClientRect().right))"""
    )
    assert right <= width, right


def _tab_through_step(page) -> list[dict[str, str]]:  # type: ignore[no-untyped-def]
    """Tab from the step's heading to the end of the step; each control focused on the way."""
    page.evaluate(
        "() => { const h = document.getElementById('step-h'); h.tabIndex = -1; h.focus(); }"
    )
    seen: list[dict[str, str]] = []
    for _ in range(400):
        page.keyboard.press("Tab")
        info = page.evaluate(_NAME)
        if not info["inStep"]:
            break
        seen.append(info)
    return seen


def test_scale_factor_step_fits_and_is_keyboard_reachable(page, server: LiveServer, folder) -> None:  # type: ignore[no-untyped-def]
    bench_id, serial = _bench(page, server)
    login(page, server.url, "tech")
    start_run(page, server.url, "platform_acceptance_tests", bench_id, serial)
    control(page, "set_table", azimuth_deg=0, tilt_deg=0)
    control(page, "mount_platform", serial=serial)
    decide(page)
    # the gyrocompass test from an instrument's values (the table's own alignment is not
    # what this test is about), then the 24 readings of the scale factor test on the bench
    for name, value in (
        ("azimuth_arcmin", "0.8"),
        ("level_north_south_arcmin", "1.5"),
        ("level_east_west_arcmin", "-2"),
    ):
        type_value(page, name, value)
    decide(page)
    assert current_step(page) == "accel_scale_factor_test"
    assert page.locator("#step table.take tbody tr").count() == 24
    for label, (w, h) in SIZES.items():
        page.set_viewport_size({"width": w, "height": h})
        page.screenshot(path=str(folder / f"scale-factor-empty-{label}.png"), full_page=True)
        _fits(page)
    control(page, "set_mode", mode="caged")
    take_readings(page)
    assert page.locator("#live-h").count() == 1
    for label, (w, h) in SIZES.items():
        page.set_viewport_size({"width": w, "height": h})
        page.screenshot(path=str(folder / f"scale-factor-taken-{label}.png"), full_page=True)
        _fits(page)

    seen = _tab_through_step(page)
    unnamed = [s for s in seen if not s["name"]]
    assert not unnamed, repr(unnamed)
    assert len(seen) == page.evaluate(_FOCUSABLE), (len(seen), seen[-3:])
    names = [s["name"] for s in seen]
    # each row's controls say which measurement they take
    assert any(n.startswith("Read again on the bench — North accelerometer") for n in names)
    assert sum(n.startswith("Type it from an instrument — ") for n in names) == 24
    assert any(n.startswith("Record this attempt") for n in names)
    # a typed-entry form opened by keyboard: its field and button come next, labelled
    summary = page.locator("#m-sf_t30_a0_north_g summary")
    summary.focus()
    page.keyboard.press("Enter")
    page.keyboard.press("Tab")
    info = page.evaluate(_NAME)
    assert info["id"] == "value-sf_t30_a0_north_g" and "North accelerometer" in info["name"]


def _sign(page, server: LiveServer, user: str, run_id: int) -> None:  # type: ignore[no-untyped-def]
    login(page, server.url, user)
    page.goto(f"{server.url}/runs/{run_id}")
    page.locator("#sign-password").fill(PASSWORDS[user])
    with page.expect_navigation():
        page.get_by_role("button", name="Sign:").click()
    logout(page)


def test_signed_run_and_its_printed_report(page, server: LiveServer, folder) -> None:  # type: ignore[no-untyped-def]
    bench_id, _serial = _bench(page, server)
    login(page, server.url, "tech")
    run_id = start_run(page, server.url, "table_leveling", bench_id)
    decide(page)
    for name, value in (
        ("level_0_div", "0.4"),
        ("level_90_div", "-0.2"),
        ("level_180_div", "0.4"),
        ("level_270_div", "-0.2"),
    ):
        type_value(page, name, value)
    decide(page)
    assert current_step(page) is None
    logout(page)
    _sign(page, server, "tech", run_id)
    _sign(page, server, "super", run_id)

    login(page, server.url, "super")
    for label, (w, h) in SIZES.items():
        page.set_viewport_size({"width": w, "height": h})
        page.goto(f"{server.url}/runs/{run_id}")
        page.screenshot(path=str(folder / f"signed-run-{label}.png"), full_page=True)
        assert page.evaluate("document.documentElement.scrollWidth") <= w
        assert page.locator("#signoffs li").count() == 2

    page.set_viewport_size({"width": 1024, "height": 768})
    page.goto(f"{server.url}/runs/{run_id}/report")
    pdf = page.pdf(path=str(folder / "report.pdf"), format="A4")
    assert pdf.startswith(b"%PDF") and len(pdf) > 5_000
    page.emulate_media(media="print")
    page.set_viewport_size({"width": 794, "height": 1123})  # A4 at 96 dpi
    page.screenshot(path=str(folder / "report-print.png"), full_page=True)
    # printed: no controls, the tables within the page, both signatures
    visible_controls = page.evaluate(
        """() => Array.from(document.querySelectorAll('button, input, select, textarea, nav'))
                 .filter((e) => e.checkVisibility()).length"""
    )
    assert visible_controls == 0
    assert page.evaluate("document.documentElement.scrollWidth") <= 794
    rows = page.locator(".signatures tbody tr")
    assert rows.count() == 2
    assert "performed" in rows.nth(0).inner_text() and "reviewed" in rows.nth(1).inner_text()
    assert page.locator(".report table.measurements").count() >= 1
