"""The logbook pages: the browser filters and pages, a bench's logbook shows the service's
numbers with their signs and senses, the supervisor's forms work and a technician gets none,
a record shows its history."""

from __future__ import annotations

import re

import pytest
from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.logbook import ResultFilters
from app.db.models import Role, User
from app.schemas.benches import BenchCreate
from app.schemas.logbook import GyrocompassResultCreate, RunningAverageParams
from app.services import benches as bench_service
from app.services import logbook as svc
from tests.conftest import csrf_from, login


@pytest.fixture
def bench_id(db: Session) -> int:
    svc.clear_caches()
    bench = bench_service.create_bench(
        db,
        BenchCreate(name="Page bench", latitude_deg=40.0, seed=4),
        actor="super",
        role=Role.supervisor,
    )
    for i, az in enumerate((0.53, -2.5, 4.0, 1.25)):
        svc.record_result(
            db,
            bench.id,
            GyrocompassResultCreate(
                platform_serial=f"12-00{i % 2}",
                platform_model="LN-12",
                azimuth_difference_arcmin=az,
                level_north_south_arcmin=1.2,
                level_east_west_arcmin=-0.4,
            ),
            actor="tech",
        )
    return bench.id


def test_bench_logbook_shows_the_running_average(
    client: TestClient, db: Session, technician: User, bench_id: int
) -> None:
    login(client, "tech")
    page = client.get(f"/logbook/benches/{bench_id}")
    assert page.status_code == 200, page.text
    ra = svc.running_average(db, bench_id, RunningAveragePublicDefaults())
    assert f"{ra.mean_arcmin:+.2f}′ east of north" in page.text
    assert f"±{ra.ci95_half_width_arcmin:.2f}′" in page.text
    assert f"±{ra.floor.ci95_half_width_with_floor_arcmin:.2f}′" in page.text
    assert ra.reason in page.text
    assert "+0.53′ east of north" in page.text and "−2.50′ west of north" in page.text
    assert "+1.20′ east side down" in page.text and "−0.40′ north side down" in page.text
    assert page.text.count("data-plot") == 3
    assert "Record the realignment" not in page.text  # a technician has no realignment form


def RunningAveragePublicDefaults() -> RunningAverageParams:
    return RunningAverageParams()


def test_supervisor_records_a_realignment(
    client: TestClient, supervisor: User, bench_id: int
) -> None:
    login(client, "super")
    page = client.get(f"/logbook/benches/{bench_id}")
    assert "Record the realignment (starts epoch 1)" in page.text
    token = csrf_from(page.text)
    bad = client.post(
        f"/logbook/benches/{bench_id}/realignments",
        data={"azimuth_correction_arcmin": "700", "csrf_token": token},
    )
    assert bad.status_code == 422 and "600" in bad.text
    ok = client.post(
        f"/logbook/benches/{bench_id}/realignments",
        data={"azimuth_correction_arcmin": "0.82", "note": "by the mean", "csrf_token": token},
    )
    assert ok.status_code == 303
    after = client.get(f"/logbook/benches/{bench_id}").text
    assert "Running average, epoch 1" in after and "+0.82′ east of north" in after
    # the same form again, with no result since: the page asks how many platforms it averages
    again = client.post(
        f"/logbook/benches/{bench_id}/realignments",
        data={"azimuth_correction_arcmin": "0.82", "csrf_token": token},
    )
    assert again.status_code == 422 and 'id="avg-error"' in again.text
    stated = client.post(
        f"/logbook/benches/{bench_id}/realignments",
        data={"azimuth_correction_arcmin": "0.1", "platforms_averaged": "3", "csrf_token": token},
    )
    assert stated.status_code == 303
    assert "Running average, epoch 2" in client.get(f"/logbook/benches/{bench_id}").text
    # a result of the closed epoch 0 says it is no longer in the running average
    closed = client.get(f"/logbook/results/{_first_result_id(client, bench_id)}").text
    assert "epoch 0 was closed by a realignment" in closed


def test_technician_cannot_realign_by_post(
    client: TestClient, technician: User, bench_id: int
) -> None:
    login(client, "tech")
    token = csrf_from(client.get(f"/logbook/benches/{bench_id}").text)
    r = client.post(
        f"/logbook/benches/{bench_id}/realignments",
        data={"azimuth_correction_arcmin": "1", "csrf_token": token},
    )
    assert r.status_code == 403 and "supervisor" in r.text


