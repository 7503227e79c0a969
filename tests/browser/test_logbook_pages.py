"""The logbook pages in a real browser: plots drawn with their numbers beside them, the
browser's rows link to records, the supervisor's realignment form starts an epoch."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from sqlalchemy.orm import sessionmaker

from app.db.models import Role
from app.db.session import make_engine
from app.schemas.benches import BenchCreate
from app.schemas.logbook import GyrocompassCorrectionCreate, GyrocompassResultCreate
from app.services import benches as bench_service
from app.services import logbook as svc

pytestmark = pytest.mark.browser


def _seed(tmp_path: Path) -> int:
    engine = make_engine(f"sqlite:///{tmp_path / 'browser.db'}")
    factory = sessionmaker(bind=engine, expire_on_commit=False)
    rng = np.random.default_rng(12)
    values = np.concatenate([rng.normal(0.8, 8.5, 30), rng.normal(14.0, 8.5, 12)])
    with factory() as session:
        bench = bench_service.create_bench(
            session,
            BenchCreate(name="Bench A", latitude_deg=40.0, seed=8),
            actor="chief",
            role=Role.admin,
        )
        ids = []
        for i, v in enumerate(values):
            body = GyrocompassResultCreate(
                platform_serial=f"12-{3700 + i % 6}",
                platform_model="LN-12",
                azimuth_difference_arcmin=round(float(v), 2),
                level_north_south_arcmin=round(float(rng.normal(0, 3)), 2),
                level_east_west_arcmin=round(float(rng.normal(0, 3)), 2),
                source="simulated" if i % 3 else "entered",
            )
            ids.append(svc.record_result(session, bench.id, body, actor="tech").id)
        svc.correct_result(
            session,
            ids[4],
            GyrocompassCorrectionCreate(
                azimuth_difference_arcmin=1.0,
                level_north_south_arcmin=0.5,
                level_east_west_arcmin=-0.5,
                reason="read the wrong dial",
            ),
            actor="chief",
            role=Role.admin,
        )
    engine.dispose()
    return bench.id


def test_bench_logbook_and_browser(
    admin_page,
    live_server: str,
    artifacts: Path,  # type: ignore[no-untyped-def]
    tmp_path: Path,
) -> None:
    page = admin_page
    bench_id = _seed(tmp_path)
    page.goto(f"{live_server}/logbook/benches/{bench_id}")
    figures = page.locator("figure[data-plot]")
    assert figures.count() == 3
    for i in range(3):
        figures.nth(i).locator("canvas").wait_for(timeout=10000)
    assert page.get_by_text("Realignment recommended").is_visible()
    assert page.locator(".plot-numbers").count() == 2
    page.screenshot(path=str(artifacts / "logbook-bench.png"), full_page=True)
    page.goto(f"{live_server}/logbook")
    page.screenshot(path=str(artifacts / "logbook-browser.png"), full_page=True)
    page.locator("a[href^='/logbook/results/']").first.click()
    page.wait_for_url("**/logbook/results/*")
    assert page.get_by_role("heading", name="History").is_visible()
    page.goto(f"{live_server}/logbook/results/5")
    page.screenshot(path=str(artifacts / "logbook-result.png"), full_page=True)
    page.goto(f"{live_server}/logbook/platforms/12-3704")
    page.screenshot(path=str(artifacts / "logbook-platform.png"), full_page=True)
    page.goto(f"{live_server}/logbook/benches/{bench_id}")
    page.get_by_role("button", name="Record the realignment (starts epoch 1)").click()
    page.wait_for_url(f"**/logbook/benches/{bench_id}?saved=realignment-1")
    assert page.get_by_role("heading", name="Running average, epoch 1").is_visible()
    assert page.get_by_role("status").filter(has_text="epoch 1 starts now").is_visible()
