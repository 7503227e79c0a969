"""The procedure pages' wording and numbers (issue 10, "Behaviour a technician relies on"):
a failed attempt that only means "not yet", strip charts by their sample count, numbers bound
to their units, limits to three significant figures, the typed-entry form opened only for a
refused typed value, an instruction step's record, the report's bench name, and the plots of a
run with their numbers beside them."""

from __future__ import annotations

import html
import re
from typing import Any

import pytest
from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import User
from app.db.users import Principal
from app.schemas.benches import BenchCreate
from app.schemas.runs import DecisionCreate, MeasurementCreate, RunCreate, RunPublic
from app.services import benches as bench_service
from app.services import runs as svc
from app.web import page_cache
from app.web import procedures as pages
from tests.conftest import csrf_from, login

NBSP = "\u00a0"


@pytest.fixture
def bench_id(db: Session) -> int:
    record = bench_service.create_bench(
        db, BenchCreate(name="Bay 3 tilt table", latitude_deg=40.0, seed=5), actor="tech"
    )
    return int(record.id)


def _start(
    db: Session, user: User, bench_id: int, procedure: str, serial: str | None = None
) -> int:
    run = svc.start_run(
        db,
        RunCreate(procedure=procedure, bench_id=bench_id, platform_serial=serial),
        actor=Principal.of(user),
    )
    return run.id


def _enter(db: Session, user: User, run_id: int, step: str, name: str, **kw: Any) -> RunPublic:
    return svc.take_measurement(
        db,
        run_id,
        MeasurementCreate(step=step, name=name, source="entered", **kw),
        actor=Principal.of(user),
    )


def _decide(db: Session, user: User, run_id: int, step: str) -> RunPublic:
    return svc.decide_step(db, run_id, DecisionCreate(step=step), actor=Principal.of(user))


def _text(page: str) -> str:
    """The page's text: tags dropped, entities decoded (a no-break space stays one)."""
    return html.unescape(re.sub(r"<[^>]+>", "", page))


def _leveling_repeated(db: Session, user: User, bench_id: int) -> int:
    """A leveling run whose first level attempt was far off level (so it repeats)."""
    run_id = _start(db, user, bench_id, "table_leveling")
    _decide(db, user, run_id, "clear_platen")
    for name, value in (
        ("level_0_div", 12.0),
        ("level_90_div", 3.0),
        ("level_180_div", -10.0),
        ("level_270_div", -2.0),
    ):
        _enter(db, user, run_id, "level", name, value=value)
    run = _decide(db, user, run_id, "level")
    attempt = next(s for s in run.steps if s.key == "level").attempts[0]
    assert (attempt.verdict, attempt.outcome) == ("fail", "repeat")
    return run_id


def test_a_repeat_reads_not_yet_and_an_instruction_reads_done(
    client: TestClient, db: Session, technician: User, bench_id: int
) -> None:
    run_id = _leveling_repeated(db, technician, bench_id)
    login(client, "tech")
    for path in (f"/runs/{run_id}", f"/runs/{run_id}/report"):
        text = _text(client.get(path).text)
        assert "Attempt 1: not within spec yet → repeat the step (tech, " in text, path
        assert "fail → repeated" not in text and "→ went on" not in text, path
        assert re.search(r"Done \(tech, \d{4}-\d\d-\d\d \d\d:\d\d:\d\d UTC\)", text), path
        assert "Attempt 1: — →" not in text, path
        assert "Read, turn the screws, repeat — in progress, not within spec yet" in text, path
    page = client.get(f"/runs/{run_id}").text
    assert 'class="verdict verdict-notyet"' in page


def test_the_report_names_the_bench(
    client: TestClient, db: Session, technician: User, bench_id: int
) -> None:
    run_id = _start(db, technician, bench_id, "table_leveling")
    login(client, "tech")
    text = _text(client.get(f"/runs/{run_id}/report").text)
    assert f"Bay 3 tilt table (bench {bench_id})" in text