def test_record_form_and_browser_filters(
    client: TestClient, technician: User, bench_id: int
) -> None:
    login(client, "tech")
    token = csrf_from(client.get(f"/logbook/benches/{bench_id}").text)
    r = client.post(
        f"/logbook/benches/{bench_id}/results",
        data={
            "platform_serial": "=HYPERLINK(1)",
            "azimuth_difference_arcmin": "20",
            "level_north_south_arcmin": "0",
            "level_east_west_arcmin": "0",
            "csrf_token": token,
        },
    )
    assert r.status_code == 303
    browser = client.get(f"/logbook?bench_id={bench_id}")
    assert browser.status_code == 200 and browser.text.count('href="/logbook/results/') == 5
    rejected = client.get(f"/logbook?bench_id={bench_id}&verdict=rejected")
    assert rejected.text.count('href="/logbook/results/') == 1
    by_serial = client.get(f"/logbook?bench_id={bench_id}&serial=12-001")
    assert by_serial.text.count('href="/logbook/results/') == 2
    bad = client.get("/logbook?date_from=15/12/2026")
    assert bad.status_code == 422 and "YYYY-MM-DD" in bad.text
    export = client.get(f"/logbook/export.csv?bench_id={bench_id}&verdict=rejected")
    assert export.status_code == 200 and "'=HYPERLINK(1)" in export.text


def test_browser_paginates(
    client: TestClient, db: Session, technician: User, bench_id: int
) -> None:
    for i in range(55):
        svc.record_result(
            db,
            bench_id,
            GyrocompassResultCreate(
                platform_serial="P",
                platform_model="LN-12",
                azimuth_difference_arcmin=float(i % 5),
                level_north_south_arcmin=0.0,
                level_east_west_arcmin=0.0,
            ),
            actor="tech",
        )
    login(client, "tech")
    first = client.get(f"/logbook?bench_id={bench_id}")
    assert first.text.count('href="/logbook/results/') == 50
    match = re.search(r'href="/logbook\?bench_id=\d+&cursor=([^"]+)">Next page', first.text)
    assert match
    second = client.get(f"/logbook?bench_id={bench_id}&cursor={match.group(1)}")
    assert second.text.count('href="/logbook/results/') == 9


def test_result_page_history_and_forms(
    client: TestClient, db: Session, supervisor: User, bench_id: int
) -> None:
    login(client, "super")
    rid = (
        svc.list_results(db, svc.ResultQuery(filters=ResultFilters(bench_id=bench_id), limit=1))
        .data[0]
        .id
    )
    page = client.get(f"/logbook/results/{rid}")
    assert page.status_code == 200 and "Value in force" in page.text
    token = csrf_from(page.text)
    c = client.post(
        f"/logbook/results/{rid}/corrections",
        data={
            "azimuth_difference_arcmin": "-0.53",
            "level_north_south_arcmin": "1.2",
            "level_east_west_arcmin": "-0.4",
            "reason": "sign",
            "csrf_token": token,
        },
    )
    assert c.status_code == 303
    old = client.get(f"/logbook/results/{rid}").text
    assert "This record was corrected" in old and "−0.53′ west of north" in old
    new_id = int(c.headers["location"].split("?")[0].rsplit("/", 1)[1])
    x = client.post(
        f"/logbook/results/{new_id}/exclusion", data={"reason": "", "csrf_token": token}
    )
    assert x.status_code == 422 and "reason" in x.text
    x = client.post(
        f"/logbook/results/{new_id}/exclusion", data={"reason": "mount loose", "csrf_token": token}
    )
    assert x.status_code == 303
    assert "excluded: mount loose" in client.get(f"/logbook/results/{new_id}").text
    assert client.get("/logbook/platforms/12-000").text.count('href="/logbook/results/') >= 2
    assert client.get("/logbook/results/999999").status_code == 404
    assert client.get("/logbook/benches/999999").status_code == 404


@pytest.mark.parametrize(
    "path",
    [
        "/logbook?bench_id=9999999999",
        "/logbook?bench_id=-1",
        "/logbook?serial=%00",
        "/logbook?cursor=%00%00",
        "/logbook/benches/99999999999999999999",
        "/logbook/results/99999999999999999999",
        "/logbook/platforms/%00",
        "/logbook/export.csv?date_to=2026-13-45",
    ],
)
def test_odd_page_queries_never_500(client: TestClient, technician: User, path: str) -> None:
    login(client, "tech")
    r = client.get(path)
    assert r.status_code in (200, 404, 422), (r.status_code, r.text[:300])


