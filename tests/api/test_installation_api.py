"""The installation analyses over HTTP: ``/analysis/bias-reversal`` and
``/analysis/table-leveling`` fed the simulated bench's readings, then the turns they give
applied to that bench; 422s name the field."""

from __future__ import annotations

import math

import pytest
from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import User
from app.sim import BenchConfig
from app.sim.limits import FACILITY_SPEC, SPEC_LIMITS
from app.sim.limits import FACILITY_SPEC as _FACILITY
from tests.conftest import bearer
from tests.sim.helpers import Driver, in_spec_serial

TARGET = _FACILITY["table_leveling_target_arcsec"].value  # VIII: a tenth of 1.19′


@pytest.fixture
def auth(db: Session, technician: User) -> dict[str, str]:
    return bearer(db, technician)


def test_bias_reversal_nulls_the_simulated_north_accelerometer(
    client: TestClient, auth: dict[str, str]
) -> None:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=2))  # north bias 26 µg: out of spec
    d("mount_platform", model="LN-12", serial=in_spec_serial(d.bench))
    d("set_mode", mode="manual")
    last = 0
    verdicts = []
    for _ in range(4):
        up = d("read_accelerometer", axis="north", orientation="up")["accel_g"]
        down = d("read_accelerometer", axis="north", orientation="down")["accel_g"]
        body = client.post(
            "/api/v1/analysis/bias-reversal",
            json={
                "up_g": up,
                "down_g": down,
                "platform_model": "LN-12",
                "axis": "north",
                "last_turn_sign": last,
            },
            headers=auth,
        ).json()
        assert body["bias_g"] == pytest.approx((up + down) / 2, abs=1e-15)
        assert body["limit_g"] == SPEC_LIMITS["accel_bias_g"].value
        verdicts.append(body["verdict"])
        if body["verdict"] == "pass":
            break
        d("adjust_bias_pot", axis="north", turns=body["pot"]["turns"])
        last = 1 if body["pot"]["turns"] > 0 else -1
    assert verdicts[0] == "fail" and verdicts[-1] == "pass"
    assert abs(d.bench.truth()["accel_bias_g"]["north"]) < SPEC_LIMITS["accel_bias_g"].value


def test_table_leveling_levels_the_simulated_table(
    client: TestClient, auth: dict[str, str]
) -> None:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=29))
    last = [1, 1, 1]
    verdicts = []
    for _ in range(4):
        r = {
            az: d("read_spirit_level", azimuth_deg=float(az))["divisions"]
            for az in (0, 90, 180, 270)
        }
        body = client.post(
            "/api/v1/analysis/table-leveling",
            json={
                "r0_div": r[0],
                "r90_div": r[90],
                "r180_div": r[180],
                "r270_div": r[270],
                "last_turn_signs": last,
            },
            headers=auth,
        ).json()
        assert body["rise_0_arcsec"] == pytest.approx(2.5 * (r[0] - r[180]))
        assert body["limit_arcsec"] == FACILITY_SPEC["table_leveling_target_arcsec"].value
        verdicts.append(body["verdict"])
        if body["verdict"] == "pass":
            break
        for screw in body["screws"]:
            if not screw["below_resolution"]:
                d("turn_leveling_screw", screw=screw["screw"], turns=screw["turns"])
                last[screw["screw"] - 1] = 1 if screw["turns"] > 0 else -1
    assert verdicts[0] == "fail" and verdicts[-1] == "pass"
    level = d.bench.truth()["table_level_error_arcsec"]
    assert math.hypot(level["north_south"], level["east_west"]) < TARGET + 1.0  # reading scatter


@pytest.mark.parametrize(
    "path,body,field",
    [
        ("bias-reversal", {"up_g": 1.0, "down_g": 0.5}, "down_g"),
        ("bias-reversal", {"up_g": 1.0, "down_g": -1.0, "platform_model": "LN-12"}, "axis"),
        ("bias-reversal", {"up_g": 1.0, "down_g": -1.0, "axis": "sideways"}, "axis"),
        ("bias-reversal", {"up_g": 1.0, "down_g": -1.0, "bias_limit_g": 0}, "bias_limit_g"),
        ("table-leveling", {"r0_div": 1, "r90_div": 1, "r180_div": 1}, "r270_div"),
        (
            "table-leveling",
            {"r0_div": 1, "r90_div": 1, "r180_div": 1, "r270_div": 1, "last_turn_signs": [1, 1]},
            "last_turn_signs",
        ),
        (
            "table-leveling",
            {"r0_div": 1, "r90_div": 1, "r180_div": 1, "r270_div": 1, "table_model": "X"},
            "table_model",
        ),
    ],
)
def test_bad_input_is_a_422_naming_the_field(
    client: TestClient, auth: dict[str, str], path: str, body: dict[str, object], field: str
) -> None:
    response = client.post(f"/api/v1/analysis/{path}", json=body, headers=auth)
    assert response.status_code == 422
    assert field in response.text


