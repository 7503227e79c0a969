"""The logbook endpoints (API.md "Logbook"): the contract's fields, roles, 422/404, cursor
pagination, CSV/JSON exports with formula injection neutralised, on SQLite and PostgreSQL."""

from __future__ import annotations

import csv
import io

import pytest
from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import User
from app.services import logbook as svc
from tests.conftest import bearer

BENCH = {"name": "Logbook bench", "latitude_deg": 40.0, "seed": 31, "shelf_size": 4}


@pytest.fixture
def tech(db: Session, technician: User) -> dict[str, str]:
    return bearer(db, technician)


@pytest.fixture
def sup(db: Session, supervisor: User) -> dict[str, str]:
    return bearer(db, supervisor)


@pytest.fixture
def bench_id(client: TestClient, sup: dict[str, str]) -> int:
    svc.clear_caches()
    r = client.post("/api/v1/benches", json=BENCH, headers=sup)
    assert r.status_code == 201, r.text
    return int(r.json()["id"])


def _post(client: TestClient, bench_id: int, headers: dict[str, str], az: float, **kw: object):  # type: ignore[no-untyped-def]
    body = {
        "platform_serial": kw.pop("serial", "12-0001"),
        "azimuth_difference_arcmin": az,
        "level_north_south_arcmin": 1.5,
        "level_east_west_arcmin": -0.5,
        **kw,
    }
    return client.post(
        f"/api/v1/benches/{bench_id}/gyrocompass-results", json=body, headers=headers
    )


def test_contract_round_trip(
    client: TestClient, tech: dict[str, str], sup: dict[str, str], bench_id: int
) -> None:
    r = _post(client, bench_id, tech, 4.0)
    assert r.status_code == 201, r.text
    body = r.json()
    assert {"id", "accepted", "recorded_at", "recorded_by"} <= body.keys()
    assert body["accepted"] is True and body["recorded_by"] == "tech"
    assert body["azimuth_limit_arcmin"] == 17.0 and body["level_limit_arcmin"] == 12.0
    assert body["source"] == "entered"
    assert _post(client, bench_id, tech, 18.0).json()["accepted"] is False
    _post(client, bench_id, tech, -2.0)
    listing = client.get(f"/api/v1/benches/{bench_id}/gyrocompass-results", headers=tech)
    assert listing.status_code == 200
    data = listing.json()["data"]
    assert [d["azimuth_difference_arcmin"] for d in data] == [4.0, 18.0, -2.0]
    assert listing.json()["count"] == 3
    ra = client.get(f"/api/v1/benches/{bench_id}/running-average", headers=tech).json()
    for key in (
        "n",
        "mean_arcmin",
        "std_arcmin",
        "ci95_half_width_arcmin",
        "since",
        "realignment_recommended",
        "reason",
    ):
        assert key in ra
    assert ra["n"] == 3 and ra["mean_arcmin"] == pytest.approx(20.0 / 3)
    assert ra["since"] == data[0]["recorded_at"]
    r = client.post(
        f"/api/v1/benches/{bench_id}/realignments",
        json={"azimuth_correction_arcmin": 6.67},
        headers=tech,
    )
    assert r.status_code == 403
    r = client.post(
        f"/api/v1/benches/{bench_id}/realignments",
        json={"azimuth_correction_arcmin": 6.67},
        headers=sup,
    )
    assert r.status_code == 201 and r.json()["epoch"] == 1
    ra = client.get(f"/api/v1/benches/{bench_id}/running-average", headers=tech).json()
    assert ra["n"] == 0 and ra["since"] == r.json()["recorded_at"]
    got = client.get(f"/api/v1/benches/{bench_id}/realignments", headers=tech).json()
    assert got["count"] == 1 and got["data"][0]["recorded_by"] == "super"


