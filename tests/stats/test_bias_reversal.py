"""Accelerometer bias by ±1 g reversal and the pot turn that nulls it (thesis VI.A.1).

Checked against independent computations: readings built from a known bias and vertical
misalignment (Fig 15's ``±g cos β + A_B``); the rounding bound by Monte Carlo on quantised
readings; and end to end on the simulated bench, whose hidden biases must reach Table I's
zero stability by repeated measure-and-turn with the data sheet's figures.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.sim import BenchConfig
from app.sim.limits import SPEC_LIMITS
from app.sim.platform import PLATFORM_MODELS
from app.stats.bias_reversal import bias_from_reversal
from app.stats.potentiometer import pot_turns_to_null
from tests.sim.helpers import Driver, in_spec_serial


@pytest.mark.parametrize("bias_g,beta_arcmin", [(3.2e-5, 4.0), (-7e-6, 0.0), (1.1e-4, 30.0)])
def test_the_pair_separates_bias_and_gravity(bias_g: float, beta_arcmin: float) -> None:
    c = math.cos(math.radians(beta_arcmin / 60.0))
    est = bias_from_reversal(c + bias_g, -c + bias_g)
    assert est.bias_g == pytest.approx(bias_g, abs=1e-15)
    assert est.gravity_component_g == pytest.approx(c, abs=1e-15)
    assert est.misalignment_arcmin == pytest.approx(beta_arcmin, abs=0.05)


def test_rounding_bound_by_monte_carlo() -> None:
    q = 2e-6  # the readings' least digit, g
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(5000):
        bias = rng.uniform(-5e-5, 5e-5)
        up = round((1.0 + bias) / q) * q
        down = round((-1.0 + bias) / q) * q
        est = bias_from_reversal(up, down, reading_resolution_g=q)
        worst = max(worst, abs(est.bias_g - bias))
    assert est.resolution_g == q / 2
    assert worst <= q / 2 * (1 + 1e-6)
    assert worst > 0.8 * q / 2  # the bound is reached, not loose


def test_a_pair_that_is_not_a_reversal_is_refused() -> None:
    with pytest.raises(ValueError, match="turned over"):
        bias_from_reversal(0.9, 0.8)
    with pytest.raises(ValueError, match="up_g"):
        bias_from_reversal(math.inf, -1.0)


def test_pot_turn_nulls_in_its_sense_and_takes_up_play_on_reversal() -> None:
    plain = pot_turns_to_null(2.0e-5, per_turn=1e-5, sense=1)
    assert plain.turns == pytest.approx(-2.0) and plain.backlash_turns == 0.0
    inverse = pot_turns_to_null(2.0e-5, per_turn=1e-5, sense=-1)
    assert inverse.turns == pytest.approx(2.0)
    reversed_ = pot_turns_to_null(
        2.0e-5, per_turn=1e-5, sense=1, backlash_turns=0.05, last_turn_sign=1
    )
    assert reversed_.turns == pytest.approx(-2.05) and reversed_.backlash_turns == 0.05
    same_way = pot_turns_to_null(
        2.0e-5, per_turn=1e-5, sense=1, backlash_turns=0.05, last_turn_sign=-1
    )
    assert same_way.turns == pytest.approx(-2.0)
    out = pot_turns_to_null(6e-5, per_turn=1e-5, sense=1, position_turns=-0.5, range_turns=5.0)
    assert not out.within_range
    with pytest.raises(ValueError, match="sense"):
        pot_turns_to_null(1e-5, per_turn=1e-5, sense=0)


@pytest.mark.parametrize("seed", [2, 17])
def test_the_simulated_platform_nulls_to_table_I(seed: int) -> None:
    """End to end: ±1 g pairs, turns from the data sheet, repeated; every hidden bias ends
    within Table I's zero stability."""
    d = Driver(BenchConfig(latitude_deg=40.0, seed=seed))
    d("mount_platform", model="LN-12", serial=in_spec_serial(d.bench))
    d("set_mode", mode="manual")
    pots = {r["axis"]: r for r in PLATFORM_MODELS["LN-12"].potentiometers() if r["pot"] == "bias"}
    last = dict.fromkeys(pots, 0)
    start = dict(d.bench.truth()["accel_bias_g"])
    limit = SPEC_LIMITS["accel_bias_g"].value
    for _ in range(4):
        for axis, pot in pots.items():
            up = d("read_accelerometer", axis=axis, orientation="up")["accel_g"]
            down = d("read_accelerometer", axis=axis, orientation="down")["accel_g"]
            est = bias_from_reversal(up, down)
            if abs(est.bias_g) < 0.2 * limit:
                continue
            turn = pot_turns_to_null(
                est.bias_g,
                per_turn=float(pot["per_turn"]),  # type: ignore[arg-type]
                sense=int(pot["sense"]),  # type: ignore[call-overload]
                backlash_turns=float(pot["backlash_turns"]),  # type: ignore[arg-type]
                last_turn_sign=last[axis],
            )
            d("adjust_bias_pot", axis=axis, turns=round(turn.turns, 3))
            last[axis] = 1 if turn.turns > 0 else -1
    final = d.bench.truth()["accel_bias_g"]
    assert any(abs(start[a]) > limit for a in pots)  # there was something to null
    assert all(abs(final[a]) < limit for a in pots), (start, final)
