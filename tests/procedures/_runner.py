"""Drive a procedure through the run model on the simulated bench, as the run service will:
each measurement's bench reading (a series' samples in ``data``), the step's analysis with its
Context, the worst verdict, the suggestions applied on the bench."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from app.procedures.run import MeasurementTaken, RunState, StepDecided, replay
from app.procedures.spec import Procedure, Step
from app.services.run_analyses import Context, StepAnalysis, analyse
from tests.sim.helpers import Driver

Instruction = Callable[[Driver, Step, int], None]


def _json_results(a: StepAnalysis) -> dict[str, Any]:
    return dict(a.results)


def context(state: RunState, step: Step, data: Mapping[str, Any], **site: Any) -> Context:
    progress = next(p for p in state.steps if p.step.key == step.key)
    decided = [a for a in progress.attempts if a.decision is not None]
    earlier = {
        p.step.key: dict(p.attempts[-1].decision.results)
        for p in state.steps
        if p.attempts and p.attempts[-1].decision is not None and p.step.key != step.key
    }
    return Context(
        step=step.key,
        previous=[dict(a.decision.results) for a in decided if a.decision is not None],
        previous_values=[{k: v.value for k, v in a.values.items()} for a in decided],
        earlier=earlier,
        data=dict(data),
        **site,
    )


def run_on_bench(
    d: Driver,
    proc: Procedure,
    *,
    instruction: Instruction,
    before: Instruction | None = None,
    entered: Mapping[str, float] | None = None,
    apply_suggestions: bool = True,
    **site: Any,
) -> tuple[RunState, list[tuple[str, StepAnalysis]]]:
    """Run ``proc`` to its end; ``instruction`` performs an instruction step's actions,
    ``before`` whatever a step needs before its readings (e.g. navigate after align);
    ``entered`` the values typed for measurements the bench does not give."""
    state = replay(proc, [])
    log: list[tuple[str, StepAnalysis]] = []
    while state.current is not None:
        step = state.current.step
        attempt = state.current_attempt
        assert attempt is not None
        if not step.measurements:
            instruction(d, step, attempt)
            state.apply(StepDecided(step.key, attempt, None, "continue"))
            continue
        if before is not None:
            before(d, step, attempt)
        values: dict[str, float] = {}
        data: dict[str, Any] = {}
        for m in step.measurements:
            if m.reading is None:
                assert entered is not None and m.name in entered, m.name
                value = m.check_entry(float(entered[m.name]))
                state.apply(MeasurementTaken(step.key, attempt, m.name, value, "entered"))
                values[m.name] = value
                continue
            sequence = d.sequence + 1
            readings = d(m.reading.action, **dict(m.reading.params))
            raw = readings[m.reading.key]
            item: dict[str, Any] | None = None
            if m.kind == "series":
                item = {**raw}
                value = float(len(raw["time_s"]))
                for v in raw["volts"]:
                    m.check_entry(float(v))
                data[m.name] = item
            else:
                value = m.check_entry(float(raw))
            state.apply(
                MeasurementTaken(step.key, attempt, m.name, value, "simulated", sequence, item)
            )
            values[m.name] = value
        a = StepAnalysis(verdict=None)
        if step.analysis is not None:
            a = analyse(step.analysis, values, context(state, step, data, **site))
        verdict = state.attempt_verdict(a.verdict)
        state.apply(
            StepDecided(step.key, attempt, verdict, step.outcome(verdict, attempt), a.results)
        )
        log.append((step.key, a))
        if verdict == "fail" and apply_suggestions:
            for s in a.suggestions:
                d(s.action, **dict(s.params))
    return state, log