def test_exclusion_and_correction_roles(
    client: TestClient, tech: dict[str, str], sup: dict[str, str], bench_id: int
) -> None:
    rid = _post(client, bench_id, tech, 30.0).json()["id"]
    r = client.post(
        f"/api/v1/gyrocompass-results/{rid}/exclusion", json={"reason": "bump"}, headers=tech
    )
    assert r.status_code == 403
    r = client.post(
        f"/api/v1/gyrocompass-results/{rid}/exclusion", json={"reason": "  "}, headers=sup
    )
    assert r.status_code == 422 and "reason" in r.json()["message"]
    r = client.post(
        f"/api/v1/gyrocompass-results/{rid}/exclusion", json={"reason": "bump"}, headers=sup
    )
    assert r.status_code == 201 and r.json()["result_id"] == rid
    assert (
        client.post(
            f"/api/v1/gyrocompass-results/{rid}/exclusion", json={"reason": "again"}, headers=sup
        ).status_code
        == 409
    )
    got = client.get(f"/api/v1/gyrocompass-results/{rid}", headers=tech).json()
    assert got["excluded"] is True and got["exclusion_reason"] == "bump"
    assert client.get(f"/api/v1/benches/{bench_id}/running-average", headers=tech).json()["n"] == 0
    rid2 = _post(client, bench_id, tech, 3.0).json()["id"]
    fix = {
        "azimuth_difference_arcmin": -3.0,
        "level_north_south_arcmin": 1.5,
        "level_east_west_arcmin": -0.5,
        "reason": "sign",
    }
    c = client.post(f"/api/v1/gyrocompass-results/{rid2}/corrections", json=fix, headers=tech)
    assert c.status_code == 201 and c.json()["corrects_id"] == rid2
    hist = client.get(f"/api/v1/gyrocompass-results/{rid2}/history", headers=tech).json()
    assert [h["id"] for h in hist["history"]] == [rid2, c.json()["id"]]
    assert hist["current"]["azimuth_difference_arcmin"] == -3.0
    ra = client.get(f"/api/v1/benches/{bench_id}/running-average", headers=tech).json()
    assert ra["n"] == 1 and ra["mean_arcmin"] == -3.0
    corr = client.get(f"/api/v1/gyrocompass-corrections?bench_id={bench_id}", headers=tech).json()
    assert [d["id"] for d in corr["data"]] == [c.json()["id"]]
    ex = client.get(f"/api/v1/exclusions?bench_id={bench_id}", headers=tech).json()
    assert ex["count"] == 1 and ex["data"][0]["reason"] == "bump"


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"azimuth_difference_arcmin": 601.0}, "azimuth_difference_arcmin"),
        ({"level_north_south_arcmin": -700}, "level_north_south_arcmin"),
        ({"azimuth_limit_arcmin": 0.5}, "azimuth_limit_arcmin"),
        ({"level_limit_arcmin": 61}, "level_limit_arcmin"),
        ({"platform_serial": ""}, "platform_serial"),
        ({"source": "guessed"}, "source"),
        ({"azimuth_difference_arcmin": "3"}, "azimuth_difference_arcmin"),
    ],
)
def test_bad_input_names_the_field(
    client: TestClient, tech: dict[str, str], bench_id: int, change: dict[str, object], field: str
) -> None:
    body = {
        "platform_serial": "1",
        "azimuth_difference_arcmin": 1.0,
        "level_north_south_arcmin": 0.0,
        "level_east_west_arcmin": 0.0,
        **change,
    }
    r = client.post(f"/api/v1/benches/{bench_id}/gyrocompass-results", json=body, headers=tech)
    assert r.status_code == 422
    assert field in r.json()["message"]


@pytest.mark.parametrize(
    ("query", "field"),
    [
        ("realign_every=0", "realign_every"),
        ("platform_sigma_arcmin=0", "platform_sigma_arcmin"),
        ("detector=median", "detector"),
        ("offset_tolerance_arcmin=-1", "offset_tolerance_arcmin"),
        ("ewma_lambda=1.5", "ewma_lambda"),
        ("acceptance_limit_arcmin=nan", "acceptance_limit_arcmin"),
    ],
)
def test_running_average_bad_params(
    client: TestClient, tech: dict[str, str], bench_id: int, query: str, field: str
) -> None:
    r = client.get(f"/api/v1/benches/{bench_id}/running-average?{query}", headers=tech)
    assert r.status_code == 422, r.text
    assert field in r.json()["message"]


