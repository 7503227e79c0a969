"""Every sentence of sense on the data sheet is true of the simulated bench (finding 1a).

The data sheet states, per potentiometer, which way a positive turn moves each reading it
names. Each clause ("raises the …", "lowers the …") is checked here against the bench: one
turn of +1 on a quiet unit (no short-term drift, so a reading's change is the pot's alone)
must move the reading the clause names the way it says. A clause this test cannot map to a
reading fails the test, so no sentence goes unchecked.
"""

from __future__ import annotations

import dataclasses
import re

import pytest

from app.sim import BenchConfig
from app.sim.datasheet import platform_data_sheet
from app.sim.platform import PLATFORM_MODELS
from tests.sim.helpers import Driver, in_spec_serial

SPEC = PLATFORM_MODELS["LN-12"]
_CLAUSE = re.compile(r"(raises|lowers) the (.+?)(?= and (?:raises|lowers) the |$)")


def _sense_rows(pot: str) -> list[dict]:
    sheet = platform_data_sheet(SPEC)
    pots = next(s for s in sheet["sections"] if s["key"] == "potentiometers")
    return [r for r in pots["rows"] if r["key"].startswith(f"{pot}_pot_sense_")]


def _clauses(text: str) -> list[tuple[int, str]]:
    assert text.startswith("a positive turn ")
    found = _CLAUSE.findall(text[len("a positive turn ") :])
    assert found, text
    return [(1 if verb == "raises" else -1, what) for verb, what in found]


@pytest.fixture
def quiet_gyros(monkeypatch: pytest.MonkeyPatch) -> None:
    quiet = dataclasses.replace(SPEC, gyro_short_term_sigma_rad_s=(0.0, 0.0, 0.0))
    monkeypatch.setitem(PLATFORM_MODELS, "LN-12", quiet)


def test_the_data_sheet_gives_every_pot_its_own_sense() -> None:
    assert [r["key"] for r in _sense_rows("bias")] == [
        f"bias_pot_sense_{a}" for a in ("north", "east", "vertical")
    ]
    assert [r["key"] for r in _sense_rows("drift")] == [
        f"drift_pot_sense_{g}" for g in ("north", "east", "azimuth")
    ]


@pytest.mark.parametrize("row", _sense_rows("bias"), ids=lambda r: r["key"])
def test_each_bias_pot_sentence_is_true_of_the_bench(row: dict) -> None:
    axis = row["key"].removeprefix("bias_pot_sense_")
    d = Driver(BenchConfig(latitude_deg=40.0, seed=21))
    d("mount_platform", model="LN-12", serial=in_spec_serial(d.bench))
    truth0 = d.bench.truth()["accel_bias_g"][axis]
    v0 = d("read_accelerometer", axis=axis)["volts"]
    d("adjust_bias_pot", axis=axis, turns=1.0)
    truth1 = d.bench.truth()["accel_bias_g"][axis]
    v1 = d("read_accelerometer", axis=axis)["volts"]
    for sign, what in _clauses(row["value"]):
        if what == f"{axis} accelerometer's bias":
            change = truth1 - truth0
        elif "test-point output (read_accelerometer)" in what and what.startswith(axis):
            change = v1 - v0
        else:
            pytest.fail(f"no reading of the bench is known for {what!r}")
        assert sign * change > 0.0, (row["value"], change)


@pytest.mark.usefixtures("quiet_gyros")
@pytest.mark.parametrize("row", _sense_rows("drift"), ids=lambda r: r["key"])
def test_each_drift_pot_sentence_is_true_of_the_bench(row: dict) -> None:
    gyro = row["key"].removeprefix("drift_pot_sense_")
    slewed = gyro == "east"  # the east gyro is drift-run slewed 90° (VI.A.2.b)
    d = Driver(BenchConfig(latitude_deg=40.0, seed=22))
    heading = d("read_compass")["heading_deg"]
    d("rotate_barrel", degrees=-((heading + 180.0) % 360.0 - 180.0))
    d("mount_platform", model="LN-12", serial=in_spec_serial(d.bench))
    d("align", duration_s=3 * 3600.0)
    d("navigate")
    if slewed:
        d("slew_azimuth", degrees=90)
    before = d("drift_run", gyro=gyro, duration_s=600.0)
    d("adjust_drift_pot", gyro=gyro, turns=1.0)
    after = d("drift_run", gyro=gyro, duration_s=600.0)
    for sign, what in _clauses(row["value"]):
        if what == f"{gyro} gyro's drift rate (drift_run drift_estimate_deg_per_h)":
            key = "drift_estimate_deg_per_h"
        elif what.startswith(f"strip-chart slope of the {gyro} gyro drift run"):
            key = "slope_v_per_s"
        else:
            pytest.fail(f"no reading of the bench is known for {what!r}")
        change = after[key] - before[key]
        # a turn is 0.1 °/h nominal: the change is far beyond the chart's noise
        assert sign * change > 0.0, (row["value"], key, change)
