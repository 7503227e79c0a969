"""The procedure model (``app/procedures/spec.py``) and a run rebuilt from its records
(``app/procedures/run.py``): verdicts from declarations, loops until within spec, refusals that
say what the run expects, and replay equal to applying the records one by one."""

from __future__ import annotations

import math

import pytest

from app.procedures.run import (
    MeasurementTaken,
    RunAborted,
    RunError,
    StepDecided,
    replay,
)
from app.procedures.spec import Limits, Measurement, Procedure, Step, worst

BIAS = Measurement(
    "bias_g", "Bias", "g", -0.01, 0.01, limits=Limits.symmetric(1e-5, marginal=0.8e-5)
)
NOTE = Measurement("reading_div", "Reading", "div", -40.0, 40.0)
PROC = Procedure(
    "demo",
    "Demo",
    "two steps",
    "VI",
    (
        Step(
            "null",
            "Null",
            "do",
            "why",
            "VI.A.1",
            measurements=(BIAS,),
            repeat_until_pass=True,
            max_attempts=3,
        ),
        Step("read", "Read", "do", "why", "VII", measurements=(NOTE,)),
    ),
)


@pytest.mark.parametrize(
    "value,verdict",
    [
        (0.0, "pass"),
        (0.8e-5, "pass"),
        (0.9e-5, "marginal"),
        (-1e-5, "marginal"),
        (1.01e-5, "fail"),
        (math.nan, "fail"),
    ],
)
def test_limits_verdict_with_marginal_band(value: float, verdict: str) -> None:
    assert BIAS.limits is not None and BIAS.limits.verdict(value) == verdict


def test_declarations_are_checked() -> None:
    with pytest.raises(ValueError, match="outside the limits"):
        Limits(low=-1, high=1, marginal_high=2)
    with pytest.raises(ValueError, match="out of order"):
        Limits(low=1, high=-1)
    with pytest.raises(ValueError, match="declared twice"):
        Step("s", "S", "w", "y", "t", measurements=(NOTE, NOTE))
    with pytest.raises(ValueError, match="share a key"):
        Procedure("p", "P", "s", "t", (PROC.steps[0], PROC.steps[0]))
    with pytest.raises(ValueError, match="reading_div: must be a number from -40 to 40 div"):
        NOTE.check_entry(41.0)
    assert worst(["marginal", "pass"]) == "marginal"


def _records() -> list[object]:
    return [
        MeasurementTaken("null", 1, "bias_g", 3e-5, "simulated", bench_sequence=12),
        StepDecided("null", 1, "fail", "repeat", {"pot_turns": -3.0}),
        MeasurementTaken("null", 2, "bias_g", 2e-5, "simulated", bench_sequence=15),
        MeasurementTaken(
            "null", 2, "bias_g", 0.9e-5, "simulated", bench_sequence=16
        ),  # newest counts
        StepDecided("null", 2, "marginal", "continue"),
        MeasurementTaken("read", 1, "reading_div", 2.5, "entered"),
        StepDecided("read", 1, None, "continue"),
    ]


def test_a_run_loops_until_within_spec_and_completes() -> None:
    state = replay(PROC, [])
    seen = []
    for record in _records():
        seen.append((state.current.step.key if state.current else None, state.current_attempt))
        state.apply(record)  # type: ignore[arg-type]
    assert seen[:4] == [("null", 1), ("null", 1), ("null", 2), ("null", 2)]
    assert state.status == "completed" and state.verdict == "pass"
    null = state.steps[0]
    assert [a.number for a in null.attempts] == [1, 2]
    assert null.attempts[1].values["bias_g"].value == 0.9e-5
    assert null.verdict == "marginal" and null.status == "done"
    assert null.attempts[0].decision is not None
    assert null.attempts[0].decision.results == {"pot_turns": -3.0}


def test_replay_of_every_prefix_equals_applying_one_by_one() -> None:
    records = _records()
    for n in range(len(records) + 1):
        state = replay(PROC, records[:n])  # type: ignore[arg-type]
        assert state.records == n
        if n < len(records):
            state.check(records[n])  # type: ignore[arg-type]  # the next one is accepted


def test_the_open_attempts_verdict_is_the_worst_of_its_measurements_and_analysis() -> None:
    state = replay(PROC, [MeasurementTaken("null", 1, "bias_g", 0.2e-5, "entered")])
    assert state.attempt_verdict() == "pass"
    assert state.attempt_verdict("marginal") == "marginal"
    state = replay(PROC, [MeasurementTaken("null", 1, "bias_g", 5e-5, "entered")])
    assert state.attempt_verdict("pass") == "fail"


@pytest.mark.parametrize(
    "record,message",
    [
        (MeasurementTaken("read", 1, "reading_div", 1.0, "entered"), "the run is on step 'null'"),
        (
            MeasurementTaken("null", 2, "bias_g", 1.0, "entered"),
            "attempt: step 'null' is on attempt 1",
        ),
        (
            MeasurementTaken("null", 1, "volts", 1.0, "entered"),
            "takes no measurement 'volts'; it takes bias_g",
        ),
        (StepDecided("null", 1, "fail", "continue"), "goes on with 'repeat', not 'continue'"),
        (StepDecided("null", 1, "pass", "continue"), "still needs bias_g"),
        (RunAborted("  "), "reason"),
    ],
)
def test_refusals_say_what_the_run_expects(record: object, message: str) -> None:
    state = replay(PROC, [])
    with pytest.raises(RunError, match=message):
        state.apply(record)  # type: ignore[arg-type]
    assert state.records == 0  # nothing applied


def test_repeated_failure_stops_the_run_failed_and_nothing_follows() -> None:
    records: list[object] = []
    for attempt in (1, 2, 3):
        records.append(MeasurementTaken("null", attempt, "bias_g", 5e-5, "entered"))
        records.append(StepDecided("null", attempt, "fail", "repeat" if attempt < 3 else "stop"))
    state = replay(PROC, records)  # type: ignore[arg-type]
    assert state.status == "completed" and state.verdict == "fail"
    assert state.steps[0].status == "stopped" and state.steps[1].status == "pending"
    with pytest.raises(RunError, match="the run is completed"):
        state.apply(MeasurementTaken("read", 1, "reading_div", 1.0, "entered"))


def test_an_aborted_run_has_no_verdict() -> None:
    state = replay(PROC, [RunAborted("platform removed for repair")])
    assert state.status == "aborted" and state.verdict is None and state.current is None
    assert state.abort_reason == "platform removed for repair"