def test_adjustments_listed_with_their_sense(
    client: TestClient, db: Session, technician: User, bench_id: int
) -> None:
    from app.schemas.logbook import BarrelAdjustment, LevelingAdjustment

    svc.record_adjustment(
        db, bench_id, LevelingAdjustment(kind="leveling", screw=3, turns=-0.5), actor="tech"
    )
    svc.record_adjustment(db, bench_id, BarrelAdjustment(kind="barrel", degrees=0.25), actor="tech")
    login(client, "tech")
    text = client.get(f"/logbook/benches/{bench_id}").text
    assert "leveling screw 3 turned −0.500 turn (lowered)" in text
    assert "barrel rotated +0.250° (clockwise seen from above)" in text


def test_a_technician_posting_a_supervisors_form_gets_403_naming_the_role(
    client: TestClient, db: Session, technician: User, supervisor: User, bench_id: int
) -> None:
    other = svc.record_result(
        db,
        bench_id,
        GyrocompassResultCreate(
            platform_serial="12-009",
            platform_model="LN-12",
            azimuth_difference_arcmin=1.0,
            level_north_south_arcmin=0.0,
            level_east_west_arcmin=0.0,
        ),
        actor="super",
    )
    login(client, "tech")
    token = csrf_from(client.get(f"/logbook/results/{other.id}").text)
    excluded = client.post(
        f"/logbook/results/{other.id}/exclusion", data={"reason": "loose", "csrf_token": token}
    )
    assert excluded.status_code == 403 and "supervisor" in excluded.text
    corrected = client.post(
        f"/logbook/results/{other.id}/corrections",
        data={
            "azimuth_difference_arcmin": "0.5",
            "level_north_south_arcmin": "0",
            "level_east_west_arcmin": "0",
            "reason": "misread",
            "csrf_token": token,
        },
    )
    assert corrected.status_code == 403 and "supervisor" in corrected.text


def _first_result_id(client: TestClient, bench_id: int) -> int:
    page = client.get(f"/logbook/benches/{bench_id}").text
    ids = [int(m) for m in re.findall(r'href="/logbook/results/(\d+)"', page)]
    return min(ids)


def test_a_recommended_realignment_leads_into_its_procedure(
    client: TestClient, db: Session, technician: User, bench_id: int
) -> None:
    for i in range(16):  # the thesis's count: the recommendation falls due
        svc.record_result(
            db,
            bench_id,
            GyrocompassResultCreate(
                platform_serial=f"12-1{i:02d}",
                platform_model="LN-12",
                azimuth_difference_arcmin=3.0 + (i % 3) - 1.0,
                level_north_south_arcmin=0.2,
                level_east_west_arcmin=0.1,
            ),
            actor="tech",
        )
    assert svc.running_average(db, bench_id, RunningAveragePublicDefaults()).realignment_recommended
    login(client, "tech")
    page = client.get(f"/logbook/benches/{bench_id}")
    assert 'id="start-realignment"' in page.text
    started = client.post(
        "/procedures/runs",
        data={
            "csrf_token": csrf_from(page.text),
            "procedure": "running_average_realignment",
            "bench_id": str(bench_id),
        },
    )
    assert started.status_code == 303, started.text
    run = client.get(started.headers["location"].split("#")[0])
    assert (
        "Realignment by the running average" in run.text
        and "Review the running average" in run.text
    )


def test_a_serial_with_a_slash_has_its_platform_page_and_history(
    client: TestClient, db: Session, technician: User, bench_id: int
) -> None:
    svc.record_result(
        db,
        bench_id,
        GyrocompassResultCreate(
            platform_serial="12/0042",
            platform_model="LN-12",
            azimuth_difference_arcmin=1.5,
            level_north_south_arcmin=0.2,
            level_east_west_arcmin=0.1,
        ),
        actor="tech",
    )
    login(client, "tech")
    page = client.get("/logbook/platforms/12%2F0042")
    assert page.status_code == 200 and "12/0042" in page.text and "+1.50′" in page.text
    assert client.get("/logbook/platforms/12/0042").status_code == 200
    from tests.conftest import bearer

    api = client.get(
        "/api/v1/platforms/12/0042/gyrocompass-results", headers=bearer(db, technician)
    )
    assert api.status_code == 200 and [r["platform_serial"] for r in api.json()["data"]] == [
        "12/0042"
    ]