def test_unknown_bench_and_result_and_no_token(client: TestClient, tech: dict[str, str]) -> None:
    assert _post(client, 999999, tech, 1.0).status_code == 404
    for path in (
        "/api/v1/benches/999999/running-average",
        "/api/v1/benches/999999/gyrocompass-results",
        "/api/v1/benches/999999/logbook-charts",
        "/api/v1/gyrocompass-results/999999",
        "/api/v1/gyrocompass-results/999999/history",
        "/api/v1/gyrocompass-results?bench_id=999999",
    ):
        assert client.get(path, headers=tech).status_code == 404, path
    for path in (
        "/api/v1/gyrocompass-results",
        "/api/v1/realignments",
        "/api/v1/exclusions",
        "/api/v1/platforms/12-1/gyrocompass-results",
    ):
        assert client.get(path).status_code == 401, path


def test_cursor_pagination_and_filters(
    client: TestClient, tech: dict[str, str], bench_id: int
) -> None:
    ids = [
        _post(client, bench_id, tech, float(i), serial=f"P-{i % 3}").json()["id"] for i in range(25)
    ]
    seen: list[int] = []
    cursor = None
    while True:
        url = f"/api/v1/gyrocompass-results?bench_id={bench_id}&limit=10&order=oldest"
        r = client.get(url + (f"&cursor={cursor}" if cursor else ""), headers=tech).json()
        seen += [d["id"] for d in r["data"]]
        cursor = r["next_cursor"]
        if cursor is None:
            break
    assert seen == ids
    newest = client.get(
        f"/api/v1/gyrocompass-results?bench_id={bench_id}&limit=5", headers=tech
    ).json()
    assert [d["id"] for d in newest["data"]] == ids[::-1][:5]
    bad = client.get("/api/v1/gyrocompass-results?cursor=zzz", headers=tech)
    assert bad.status_code == 422 and "cursor" in bad.json()["message"]
    big = client.get("/api/v1/gyrocompass-results?limit=1001", headers=tech)
    assert big.status_code == 422 and "limit" in big.json()["message"]
    rejected = client.get(
        f"/api/v1/gyrocompass-results?bench_id={bench_id}&accepted=false", headers=tech
    ).json()
    assert {d["azimuth_difference_arcmin"] for d in rejected["data"]} == {
        float(i) for i in range(18, 25)
    }
    plat = client.get("/api/v1/platforms/P-1/gyrocompass-results", headers=tech).json()
    assert [d["id"] for d in plat["data"]] == [i for n, i in enumerate(ids) if n % 3 == 1]
    later = client.get(
        f"/api/v1/gyrocompass-results?bench_id={bench_id}&recorded_from=2999-01-01", headers=tech
    )
    assert later.status_code == 200 and later.json()["count"] == 0
    earlier = client.get(
        f"/api/v1/gyrocompass-results?bench_id={bench_id}&recorded_to=2999-01-01T00:00:00",
        headers=tech,
    )
    assert earlier.json()["count"] == 25
    paged = client.get(f"/api/v1/benches/{bench_id}/gyrocompass-results?limit=20", headers=tech)
    assert paged.json()["count"] == 20 and paged.json()["next_cursor"]


