"""The azimuth procedures (``app/procedures/catalog/_azimuth.py``) end to end through the run
model: on the simulated bench (validated platforms, the verdicts and intervals checked against
the bench's hidden truth) and with entered values only."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pytest
from scipy import stats

from app.physics.readiness import alignment_ready_after_s, gyrocompass_envelope
from app.procedures.catalog import PROCEDURES
from app.procedures.catalog._azimuth import READY_AFTER_S
from app.procedures.run import MeasurementTaken, RunState, StepDecided, replay
from app.procedures.spec import Procedure
from app.services.run_analyses import Context, StepAnalysis, analyse
from app.sim import BenchConfig
from tests.sim.helpers import Driver, in_spec_serial, validate_platform


class Runner:
    """Drives a procedure through the run model as the run service would (Context built from
    the run's own records)."""

    def __init__(
        self, proc: Procedure, extra: Mapping[str, Any] | None = None, serial: str | None = None
    ) -> None:
        self.proc = proc
        self.serial = serial
        self.state: RunState = replay(proc, [])
        self.extra = dict(extra or {})
        self.history: dict[str, list[tuple[dict[str, float], dict[str, Any]]]] = {}
        self.analyses: dict[str, list[StepAnalysis]] = {}

    @property
    def step(self) -> Any:
        assert self.state.current is not None
        return self.state.current.step

    @property
    def attempt(self) -> int:
        a = self.state.current_attempt
        assert a is not None
        return a

    def instruction(self) -> None:
        self.state.apply(StepDecided(self.step.key, self.attempt, None, "continue"))

    def take(
        self,
        d: Driver | None,
        entered: Mapping[str, float] | None = None,
        serial: str | None = None,
    ) -> tuple[dict[str, float], dict[str, Any]]:
        step, attempt = self.step, self.attempt
        values: dict[str, float] = {}
        data: dict[str, Any] = {}
        for m in step.measurements:
            if d is not None:
                assert m.reading is not None
                seq = d.sequence + 1
                value = float(d(m.reading.action, **dict(m.reading.params))[m.reading.key])
                m.check_entry(value)
                mounted = d.bench.truth()["platform"]
                item = {"platform_serial": mounted["serial"]} if mounted else None
                self.state.apply(
                    MeasurementTaken(step.key, attempt, m.name, value, "simulated", seq, item)
                )
            else:
                assert entered is not None
                value = m.check_entry(float(entered[m.name]))
                item = {"platform_serial": serial} if serial and step.per_platform else None
                self.state.apply(
                    MeasurementTaken(step.key, attempt, m.name, value, "entered", None, item)
                )
            values[m.name] = value
            if item is not None:
                data[m.name] = item
        return values, data

    def decide(self, values: dict[str, float], data: Mapping[str, Any]) -> StepAnalysis:
        step, attempt = self.step, self.attempt
        past = self.history.get(step.key, [])
        ctx = Context(
            step=step.key,
            platform_model="LN-12",
            platform_serial=self.serial,
            latitude_deg=40.0,
            readout_device="synchro_bridge",
            previous=[r for _, r in past],
            previous_values=[v for v, _ in past],
            earlier={k: h[-1][1] for k, h in self.history.items() if k != step.key and h},
            data=data,
            extra=self.extra,
        )
        assert step.analysis is not None
        a = analyse(step.analysis, values, ctx)
        verdict = self.state.attempt_verdict(a.verdict)
        self.state.apply(
            StepDecided(step.key, attempt, verdict, step.outcome(verdict, attempt), a.results)
        )
        self.history.setdefault(step.key, []).append((values, dict(a.results)))
        self.analyses.setdefault(step.key, []).append(a)
        return a


def _apply(d: Driver, a: StepAnalysis) -> None:
    for s in a.suggestions:
        if s.action in ("rotate_barrel", "tap_barrel"):
            d(s.action, **dict(s.params))


def _align_with(r: Runner, d: Driver) -> StepAnalysis:
    """Drive table_azimuth_alignment to its end; returns the recorded result's analysis."""
    while r.state.current is not None:
        key = r.step.key
        if key == "realign":
            d("set_table", azimuth_deg=0.0, tilt_deg=0.0)
            d("set_mode", mode="caged")
            d("align", duration_s=READY_AFTER_S)
        a = r.decide(*r.take(d))
        if key in ("turn_onto_north", "record_alignment"):
            _apply(d, a)
    return r.analyses["record_alignment"][-1]


def _validated_bench(seed: int, count: int) -> tuple[Driver, list[str]]:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=seed))
    serials = [in_spec_serial(d.bench, i) for i in range(count)]
    for s in serials:  # VI.A on the bench: each platform nulled and trimmed, then unmounted
        validate_platform(d, s)
        d("unmount_platform")
    return d, serials


