"""The procedures as declared (``app/procedures/catalog.py``): every action and reading they name
exists, and each runs end to end on the simulated bench through the run model, its analyses
answered by the services the API uses, to the verdict the bench's hidden truth agrees with."""

from __future__ import annotations

import math
from typing import Any

import pytest

from app.procedures.catalog import PROCEDURES
from app.procedures.run import MeasurementTaken, RunState, StepDecided, replay
from app.procedures.spec import Step
from app.schemas.installation import BiasReversalIn, TableLevelingIn
from app.services.installation import compute_bias_reversal, compute_table_leveling
from app.sim import BenchConfig
from app.sim.actions import ACTIONS, validate_params
from app.sim.limits import FACILITY_SPEC as _FACILITY
from app.sim.limits import SPEC_LIMITS
from tests.sim.helpers import Driver, in_spec_serial

TARGET = _FACILITY["table_leveling_target_arcsec"].value  # VIII: a tenth of 1.19′


@pytest.mark.parametrize("name", sorted(PROCEDURES))
def test_every_action_and_reading_exists(name: str) -> None:
    for step in PROCEDURES[name].steps:
        for action in step.actions:
            assert action in ACTIONS, (step.key, action)
        for m in step.measurements:
            if m.reading is not None:
                assert m.reading.action in step.actions, (step.key, m.name)
                validate_params(m.reading.action, dict(m.reading.params))  # raises if invalid


def _take(d: Driver, state: RunState, step: Step, attempt: int) -> dict[str, float]:
    values: dict[str, float] = {}
    for m in step.measurements:
        assert m.reading is not None
        sequence = d.sequence + 1
        value = float(d(m.reading.action, **dict(m.reading.params))[m.reading.key])
        m.check_entry(value)  # a simulated reading is within what a technician could type
        state.apply(MeasurementTaken(step.key, attempt, m.name, value, "simulated", sequence))
        values[m.name] = value
    return values


def _decide(state: RunState, step: Step, attempt: int, analysis: Any) -> str:
    verdict = state.attempt_verdict(analysis.verdict)
    state.apply(
        StepDecided(
            step.key, attempt, verdict, step.outcome(verdict, attempt), analysis.model_dump()
        )
    )
    return str(verdict)


def test_accelerometer_bias_nulling_on_the_simulated_bench() -> None:
    proc = PROCEDURES["accelerometer_bias_nulling"]
    d = Driver(BenchConfig(latitude_deg=40.0, seed=2))  # north bias 26 µg, east −10 µg
    state = replay(proc, [])
    last: dict[str, int] = {}
    while state.current is not None:
        step = state.current.step
        attempt = state.current_attempt
        assert attempt is not None
        if step.key == "manual_gimbals":
            d("mount_platform", model="LN-12", serial=in_spec_serial(d.bench))
            d("set_mode", mode="manual")
            state.apply(StepDecided(step.key, attempt, None, "continue"))
            continue
        axis = step.key.removeprefix("null_")
        v = _take(d, state, step, attempt)
        answer = compute_bias_reversal(
            BiasReversalIn(
                up_g=v[f"{axis}_up_g"],
                down_g=v[f"{axis}_down_g"],
                platform_model="LN-12",
                axis=axis,
                last_turn_sign=last.get(axis, 0),
            )
        )
        if _decide(state, step, attempt, answer) == "fail":
            assert answer.pot is not None
            d("adjust_bias_pot", axis=axis, turns=answer.pot.turns)
            last[axis] = 1 if answer.pot.turns > 0 else -1
    assert state.status == "completed" and state.verdict == "pass"
    assert len(state.steps[1].attempts) > 1  # the north axis needed a turn and a second pair
    truth = d.bench.truth()["accel_bias_g"]
    assert all(abs(b) < SPEC_LIMITS["accel_bias_g"].value for b in truth.values())


def test_table_leveling_on_the_simulated_bench() -> None:
    proc = PROCEDURES["table_leveling"]
    d = Driver(BenchConfig(latitude_deg=40.0, seed=29))  # 72″ off level
    state = replay(proc, [])
    last = [1, 1, 1]
    while state.current is not None:
        step = state.current.step
        attempt = state.current_attempt
        assert attempt is not None
        if step.key == "clear_platen":
            d("set_table", azimuth_deg=0.0, tilt_deg=0.0)
            state.apply(StepDecided(step.key, attempt, None, "continue"))
            continue
        v = _take(d, state, step, attempt)
        answer = compute_table_leveling(
            TableLevelingIn(
                r0_div=v["level_0_div"],
                r90_div=v["level_90_div"],
                r180_div=v["level_180_div"],
                r270_div=v["level_270_div"],
                last_turn_signs=last,
            )
        )
        if _decide(state, step, attempt, answer) == "fail":
            for screw in answer.screws:
                if not screw.below_resolution:
                    d("turn_leveling_screw", screw=screw.screw, turns=screw.turns)
                    last[screw.screw - 1] = 1 if screw.turns > 0 else -1
    assert state.status == "completed" and state.verdict == "pass"
    assert len(state.steps[1].attempts) > 1
    level = d.bench.truth()["table_level_error_arcsec"]
    assert math.hypot(level["north_south"], level["east_west"]) < TARGET + 1.0  # reading scatter


@pytest.mark.parametrize("name", sorted(PROCEDURES))
def test_a_drift_run_step_offers_navigate(name: str) -> None:
    """A drift run needs the platform navigating: a step that records one offers navigate, so
    a platform left in align by the step before is never a dead end (found in the browser)."""
    for step in PROCEDURES[name].steps:
        actions = {m.reading.action for m in step.measurements if m.reading is not None}
        if actions & {"drift_run", "gyro_drift_test"}:
            assert "navigate" in step.actions, (name, step.key)
