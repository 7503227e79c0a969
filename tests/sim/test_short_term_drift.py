"""Short-term drift that behaves like Table II, and potentiometers that do what they say.

Table II's footnote: "the standard deviation of 5 consecutive 1° of arc drift readings during
a total elapsed time of approximately 1 hour". Made on simulated units it must read 0.02 °/h
(level) and 0.03 °/h (azimuth) on average; the tolerance is the Monte Carlo's own standard
error.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from app.physics.earth import earth_model
from app.physics.units import DEG_PER_H_RAD_S
from app.sim import BenchConfig
from app.sim.limits import TABLE_II
from app.sim.platform import ACCEL_AXES, GYRO_AXES, PLATFORM_MODELS
from app.stats.gauss_markov import FOOTNOTE_READINGS, FOOTNOTE_WINDOW_S
from tests.sim.helpers import Driver, in_spec_serial

SPEC = PLATFORM_MODELS["LN-12"]
G = earth_model().gravity_m_s2


def _reading_deg_per_h(r: dict, scale_v_per_rad: float) -> float:
    """A "1° of arc drift reading": the angle drifted over the reading over its duration."""
    v = r["samples"]["volts"]
    return (v[-1] - v[0]) / r["duration_s"] / scale_v_per_rad / DEG_PER_H_RAD_S


def _footnote_measurement(seed: int) -> tuple[float, float]:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=seed))
    # Measured as the footnote means it: on an aligned platform. (Navigating far off north, the
    # full Earth-rate projections torque the level loops and swamp the drift readings.)
    heading = d("read_compass")["heading_deg"]
    d("rotate_barrel", degrees=-((heading + 180.0) % 360.0 - 180.0))
    d("mount_platform", model="LN-12", serial=in_spec_serial(d.bench))
    d("align", duration_s=3 * 3600.0)
    d("navigate")
    out = []
    for gyro, k in (
        ("north", -SPEC.accel_volts_per_m_s2 * G),  # east accelerometer: −g per rad of θ_N
        ("azimuth", SPEC.control_transformer_v_per_rad),
    ):
        readings = [
            _reading_deg_per_h(d("drift_run", gyro=gyro, duration_s=FOOTNOTE_WINDOW_S), k)
            for _ in range(FOOTNOTE_READINGS)
        ]
        out.append(float(np.std(readings, ddof=1)))
    return out[0], out[1]


def test_table_ii_footnote_measurement_on_simulated_units_reads_table_ii() -> None:
    n = 120
    s = np.array([_footnote_measurement(70_000 + i) for i in range(n)])
    for column, key in (
        (0, "short_term_drift_level_deg_per_h"),
        (1, "short_term_drift_azimuth_deg_per_h"),
    ):
        values = s[:, column]
        se = float(values.std(ddof=1)) / math.sqrt(n)
        assert float(values.mean()) == pytest.approx(TABLE_II[key].value, abs=4 * se)


def test_consecutive_drift_runs_scatter_and_the_wander_se_shrinks_with_run_length() -> None:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=7))
    d("mount_platform", model="LN-12", serial=in_spec_serial(d.bench))
    d("align", duration_s=3600.0)
    d("navigate")
    runs = [d("drift_run", gyro="north", duration_s=900.0) for _ in range(6)]
    estimates = [r["drift_estimate_deg_per_h"] for r in runs]
    wander = runs[0]["drift_wander_std_error_deg_per_h"]
    # The runs scatter by the wander (≈ 0.02 °/h), far beyond the chart's own resolution.
    assert float(np.std(estimates, ddof=1)) > 0.2 * wander
    assert float(np.std(estimates, ddof=1)) > 30 * runs[0]["drift_estimate_std_error_deg_per_h"]
    longer = d("drift_run", gyro="north", duration_s=3600.0)["drift_wander_std_error_deg_per_h"]
    assert longer < wander  # "record longer for a finer drift estimate" means something


def test_the_process_reads_its_sigma_from_the_unit() -> None:
    """A unit's own σ drives its process (a faulty unit may carry a larger one)."""
    d = Driver(BenchConfig(latitude_deg=40.0, seed=8))
    d("mount_platform", model="LN-12", serial=in_spec_serial(d.bench))
    rig = d.bench._rig
    unit = rig.unit()
    assert unit.short_term_drift_sigma_rad_s == SPEC.gyro_short_term_sigma_rad_s
    rig._units[rig.key] = dataclasses.replace(unit, short_term_drift_sigma_rad_s=(0.0, 0.0, 0.0))
    d("align", duration_s=600.0)
    assert d.bench.truth()["platform"]["gyro_drift_short_term_deg_per_h"] == dict.fromkeys(
        GYRO_AXES, 0.0
    )
    d("set_mode", mode="caged")
    rig._units[rig.key] = unit
    d("align", duration_s=600.0)
    short = d.bench.truth()["platform"]["gyro_drift_short_term_deg_per_h"]
    assert all(v != 0.0 for v in short.values())