def test_the_ready_time_is_the_physics_settling_time() -> None:
    assert math.ceil(alignment_ready_after_s()) == READY_AFTER_S
    # 1° of rough azimuth down to 1′: e^(−x)(1 + x + x²/2) = 1/60 at x = t/900
    x = READY_AFTER_S / 900.0
    assert math.exp(-x) * (1 + x + x * x / 2) == pytest.approx(1 / 60, rel=2e-3)
    a = analyse("gyrocompass_settling", {"time_in_align_s": 3600.0}, Context(step="realign"))
    assert a.verdict == "fail"
    conv = a.results["convergence"]
    assert conv["azimuth_fraction"][0] == 1.0
    assert conv["azimuth_fraction"][10] == pytest.approx(
        gyrocompass_envelope(conv["time_s"][10] / 900.0)
    )


def test_table_azimuth_alignment_on_the_simulated_bench() -> None:
    proc = PROCEDURES["table_azimuth_alignment"]
    assert proc.needs_platform and proc.needs_validated_platform
    d, (serial,) = _validated_bench(2, 1)
    d("mount_platform", model="LN-12", serial=serial)
    r = Runner(proc)
    final = _align_with(r, d)
    assert r.state.status == "completed" and r.state.verdict == "pass"
    first = r.analyses["turn_onto_north"][0]
    assert first.verdict == "fail" and first.suggestions  # the compass left it off north
    assert len(r.analyses["turn_onto_north"]) > 1
    res = final.results
    assert abs(res["difference_arcmin"]) <= 0.5
    # the table's true residual misalignment lies within the interval the analysis gives
    truth = d.bench.truth()["table_azimuth_misalignment_arcmin"]
    assert res["low_arcmin"] <= truth <= res["high_arcmin"]
    assert res["half_interval_arcmin"] == pytest.approx(stats.norm.ppf(0.975) * res["sigma_arcmin"])
    (entry,) = final.logbook
    assert entry["platform_serial"] == serial
    assert entry["azimuth_difference_arcmin"] == res["difference_arcmin"]
    assert entry["source"] == "simulated"
    # the level synchros through the circle judged against ±12′, as the truth says: in spec
    circle = r.analyses["level_circle"][0]
    assert circle.verdict == "pass"
    assert d.bench.truth()["platform"]["in_spec"]


