"""Faults of repaired units: the stated in-spec fraction, each kind's criterion, and what the
existing actions show of a fault (the pot at its end stop, the ±1 g reversal's scale)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.physics.earth import earth_model
from app.physics.units import DEG_PER_H_RAD_S, STANDARD_GRAVITY_M_S2
from app.sim import Bench, BenchConfig
from app.sim.datasheet import data_sheet_row, platform_data_sheet
from app.sim.faults import FAULT_KINDS, failed_criteria, in_spec_fraction
from app.sim.limits import TABLE_I, TABLE_II
from app.sim.platform import ACCEL_AXES, GYRO_AXES, PLATFORM_MODELS
from tests.sim.helpers import Driver

SPEC = PLATFORM_MODELS["LN-12"]
N = 4000


def test_fraction_of_in_spec_units_is_the_data_sheets() -> None:
    """Seeded Monte Carlo over units drawn at the rates; tolerance 4 binomial SEs."""
    rng = np.random.default_rng(19710601)
    units = [SPEC.draw(rng, "LN-12", f"12-{i:04d}") for i in range(N)]
    failed = [failed_criteria(SPEC, u) for u in units]  # from the physical quantities alone
    assert all(f == u.faults for f, u in zip(failed, units, strict=True))
    stated = data_sheet_row(platform_data_sheet(SPEC), "faults", "in_spec_fraction")["value"]
    assert stated == pytest.approx(in_spec_fraction(SPEC), rel=1e-5)
    p = in_spec_fraction(SPEC)
    observed = sum(1 for f in failed if not f) / N
    assert abs(observed - p) <= 4 * math.sqrt(p * (1 - p) / N)
    for kind, rate in SPEC.fault_rates:
        share = sum(1 for f in failed if kind in f) / N
        assert abs(share - rate) <= 4 * math.sqrt(rate * (1 - rate) / N), kind


@pytest.mark.parametrize("kind", list(FAULT_KINDS))
def test_a_given_fault_fails_exactly_its_criterion(kind: str) -> None:
    rng = np.random.default_rng(7)
    for i in range(50):
        unit = SPEC.draw(rng, "LN-12", f"x{i}", faults=(kind,))
        assert unit.faults == (kind,)
        assert failed_criteria(SPEC, unit) == (kind,)
    healthy = SPEC.draw(rng, "LN-12", "y", faults=())
    assert healthy.faults == () and failed_criteria(SPEC, healthy) == ()
    with pytest.raises(ValueError, match="unknown fault kind"):
        SPEC.draw(rng, "LN-12", "z", faults=("gremlins",))


def test_fault_magnitudes_fail_the_thesis_limits() -> None:
    """A faulty unit fails the test that finds its fault by a margin, not by a hair."""
    rng = np.random.default_rng(11)
    sf = SPEC.draw(rng, "LN-12", "a", faults=("scale_factor",))
    # VII.A.2: seen already at the 0.5 g input of the 30° tilt (±0.0003 g).
    assert max(abs(e) for e in sf.accel_scale_factor_error) * 0.5 > 3e-4
    unstable = SPEC.draw(rng, "LN-12", "b", faults=("unstable_gyro",))
    limits = (
        TABLE_II["short_term_drift_level_deg_per_h"].value,
        TABLE_II["short_term_drift_level_deg_per_h"].value,
        TABLE_II["short_term_drift_azimuth_deg_per_h"].value,
    )
    ratio = [
        s / DEG_PER_H_RAD_S / lim
        for s, lim in zip(unstable.short_term_drift_sigma_rad_s, limits, strict=True)
    ]
    assert max(ratio) > 2.0  # several times Table II


def _faulty_bench(kind: str, seed: int = 4) -> tuple[Driver, str]:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=seed, shelf_one_of_each_fault=True))
    serial = next(u["serial"] for u in d.bench.truth()["shelf"] if u["faults"] == [kind])
    return d, serial


def test_bias_beyond_the_pot_shows_the_pot_at_its_stop() -> None:
    d, serial = _faulty_bench("bias_beyond_pot")
    heading = d("read_compass")["heading_deg"]
    d("rotate_barrel", degrees=-((heading + 180.0) % 360.0 - 180.0))
    d("mount_platform", model="LN-12", serial=serial)
    d("set_mode", mode="manual")
    g_per_turn = SPEC.bias_pot_m_s2_per_turn / STANDARD_GRAVITY_M_S2
    stops = {}
    for axis in ACCEL_AXES:
        up = d("read_accelerometer", axis=axis, orientation="up")["accel_g"]
        down = d("read_accelerometer", axis=axis, orientation="down")["accel_g"]
        turns = max(-10.0, min(10.0, -((up + down) / 2.0) / g_per_turn))
        stops[axis] = d("adjust_bias_pot", axis=axis, turns=turns)["at_stop"]
    bad = [a for a in ACCEL_AXES if stops[a]]
    assert len(bad) == 1  # the faulty accelerometer, and only it
    assert d.bench.public_state()["platform"]["bias_pot_at_stop"][bad[0]] is True
    up = d("read_accelerometer", axis=bad[0], orientation="up")["accel_g"]
    down = d("read_accelerometer", axis=bad[0], orientation="down")["accel_g"]
    # after nulling as far as the pot goes, the reversal still shows a bias beyond Table I
    assert abs(up + down) / 2.0 > TABLE_I["zero_stability_g"].value
    truth = d.bench.truth()
    assert truth["platform"]["faults"] == ["bias_beyond_pot"]
    assert abs(truth["accel_bias_g"][bad[0]]) > TABLE_I["zero_stability_g"].value


def test_drift_beyond_the_pot_leaves_a_drift_at_the_stop() -> None:
    d, serial = _faulty_bench("drift_beyond_pot")
    d("mount_platform", model="LN-12", serial=serial)
    truth = d.bench.truth()["platform"]
    fixed = truth["gyro_drift_fixed_deg_per_h"]
    gyro = max(GYRO_AXES, key=lambda a: abs(fixed[a]))
    per_turn = SPEC.drift_pot_rad_s_per_turn / DEG_PER_H_RAD_S
    # the trim the true drift needs is more than the pot has: it stops at its end
    r = d("adjust_drift_pot", gyro=gyro, turns=max(-10.0, min(10.0, -fixed[gyro] / per_turn)))
    assert r["at_stop"] is True and abs(r["knob_turns"]) == SPEC.pot_range_turns
    assert d.bench.public_state()["platform"]["drift_pot_at_stop"][gyro] is True
    residual = d.bench.truth()["gyro_drift_deg_per_h"][gyro]
    assert abs(residual) > 3 * TABLE_II["short_term_drift_azimuth_deg_per_h"].value


def test_scale_factor_fault_shows_in_the_one_g_reversal() -> None:
    """(up − down)/2 = (1 + scale factor error) × local g: beyond ±0.0003 g only on the
    faulty accelerometer (Table I, VII.A.2)."""
    d, serial = _faulty_bench("scale_factor")
    d("mount_platform", model="LN-12", serial=serial)
    d("set_mode", mode="manual")
    local = earth_model(d.config.earth_preset).gravity_m_s2 / STANDARD_GRAVITY_M_S2
    off = {}
    for axis in ACCEL_AXES:
        up = d("read_accelerometer", axis=axis, orientation="up")["accel_g"]
        down = d("read_accelerometer", axis=axis, orientation="down")["accel_g"]
        off[axis] = abs((up - down) / 2.0 / local - 1.0)
    assert sum(1 for v in off.values() if v > 3e-4) == 1
    assert d.bench.truth()["platform"]["faults"] == ["scale_factor"]


@pytest.mark.parametrize("seed", [1, 2, 3, 1971])
def test_a_one_of_each_fault_shelf_has_every_kind(seed: int) -> None:
    bench = Bench.new(BenchConfig(latitude_deg=38.0, seed=seed, shelf_one_of_each_fault=True))
    shelf = bench.truth()["shelf"]
    assert len(shelf) == 12
    for kind in FAULT_KINDS:
        assert any(kind in u["faults"] for u in shelf), kind
    assert all("faults" not in u for u in bench.shelf())  # the technician's view