@pytest.fixture
def quiet_gyros(monkeypatch: pytest.MonkeyPatch) -> None:
    """No short-term drift: a reading's change is the pot's alone."""
    quiet = dataclasses.replace(SPEC, gyro_short_term_sigma_rad_s=(0.0, 0.0, 0.0))
    monkeypatch.setitem(PLATFORM_MODELS, "LN-12", quiet)


@pytest.mark.parametrize("axis", ACCEL_AXES)
def test_a_positive_bias_pot_turn_raises_the_accelerometer_output(axis: str) -> None:
    i = ACCEL_AXES.index(axis)
    assert "accelerometer test-point output" in SPEC.bias_pot_raises[i]
    d = Driver(BenchConfig(latitude_deg=40.0, seed=11))
    d("mount_platform", model="LN-12", serial=in_spec_serial(d.bench))
    before = d("read_accelerometer", axis=axis)["volts"]
    d("adjust_bias_pot", axis=axis, turns=1.0)
    after = d("read_accelerometer", axis=axis)["volts"]
    row = next(r for r in SPEC.potentiometers() if r["pot"] == "bias" and r["axis"] == axis)
    nominal = float(row["reading_per_turn"])  # type: ignore[arg-type]
    # the change is the data sheet's figure to within the pot's gain error and backlash (4σ)
    low = nominal * (1 - 4 * SPEC.pot_gain_error_sigma) * (1 - SPEC.bias_pot_backlash_turns)
    assert nominal * (1 + 4 * SPEC.pot_gain_error_sigma) > after - before > low > 0.0


@pytest.mark.usefixtures("quiet_gyros")
@pytest.mark.parametrize(
    ("gyro", "slewed"), [("north", False), ("east", True), ("east", False), ("azimuth", False)]
)
def test_a_positive_drift_pot_turn_raises_the_drift_run_chart_slope(
    gyro: str, slewed: bool
) -> None:
    i = GYRO_AXES.index(gyro)
    assert f"strip-chart slope of the {gyro} gyro drift run" in SPEC.drift_pot_raises[i]
    d = Driver(BenchConfig(latitude_deg=40.0, seed=12))
    heading = d("read_compass")["heading_deg"]
    d("rotate_barrel", degrees=-((heading + 180.0) % 360.0 - 180.0))
    d("mount_platform", model="LN-12", serial=in_spec_serial(d.bench))
    d("align", duration_s=3 * 3600.0)
    d("navigate")
    if slewed:
        d("slew_azimuth", degrees=90)
    before = d("drift_run", gyro=gyro, duration_s=600.0)["slope_v_per_s"]
    d("adjust_drift_pot", gyro=gyro, turns=1.0)
    after = d("drift_run", gyro=gyro, duration_s=600.0)["slope_v_per_s"]
    row = next(r for r in SPEC.potentiometers() if r["pot"] == "drift" and r["axis"] == gyro)
    nominal = float(row["reading_per_turn"])  # type: ignore[arg-type]
    low = nominal * (1 - 4 * SPEC.pot_gain_error_sigma) * (1 - SPEC.drift_pot_backlash_turns)
    assert nominal * (1 + 4 * SPEC.pot_gain_error_sigma) > after - before > low > 0.0
