"""Event sourcing, the action contract and the public/hidden split of the bench."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
import pytest

from app.sim import ACTIONS, ActionNotAllowed, Bench, BenchConfig, InvalidAction, actions_table
from tests.sim.helpers import Driver, in_spec_serial, shelf_serial, validate_platform

CONFIG = BenchConfig(latitude_deg=40.0, seed=99)
SERIAL_A = shelf_serial(Bench.new(CONFIG), 0)
SERIAL_B = shelf_serial(Bench.new(CONFIG), 1)


def _session() -> Driver:
    d = Driver(CONFIG)
    validate_platform(d, in_spec_serial(d.bench), drift_s=300.0, iterations=1)
    d("read_synchros")
    d("read_control_transformer")
    d("set_mode", mode="caged")
    d("set_table", tilt_deg=30.0, azimuth_deg=90.0)
    d("read_accelerometer", axis="north")
    d("set_table", tilt_deg=0.0, azimuth_deg=0.0)
    d("align", duration_s=1800.0)
    d("navigate")
    d("tap_barrel", direction="cw")
    d("read_synchros")
    d("unmount_platform")
    d("turn_leveling_screw", screw="b", turns=0.25)
    d("read_spirit_level", azimuth_deg=0.0)
    d("read_spirit_level", azimuth_deg=180.0)
    return d


def _replay(config: BenchConfig, log: list[tuple[str, dict[str, Any], int]]) -> list[Any]:
    b = Bench.new(config)
    return [json.dumps(b.apply(a, p, s).readings, sort_keys=True) for a, p, s in log]


def test_same_config_and_actions_give_identical_readings() -> None:
    d = _session()
    first = _replay(CONFIG, d.log)
    assert first == _replay(CONFIG, d.log)
    # another seed: another site (and another shelf, so only the actions before the mount)
    other = _replay(BenchConfig(latitude_deg=40.0, seed=100), d.log[:2])
    assert first[:2] != other


@pytest.mark.parametrize("cut", [1, 5, 17, 30])
def test_snapshot_and_tail_replay_equal_full_replay(cut: int) -> None:
    d = _session()
    full = Bench.new(CONFIG)
    full_readings = [full.apply(a, p, s).readings for a, p, s in d.log]
    head = Bench.new(CONFIG)
    for a, p, s in d.log[:cut]:
        head.apply(a, p, s)
    snap = json.loads(json.dumps(head.to_snapshot()))
    restored = Bench.from_snapshot(CONFIG, snap)
    tail = [restored.apply(a, p, s).readings for a, p, s in d.log[cut:]]
    assert json.dumps(tail, sort_keys=True) == json.dumps(full_readings[cut:], sort_keys=True)
    assert restored.to_snapshot() == json.loads(json.dumps(full.to_snapshot()))
    assert restored.truth() == full.truth()


def test_readings_state_and_truth_are_json_serialisable_and_separate() -> None:
    d = _session()
    serial = shelf_serial(d.bench, 2)
    d("mount_platform", model="LN-12", serial=serial)
    public = json.dumps(d.bench.public_state())
    truth = d.bench.truth()
    json.dumps(truth)
    for key in ("accel_bias_g", "gyro_drift_deg_per_h", "table_level_error_arcsec"):
        assert key in truth and key not in public
    assert "table_azimuth_misalignment_arcmin" in truth
    assert "misalignment" not in public and "vial" not in public
    assert d.bench.public_state()["platform"]["serial"] == serial
    assert "faults" in truth["platform"] and "fault" not in public


def test_action_errors_name_what_is_needed() -> None:
    b = Bench.new(CONFIG)
    with pytest.raises(InvalidAction, match="unknown action 'fly'"):
        b.apply("fly", {}, 1)
    with pytest.raises(InvalidAction, match=r"duration_s must be a number in \[1, 172800\]"):
        b.apply("align", {"duration_s": -5}, 1)
    with pytest.raises(InvalidAction, match="unknown parameter speed"):
        b.apply("tap_barrel", {"direction": "cw", "speed": 2}, 1)
    with pytest.raises(InvalidAction, match="axis must be one of"):
        b.apply("read_accelerometer", {"axis": "up"}, 1)
    with pytest.raises(ActionNotAllowed, match="mount_platform first"):
        b.apply("align", {"duration_s": 60}, 1)
    b.apply("mount_platform", {"model": "LN-12", "serial": SERIAL_A}, 1)
    with pytest.raises(ActionNotAllowed, match="drift_run needs an aligned platform"):
        b.apply("drift_run", {"gyro": "north", "duration_s": 600}, 2)
    with pytest.raises(ActionNotAllowed, match="run align first"):
        b.apply("navigate", {}, 2)
    with pytest.raises(ActionNotAllowed, match="already mounted"):
        b.apply("mount_platform", {"model": "LN-12", "serial": SERIAL_B}, 2)
    with pytest.raises(ActionNotAllowed, match="unmount_platform first"):
        b.apply("read_spirit_level", {"azimuth_deg": 0}, 2)


def test_failed_action_changes_nothing() -> None:
    b = Bench.new(CONFIG)
    b.apply("mount_platform", {"model": "LN-12", "serial": SERIAL_A}, 1)
    before = json.dumps(b.to_snapshot(), sort_keys=True)
    b.apply("set_table", {"tilt_deg": 45.0}, 2)
    after_set = json.dumps(b.to_snapshot(), sort_keys=True)
    with pytest.raises(ActionNotAllowed, match="tilt_deg=0"):
        b.apply("align", {"duration_s": 60}, 3)
    assert json.dumps(b.to_snapshot(), sort_keys=True) == after_set != before


def test_time_advances_only_with_actions() -> None:
    b = Bench.new(CONFIG)
    assert b.public_state()["sim_time_s"] == 0.0
    b.apply("mount_platform", {"model": "LN-12", "serial": SERIAL_A}, 1)
    t = b.apply("align", {"duration_s": 3600}, 2).sim_time_s
    assert t == pytest.approx(ACTIONS["mount_platform"].time_s + 3600)
    r = b.apply("navigate", {}, 3)
    drift = b.apply("drift_run", {"gyro": "azimuth", "duration_s": 900}, 4)
    assert drift.sim_time_s == pytest.approx(r.sim_time_s + 900)
    samples = drift.readings["samples"]
    assert len(samples["time_s"]) == len(samples["volts"]) <= 2000


def test_actions_table_describes_every_action() -> None:
    table = actions_table()
    assert {a["name"] for a in table} == set(ACTIONS)
    json.dumps(table)
    for required in ("mount_platform", "align", "drift_run", "read_synchros", "tap_barrel"):
        assert required in ACTIONS


def test_bad_configuration_is_rejected() -> None:
    with pytest.raises(ValueError, match="latitude_deg"):
        BenchConfig(latitude_deg=86.0, seed=1)
    with pytest.raises(ValueError, match="readout_device"):
        BenchConfig(latitude_deg=10.0, seed=1, readout_device="eyeball")
    with pytest.raises(ValueError, match="seed"):
        BenchConfig(latitude_deg=10.0, seed=True)


@pytest.mark.parametrize("gyro", ["north", "azimuth"])
def test_drift_run_estimate_and_its_standard_error_come_from_the_chart(gyro: str) -> None:
    """Thesis VI.A.2 step 4: the chart's slope over the system scale factor, with its SE."""
    from scipy import stats

    from app.physics.earth import earth_model
    from app.physics.units import DEG_PER_H_RAD_S
    from app.sim.instruments import STRIP_CHART
    from app.sim.platform import GYRO_AXES, PLATFORM_MODELS
    from app.stats.gauss_markov import slope_average_variance

    b = Bench.new(CONFIG)
    b.apply("mount_platform", {"model": "LN-12", "serial": in_spec_serial(b)}, 1)
    b.apply("align", {"duration_s": 3600}, 2)
    b.apply("navigate", {}, 3)
    r = b.apply("drift_run", {"gyro": gyro, "duration_s": 600}, 4).readings
    ref = stats.linregress(r["samples"]["time_s"], r["samples"]["volts"])
    spec = PLATFORM_MODELS["LN-12"]
    if gyro == "north":  # east accelerometer: −g per radian of θ_N
        k = -spec.accel_volts_per_m_s2 * earth_model().gravity_m_s2
    else:  # the control transformer
        k = spec.control_transformer_v_per_rad
    assert r["slope_v_per_s"] == pytest.approx(ref.slope, rel=1e-9)
    assert r["slope_std_error_v_per_s"] == pytest.approx(ref.stderr, rel=1e-7)
    assert r["drift_estimate_deg_per_h"] == pytest.approx(ref.slope / k / DEG_PER_H_RAD_S, rel=1e-9)
    assert r["drift_estimate_std_error_deg_per_h"] == pytest.approx(
        ref.stderr / abs(k) / DEG_PER_H_RAD_S, rel=1e-7
    )
    # The least-squares SE assumes independent residuals: the chart's 2 µV preamplifier noise
    # is its floor (σ / √S_tt); the short-term drift's wander curves the chart, so it reads
    # more, but it is no measure of the wander itself. That is the separate wander SE, the
    # spread of a run's slope about the long-run drift (app.stats.gauss_markov, data sheet).
    t = np.asarray(r["samples"]["time_s"])
    chart_only = STRIP_CHART.noise_sigma_v / math.sqrt(float(((t - t.mean()) ** 2).sum()))
    assert r["drift_estimate_std_error_deg_per_h"] >= 0.75 * chart_only / abs(k) / DEG_PER_H_RAD_S
    i = GYRO_AXES.index(gyro)
    wander = math.sqrt(
        slope_average_variance(
            spec.gyro_short_term_sigma_rad_s[i], spec.short_term_drift_correlation_time_s, 600.0
        )
    )
    assert r["drift_wander_std_error_deg_per_h"] == pytest.approx(wander / DEG_PER_H_RAD_S)
    assert r["drift_wander_std_error_deg_per_h"] > 10 * r["drift_estimate_std_error_deg_per_h"]
