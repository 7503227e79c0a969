"""What the last decision asks to be done before the next readings (a run's ``suggestions``):
a failed attempt's adjustment, or the turn the step just finished computed (the realignment's
"turn the barrel by the mean", then "confirm on north") — and nothing once readings are taken
again, or after a pass that asks for nothing."""

from __future__ import annotations

from app.procedures.run import MeasurementTaken, StepDecided, replay
from app.procedures.spec import Limits, Measurement, Procedure, Step
from app.services.runs._state import _pending

_M = Measurement("x", "X", "′", -100.0, 100.0, limits=Limits.symmetric(1.0))
_PROC = Procedure(
    "p",
    "P",
    "s",
    "VIII",
    (
        Step("turn", "Turn", "do", "why", "VIII", measurements=(_M,)),
        Step("check", "Check", "do", "why", "VIII", measurements=(_M,), repeat_until_pass=True),
    ),
)
_TURN = {
    "suggestions": [{"action": "rotate_barrel", "params": {"degrees": -0.1}, "label": "Rotate"}]
}


def test_a_finished_steps_turn_is_pending_before_the_next_readings() -> None:
    state = replay(
        _PROC,
        [
            MeasurementTaken("turn", 1, "x", 0.5, "entered"),
            StepDecided("turn", 1, "pass", "continue", _TURN),
        ],
    )
    pending = _pending(state)
    assert (
        pending is not None and pending[0] == "turn" and pending[2][0]["action"] == "rotate_barrel"
    )
    state.apply(MeasurementTaken("check", 1, "x", 3.0, "entered"))
    assert _pending(state) is None  # acted on: readings taken since


def test_a_repeat_asks_for_its_adjustment_and_a_plain_pass_for_nothing() -> None:
    state = replay(
        _PROC,
        [
            MeasurementTaken("turn", 1, "x", 0.5, "entered"),
            StepDecided("turn", 1, "pass", "continue", {}),
        ],
    )
    assert _pending(state) is None
    state.apply(MeasurementTaken("check", 1, "x", 3.0, "entered"))
    state.apply(StepDecided("check", 1, "fail", "repeat", _TURN))
    pending = _pending(state)
    assert pending is not None and pending[:2] == ("check", 1)
