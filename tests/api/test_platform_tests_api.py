"""The VII.A acceptance-test analysis endpoints: fed a simulated bench's readings, they answer
what app.stats.platform_tests computes, with the limits of app.sim.limits, and 422 on bad input."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import User
from app.sim import Bench, BenchConfig
from app.sim.limits import ACCEPTANCE_TEST_LIMITS
from app.stats.gauss_markov import FOOTNOTE_READINGS, FOOTNOTE_WINDOW_S
from app.stats.platform_tests import AccelReading, accel_scale_factor_test, short_term_drift_test
from tests.conftest import bearer
from tests.sim.helpers import Driver, in_spec_serial, validate_platform


@pytest.fixture
def auth(db: Session, technician: User) -> dict[str, str]:
    return bearer(db, technician)


def test_scale_factor_endpoint_on_bench_readings(client: TestClient, auth: dict[str, str]) -> None:
    b = Bench.new(BenchConfig(latitude_deg=40.0, seed=5))
    b.apply("mount_platform", {"model": "LN-12", "serial": in_spec_serial(b)}, 1)
    readings = []
    for seq, az in enumerate((0.0, 180.0), start=2):
        r = b.apply("accel_scale_factor_test", {"tilt_deg": 30.0, "azimuth_deg": az}, seq).readings
        for axis in ("north", "east", "vertical"):
            readings.append(
                {"axis": axis, "tilt_deg": 30.0, "azimuth_deg": az, "accel_g": r[f"{axis}_accel_g"]}
            )
    body = client.post(
        "/api/v1/analysis/accel-scale-factor-test", json={"readings": readings}, headers=auth
    ).json()
    ref = accel_scale_factor_test(
        [AccelReading(**x) for x in readings], ACCEPTANCE_TEST_LIMITS["accel_scale_factor_g"].value
    )
    assert body["limit_g"] == ACCEPTANCE_TEST_LIMITS["accel_scale_factor_g"].value
    assert body["verdict"] == ref.verdict
    assert [a["scale_factor_error"] for a in body["axes"]] == [
        a.scale_factor_error for a in ref.axes
    ]
    assert [r["expected_g"] for r in body["readings"]][:3] == pytest.approx([-0.5, 0.0, 0.8660254])
    truth = b.truth()["platform"]["accel_scale_factor_error"]["north"]
    assert body["axes"][0]["scale_factor_error"] == pytest.approx(truth, abs=2e-4)


def test_synchro_and_drift_endpoints_on_bench_readings(
    client: TestClient, auth: dict[str, str]
) -> None:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=6))
    validate_platform(d, in_spec_serial(d.bench), drift_s=300.0, iterations=1)
    null = d("synchro_null_test")
    channels = ("azimuth_arcmin", "level_north_south_arcmin", "level_east_west_arcmin")
    r = client.post(
        "/api/v1/analysis/synchro-null-test", json={k: null[k] for k in channels}, headers=auth
    ).json()
    assert [c["errors_arcmin"][0] for c in r["channels"]] == pytest.approx(
        [null[k] for k in channels]
    )
    assert [c["limit_arcmin"] for c in r["channels"]] == [17.0, 12.0, 12.0]
    points = []
    for tilt, az in ((0.0, 90.0), (20.0, 0.0)):
        x = d("synchro_linearity_test", tilt_deg=tilt, azimuth_deg=az)
        points.append(
            {"table_tilt_deg": tilt, "table_azimuth_deg": az, **{k: x[k] for k in channels}}
        )
    r = client.post(
        "/api/v1/analysis/synchro-linearity-test", json={"points": points}, headers=auth
    ).json()
    assert r["expected"][0]["azimuth_arcmin"] == pytest.approx(5400.0)
    assert r["expected"][1]["level_east_west_arcmin"] == pytest.approx(-1200.0)
    d("set_table", tilt_deg=0.0, azimuth_deg=0.0)
    run = d("gyro_drift_test", gyro="north", duration_s=300.0)
    request = {
        "gyro": "north",
        "drift_estimate_deg_per_h": run["drift_estimate_deg_per_h"],
        "drift_estimate_std_error_deg_per_h": run["drift_estimate_std_error_deg_per_h"],
        "slewed_deg": run["slewed_deg"],
        "table_azimuth_deg": run["table_azimuth_deg"],
        "azimuth_synchro_start_arcmin": run["azimuth_synchro_start_arcmin"],
        "azimuth_synchro_end_arcmin": run["azimuth_synchro_end_arcmin"],
        "table_tilt_deg": run["table_tilt_deg"],
        "drift_wander_std_error_deg_per_h": run["drift_wander_std_error_deg_per_h"],
        "latitude_deg": 40.0,
    }
    r = client.post("/api/v1/analysis/gyro-drift-test", json=request, headers=auth).json()
    assert r["limit_deg_per_h"] == ACCEPTANCE_TEST_LIMITS["gyro_drift_level_deg_per_h"].value
    assert r["earth_rate_negligible"] is True
    assert r["drift_deg_per_h"] == pytest.approx(
        run["drift_estimate_deg_per_h"] - r["earth_rate_deg_per_h"]
    )
    # the run's wander is part of the verdict's uncertainty
    assert r["drift_wander_std_error_deg_per_h"] == run["drift_wander_std_error_deg_per_h"]
    assert r["drift_std_error_deg_per_h"] >= run["drift_wander_std_error_deg_per_h"] > 0.0
    # a tilted table is refused, naming the field
    tilted = client.post(
        "/api/v1/analysis/gyro-drift-test", json={**request, "table_tilt_deg": 30}, headers=auth
    )
    assert tilted.status_code == 422 and "table_tilt_deg" in tilted.json()["message"]
    no_wander = {k: v for k, v in request.items() if k != "drift_wander_std_error_deg_per_h"}
    r = client.post("/api/v1/analysis/gyro-drift-test", json=no_wander, headers=auth)
    assert r.status_code == 422 and "drift_wander_std_error_deg_per_h" in r.json()["message"]


def test_short_term_drift_endpoint_on_bench_readings(
    client: TestClient, auth: dict[str, str]
) -> None:
    """Table II's footnote on a validated unit: 5 consecutive 12-minute drift readings."""
    d = Driver(BenchConfig(latitude_deg=40.0, seed=7))
    validate_platform(d, in_spec_serial(d.bench), drift_s=300.0, iterations=1)
    readings = []
    for _ in range(FOOTNOTE_READINGS):
        run = d("drift_run", gyro="azimuth", duration_s=FOOTNOTE_WINDOW_S)
        v = run["samples"]["volts"]
        per_v_per_s = run["drift_estimate_deg_per_h"] / run["slope_v_per_s"]
        readings.append((v[-1] - v[0]) / run["duration_s"] * per_v_per_s)
    r = client.post(
        "/api/v1/analysis/short-term-drift-test",
        json={"gyro": "azimuth", "readings_deg_per_h": readings},
        headers=auth,
    ).json()
    limit = ACCEPTANCE_TEST_LIMITS["gyro_drift_azimuth_deg_per_h"]
    ref = short_term_drift_test(readings, limit.value)
    assert r["limit_deg_per_h"] == limit.value and r["limit_source"] == limit.source
    assert r["std_deg_per_h"] == pytest.approx(ref.std_deg_per_h, rel=1e-12)
    assert r["critical_std_deg_per_h"] == pytest.approx(ref.critical_std_deg_per_h, rel=1e-12)
    assert (r["verdict"], r["exceeds_table_ii"]) == (ref.verdict, ref.exceeds_table_ii)
    given = client.post(
        "/api/v1/analysis/short-term-drift-test",
        json={"gyro": "north", "readings_deg_per_h": readings, "limit_deg_per_h": 0.5},
        headers=auth,
    ).json()
    assert given["limit_source"] == "given" and given["verdict"] == "pass"