def test_form_errors_lead_the_page_and_a_save_is_confirmed(
    client: TestClient, supervisor: User, bench_id: int
) -> None:
    login(client, "super")
    token = csrf_from(client.get(f"/logbook/benches/{bench_id}").text)
    bad = client.post(
        f"/logbook/benches/{bench_id}/results",
        data={
            "platform_serial": "",
            "azimuth_difference_arcmin": "east",
            "level_north_south_arcmin": "0",
            "level_east_west_arcmin": "0",
            "csrf_token": token,
        },
    )
    assert bad.status_code == 422
    html = bad.text
    # the summary comes right after the heading, before the first section of the page
    summary = html.index('id="error-summary"')
    assert html.index("<h1>") < summary < html.index('<section class="card"')
    assert "2 problems" in html[summary : summary + 400] and 'href="#result-form"' in html
    # at the top of the form, each error links to its field; beside the field too
    form = html.index('id="result-form"')
    top = html.index('id="form-errors"')
    assert form < top < html.index('name="platform_serial"', form)
    assert 'href="#azimuth_difference_arcmin"' in html and 'id="platform_serial-error"' in html
    assert html.count('id="form-errors"') == 1  # only the failed form's

    ok = client.post(
        f"/logbook/benches/{bench_id}/results",
        data={
            "platform_serial": "12-777",
            "azimuth_difference_arcmin": "0.53",
            "level_north_south_arcmin": "1.2",
            "level_east_west_arcmin": "-0.4",
            "csrf_token": token,
        },
    )
    assert ok.status_code == 303
    where = ok.headers["location"]
    assert re.match(rf"^/logbook/benches/{bench_id}\?saved=result-\d+$", where)
    after = client.get(where.split("#")[0]).text
    line = re.search(r'<p class="notice saved" role="status" id="saved">([^<]*)</p>', after)
    assert line is not None, after[:2000]
    text = line.group(1)
    assert "Recorded gyrocompass result #" in text and "12-777" in text
    assert "+0.53′ east of north" in text and "accepted" in text
    # a saved id of another bench, or nonsense, shows no line
    assert 'id="saved"' not in client.get(f"/logbook/benches/{bench_id}?saved=result-1x").text

    realigned = client.post(
        f"/logbook/benches/{bench_id}/realignments",
        data={"azimuth_correction_arcmin": "0.82", "csrf_token": token},
    )
    assert realigned.status_code == 303
    shown = client.get(realigned.headers["location"].split("#")[0]).text
    assert "Recorded the realignment" in shown and "epoch 1 starts now" in shown
    assert "+0.82′ east of north" in shown

    rid = int(re.search(r"saved=result-(\d+)", where).group(1))  # type: ignore[union-attr]
    corrected = client.post(
        f"/logbook/results/{rid}/corrections",
        data={
            "azimuth_difference_arcmin": "0.6",
            "level_north_south_arcmin": "1.2",
            "level_east_west_arcmin": "-0.4",
            "reason": "misread",
            "csrf_token": token,
        },
    )
    assert corrected.status_code == 303 and "saved=corrected" in corrected.headers["location"]
    page = client.get(corrected.headers["location"].split("#")[0]).text
    assert f"of result #{rid}" in page and "reason: misread" in page
    new_id = corrected.headers["location"].split("?")[0].rsplit("/", 1)[1]
    missing = client.post(
        f"/logbook/results/{new_id}/exclusion", data={"reason": " ", "csrf_token": token}
    )
    assert missing.status_code == 422 and 'href="#exclude-form"' in missing.text
    assert 'href="#reason"' in missing.text
    excluded = client.post(
        f"/logbook/results/{new_id}/exclusion", data={"reason": "bad mount", "csrf_token": token}
    )
    assert excluded.status_code == 303
    page = client.get(excluded.headers["location"].split("#")[0]).text
    assert f"Excluded result #{new_id} from the running average; reason: bad mount." in page


def test_date_filter_takes_what_its_label_says(
    client: TestClient, technician: User, bench_id: int
) -> None:
    login(client, "tech")
    page = client.get("/logbook").text
    for name in ("date_from", "date_to"):
        field = re.search(rf'<label for="{name}">([^<]*)</label>\s*<input ([^>]*)>', page)
        assert field is not None
        label, attrs = field.groups()
        assert "YYYY-MM-DD" in label
        # a type="date" picker shows the browser's locale format (e.g. mm/dd/yyyy), not the label's
        assert 'type="text"' in attrs and 'placeholder="YYYY-MM-DD"' in attrs
    today = client.get(f"/logbook?bench_id={bench_id}&date_from=2000-01-01&date_to=2999-12-31")
    assert today.status_code == 200 and today.text.count('href="/logbook/results/') == 4
    iso = client.get(f"/logbook?bench_id={bench_id}&date_from=2000-01-01T08:30:00Z")
    assert iso.status_code == 200 and iso.text.count('href="/logbook/results/') == 4
    none = client.get(f"/logbook?bench_id={bench_id}&date_to=2000-01-01T08:30")
    assert none.status_code == 200 and 'href="/logbook/results/' not in none.text
    bad = client.get("/logbook?date_to=12/15/2026")
    assert bad.status_code == 422 and "YYYY-MM-DD" in bad.text and "12/15/2026" in bad.text
