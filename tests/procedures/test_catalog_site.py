"""Site set-up end to end on the simulated bench through the run model (the compass placement
against the hidden truth), the error-budget floor against an independent sum, and a run with
typed values only."""

from __future__ import annotations

import math

from app.procedures.catalog import PROCEDURES
from app.procedures.spec import Step
from app.services.run_analyses import Context, analyse
from app.services.run_analyses.site import true_heading_deg
from app.sim import BenchConfig
from tests.procedures._runner import run_on_bench
from tests.sim.helpers import Driver

TYPED = {"latitude_deg": 40.0, "latitude_uncertainty_arcmin": 1.0, "magnetic_declination_deg": 0.0}


def _platen_to_zero(d: Driver, step: Step, attempt: int) -> None:
    if step.key == "rough_placement" and attempt == 1:
        d("set_table", azimuth_deg=0.0, tilt_deg=0.0)


def test_site_setup_on_the_simulated_bench() -> None:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=2))  # the 0° line 149′ east of north
    state, log = run_on_bench(
        d,
        PROCEDURES["site_setup"],
        instruction=lambda *_: None,
        before=_platen_to_zero,
        entered=TYPED,
        readout_device="synchro_bridge",
    )
    assert state.status == "completed" and state.verdict == "pass"
    placements = [a for k, a in log if k == "rough_placement"]
    assert placements[0].verdict == "fail" and placements[0].suggestions
    assert placements[-1].verdict == "pass"
    truth = d.bench.truth()
    # the compass's own error (σ 1°, truth) is what is left: within 1° + 3σ of its scatter
    misalignment_deg = truth["table_azimuth_misalignment_arcmin"] / 60.0
    assert abs(misalignment_deg) <= 1.0 + abs(truth["compass_error_deg"]) + 0.75
    site = log[0][1]
    assert site.verdict == "pass"
    # independent: floor = √(latitude term² + device²), the device 10″
    r = site.results
    lat_term = r["readout_combination"]["azimuth"]["latitude_error_arcmin"]
    assert math.isclose(r["azimuth_floor_arcmin"], math.hypot(lat_term, 10.0 / 60.0))


def test_the_angle_indicator_cannot_meet_the_facility_spec() -> None:
    a = analyse(
        "site_budget",
        {"latitude_deg": 40.0, "latitude_uncertainty_arcmin": 1.0},
        Context(step="site", readout_device="angle_indicator"),
    )
    assert a.verdict == "fail" and a.results["azimuth_floor_arcmin"] > 6.0


def test_a_latitude_disagreeing_with_the_record_is_refused() -> None:
    a = analyse(
        "site_budget",
        {"latitude_deg": 41.0, "latitude_uncertainty_arcmin": 1.0},
        Context(step="site", latitude_deg=40.0, readout_device="synchro_bridge"),
    )
    assert a.verdict == "fail"


def test_true_heading_and_the_barrel_turn() -> None:
    assert true_heading_deg(350.0, 4.0) == -6.0  # magnetic north 4° east of true
    a = analyse(
        "rough_placement",
        {"compass_heading_deg": 12.5, "magnetic_declination_deg": -2.5},
        Context(step="rough_placement"),
    )
    assert a.verdict == "fail"
    assert a.suggestions[0].params["degrees"] == -10.0


def test_entered_values_run_of_site_setup() -> None:
    from app.procedures.run import MeasurementTaken, StepDecided, replay

    proc = PROCEDURES["site_setup"]
    typed = {
        **TYPED,
        "latitude_deg": 38.95,
        "compass_heading_deg": 359.5,
        "magnetic_declination_deg": 0.3,
    }
    state = replay(proc, [])
    while state.current is not None:
        step = state.current.step
        n = state.current_attempt
        assert n is not None
        values = {}
        for m in step.measurements:
            value = m.check_entry(typed[m.name])
            state.apply(MeasurementTaken(step.key, n, m.name, value, "entered"))
            values[m.name] = value
        assert step.analysis is not None
        a = analyse(
            step.analysis,
            values,
            Context(step=step.key, latitude_deg=38.95, readout_device="synchro_bridge"),
        )
        v = state.attempt_verdict(a.verdict)
        state.apply(StepDecided(step.key, n, v, step.outcome(v, n), a.results))
    assert state.status == "completed" and state.verdict == "pass"
