"""Gyro drift trimming and platform validation end to end on the simulated bench through the
run model, their verdicts against the bench's hidden truth; a faulty unit fails validation on
the right step; a run with typed values; the analyses' formulas against independent sums."""

from __future__ import annotations

import math

import numpy as np

from app.physics.units import DEG_PER_H_RAD_S
from app.procedures.catalog import PROCEDURES
from app.procedures.catalog._platform import READY_AFTER_S
from app.procedures.spec import Step
from app.services.run_analyses import Context, analyse
from app.services.run_analyses.platform import drift_run_scale_v_per_rad
from app.sim import BenchConfig
from app.sim.limits import SPEC_LIMITS
from app.sim.platform import PLATFORM_MODELS
from tests.procedures._runner import run_on_bench
from tests.sim.helpers import Driver, in_spec_serial, validate_platform

LEVEL = SPEC_LIMITS["gyro_drift_level_deg_per_h"].value
AZIMUTH = SPEC_LIMITS["gyro_drift_azimuth_deg_per_h"].value
BIAS = SPEC_LIMITS["accel_bias_g"].value
SITE = {"latitude_deg": 40.0, "platform_model": "LN-12"}


def _null_biases(d: Driver) -> None:
    for _ in range(2):
        for axis in ("north", "east", "vertical"):
            up = d("read_accelerometer", axis=axis, orientation="up")["accel_g"]
            down = d("read_accelerometer", axis=axis, orientation="down")["accel_g"]
            d("adjust_bias_pot", axis=axis, turns=-((up + down) / 2.0) / 1e-5)


def _navigate_after_align(d: Driver, step: Step, attempt: int) -> None:
    if step.key == "north_drift" and attempt == 1:
        d("navigate")


def _manual(d: Driver, step: Step, attempt: int) -> None:
    assert step.key == "manual_gimbals"
    d("set_mode", mode="manual")


def _trim(d: Driver, serial: str) -> tuple[object, list]:
    d("mount_platform", model="LN-12", serial=serial)
    d("set_mode", mode="manual")
    _null_biases(d)
    return run_on_bench(
        d,
        PROCEDURES["gyro_drift_trimming"],
        instruction=lambda *_: None,
        before=_navigate_after_align,
        **SITE,
    )


def _agrees_with_truth(log: list, truth: dict[str, float]) -> None:
    """Each gyro's last verdict: pass or marginal, the trimmed truth within the limit widened
    by the run's stated uncertainty (a 30-minute run's wander is about the level limit itself,
    so its pass is the estimate's, not decided beyond doubt), and within 3u of the estimate; a
    pass decided beyond doubt has the truth within the limit."""
    for gyro in ("north", "east", "azimuth"):
        a = [a for k, a in log if k == f"{gyro}_drift"][-1]
        r = a.results
        assert a.verdict in ("pass", "marginal"), gyro
        u = r["drift_std_error_deg_per_h"]
        assert abs(truth[gyro] - r["drift_deg_per_h"]) <= 3.0 * u, gyro
        assert abs(truth[gyro]) <= r["limit_deg_per_h"] + r["coverage_factor"] * u, gyro
        if a.verdict == "pass" and r["decided_beyond_doubt"]:
            assert abs(truth[gyro]) <= r["limit_deg_per_h"], gyro
        if a.verdict == "pass" and not r["decided_beyond_doubt"]:
            assert not r["resolvable_by_this_run"], gyro  # passed on the estimate alone
            assert abs(r["drift_deg_per_h"]) <= r["limit_deg_per_h"], gyro


def test_gyro_drift_trimming_on_the_simulated_bench() -> None:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=2))
    state, log = _trim(d, in_spec_serial(d.bench))
    assert state.status == "completed" and state.verdict == "pass"  # type: ignore[attr-defined]
    keys = [k for k, _ in log]
    assert keys.count("north_drift") > 1  # an untrimmed gyro needs a turn and a second run
    truth = d.bench.truth()["gyro_drift_trimmed_deg_per_h"]
    _agrees_with_truth(log, truth)
    # the fitted drift is the bench's own estimate (the same fit, an independent caller)
    first = next(a for k, a in log if k == "north_drift")
    assert first.results["samples"] == 1801
    east = next(a for k, a in log if k == "slew_east")
    assert east.verdict == "pass" and east.results["slewed_deg"] == 90.0
    # 6.2 at 40°: ψ Ω cos φ for 1°, computed independently
    om_c = 7.292115e-5 * math.cos(math.radians(40.0)) / DEG_PER_H_RAD_S
    assert math.isclose(
        east.results["east_at_north_1deg_deg_per_h"], om_c * math.radians(1.0), rel_tol=1e-6
    )
    assert math.isclose(
        east.results["east_slewed_1deg_deg_per_h"],
        -0.5 * math.radians(1.0) ** 2 * om_c,
        rel_tol=1e-6,
    )


def test_validation_passes_a_trimmed_platform_and_agrees_with_the_truth() -> None:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=3))  # trimmed within the limits (truth)
    serial = in_spec_serial(d.bench)
    _trim(d, serial)
    state, log = run_on_bench(
        d,
        PROCEDURES["platform_validation"],
        instruction=_manual,
        before=_navigate_after_align,
        **SITE,
    )
    assert state.status == "completed"
    truth = d.bench.truth()
    assert state.verdict == "pass"
    assert all(abs(b) < BIAS for b in truth["accel_bias_g"].values())
    _agrees_with_truth(log, truth["gyro_drift_trimmed_deg_per_h"])
    assert [k for k, _ in log] == [
        "accelerometer_biases",
        "align",
        "north_drift",
        "slew_east",
        "east_drift",
        "slew_north",
        "azimuth_drift",
    ]