def test_needs_a_token(client: TestClient) -> None:
    response = client.post("/api/v1/analysis/bias-reversal", json={"up_g": 1.0, "down_g": -1.0})
    assert response.status_code == 401


def test_barrel_correction_brings_the_simulated_table_onto_north(
    client: TestClient, auth: dict[str, str]
) -> None:
    """The endpoint's δ and turn, fed the table's hidden misalignment as the reading an ideal
    platform would give, bring the simulated barrel within the ±30″ spec."""
    d = Driver(BenchConfig(latitude_deg=40.0, seed=8))
    d("rotate_barrel", degrees=2.0)
    answers = []
    for _ in range(40):
        truth = d.bench.truth()["table_azimuth_misalignment_arcmin"]
        body = client.post(
            "/api/v1/analysis/barrel-correction",
            json={"azimuth_arcmin": truth + 90 * 60.0, "platen_azimuth_deg": 90.0},
            headers=auth,
        ).json()
        assert body["difference_arcmin"] == pytest.approx(truth, abs=1e-9)
        answers.append(body["method"])
        if body["verdict"] == "pass":
            break
        if body["method"] == "rotate":
            d("rotate_barrel", degrees=body["rotate_deg"])
        else:
            d("tap_barrel", direction=body["tap_direction"])
    assert answers[-1] == "none" and answers[0] != "none"
    assert abs(d.bench.truth()["table_azimuth_misalignment_arcmin"]) <= 0.5
    bad = client.post(
        "/api/v1/analysis/barrel-correction", json={"azimuth_arcmin": 1e9}, headers=auth
    )
    assert bad.status_code == 422 and "azimuth_arcmin" in bad.text


def test_drift_trim_on_a_simulated_north_gyro(client: TestClient, auth: dict[str, str]) -> None:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=4))  # north gyro 0.18 °/h untrimmed
    d("mount_platform", model="LN-12", serial=in_spec_serial(d.bench))
    d("set_mode", mode="align")
    d("align", duration_s=3 * 3600.0)
    d("navigate")
    verdicts = []
    last = 0
    for _ in range(6):
        r = d("drift_run", gyro="north", duration_s=1800.0)
        body = client.post(
            "/api/v1/analysis/drift-trim",
            json={
                "gyro": "north",
                "measured_drift_deg_per_h": r["drift_estimate_deg_per_h"],
                "measured_std_error_deg_per_h": r["drift_estimate_std_error_deg_per_h"],
                "wander_std_error_deg_per_h": r["drift_wander_std_error_deg_per_h"],
                "latitude_deg": 40.0,
                "last_turn_sign": last,
            },
            headers=auth,
        ).json()
        assert body["limit_deg_per_h"] == SPEC_LIMITS["gyro_drift_level_deg_per_h"].value
        assert body["pot"]["per_turn_unit"] == "°/h"
        verdicts.append(body["verdict"])
        if body["verdict"] in ("pass", "marginal"):
            break
        d("adjust_drift_pot", gyro="north", turns=body["pot"]["turns"])
        last = 1 if body["pot"]["turns"] > 0 else -1
    assert verdicts[0] == "fail" and verdicts[-1] in ("pass", "marginal")
    assert body["run_length_for_spec_s"] is None or body["run_length_for_spec_s"] > 1800.0
    final = d.bench.truth()["gyro_drift_trimmed_deg_per_h"]["north"]
    assert abs(final) < 0.02 + 3 * r["drift_wander_std_error_deg_per_h"]


@pytest.mark.parametrize(
    "change,field",
    [
        ({"slewed_deg": 45}, "slewed_deg"),
        ({"gyro": "roll"}, "gyro"),
        ({"latitude_deg": 89.0}, "latitude_deg"),
        ({"measured_std_error_deg_per_h": -1}, "measured_std_error_deg_per_h"),
    ],
)
def test_drift_trim_bad_input(
    client: TestClient, auth: dict[str, str], change: dict[str, object], field: str
) -> None:
    body: dict[str, object] = {
        "gyro": "north",
        "measured_drift_deg_per_h": 0.01,
        "measured_std_error_deg_per_h": 0.001,
        "wander_std_error_deg_per_h": 0.02,
        "latitude_deg": 40.0,
    }
    body.update(change)
    response = client.post("/api/v1/analysis/drift-trim", json=body, headers=auth)
    assert response.status_code == 422 and field in response.text


def test_drift_trim_slewed_north_gyro_is_a_422_not_a_500(
    client: TestClient, auth: dict[str, str]
) -> None:
    response = client.post(
        "/api/v1/analysis/drift-trim",
        json={
            "gyro": "north",
            "measured_drift_deg_per_h": 0.01,
            "measured_std_error_deg_per_h": 0.001,
            "wander_std_error_deg_per_h": 0.02,
            "latitude_deg": 40.0,
            "slewed_deg": 90,
        },
        headers=auth,
    )
    assert response.status_code == 422 and "slewed_deg" in response.text
