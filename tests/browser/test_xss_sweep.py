"""Markup in every user-supplied text field is shown as text on every page that shows it
(issue 11: XSS). Each field gets a payload; each page is loaded in Chromium; nothing from a
payload becomes an element or runs.

The pages' Content-Security-Policy would block an inline script even if escaping failed, so the
test looks for the payloads' *elements* in the DOM (an ``img`` or ``script`` a payload would
have made) as well as for the side effect, and for the payload's text shown as text.
"""

from __future__ import annotations

from pathlib import Path

import httpx
import pytest
from sqlalchemy.orm import Session

from app.db.session import make_engine
from app.services.accounts import issue_token
from tests.browser._procedure_pages import LiveServer, login

pytestmark = pytest.mark.browser

#: One payload per kind of breakout: an element, an attribute break, a script, a URL.
PAYLOADS = [
    '<img src=x id=xss-img onerror="window.__xss=1">',
    '"><svg id=xss-svg onload="window.__xss=2">',
    "<script id=xss-script>window.__xss=3</script>",
    "javascript:window.__xss=4//",
]


def _mark(i: int) -> str:
    return f"P{i}{PAYLOADS[i % len(PAYLOADS)]}"


@pytest.fixture
def server(tmp_path: Path):  # type: ignore[no-untyped-def]
    live = LiveServer(tmp_path / "xss.db", tmp_path / "var")
    live.start()  # migrates the database
    live.add_users("tech", "super")
    yield live
    live.stop()


def _token(server: LiveServer, username: str) -> str:
    from app.db.users import get_user_by_username

    engine = make_engine(server.db_url)
    try:
        with Session(engine) as session:
            user = get_user_by_username(session, username)
            assert user is not None
            token = issue_token(session, user, label=_mark(0)).token
            session.commit()
            return token
    finally:
        engine.dispose()


def test_markup_in_every_text_field_stays_text(page, server: LiveServer) -> None:  # type: ignore[no-untyped-def]
    sup = httpx.Client(
        base_url=server.url + "/api/v1",
        headers={"Authorization": f"Bearer {_token(server, 'super')}"},
    )
    site = sup.post(
        "/sites", json={"name": _mark(1), "latitude_deg": 40.0, "platform_model": _mark(2)[:60]}
    )
    assert site.status_code == 201, site.text
    bench = sup.post(
        "/benches",
        json={"name": _mark(3), "latitude_deg": 40.0, "site_id": site.json()["id"], "seed": 5},
    )
    assert bench.status_code == 201, bench.text
    bench_id = bench.json()["id"]
    serial = _mark(0)[:60]
    shelf = sup.post(f"/benches/{bench_id}/shelf", json={"model": "LN-12", "serial": serial})
    assert shelf.status_code in (200, 201), shelf.text
    result = sup.post(
        f"/benches/{bench_id}/gyrocompass-results",
        json={
            "platform_serial": serial,
            "azimuth_difference_arcmin": 1.0,
            "level_north_south_arcmin": 0.5,
            "level_east_west_arcmin": -0.5,
            "note": _mark(1),
        },
    )
    assert result.status_code == 201, result.text
    rid = result.json()["id"]
    assert (
        sup.post(
            f"/gyrocompass-results/{rid}/corrections",
            json={
                "azimuth_difference_arcmin": 1.5,
                "level_north_south_arcmin": 0.5,
                "level_east_west_arcmin": -0.5,
                "reason": _mark(2),
            },
        ).status_code
        == 201
    )
    run = sup.post("/runs", json={"procedure": "table_leveling", "bench_id": bench_id})
    assert run.status_code == 201, run.text
    run_id = run.json()["id"]
    assert sup.post(f"/runs/{run_id}/abort", json={"reason": _mark(3)}).status_code == 200
    aligned = sup.post(
        f"/benches/{bench_id}/realignments",
        json={"azimuth_correction_arcmin": 1.0, "note": _mark(2)},
    )
    assert aligned.status_code == 201, aligned.text

    login(page, server.url, "super")
    pages = [
        "/",
        "/sites",
        "/benches",
        f"/benches/{bench_id}",
        "/procedures",
        f"/runs/{run_id}",
        f"/runs/{run_id}/report",
        "/logbook",
        f"/logbook/benches/{bench_id}",
        f"/logbook/results/{rid}",
        "/account",
        f"/benches/{bench_id}/truth",
    ]
    dialogs: list[str] = []
    page.on("dialog", lambda d: (dialogs.append(d.message), d.dismiss()))
    for path in pages:
        response = page.goto(server.url + path)
        assert response is not None and response.status == 200, path
        page.wait_for_timeout(100)  # let htmx fragments (the bench's runs panel) arrive
        made = page.evaluate(
            "() => [window.__xss, document.querySelectorAll('#xss-img, #xss-svg, #xss-script')"
            ".length, [...document.querySelectorAll('a[href^=\"javascript:\"]')].length]"
        )
        assert made == [None, 0, 0], (path, made)
    assert not dialogs
    # the payloads are shown, as text, where the records are
    page.goto(f"{server.url}/runs/{run_id}")
    assert PAYLOADS[3 % len(PAYLOADS)] in page.locator("body").inner_text()
    page.goto(f"{server.url}/logbook/results/{rid}")
    assert (
        "<img src=x" in page.locator("body").inner_text()
        or "<svg" in page.locator("body").inner_text()
    )
