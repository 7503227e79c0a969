"""A run's page and its step fragment are rendered once per stored stamp (the audit chain's
head and the bench's stamp) and answered from the render until something is written."""

from __future__ import annotations

from typing import Any

import pytest
from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import User
from app.db.users import Principal
from app.schemas.benches import BenchCreate
from app.schemas.runs import MeasurementCreate, RunCreate
from app.services import benches as bench_service
from app.services import runs as svc
from app.web import page_cache
from app.web import procedures as pages
from tests.conftest import csrf_from, login


@pytest.fixture
def run_id(db: Session, technician: User) -> int:
    bench = bench_service.create_bench(
        db, BenchCreate(name="Bay 7", latitude_deg=40.0, seed=11), actor="tech"
    )
    run = svc.start_run(
        db,
        RunCreate(procedure="table_leveling", bench_id=int(bench.id)),
        actor=Principal.of(technician),
    )
    return run.id


@pytest.fixture
def renders(monkeypatch: pytest.MonkeyPatch) -> list[str | None]:
    """The blocks rendered anew (a cache hit renders nothing)."""
    page_cache.pages.clear()
    made: list[str | None] = []
    real = pages._run_page

    def counting(*args: Any, **kwargs: Any) -> Any:
        made.append(kwargs.get("block"))
        return real(*args, **kwargs)

    monkeypatch.setattr(pages, "_run_page", counting)
    return made


def test_a_run_page_is_rendered_once_per_stamp(
    client: TestClient,
    db: Session,
    technician: User,
    run_id: int,
    renders: list[str | None],
) -> None:
    login(client, "tech")
    first = client.get(f"/runs/{run_id}")
    second = client.get(f"/runs/{run_id}")
    assert first.status_code == second.status_code == 200
    assert renders == [None], "the second request must be answered from the first render"
    assert first.text == second.text
    # the session's own CSRF token is in every form, never the placeholder
    assert page_cache.CSRF_PLACEHOLDER not in second.text
    assert csrf_from(second.text) and csrf_from(second.text) in second.text

    # a write to the run: rendered anew, and it shows
    svc.decide_step(db, run_id, _decision("clear_platen"), actor=Principal.of(technician))
    svc.take_measurement(
        db,
        run_id,
        MeasurementCreate(step="level", name="level_0_div", source="entered", value=1.25),
        actor=Principal.of(technician),
    )
    third = client.get(f"/runs/{run_id}")
    assert renders == [None, None]
    assert "1.25" in third.text and third.text != second.text

    # any other audited write (here another bench) may change what a live analysis reads
    bench_service.create_bench(db, BenchCreate(name="Bay 8", latitude_deg=41.0), actor="tech")
    client.get(f"/runs/{run_id}")
    assert renders == [None, None, None]


def test_the_step_fragment_is_the_step_alone(
    client: TestClient, run_id: int, renders: list[str | None]
) -> None:
    login(client, "tech")
    page = client.get(f"/runs/{run_id}").text
    fragment = client.get(f"/runs/{run_id}/step", headers={"HX-Request": "true"})
    assert fragment.status_code == 200
    assert fragment.headers["vary"] == "HX-Request"
    text = fragment.text
    assert "<html" not in text and "The run's record" not in text
    assert text.lstrip().startswith('<div id="run-live"') and "Step 1 of" in text
    assert 'id="next-text"' in text and 'aria-label="Steps of the procedure"' in text
    # the same step as the whole page shows, with this session's token in its forms
    assert text.strip() in page
    assert page_cache.CSRF_PLACEHOLDER not in text and csrf_from(page) in text
    assert renders == [None, "step"]
    client.get(f"/runs/{run_id}/step", headers={"HX-Request": "true"})
    assert renders == [None, "step"]
    # nobody to wait for on a technician's step: no polling
    assert "hx-trigger" not in text


def test_a_missing_run_is_404(client: TestClient, technician: User) -> None:
    login(client, "tech")
    assert client.get("/runs/999999/step").status_code == 404
    assert client.get("/runs/2147483648/step").status_code == 404


def test_the_viewer_who_can_only_wait_polls() -> None:
    from app.procedures.catalog import PROCEDURES

    proc = PROCEDURES["running_average_realignment"]
    record = proc.step("record")
    review = proc.step("review")

    class _Run:
        pass

    assert pages._waiting_on_other(_Run(), record, supervisor=False)  # type: ignore[arg-type]
    assert not pages._waiting_on_other(_Run(), record, supervisor=True)  # type: ignore[arg-type]
    assert not pages._waiting_on_other(_Run(), review, supervisor=False)  # type: ignore[arg-type]
    assert not pages._waiting_on_other(_Run(), None, supervisor=False)  # type: ignore[arg-type]


def _decision(step: str) -> Any:
    from app.schemas.runs import DecisionCreate

    return DecisionCreate(step=step)