def test_exports_stream_and_neutralise_formulas(
    client: TestClient, tech: dict[str, str], bench_id: int
) -> None:
    evil = '=HYPERLINK("http://x","y")'
    _post(client, bench_id, tech, -4.25, serial=evil, note="+1 looks like a formula")
    _post(client, bench_id, tech, 2.0, serial="@SUM(A1)")
    r = client.get(f"/api/v1/benches/{bench_id}/gyrocompass-results?format=csv", headers=tech)
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/csv")
    rows = list(csv.DictReader(io.StringIO(r.text)))
    assert rows[0]["platform_serial"] == "'" + evil
    assert rows[0]["note"].startswith("'+1")
    assert rows[1]["platform_serial"] == "'@SUM(A1)"
    assert rows[0]["azimuth_difference_arcmin"] == "-4.25"  # a number stays a number
    j = client.get(f"/api/v1/gyrocompass-results?format=json&bench_id={bench_id}", headers=tech)
    assert j.status_code == 200 and j.json()["count"] == 2
    assert j.json()["data"][0]["platform_serial"] == "@SUM(A1)"  # JSON is data, not a sheet


def test_charts_and_floor(client: TestClient, tech: dict[str, str], bench_id: int) -> None:
    for v in (1.0, -3.0, 4.0, 2.0, 0.5):
        _post(client, bench_id, tech, v)
    got = client.get(f"/api/v1/benches/{bench_id}/logbook-charts?points=3", headers=tech)
    assert got.status_code == 200, got.text
    ch = got.json()
    assert ch["n"] == 5 and ch["control_chart"]["first_index"] == 2
    assert ch["control_chart"]["azimuth_difference_arcmin"] == [4.0, 2.0, 0.5]
    assert sum(ch["histogram"]["counts"]) == 5
    ra = client.get(f"/api/v1/benches/{bench_id}/running-average", headers=tech).json()
    assert ra["floor"]["readout_device"] == "synchro_bridge"
    assert ra["floor"]["ci95_half_width_with_floor_arcmin"] >= ra["ci95_half_width_arcmin"]
    assert 0 < ra["acceptance"]["p_accept_given_good"] <= 1
    assert ra["shift_detector"]["cusum_limit_arcmin"] == pytest.approx(5 * 8.5)


@pytest.mark.parametrize(
    "path",
    [
        "/api/v1/gyrocompass-results?bench_id=abc",
        "/api/v1/gyrocompass-results?bench_id=99999999999999999999",
        "/api/v1/gyrocompass-results?recorded_from=yesterday",
        "/api/v1/gyrocompass-results?limit=-1",
        "/api/v1/gyrocompass-results?accepted=maybe",
        "/api/v1/gyrocompass-results?cursor=" + "A" * 199,
        "/api/v1/gyrocompass-results?serial=%00%01",
        "/api/v1/gyrocompass-results/99999999999999999999",
        "/api/v1/gyrocompass-results/99999999999999999999/history",
        "/api/v1/benches/99999999999999999999/running-average",
        "/api/v1/benches/99999999999999999999/gyrocompass-results?format=csv",
        "/api/v1/platforms/%E2%88%92%00x/gyrocompass-results",
        "/api/v1/realignments?bench_id=-99999999999999999999",
        "/api/v1/exclusions?cursor=eyJhZnRlciI6IC0xfQ",
    ],
)
def test_odd_queries_never_500(client: TestClient, tech: dict[str, str], path: str) -> None:
    r = client.get(path, headers=tech)
    assert r.status_code in (200, 404, 422), (r.status_code, r.text)


def test_odd_bodies_never_500(
    client: TestClient, tech: dict[str, str], sup: dict[str, str], bench_id: int
) -> None:
    huge = 99999999999999999999
    for path, body in (
        (
            f"/api/v1/benches/{huge}/gyrocompass-results",
            {
                "platform_serial": "x",
                "azimuth_difference_arcmin": 1.0,
                "level_north_south_arcmin": 0.0,
                "level_east_west_arcmin": 0.0,
            },
        ),
        (f"/api/v1/gyrocompass-results/{huge}/exclusion", {"reason": "x"}),
        (
            f"/api/v1/gyrocompass-results/{huge}/corrections",
            {
                "azimuth_difference_arcmin": 1.0,
                "level_north_south_arcmin": 0.0,
                "level_east_west_arcmin": 0.0,
                "reason": "x",
            },
        ),
        (f"/api/v1/benches/{huge}/realignments", {"azimuth_correction_arcmin": 1.0}),
        (
            f"/api/v1/benches/{bench_id}/realignments",
            {"azimuth_correction_arcmin": 1.0, "platforms_averaged": 0},
        ),
        (
            f"/api/v1/benches/{bench_id}/gyrocompass-results",
            {
                "platform_serial": "x" * 65,
                "azimuth_difference_arcmin": 1.0,
                "level_north_south_arcmin": 0.0,
                "level_east_west_arcmin": 0.0,
            },
        ),
    ):
        r = client.post(path, json=body, headers=sup)
        assert r.status_code in (404, 422), (path, r.status_code, r.text)


