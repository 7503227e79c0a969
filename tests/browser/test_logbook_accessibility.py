"""The logbook pages at 1024×768 in a real browser: the result tables fit (no column off-screen),
the charts' count axes tick at whole numbers, and axe-core finds no serious or critical
accessibility violation on the browser, a bench's logbook, a platform's history and a record.

axe-core is vendored for the tests (``tests/browser/vendor/axe.min.js``) and injected with
``page.add_script_tag``; the context bypasses the app's CSP for that script only (the app's own
pages load no inline script)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from sqlalchemy.orm import sessionmaker

from app.db.models import Role
from app.db.session import make_engine
from app.schemas.benches import BenchCreate
from app.schemas.logbook import GyrocompassResultCreate
from app.services import benches as bench_service
from app.services import logbook as svc
from tests.browser.conftest import ARTIFACTS
from tests.browser.test_logbook_pages import _seed

pytestmark = pytest.mark.browser

AXE = Path(__file__).resolve().parent / "vendor" / "axe.min.js"
WIDTH, HEIGHT = 1024, 768


@pytest.fixture
def small_page(browser: Any, live_server: str) -> Iterator[Any]:
    """A 1024×768 page logged in as a fresh first admin."""
    context = browser.new_context(viewport={"width": WIDTH, "height": HEIGHT}, bypass_csp=True)
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.goto(live_server + "/setup")
    page.get_by_label("Username").fill("chief")
    page.get_by_label("Password (at least 8 characters)").fill("install-day-1")
    page.get_by_label("Repeat the password").fill("install-day-1")
    page.get_by_role("button", name="Create administrator").click()
    page.wait_for_url(live_server + "/")
    yield page
    context.close()
    assert not errors, errors


def _small_bench(tmp_path: Path) -> int:
    """A second bench, its name and serials as long as a facility's, with three results (few
    enough that a chart's count axes would tick at halves)."""
    engine = make_engine(f"sqlite:///{tmp_path / 'browser.db'}")
    factory = sessionmaker(bind=engine, expire_on_commit=False)
    with factory() as session:
        bench = bench_service.create_bench(
            session,
            BenchCreate(name="Tilt table 2, north bay", latitude_deg=40.0, seed=9),
            actor="chief",
            role=Role.admin,
        )
        for i, v in enumerate((2.25, -14.5, 16.75)):
            body = GyrocompassResultCreate(
                platform_serial=f"12-3704-R{i}",
                platform_model="LN-12",
                azimuth_difference_arcmin=v,
                level_north_south_arcmin=-11.25,
                level_east_west_arcmin=-10.5,
            )
            svc.record_result(session, bench.id, body, actor="technician2")
    engine.dispose()
    return bench.id


def _pages(live_server: str, bench_id: int) -> dict[str, str]:
    return {
        "browser": f"{live_server}/logbook",
        "bench": f"{live_server}/logbook/benches/{bench_id}",
        "platform": f"{live_server}/logbook/platforms/12-3704",
        "result": f"{live_server}/logbook/results/5",
    }


def test_result_tables_fit_1024(small_page: Any, live_server: str, tmp_path: Path) -> None:
    page = small_page
    bench_id = _seed(tmp_path)
    _small_bench(tmp_path)
    ARTIFACTS.mkdir(exist_ok=True)
    for name, url in _pages(live_server, bench_id).items():
        if name == "result":
            continue
        page.goto(url)
        page.wait_for_load_state("networkidle")
        assert page.evaluate("document.documentElement.scrollWidth") <= WIDTH, name
        table = page.locator("table.logbook-table").first
        table.scroll_into_view_if_needed()
        page.screenshot(path=str(ARTIFACTS / f"logbook-{name}-1024.png"))
        box = table.bounding_box()
        card = page.locator("table.logbook-table").first.locator("xpath=ancestor::section[1]")
        card_box = card.bounding_box()
        assert box is not None and card_box is not None
        assert box["x"] + box["width"] <= card_box["x"] + card_box["width"] + 0.5, name
        for header in ("Result", "Azimuth difference", "Verdict", "Status"):
            cell = table.locator("thead th", has_text=header).first.bounding_box()
            assert cell is not None, (name, header)
            assert cell["x"] >= 0 and cell["x"] + cell["width"] <= WIDTH, (name, header, cell)


_SPLITS = """(args) => {
    const [id, axis] = args;
    for (const fig of document.querySelectorAll("figure[data-plot]")) {
        const spec = JSON.parse(fig.querySelector("script[type='application/json']").textContent);
        if (spec.id === id && fig._uplot) return fig._uplot.axes[axis]._splits;
    }
    return null;
}"""


def test_count_axes_tick_at_whole_numbers(
    small_page: Any, live_server: str, tmp_path: Path
) -> None:
    page = small_page
    bench_id = _small_bench(tmp_path)
    page.goto(f"{live_server}/logbook/benches/{bench_id}")
    page.wait_for_function("document.querySelectorAll('figure[data-drawn]').length === 3")
    for plot, axis in (("histogram", 1), ("control", 0), ("cusum", 0)):
        splits = page.evaluate(_SPLITS, [plot, axis])
        assert splits, (plot, axis)
        assert all(float(v).is_integer() for v in splits), (plot, axis, splits)


def _serious(page: Any) -> list[str]:
    """axe-core's serious and critical violations on the page as it stands."""
    if not page.evaluate("typeof window.axe !== 'undefined'"):
        page.add_script_tag(path=str(AXE))
    result = page.evaluate("async () => await axe.run(document, {resultTypes: ['violations']})")
    return [
        f"{v['id']} ({v['impact']}): {v['help']} — "
        + "; ".join(str(n["target"][0]) if n["target"] else "?" for n in v["nodes"][:5])
        for v in result["violations"]
        if v["impact"] in ("serious", "critical")
    ]


def test_no_serious_accessibility_violations(
    small_page: Any, live_server: str, tmp_path: Path
) -> None:
    page = small_page
    bench_id = _seed(tmp_path)
    found: dict[str, list[str]] = {}
    for name, url in _pages(live_server, bench_id).items():
        page.goto(url)
        page.wait_for_load_state("networkidle")
        if bad := _serious(page):
            found[name] = bad
    # the pages with a failed form: the summaries at the top, the errors beside the fields
    page.goto(f"{live_server}/logbook?date_from=12/15/2026")
    if bad := _serious(page):
        found["browser, bad date"] = bad
    page.goto(f"{live_server}/logbook/benches/{bench_id}")
    page.fill("#azimuth_difference_arcmin", "east")
    page.get_by_role("button", name="Record (limits").click()
    page.wait_for_load_state("networkidle")
    assert page.locator("#error-summary").is_visible()
    if bad := _serious(page):
        found["bench, bad result"] = bad
    page.goto(f"{live_server}/logbook/results/5")
    page.get_by_role("button", name="Record the correction").click()
    page.wait_for_load_state("networkidle")
    if bad := _serious(page):
        found["result, bad correction"] = bad
    assert not found, found
    # the check can fail: an unlabelled field and a link without text are caught
    page.evaluate(
        """() => { const main = document.querySelector('main');
                   main.insertAdjacentHTML('beforeend', '<input id="bare"><a href="/x"></a>'); }"""
    )
    caught = " ".join(_serious(page))
    assert "label" in caught and "link-name" in caught, caught