@pytest.mark.parametrize(
    ("path", "body", "field"),
    [
        ("accel-scale-factor-test", {"readings": []}, "readings"),
        (
            "accel-scale-factor-test",
            {"readings": [{"axis": "up", "tilt_deg": 0, "azimuth_deg": 0, "accel_g": 1}]},
            "axis",
        ),
        (
            "synchro-null-test",
            {"azimuth_arcmin": 0, "level_north_south_arcmin": 0},
            "level_east_west",
        ),
        ("synchro-linearity-test", {"points": [], "azimuth_limit_arcmin": 0}, "points"),
        (
            "gyro-drift-test",
            {
                "gyro": "north",
                "drift_estimate_deg_per_h": 0.0,
                "slewed_deg": 90,
                "table_azimuth_deg": 0,
                "azimuth_synchro_start_arcmin": 0,
                "table_tilt_deg": 0,
                "drift_wander_std_error_deg_per_h": 0.02,
                "latitude_deg": 40,
            },
            "slewed_deg",
        ),
        ("short-term-drift-test", {"gyro": "north", "readings_deg_per_h": [0.01]}, "readings"),
        (
            "short-term-drift-test",
            {"gyro": "azimuth", "readings_deg_per_h": [0.0, 0.1], "false_reject": 0.9},
            "false_reject",
        ),
    ],
)
def test_bad_input_is_a_422_naming_the_field(
    client: TestClient, auth: dict[str, str], path: str, body: dict, field: str
) -> None:
    r = client.post(f"/api/v1/analysis/{path}", json=body, headers=auth)
    assert r.status_code == 422, r.text
    assert field in r.json()["message"]