def test_adjustments(client: TestClient, tech: dict[str, str], bench_id: int) -> None:
    path = f"/api/v1/benches/{bench_id}/adjustments"
    r = client.post(path, json={"kind": "leveling", "screw": 2, "turns": -0.25}, headers=tech)
    assert r.status_code == 201, r.text
    assert r.json()["unit"] == "turn" and r.json()["screw"] == 2 and r.json()["amount"] == -0.25
    r = client.post(
        path, json={"kind": "barrel", "degrees": 0.5, "note": "by the mean"}, headers=tech
    )
    assert r.status_code == 201 and r.json()["unit"] == "deg" and r.json()["screw"] is None
    for bad, field in (
        ({"kind": "leveling", "screw": 4, "turns": 1.0}, "screw"),
        ({"kind": "leveling", "screw": 1, "turns": 6.0}, "turns"),
        ({"kind": "barrel", "degrees": 400.0}, "degrees"),
        ({"kind": "shim", "degrees": 1.0}, "kind"),
    ):
        r = client.post(path, json=bad, headers=tech)
        assert r.status_code == 422 and field in r.json()["message"], (bad, r.text)
    got = client.get(path, headers=tech).json()
    assert [a["kind"] for a in got["data"]] == ["leveling", "barrel"]
    assert (
        client.post(
            "/api/v1/benches/999999/adjustments",
            json={"kind": "barrel", "degrees": 1.0},
            headers=tech,
        ).status_code
        == 404
    )


def test_a_realignment_with_no_results_since_the_last_needs_platforms_averaged(
    client: TestClient, db: Session, supervisor: User
) -> None:
    """A second submit of the same realignment is refused with what to do, not stored as an
    empty epoch with a made-up σy."""
    auth = bearer(db, supervisor)
    bench = client.post(
        "/api/v1/benches", json={"name": "twice", "latitude_deg": 40.0}, headers=auth
    )
    bid = bench.json()["id"]
    result = {
        "platform_serial": "12-1",
        "platform_model": "LN-12",
        "azimuth_difference_arcmin": 2.0,
        "level_north_south_arcmin": 0.0,
        "level_east_west_arcmin": 0.0,
    }
    assert (
        client.post(
            f"/api/v1/benches/{bid}/gyrocompass-results", json=result, headers=auth
        ).status_code
        == 201
    )
    first = client.post(
        f"/api/v1/benches/{bid}/realignments", json={"azimuth_correction_arcmin": 2.0}, headers=auth
    )
    assert first.status_code == 201 and first.json()["platforms_averaged"] == 1
    again = client.post(
        f"/api/v1/benches/{bid}/realignments", json={"azimuth_correction_arcmin": 2.0}, headers=auth
    )
    assert again.status_code == 422 and "platforms_averaged" in again.text
    stated = client.post(
        f"/api/v1/benches/{bid}/realignments",
        json={"azimuth_correction_arcmin": 0.3, "platforms_averaged": 4},
        headers=auth,
    )
    assert stated.status_code == 201
    epochs = client.get(f"/api/v1/benches/{bid}/realignments", headers=auth).json()["data"]
    assert [e["platforms_averaged"] for e in epochs] == [1, 4]


