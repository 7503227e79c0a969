"""Potentiometer turns that null a bias or a drift, from the data sheet (thesis VI.A.1–2).

Both adjustments of the platform's validation end with a pot: an accelerometer's bias pot
(VI.A.1) and a gyro's drift-trim pot (VI.A.2). The data sheet gives each pot's nominal change
per turn, its sense and its play (:meth:`app.sim.platform.PlatformSpec.potentiometers`); a
turn that reverses the last one first takes up the play.

Examples
--------
>>> round(pot_turns_to_null(0.012, per_turn=0.01, sense=-1).turns, 3)
1.2
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["PotTurn", "pot_turns_to_null"]


@dataclass(frozen=True)
class PotTurn:
    """The potentiometer turn that nulls an error (thesis VI.A.1, VI.A.2 step 5).

    Attributes
    ----------
    turns : float
        Signed turns to make (positive: the pot's positive sense), including ``backlash_turns``
        when the turn reverses the last one.
    nominal_turns : float
        The turn from the nominal sensitivity alone, ``−error / (sense · per turn)``.
    backlash_turns : float
        The play taken up first because the turn reverses the previous one (0 otherwise).
    within_range : bool
        Whether the pot can make the turn from where it is (``range_turns`` given), else True.
    """

    turns: float
    nominal_turns: float
    backlash_turns: float
    within_range: bool


def pot_turns_to_null(
    error: float,
    *,
    per_turn: float,
    sense: int,
    backlash_turns: float = 0.0,
    last_turn_sign: int = 0,
    position_turns: float = 0.0,
    range_turns: float | None = None,
) -> PotTurn:
    """Turns of a bias or drift-trim potentiometer that bring ``error`` to zero (data sheet).

    A bias pot nulls an accelerometer's bias (VI.A.1: "adjustment of the potentiometer in a
    direction to reduce the difference … to zero"); a drift-trim pot a gyro's drift (VI.A.2
    step 5: "adjusted in the appropriate direction and amount until the rate of change of
    voltage at T.P. is zero"). The data sheet's sensitivity is nominal (each pot's gain
    differs a little), so a null is reached by repeating measure-and-turn until the error is
    within its limit.

    Parameters
    ----------
    error : float
        The error now (an accelerometer bias, g; a gyro drift, °/h).
    per_turn : float
        Nominal change of the error per turn, in its unit (positive).
    sense : {1, -1}
        Sign of the error's change per positive turn (the data sheet's "sense").
    backlash_turns : float
        The pot's play: after a reversal of the direction of turning, this much moves nothing.
    last_turn_sign : {1, -1, 0}
        Sign of the last turn made on this pot (0: unknown or none; no play is added).
    position_turns : float
        Where the pot stands from its centre, turns (to check ``range_turns``).
    range_turns : float, optional
        The pot moves ± this many turns from centre.

    Returns
    -------
    PotTurn

    Raises
    ------
    ValueError
        For a non-finite input, a non-positive sensitivity, a sense or last sign not in the
        allowed set, or a negative backlash.

    Examples
    --------
    >>> t = pot_turns_to_null(2e-5, per_turn=1e-5, sense=1, backlash_turns=0.05, last_turn_sign=1)
    >>> round(t.turns, 3), t.backlash_turns
    (-2.05, 0.05)
    """
    for name, value in (
        ("error", error),
        ("per_turn", per_turn),
        ("backlash_turns", backlash_turns),
        ("position_turns", position_turns),
    ):
        if not math.isfinite(value):
            raise ValueError(f"{name} must be a finite number")
    if per_turn <= 0.0:
        raise ValueError("per_turn must be positive (the data sheet's sensitivity)")
    if sense not in (1, -1):
        raise ValueError("sense must be +1 or -1")
    if last_turn_sign not in (1, 0, -1):
        raise ValueError("last_turn_sign must be +1, 0 or -1")
    if backlash_turns < 0.0:
        raise ValueError("backlash_turns must not be negative")
    nominal = -error / (sense * per_turn)
    direction = (nominal > 0.0) - (nominal < 0.0)
    play = backlash_turns if direction != 0 and last_turn_sign == -direction else 0.0
    turns = nominal + direction * play
    within = True
    if range_turns is not None:
        within = abs(position_turns + turns) <= range_turns
    return PotTurn(turns=turns, nominal_turns=nominal, backlash_turns=play, within_range=within)