def test_a_platform_whose_bias_is_beyond_its_pot_fails_validation_on_its_biases() -> None:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=6))
    serial = "12-3956"
    assert "bias_beyond_pot" in next(
        u["faults"] for u in d.bench.truth()["shelf"] if u["serial"] == serial
    )
    validate_platform(d, serial)  # bias nulling and drift trimming as far as the pots go
    state, log = run_on_bench(
        d,
        PROCEDURES["platform_validation"],
        instruction=_manual,
        before=_navigate_after_align,
        **SITE,
    )
    assert state.verdict == "fail"
    stopped = [p.step.key for p in state.steps if p.status == "stopped"]
    assert stopped == ["accelerometer_biases"]
    biases = d.bench.truth()["accel_bias_g"]
    bad_truth = sorted(a for a, b in biases.items() if abs(b) > BIAS)
    assert log[-1][1].results["failed"] == bad_truth and bad_truth


def _chart(drift_deg_per_h: float, k: float, minutes: float = 30.0) -> dict[str, list[float]]:
    t = np.arange(0.0, minutes * 60.0 + 1.0, 10.0)
    rng = np.random.default_rng(5)
    v = 0.001 + k * drift_deg_per_h * DEG_PER_H_RAD_S * t + 2e-6 * rng.standard_normal(t.size)
    return {"time_s": [float(x) for x in t], "volts": [float(x) for x in v]}


def test_entered_drift_runs_reach_a_verdict_and_a_trim() -> None:
    spec = PLATFORM_MODELS["LN-12"]
    k = drift_run_scale_v_per_rad(spec, "north", 9.80665)
    # independent: the east accelerometer reads −g θ_N at V/(m/s²)
    assert math.isclose(k, -spec.accel_volts_per_m_s2 * 9.80665)
    chart = _chart(0.08, k)
    ctx = Context(step="north_drift", platform_model="LN-12", data={"north_chart": chart})
    a = analyse("drift_trim", {"north_chart": float(len(chart["time_s"]))}, ctx)
    assert a.verdict == "fail"
    assert math.isclose(a.results["drift_deg_per_h"], 0.08, rel_tol=0.02)
    turn = a.suggestions[0].params["turns"]
    # independent: −ε / (sense × per turn), sense −1, 0.1 °/h a turn
    assert math.isclose(turn, -0.08 / (-1 * 0.1), rel_tol=0.05)
    assert a.results["more_minutes"] is not None and a.results["more_minutes"] > 0
    # a trimmed gyro typed in: within the limit
    small = _chart(0.002, k)
    b = analyse(
        "drift_check",
        {"north_chart": float(len(small["time_s"]))},
        Context(step="north_drift", platform_model="LN-12", data={"north_chart": small}),
    )
    assert b.verdict in ("pass", "marginal") and not b.suggestions


def test_entered_values_run_of_validation() -> None:
    proc = PROCEDURES["platform_validation"]
    spec = PLATFORM_MODELS["LN-12"]
    typed = {
        "north_up_g": 0.999994,
        "north_down_g": -0.999990,
        "east_up_g": 1.000003,
        "east_down_g": -0.999999,
        "vertical_up_g": 0.999998,
        "vertical_down_g": -1.000004,
        "time_in_align_s": READY_AFTER_S + 600.0,
        "slewed_deg": 90.0,
    }
    from app.procedures.run import MeasurementTaken, StepDecided, replay

    state = replay(proc, [])
    charts = {
        "north": _chart(0.004, drift_run_scale_v_per_rad(spec, "north", 9.80665)),
        "east": _chart(-0.003, drift_run_scale_v_per_rad(spec, "east", 9.80665)),
        "azimuth": _chart(0.005, drift_run_scale_v_per_rad(spec, "azimuth", 9.80665)),
    }
    while state.current is not None:
        step = state.current.step
        n = state.current_attempt
        assert n is not None
        if not step.measurements:
            state.apply(StepDecided(step.key, n, None, "continue"))
            continue
        values, data = {}, {}
        for m in step.measurements:
            if m.kind == "series":
                c = charts[step.key.removesuffix("_drift")]
                value = float(len(c["time_s"]))
                data[m.name] = c
                for v in c["volts"]:
                    m.check_entry(v)
            elif m.name == "slewed_deg":
                value = 90.0 if step.key == "slew_east" else 0.0
            elif m.name == "ct_null_v":
                value = 0.012
            else:
                value = typed[m.name]
            if m.kind == "value":
                m.check_entry(value)
            state.apply(
                MeasurementTaken(step.key, n, m.name, value, "entered", None, data.get(m.name))
            )
            values[m.name] = value
        a = (
            analyse(
                step.analysis, values, Context(step=step.key, platform_model="LN-12", data=data)
            )
            if step.analysis
            else None
        )
        v = state.attempt_verdict(a.verdict if a else None)
        state.apply(StepDecided(step.key, n, v, step.outcome(v, n), a.results if a else {}))
    assert state.status == "completed" and state.verdict == "pass"