@pytest.mark.parametrize(
    "path",
    [
        "/api/v1/exclusions",
        "/api/v1/realignments",
        "/api/v1/benches/{bid}/realignments",
        "/api/v1/benches/{bid}/adjustments",
    ],
)
def test_every_listing_exports_csv_and_json(
    client: TestClient, db: Session, supervisor: User, path: str
) -> None:
    auth = bearer(db, supervisor)
    bid = client.post(
        "/api/v1/benches", json={"name": "=HYPERLINK(1)", "latitude_deg": 40.0}, headers=auth
    ).json()["id"]
    result = {
        "platform_serial": "=cmd|' /C calc'!A0",
        "platform_model": "LN-12",
        "azimuth_difference_arcmin": 1.0,
        "level_north_south_arcmin": 0.0,
        "level_east_west_arcmin": 0.0,
    }
    rid = client.post(
        f"/api/v1/benches/{bid}/gyrocompass-results", json=result, headers=auth
    ).json()["id"]
    client.post(
        f"/api/v1/gyrocompass-results/{rid}/exclusion", json={"reason": "=1+1"}, headers=auth
    )
    client.post(
        f"/api/v1/benches/{bid}/realignments",
        json={"azimuth_correction_arcmin": 1.0, "platforms_averaged": 2, "note": "@SUM(A1)"},
        headers=auth,
    )
    client.post(
        f"/api/v1/benches/{bid}/adjustments",
        json={"kind": "barrel", "degrees": -0.5, "note": "+danger"},
        headers=auth,
    )
    url = path.format(bid=bid)
    page = client.get(url, headers=auth).json()
    assert page["count"] >= 1
    csv = client.get(url + "?format=csv", headers=auth)
    assert csv.status_code == 200 and csv.headers["content-type"].startswith("text/csv")
    lines = csv.text.splitlines()
    assert len(lines) == 1 + client.get(url + "?format=json", headers=auth).json()["count"]
    for cell in csv.text.replace("\r", "").replace("\n", ",").split(","):
        assert not cell.strip('"').startswith(("=", "+", "@")), cell  # no formula survives
    assert client.get(url + "?format=bogus", headers=auth).status_code == 422


def test_platform_model_is_one_the_facility_knows(
    client: TestClient, tech: dict[str, str], bench_id: int
) -> None:
    known = _post(client, bench_id, tech, 1.0, platform_model="LN-12")
    assert known.status_code == 201 and known.json()["platform_model"] == "LN-12"
    unknown = _post(client, bench_id, tech, 1.0, platform_model="LN-99")
    assert unknown.status_code == 422, unknown.text
    assert "platform_model" in unknown.json()["message"]
    assert "LN-12" in unknown.json()["message"]
    schema = client.get("/openapi.json", headers=tech).json()["components"]["schemas"]
    prop = schema["GyrocompassResultCreate"]["properties"]["platform_model"]
    enums = [alt.get("enum") or [alt.get("const")] for alt in prop.get("anyOf", [prop])]
    assert ["LN-12"] in enums, prop


def test_the_running_average_json_is_the_services_and_follows_every_write(
    client: TestClient, db: Session, tech: dict[str, str], bench_id: int
) -> None:
    """The endpoint answers the JSON made once per stamp: field for field what the service's
    model says (the response model's own serialisation), and a new answer after a write."""
    from app.schemas.logbook import RunningAverageParams, RunningAveragePublic

    url = f"/api/v1/benches/{bench_id}/running-average"
    _post(client, bench_id, tech, 3.0)
    first = client.get(url, headers=tech)
    assert first.status_code == 200 and first.headers["content-type"] == "application/json"
    model = svc.running_average(db, bench_id, RunningAverageParams())
    assert first.json() == RunningAveragePublic.model_validate(first.json()).model_dump(mode="json")
    assert first.json() == model.model_dump(mode="json")
    assert client.get(url, headers=tech).content == first.content
    _post(client, bench_id, tech, -1.0)
    second = client.get(url, headers=tech).json()
    assert second["n"] == 2 and second["mean_arcmin"] == pytest.approx(1.0)
    assert client.get("/api/v1/benches/999999/running-average", headers=tech).status_code == 404
