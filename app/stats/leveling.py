"""Leveling the tilt table by spirit level: the tilt from reversed readings, the screw turns.

The thesis levels the table with a spirit level, not with the platform's pickoffs: "the spirit
level may be placed on the adapter plate … and the leveling screws on the leveling plate
adjusted until the spirit level indicates a level condition for all azimuth angles" (II), to
"ten times better than 1.2 arc minutes" with the Watts TB-19's 5″ per division (VIII).

A reading ``r(α)`` in divisions, the level along the platen's 0° line with the platen turned to
``α`` on the base, is ``rise(α) / d + z``: the rise of the level's far end over the division
value ``d``, plus the vial's own zero ``z``, which nobody knows. The rise is that of the
leveling plate's plane along direction ``α`` of the base, ``rise(α) = t₀ cos α + t₉₀ sin α``.
Reversal separates the two: ``t₀ = d (r₀ − r₁₈₀) / 2``, ``t₉₀ = d (r₉₀ − r₂₇₀) / 2``, and
``z = (r₀ + r₁₈₀) / 2`` (and again ``(r₉₀ + r₂₇₀) / 2``; their difference is a check of the
readings).

The plate stands on screws at known positions of the base; raising screw ``i`` by ``Δhᵢ``
changes the plane's slopes by the solution of ``Δhᵢ = Δc + Δs₀ xᵢ + Δs₉₀ yᵢ``. The turns here
take out the tilt with the plate's centre height unchanged (``Δc = 0``: for screws spread
evenly round a circle, the smallest turns that do it).

Examples
--------
>>> t = tilt_from_reversal(r0=3.0, r90=1.0, r180=-1.0, r270=1.0, division_arcsec=5.0)
>>> t.rise_0_arcsec, t.rise_90_arcsec, t.vial_zero_div
(10.0, 0.0, 1.0)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "ScrewTurns",
    "TableTilt",
    "leveling_screw_turns",
    "tilt_from_reversal",
]

_ARCSEC_RAD = math.pi / (180.0 * 3600.0)


@dataclass(frozen=True)
class TableTilt:
    """The leveling plate's tilt from four spirit-level readings.

    Attributes
    ----------
    rise_0_arcsec, rise_90_arcsec : float
        Rise of the plane along the base's 0° and 90° lines, arc seconds (positive: high
        toward that line).
    tilt_arcsec : float
        The tilt's magnitude, ``√(t₀² + t₉₀²)``, arc seconds.
    high_azimuth_deg : float
        The base azimuth the plane rises toward, 0–360° (0 when level).
    vial_zero_div : float
        The level's own zero, mean of the two reversal pairs' half-sums, divisions.
    zero_disagreement_div : float
        The two pairs' half-sums differ by this much, divisions: the readings' scatter (and
        any platen wobble); a large value says read again.
    """

    rise_0_arcsec: float
    rise_90_arcsec: float
    tilt_arcsec: float
    high_azimuth_deg: float
    vial_zero_div: float
    zero_disagreement_div: float


def tilt_from_reversal(
    *, r0: float, r90: float, r180: float, r270: float, division_arcsec: float
) -> TableTilt:
    """The plate's tilt from readings at platen azimuths 0°, 90°, 180° and 270° (reversal).

    Parameters
    ----------
    r0 : float
        The level's reading at platen azimuth 0°, divisions (positive: its far end high).
    r90 : float
        The reading at 90°, divisions.
    r180 : float
        The reading at 180°, divisions.
    r270 : float
        The reading at 270°, divisions.
    division_arcsec : float
        The level's sensitivity, arc seconds per division (5″ for the Watts TB-19, VIII).

    Returns
    -------
    TableTilt

    Raises
    ------
    ValueError
        For a reading that is not finite or a non-positive division value.

    Examples
    --------
    >>> t = tilt_from_reversal(r0=2.0, r90=3.0, r180=0.0, r270=-1.0, division_arcsec=5.0)
    >>> t.rise_0_arcsec, t.rise_90_arcsec, t.vial_zero_div
    (5.0, 10.0, 1.0)
    """
    for name, value in (("r0", r0), ("r90", r90), ("r180", r180), ("r270", r270)):
        if not math.isfinite(value):
            raise ValueError(f"{name} must be a finite number of divisions")
    if not (math.isfinite(division_arcsec) and division_arcsec > 0.0):
        raise ValueError("division_arcsec must be positive")
    t0 = 0.5 * (r0 - r180) * division_arcsec
    t90 = 0.5 * (r90 - r270) * division_arcsec
    z_a = 0.5 * (r0 + r180)
    z_b = 0.5 * (r90 + r270)
    tilt = math.hypot(t0, t90)
    high = math.degrees(math.atan2(t90, t0)) % 360.0 if tilt > 0.0 else 0.0
    return TableTilt(
        rise_0_arcsec=t0,
        rise_90_arcsec=t90,
        tilt_arcsec=tilt,
        high_azimuth_deg=high,
        vial_zero_div=0.5 * (z_a + z_b),
        zero_disagreement_div=z_a - z_b,
    )


@dataclass(frozen=True)
class ScrewTurns:
    """Turns of the leveling screws that take a tilt out.

    Attributes
    ----------
    turns : tuple of float
        Signed turns per screw (positive raises it), in the order the positions were given,
        including the play taken up where a turn reverses that screw's last one.
    nominal_turns : tuple of float
        The same without the play.
    backlash_turns : tuple of float
        The play added per screw (0 where the turn does not reverse).
    below_resolution : tuple of bool
        Where a screw's turn is smaller than the hand can make (leave that screw).
    """

    turns: tuple[float, ...]
    nominal_turns: tuple[float, ...]
    backlash_turns: tuple[float, ...]
    below_resolution: tuple[bool, ...]


def leveling_screw_turns(
    *,
    rise_0_arcsec: float,
    rise_90_arcsec: float,
    screw_positions_m: Sequence[tuple[float, float]],
    pitch_m_per_turn: float,
    backlash_turns: float = 0.0,
    last_turn_signs: Sequence[int] | None = None,
    resolution_turns: float = 0.0,
    level_frame_deg: float = 0.0,
) -> ScrewTurns:
    """Screw turns that bring the plate level, its centre height unchanged.

    Parameters
    ----------
    rise_0_arcsec : float
        The plate's rise along the table's 0° line (:func:`tilt_from_reversal`), ″.
    rise_90_arcsec : float
        Its rise along the table's 90° line, ″.
    screw_positions_m : sequence of (float, float)
        Each screw's position from the plate's centre, (along the 0° line, along the 90°
        line), m — the table's data (three screws on a circle for the PI-2's plate).
    pitch_m_per_turn : float
        Screw lead, m per turn (positive).
    backlash_turns : float
        Play of each screw in its nut: after a reversal, this much of the knob moves nothing.
    last_turn_signs : sequence of {1, -1, 0}, optional
        The sign of the last turn of each screw (0: unknown); play is added where the turn
        reverses it.
    resolution_turns : float
        The smallest turn a hand makes; smaller turns are flagged ``below_resolution``.
    level_frame_deg : float
        Where the 0° line the rises were measured along points, degrees clockwise (seen from
        above) of the screws' 0° line: the table's 0° line turns with its barrel, the leveling
        plate does not. 0 when they agree; the table's heading (rough, by compass, before the
        azimuth alignment) otherwise. An error ε here leaves ``sin ε`` of the tilt, taken out
        by the next pass.

    Returns
    -------
    ScrewTurns

    Raises
    ------
    ValueError
        Fewer than three screws, screws on one line (the plane is not determined), a
        non-positive pitch, a negative play or resolution, or a bad list of last signs.

    Examples
    --------
    >>> from app.sim.table import PI2_GEOMETRY
    >>> t = leveling_screw_turns(rise_0_arcsec=60.0, rise_90_arcsec=0.0,
    ...     screw_positions_m=PI2_GEOMETRY.screw_positions_m(), pitch_m_per_turn=5e-4)
    >>> [round(x, 3) for x in t.turns]
    [-0.081, 0.041, 0.041]
    """
    positions = np.asarray(screw_positions_m, dtype=float)
    if positions.ndim != 2 or positions.shape[1] != 2 or positions.shape[0] < 3:
        raise ValueError("screw_positions_m must list at least three (x, y) positions")
    if not np.all(np.isfinite(positions)):
        raise ValueError("screw_positions_m must be finite")
    design = np.column_stack([np.ones(len(positions)), positions])
    if np.linalg.matrix_rank(design) < 3:
        raise ValueError("the screws must not stand on one line")
    for name, value in (("rise_0_arcsec", rise_0_arcsec), ("rise_90_arcsec", rise_90_arcsec)):
        if not math.isfinite(value):
            raise ValueError(f"{name} must be finite")
    if not (math.isfinite(pitch_m_per_turn) and pitch_m_per_turn > 0.0):
        raise ValueError("pitch_m_per_turn must be positive")
    if not (math.isfinite(backlash_turns) and backlash_turns >= 0.0):
        raise ValueError("backlash_turns must not be negative")
    if not (math.isfinite(resolution_turns) and resolution_turns >= 0.0):
        raise ValueError("resolution_turns must not be negative")
    signs = tuple(last_turn_signs) if last_turn_signs is not None else (0,) * len(positions)
    if len(signs) != len(positions) or any(s not in (1, 0, -1) for s in signs):
        raise ValueError("last_turn_signs must give +1, 0 or -1 for each screw")
    if not math.isfinite(level_frame_deg):
        raise ValueError("level_frame_deg must be finite")
    # the rises in the screws' frame: rise(β) = s₀ cos β + s₉₀ sin β, measured at β = ψ, ψ + 90°
    psi = math.radians(level_frame_deg)
    t0, t90 = rise_0_arcsec, rise_90_arcsec
    s0 = t0 * math.cos(psi) - t90 * math.sin(psi)
    s90 = t0 * math.sin(psi) + t90 * math.cos(psi)
    # slopes to remove (small angles: the rise per metre is the angle in radians)
    d_slope = -np.array([s0, s90]) * _ARCSEC_RAD
    nominal = positions @ d_slope / pitch_m_per_turn
    turns: list[float] = []
    play: list[float] = []
    below: list[bool] = []
    for n, last in zip(nominal, signs, strict=True):
        direction = int(np.sign(n))
        tiny = abs(float(n)) < resolution_turns
        extra = backlash_turns if direction != 0 and last == -direction and not tiny else 0.0
        play.append(extra)
        turns.append(float(n) + direction * extra)
        below.append(tiny)
    return ScrewTurns(
        turns=tuple(turns),
        nominal_turns=tuple(float(n) for n in nominal),
        backlash_turns=tuple(play),
        below_resolution=tuple(below),
    )