def test_limits_to_three_significant_figures_and_units_bound(
    client: TestClient, db: Session, technician: User, bench_id: int
) -> None:
    run_id = _leveling_repeated(db, technician, bench_id)
    login(client, "tech")
    for path in (f"/runs/{run_id}", f"/runs/{run_id}/report"):
        text = _text(client.get(path).text)
        # no limit printed with more than three significant figures
        for limit in re.findall(r"(?:≤|≥|±) ?([0-9.]+)", text):
            digits = limit.replace(".", "").lstrip("0")
            assert len(digits) <= 3, (path, limit)
        assert " ′" not in text and " ″" not in text and " °" not in text, path
    assert pages.sig3(7.14594) == "7.15" and pages.sig3(0.0003) == "0.0003"
    assert pages.sig3(-0.000312345) == "−0.000312" and pages.sig3(1234.0) == "1230"
    assert pages.with_unit("+0.5", "g") == "+0.5 g" and pages.with_unit("+2", "°/h") == "+2 °/h"
    # every number with its unit sits in a span that never wraps
    page = client.get(f"/runs/{run_id}/report").text
    assert re.search(r'<span class="nowrap">\+12 div</span>', page), "value not bound"
    assert '<td class="num"><span class="nowrap">' in page
    assert pages.with_unit("+8.883", "′") == "+8.883′"
    assert pages.keep_together("+8.883 ′ east of north") == "+8.883′ east of north"
    assert pages.keep_together("+1.32 turns (raises it)") == f"+1.32{NBSP}turns (raises it)"


def test_a_strip_chart_reads_as_its_sample_count(
    client: TestClient, db: Session, technician: User, bench_id: int
) -> None:
    record = bench_service.get_bench(db, bench_id)
    serial = bench_service.truth(db, record)["shelf"][0]["serial"]
    run_id = _start(db, technician, bench_id, "gyro_drift_trimming", serial)
    _enter(db, technician, run_id, "align", "time_in_align_s", value=8000.0)
    _decide(db, technician, run_id, "align")
    chart = "\n".join(f"{10 * i}, {0.001 * i:.4f}" for i in range(31))
    run = _enter(db, technician, run_id, "north_drift", "north_chart", series=chart)
    taken = next(s for s in run.steps if s.key == "north_drift").attempts[-1].measurements[0]
    assert taken.kind == "series" and taken.value == 31
    login(client, "tech")
    text = _text(client.get(f"/runs/{run_id}").text)
    assert "31 samples" in text and "+31 V" not in text and "V samples" not in text
    _decide(db, technician, run_id, "north_drift")
    report = _text(client.get(f"/runs/{run_id}/report").text)
    assert "31 samples" in report and "+31 V" not in report
    assert pages.measured_text(1.0, "V", "series") == "1 sample"


def _details_of(page: str, name: str) -> str:
    row = page[page.index(f'id="m-{name}"') :]
    return row[row.index("<details") : row.index("</details>")]


def test_a_refused_bench_reading_leaves_the_typed_form_closed(
    client: TestClient, db: Session, technician: User, bench_id: int
) -> None:
    run_id = _start(db, technician, bench_id, "table_leveling")
    _decide(db, technician, run_id, "clear_platen")
    login(client, "tech")
    page = client.get(f"/runs/{run_id}").text
    token = csrf_from(page)
    stale = {"csrf_token": token, "step": "level", "name": "level_0_div"}
    # a bench reading on a run that has moved on: 409, the typed form stays closed and clean
    r = client.post(
        f"/runs/{run_id}/measure", data={**stale, "source": "simulated", "expected_sequence": "0"}
    )
    assert r.status_code == 409, r.text
    details = _details_of(r.text, "level_0_div")
    assert details.startswith("<details>") and 'aria-invalid="true"' not in details
    # a typed value refused: that row's form opens with the value, marked invalid
    r = client.post(
        f"/runs/{run_id}/measure", data={**stale, "source": "entered", "value": "99 div"}
    )
    assert r.status_code == 422, r.text
    details = _details_of(r.text, "level_0_div")
    assert details.startswith("<details open>") and 'aria-invalid="true"' in details
    assert 'value="99 div"' in details
    assert _details_of(r.text, "level_90_div").startswith("<details>")


