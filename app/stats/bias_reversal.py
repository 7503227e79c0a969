"""Accelerometer bias from a ±1 g reversal, and the potentiometer turn that nulls it.

Thesis VI.A.1 (Figs 14–15): with the gimbals worked by hand until two accelerometers read
zero, the third stands β off vertical and reads ``g cos β + A_B``; turned over, it reads
``−g cos β + A_B``. The sum of the pair is ``2 A_B``, "twice the amount of correction required
for the accelerometer bias potentiometer", and the difference is ``2 g cos β``. The correction
turns the pot "in a direction to reduce the difference in magnitude of the two voltages to
zero".

These functions analyse readings, wherever they come from (the simulated bench's
``read_accelerometer`` or a technician typing what a real DVM shows): they take the two
readings in g (the test-point volts over the unit's nominal V/g, which cancels in the sum) and
the data sheet's figures for the potentiometer.

Examples
--------
>>> est = bias_from_reversal(1.000023, -0.999977)
>>> round(est.bias_g * 1e6, 3), round(est.gravity_component_g, 6)
(23.0, 1.0)
>>> turn = pot_turns_to_null(est.bias_g, g_per_turn=1e-5, sense=1)
>>> round(turn.turns, 2)
-2.3
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["BiasEstimate", "PotTurn", "bias_from_reversal", "pot_turns_to_null"]


@dataclass(frozen=True)
class BiasEstimate:
    """One accelerometer's bias from its up and down readings.

    Attributes
    ----------
    bias_g : float
        ``A_B = (up + down) / 2``, g.
    gravity_component_g : float
        ``g cos β = (up − down) / 2``, g (about 1: it says the axis was vertical, and that the
        two readings are a real up/down pair).
    misalignment_arcmin : float
        β, the axis's angle off vertical implied by ``g cos β`` (0 when the component reads 1 g
        or more), arc minutes: the other two accelerometers' biases (VI.A.1, Fig 15).
    resolution_g : float or None
        Half the reading resolution: the bias is the half-sum of two readings each rounded to
        that resolution, so it is known to ± this much from the rounding alone (None when no
        resolution is given).
    """

    bias_g: float
    gravity_component_g: float
    misalignment_arcmin: float
    resolution_g: float | None


def bias_from_reversal(
    up_g: float,
    down_g: float,
    *,
    reading_resolution_g: float | None = None,
    gravity_g: float = 1.0,
) -> BiasEstimate:
    """The bias of a vertically held accelerometer from its ±1 g pair (thesis VI.A.1).

    Parameters
    ----------
    up_g : float
        The reading with the axis up (sensing ``+g cos β + A_B``), g; positive.
    down_g : float
        The reading with the axis turned over (``−g cos β + A_B``), g; negative.
    reading_resolution_g : float, optional
        The readings' least significant digit, g (the DVM's volts digit over the unit's V/g).
    gravity_g : float
        What the full gravity vector reads, g (1 for readings scaled to the site's g).

    Returns
    -------
    BiasEstimate

    Raises
    ------
    ValueError
        When a reading is not finite, the pair is not of opposite sign (not a reversal), or
        ``reading_resolution_g`` / ``gravity_g`` is not positive.

    Examples
    --------
    >>> est = bias_from_reversal(1.00002, -0.99998, reading_resolution_g=2e-6)
    >>> round(est.bias_g * 1e6, 6), est.resolution_g
    (20.0, 1e-06)
    """
    for name, value in (("up_g", up_g), ("down_g", down_g)):
        if not math.isfinite(value):
            raise ValueError(f"{name} must be a finite number of g")
    if not (up_g > 0.0 > down_g):
        raise ValueError(
            "up_g must be positive and down_g negative: the pair is the axis up, then turned "
            f"over (got up_g={up_g:+.6f} g, down_g={down_g:+.6f} g)"
        )
    if reading_resolution_g is not None and not (
        math.isfinite(reading_resolution_g) and reading_resolution_g > 0.0
    ):
        raise ValueError("reading_resolution_g must be a positive number of g")
    if not (math.isfinite(gravity_g) and gravity_g > 0.0):
        raise ValueError("gravity_g must be a positive number of g")
    bias = 0.5 * (up_g + down_g)
    component = 0.5 * (up_g - down_g)
    cos_beta = min(1.0, component / gravity_g)
    beta_arcmin = math.degrees(math.acos(cos_beta)) * 60.0
    return BiasEstimate(
        bias_g=bias,
        gravity_component_g=component,
        misalignment_arcmin=beta_arcmin,
        resolution_g=None if reading_resolution_g is None else 0.5 * reading_resolution_g,
    )


@dataclass(frozen=True)
class PotTurn:
    """The potentiometer turn that nulls a bias (thesis VI.A.1).

    Attributes
    ----------
    turns : float
        Signed turns to make (positive: the pot's positive sense), including ``backlash_turns``
        when the turn reverses the last one.
    nominal_turns : float
        The turn from the nominal sensitivity alone, ``−bias / (sense · per turn)``.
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
    bias_g: float,
    *,
    g_per_turn: float,
    sense: int,
    backlash_turns: float = 0.0,
    last_turn_sign: int = 0,
    position_turns: float = 0.0,
    range_turns: float | None = None,
) -> PotTurn:
    """Turns of a bias potentiometer that bring ``bias_g`` to zero, from its data sheet.

    The data sheet's sensitivity is nominal (each pot's gain differs a little), so a null is
    reached by repeating measure-and-turn until the bias is within its limit (VI.A.1's "repeat
    until within spec").

    Parameters
    ----------
    bias_g : float
        The bias now (:func:`bias_from_reversal`), g.
    g_per_turn : float
        Nominal bias change per turn, g (positive).
    sense : {1, -1}
        Sign of the bias change per positive turn (the data sheet's "sense").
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
    >>> t = pot_turns_to_null(2e-5, g_per_turn=1e-5, sense=1, backlash_turns=0.05, last_turn_sign=1)
    >>> round(t.turns, 3), t.backlash_turns
    (-2.05, 0.05)
    """
    for name, value in (
        ("bias_g", bias_g),
        ("g_per_turn", g_per_turn),
        ("backlash_turns", backlash_turns),
        ("position_turns", position_turns),
    ):
        if not math.isfinite(value):
            raise ValueError(f"{name} must be a finite number")
    if g_per_turn <= 0.0:
        raise ValueError("g_per_turn must be positive (the data sheet's sensitivity)")
    if sense not in (1, -1):
        raise ValueError("sense must be +1 or -1")
    if last_turn_sign not in (1, 0, -1):
        raise ValueError("last_turn_sign must be +1, 0 or -1")
    if backlash_turns < 0.0:
        raise ValueError("backlash_turns must not be negative")
    nominal = -bias_g / (sense * g_per_turn)
    direction = (nominal > 0.0) - (nominal < 0.0)
    play = backlash_turns if direction != 0 and last_turn_sign == -direction else 0.0
    turns = nominal + direction * play
    within = True
    if range_turns is not None:
        within = abs(position_turns + turns) <= range_turns
    return PotTurn(turns=turns, nominal_turns=nominal, backlash_turns=play, within_range=within)
