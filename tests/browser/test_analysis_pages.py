"""The Analysis pages in a real browser: live results, plots drawn, errors named."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.web.analysis import CALCULATORS
from tests.browser.conftest import wait_js

pytestmark = pytest.mark.browser


@pytest.mark.parametrize("slug", list(CALCULATORS))
def test_calculator_page(admin_page, live_server: str, artifacts: Path, slug: str) -> None:  # type: ignore[no-untyped-def]
    page = admin_page
    page.goto(f"{live_server}/analysis/{slug}")
    assert page.get_by_role("heading", name=CALCULATORS[slug].title, exact=True).is_visible()
    figures = page.locator("figure[data-plot]")
    for i in range(figures.count()):
        figures.nth(i).locator("canvas").wait_for(timeout=10000)
    page.screenshot(path=str(artifacts / f"analysis-{slug}.png"), full_page=True)


def test_live_update_and_error(admin_page, live_server: str, artifacts: Path) -> None:  # type: ignore[no-untyped-def]
    page = admin_page
    page.goto(f"{live_server}/analysis/platforms-required")
    heading = page.locator("#result h2")
    assert heading.inner_text() == "4 platforms"
    page.get_by_label("Half-interval k").fill("2")
    wait_js(
        page,
        "document.querySelector('#result h2') && document.querySelector('#result h2').innerText !== '4 platforms'",
    )
    assert heading.inner_text() == "70 platforms"  # ceil((1.96*8.5/2)^2) = ceil(69.4)
    page.locator("figure[data-plot] canvas").wait_for()
    page.get_by_label("Confidence γ").fill("1.5")
    alert = page.locator("#result [role=alert]")
    alert.wait_for()
    assert "confidence" in alert.inner_text()
    assert "0.999999" in alert.inner_text()
    page.screenshot(path=str(artifacts / "analysis-error.png"), full_page=True)