def test_multi_platform_averaging_on_the_simulated_bench() -> None:
    d, serials = _validated_bench(2, 5)
    d("mount_platform", model="LN-12", serial=serials[0])
    _align_with(Runner(PROCEDURES["table_azimuth_alignment"]), d)
    proc = PROCEDURES["multi_platform_averaging"]
    r = Runner(proc, extra={"validated_serials": serials[:4]})
    mounted = serials[0]
    queue = [serials[0], serials[4], *serials[1:4]]  # serials[4] was never listed as validated
    truth_before = math.nan
    while r.state.current is not None:
        key = r.step.key
        if key == "prepare":
            r.instruction()
            continue
        if key == "platform_difference":
            nxt = queue.pop(0)
            if nxt != mounted:
                d("unmount_platform")
                d("mount_platform", model="LN-12", serial=nxt)
                mounted = nxt
            d("set_mode", mode="align")
            d("align", duration_s=READY_AFTER_S)
            a = r.decide(*r.take(d))
            truth_before = d.bench.truth()["table_azimuth_misalignment_arcmin"]
            continue
        a = r.decide(*r.take(d))
        _apply(d, a)
    assert r.state.status == "completed" and r.state.verdict == "pass"
    attempts = r.analyses["platform_difference"]
    refused = attempts[1]
    assert refused.verdict == "fail" and not refused.results["platform"]["included"]
    assert "“Platform validation”" in refused.advice and "platform_validation" not in refused.advice
    last = attempts[-1].results
    assert last["n"] == 4 and last["reached"] and attempts[-1].verdict == "pass"
    assert [a.verdict for a in attempts] == ["fail"] * 4 + ["pass"]
    # the mean and its interval against an independent computation
    deltas = np.array(last["differences_arcmin"])
    c = stats.norm.ppf(0.975)
    assert last["mean_arcmin"] == pytest.approx(deltas.mean())
    assert last["half_interval_arcmin"] == pytest.approx(c * last["sigma_arcmin"] / 2.0)
    assert last["half_interval_with_floor_arcmin"] == pytest.approx(
        c * math.sqrt(last["sigma_random_arcmin"] ** 2 / 4 + last["sigma_fixed_arcmin"] ** 2)
    )
    assert last["t_interval"]["half_width"] == pytest.approx(
        stats.t.ppf(0.975, 3) * deltas.std(ddof=1) / 2.0
    )
    assert last["platforms_required"] == 4  # eq 6.6: 3.84 → 4
    fig19 = last["figure_19"]
    assert len(fig19["curves"]) == 4 and fig19["platforms"][0] == 1
    assert len(last["history"]) == 4
    # the truth lies within the interval the analysis gives, before and after the correction
    assert last["low_arcmin"] <= truth_before <= last["high_arcmin"]
    after = d.bench.truth()["table_azimuth_misalignment_arcmin"]
    assert abs(after) <= last["half_interval_with_floor_arcmin"] + 0.5
    corr = r.analyses["apply_correction"][-1]
    (entry,) = corr.logbook
    assert entry["azimuth_correction_arcmin"] == pytest.approx(last["mean_arcmin"])
    assert entry["platforms_averaged"] == 4
    assert proc.step("apply_correction").role == "supervisor"
    assert proc.step("apply_correction").records == "realignment"


def test_table_azimuth_alignment_with_entered_values() -> None:
    r = Runner(PROCEDURES["table_azimuth_alignment"], serial="12-0001")
    typed = {
        "realign": [{"time_in_align_s": 3000.0}, {"time_in_align_s": 7200.0}],
        "turn_onto_north": [
            {"platen_azimuth_deg": 0.0, "azimuth_arcmin": 95.0},
            {"platen_azimuth_deg": 0.0, "azimuth_arcmin": 2.1},
            {"platen_azimuth_deg": 0.0, "azimuth_arcmin": -0.3},
        ],
        "level_circle": [
            {
                **{f"platen_{a}_deg": float(a) for a in (0, 90, 180, 270)},
                **{
                    f"level_north_south_{a}_arcmin": v
                    for a, v in zip((0, 90, 180, 270), (1.2, 0.8, 1.5, 1.0), strict=True)
                },
                **{
                    f"level_east_west_{a}_arcmin": v
                    for a, v in zip((0, 90, 180, 270), (-2.0, -2.4, -1.8, -2.1), strict=True)
                },
            }
        ],
        "record_alignment": [
            {
                "platen_azimuth_deg": 0.0,
                "azimuth_arcmin": 0.4,
                "level_north_south_arcmin": 1.1,
                "level_east_west_arcmin": -2.0,
            }
        ],
    }
    while r.state.current is not None:
        key = r.step.key
        values = typed[key].pop(0)
        r.decide(*r.take(None, values))
    assert r.state.status == "completed" and r.state.verdict == "pass"
    turns = r.analyses["turn_onto_north"]
    assert [a.verdict for a in turns] == ["fail", "fail", "pass"]
    assert turns[0].suggestions[0].action == "rotate_barrel"
    assert turns[0].suggestions[0].params["degrees"] == pytest.approx(-95.0 / 60.0, abs=1e-4)
    assert turns[1].suggestions[0].params == {"direction": "ccw"}  # east of north: turn west
    assert "east of north" in turns[0].figures[0].text
    (entry,) = r.analyses["record_alignment"][0].logbook
    assert entry["source"] == "entered" and entry["azimuth_difference_arcmin"] == pytest.approx(0.4)
    assert entry["platform_serial"] == "12-0001"
    assert [a.verdict for a in r.analyses["realign"]] == ["fail", "pass"]


