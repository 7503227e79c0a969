"""The bench page's shelf and data sheets: the technician sees the units and where they are, a
supervisor also their faults and the add-unit control; both see the same data sheets the API
returns."""

from __future__ import annotations

import html
import re

from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import User
from app.schemas.benches import BenchCreate
from app.services import benches as svc
from app.sim.datasheet import bench_data_sheet
from tests.conftest import csrf_from, login

HX = {"HX-Request": "true"}


def _bench(db: Session) -> int:
    body = BenchCreate(
        name="Training", latitude_deg=40.0, seed=5, shelf_size=8, shelf_one_of_each_fault=True
    )
    return svc.create_bench(db, body, actor="super").id


def _shelf_rows(page: str) -> list[str]:
    section = re.search(r'<section id="shelf".*?</section>', page, re.S)
    assert section
    return re.findall(r'<tr data-serial="([^"]+)">', section.group(0))


def test_technician_sees_the_shelf_without_faults(
    client: TestClient, technician: User, db: Session
) -> None:
    bench_id = _bench(db)
    serials = [u.serial for u in svc.bench_public(db, svc.get_bench(db, bench_id)).shelf]
    login(client, "tech")
    page = client.get(f"/benches/{bench_id}").text
    assert _shelf_rows(page) == serials
    # the mount form's serial is a select of the shelf, and its help says so
    assert f"One of the {len(serials)} units on the shelf" in page
    assert "non-empty string" not in page
    # a choice's help lists the words of its select, not Python reprs
    assert "One of: manual, caged, align, navigate." in page and "One of 'manual'" not in page
    assert "shelf-fault" not in page and "in spec</span>" not in page
    assert 'id="form-add_shelf_unit"' not in page
    token = csrf_from(page)
    refused = client.post(
        f"/benches/{bench_id}/actions",
        data={"action": "add_shelf_unit", "model": "LN-12", "serial": "X", "csrf_token": token},
        headers=HX,
    )
    assert refused.status_code == 403 and "supervisor" in refused.text
    bad = client.post(
        f"/benches/{bench_id}/actions",
        data={"action": "mount_platform", "model": "LN-12", "serial": "X", "csrf_token": token},
        headers=HX,
    )
    assert bad.status_code == 422 and serials[0] in bad.text


def test_supervisor_sees_faults_and_adds_a_unit(
    client: TestClient, supervisor: User, db: Session
) -> None:
    bench_id = _bench(db)
    truth = svc.truth(db, svc.get_bench(db, bench_id))["shelf"]
    login(client, "super")
    page = client.get(f"/benches/{bench_id}").text
    section = re.search(r'<section id="shelf".*?</section>', page, re.S)
    assert section
    faulty = [u for u in truth if u["faults"]]
    assert section.group(0).count("shelf-fault") == len(faulty) >= 5
    token = csrf_from(page)
    added = client.post(
        f"/benches/{bench_id}/actions",
        data={
            "action": "add_shelf_unit",
            "model": "LN-12",
            "serial": "12-0042",
            "csrf_token": token,
        },
        headers=HX,
    )
    assert added.status_code == 200
    assert _shelf_rows(added.text)[-1] == "12-0042"
    select = re.search(
        r'<select id="mount_platform-serial"[^>]*hx-swap-oob="true">(.*?)</select>',
        added.text,
        re.S,
    )
    assert select and 'value="12-0042"' in select.group(1)


def test_the_page_shows_the_api_data_sheets(
    client: TestClient, technician: User, db: Session
) -> None:
    bench_id = _bench(db)
    login(client, "tech")
    page = html.unescape(client.get(f"/benches/{bench_id}").text)
    sheets = bench_data_sheet("PI-2")
    for sheet in (sheets["table"], *sheets["platforms"]):
        for section in sheet["sections"]:
            for row in section["rows"]:
                assert row["quantity"] in page, row
                value = row["value"]
                shown = f"{value:g}" if isinstance(value, float | int) else value
                assert shown in page, row