def test_a_plot_renders_with_its_numbers(
    client: TestClient,
    db: Session,
    technician: User,
    bench_id: int,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    run_id = _start(db, technician, bench_id, "table_leveling")
    _decide(db, technician, run_id, "clear_platen")
    for name in ("level_0_div", "level_90_div", "level_180_div", "level_270_div"):
        _enter(db, technician, run_id, "level", name, value=0.5)
    spec = {
        "id": "trend",
        "title": "Tilt against attempt",
        "x_label": "attempt",
        "y_label": "arcsec",
        "x": [1.0, 2.0, 3.0],
        "series": [
            {"label": "N/S tilt", "values": [12.5, -3.25, 0.75], "color": "#1f5f99", "dash": False},
            {"label": "limit", "values": [7.2, 7.2, 7.2], "color": "#a31515", "dash": True},
        ],
    }
    real = svc.get_run

    def with_plot(session: Session, rid: int) -> RunPublic:
        run = real(session, rid)
        assert run.live is not None
        live = run.live.model_copy(update={"results": {**run.live.results, "plots": [spec]}})
        return run.model_copy(update={"live": live})

    monkeypatch.setattr(pages.svc, "get_run", with_plot)
    login(client, "tech")
    page = client.get(f"/runs/{run_id}").text
    assert page.count('<figure class="plot-figure" data-plot>') == 1
    assert '"title": "Tilt against attempt"' in page or "Tilt against attempt" in page
    text = _text(page)
    assert "The numbers of “Tilt against attempt”" in text
    assert "N/S tilt" in text and "−3.25" in text and "12.5" in text and "7.2" in text
    # a long series is shown by every n-th point, and says so
    long = {**spec, "x": [float(i) for i in range(400)]}
    long["series"] = [{"label": "s", "values": [float(i) for i in range(400)], "color": "#000"}]
    spec.clear()
    spec.update(long)
    # the patched view changed with no write, which no stored stamp can see: drop the render
    page_cache.pages.clear()
    text = _text(client.get(f"/runs/{run_id}").text)
    assert "(every 10th of 400 points)" in text


_CODE_NAMES = (
    "site_setup",
    "accelerometer_bias_nulling",
    "gyro_drift_trimming",
    "platform_validation",
    "table_leveling",
    "table_azimuth_alignment",
    "multi_platform_averaging",
    "platform_acceptance_tests",
    "running_average_realignment",
)


def test_a_drift_run_page_and_report_read_as_a_technician_reads(
    client: TestClient, db: Session, technician: User, bench_id: int
) -> None:
    """The screenshot review: no procedure code names, no exponents, °/h to four decimals, the
    estimate's verdict beside a plain "Decided beyond doubt"."""
    record = bench_service.get_bench(db, bench_id)
    serial = bench_service.truth(db, record)["shelf"][0]["serial"]
    run_id = _start(db, technician, bench_id, "gyro_drift_trimming", serial)
    _enter(db, technician, run_id, "align", "time_in_align_s", value=8000.0)
    _decide(db, technician, run_id, "align")
    # half an hour of a flat chart: a drift of a few 1e-5 °/h
    chart = "\n".join(f"{60 * i}, {0.001 + 1e-9 * i:.12f}" for i in range(31))
    _enter(db, technician, run_id, "north_drift", "north_chart", series=chart)
    login(client, "tech")
    live = _text(client.get(f"/runs/{run_id}").text)
    assert "Decided beyond doubt" in live and "would decide it" in live
    _decide(db, technician, run_id, "north_drift")
    for path in (f"/runs/{run_id}", f"/runs/{run_id}/report"):
        text = re.sub(r"\b[0-9a-f]{64}\b", "", _text(client.get(path).text))  # no hashes
        assert not re.search(r"\d[eE][-+−]?\d", text), path
        for name in _CODE_NAMES:
            assert name not in text, (path, name)
        assert "(s)" not in text, path
        for m in re.findall(r"(\d+\.\d+)[ \u00a0]°/h", text):
            assert len(m.split(".")[1]) == 4 or m in ("0.02", "0.03"), (path, m)
    report = _text(client.get(f"/runs/{run_id}/report").text)
    assert "Gyro drift trimming (thesis VI.A.2)" in report


def test_measured_values_and_plot_numbers_are_written_in_fixed_notation() -> None:
    assert pages.measured_text(0.00002, "°/h") == "+0.0000 °/h"
    assert pages.measured_text(-0.53, "′") == "−0.53′"
    assert pages.measured_text(5400.0, "′") == "+5400.00′ (+90° 0.00′)"
    assert pages.measured_text(0.0000123, "mV") == "+0.0000123 mV"
    assert pages.measured_text(123456.0, "s") == "+123500 s"
    assert pages.sig4(-0.0000123456) == "−0.00001235" and pages.sig4(1.5e6) == "1500000"
    assert pages.plain(-0.00001) == "−0.00001" and pages.plain(21600.0) == "21600"


def test_the_printed_pages_keep_a_margin_and_clip_nothing() -> None:
    from pathlib import Path

    css = (Path(__file__).parents[2] / "static" / "css" / "print.css").read_text()
    rule = re.search(r"@page\s*\{([^}]*)\}", css)
    assert rule, "no @page rule"
    margin = re.search(r"margin:\s*(\d+(?:\.\d+)?)mm", rule.group(1))
    assert margin and 10.0 <= float(margin.group(1)) <= 25.0, rule.group(1)
    assert "size:" not in rule.group(1)  # A4 forced on Letter paper cuts the page's foot
    clipped = re.search(r"\.card[^{]*\{[^}]*overflow:\s*visible", css)
    assert clipped, "a scrolling card would print clipped at the page's edge"