def test_multi_platform_averaging_with_entered_values() -> None:
    serials = ["A1", "A2", "A3", "A4", "A5"]
    r = Runner(
        PROCEDURES["multi_platform_averaging"],
        extra={
            "validated_serials": serials,
            "averaging_target": {"confidence": 0.9, "half_interval_arcmin": 8.0},
        },
    )
    deltas = {"A1": 0.3, "A2": -6.2, "X9": 40.0, "A3": 4.4, "A4": -9.1, "A5": 2.0}
    order = ["A1", "A2", "X9", "A2", "A3", "A4", "A5"]
    while r.state.current is not None:
        key = r.step.key
        if key == "prepare":
            r.instruction()
        elif key == "platform_difference":
            s = order.pop(0)
            values = {
                "time_in_align_s": 7200.0,
                "platen_azimuth_deg": 0.0,
                "azimuth_arcmin": deltas[s],
                "level_north_south_arcmin": 1.0,
                "level_east_west_arcmin": -1.0,
            }
            r.decide(*r.take(None, values, serial=s))
        else:
            avg = r.history["platform_difference"][-1][1]
            ref = avg["differences_arcmin"][-1]
            target = ref - avg["mean_arcmin"]
            for now in (target + 3.0, target + 0.2):
                if r.state.current is None:
                    break
                r.decide(*r.take(None, {"platen_azimuth_deg": 0.0, "azimuth_arcmin": now}))
    assert r.state.status == "completed" and r.state.verdict == "pass"
    attempts = r.analyses["platform_difference"]
    included = [a.results["platform"]["included"] for a in attempts]
    assert included == [True, True, False, False, True, True]  # X9 not validated, A2 twice
    # n = σr² / ((k/c)² − σf²) at 90 %, ±8′: c = 1.645 → 4 platforms (the thesis's 6.5: 4)
    last = attempts[-1].results
    sr, sf = last["sigma_random_arcmin"], last["sigma_fixed_arcmin"]
    cq = stats.norm.ppf(0.95)
    assert last["platforms_required_with_floor"] == math.ceil(sr**2 / ((8.0 / cq) ** 2 - sf**2))
    assert last["n"] == last["platforms_required_with_floor"] == 4
    assert last["mean_arcmin"] == pytest.approx(np.mean([0.3, -6.2, 4.4, -9.1]))
    corr = r.analyses["apply_correction"]
    assert [a.verdict for a in corr] == ["fail", "pass"]
    assert corr[0].suggestions[0].params == {"direction": "ccw"}
    (entry,) = corr[-1].logbook
    assert entry["platforms_averaged"] == 4
    assert entry["azimuth_correction_arcmin"] == pytest.approx(last["mean_arcmin"])


def test_a_floor_wider_than_the_target_is_said() -> None:
    ctx = Context(
        step="platform_difference",
        readout_device="angle_indicator",  # 6′ fixed: c σf = 11.8′ > 8.5′
        data={"azimuth_arcmin": {"platform_serial": "B1"}},
        extra={"validated_serials": ["B1"]},
    )
    a = analyse(
        "platform_averaging",
        {
            "time_in_align_s": 7200.0,
            "platen_azimuth_deg": 0.0,
            "azimuth_arcmin": 1.0,
            "level_north_south_arcmin": 0.0,
            "level_east_west_arcmin": 0.0,
        },
        ctx,
    )
    assert a.verdict == "fail"
    assert a.results["platforms_still_needed"] is None
    assert "floor" in a.advice


def test_the_barrel_suggestions_say_sign_sense_and_count() -> None:
    """One wording of the barrel's turn for alignment, averaging and realignment: the signed
    turn in minutes, its sense seen from above, and degrees beside it past one; taps counted
    in the singular or plural."""
    import doctest

    import app.services.run_analyses._barrel as module

    result = doctest.testmod(module)
    assert result.failed == 0 and result.attempted >= 4
