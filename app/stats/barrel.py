"""Turning the table onto north: the difference angle and the barrel correction (VI.B).

After gyrocompassing, the platform's stable element points north and its azimuth synchro
reads the case clockwise of it (:mod:`app.sim.table`'s senses). The case sits on the platen's
0° line turned by the platen angle ``A``, so the table's 0° line points

    δ = reading − A   (east of north, positive clockwise seen from above)

— the *difference angle* of thesis VI.C–D, this platform's estimate of the table's azimuth
misalignment (each platform's is averaged in VI.D). Bringing the 0° line onto north turns the
barrel by ``−δ``: by hand while the turn is large (the hand turns it to about 1 % of the turn
plus 3′, VI.B), then by lead-hammer taps (each a random 0.3′–1.5′ in the tapped direction),
reading the synchros again between them until ``|δ|`` is within the tolerance.

Examples
--------
>>> c = barrel_correction(-95.0)
>>> c.method, round(c.rotate_deg, 4), c.tap_direction
('rotate', 1.5833, None)
>>> c = barrel_correction(+2.1)
>>> c.method, c.tap_direction, c.taps
('tap', 'ccw', 2)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

__all__ = ["BarrelCorrection", "barrel_correction", "difference_angle_arcmin"]


def difference_angle_arcmin(
    azimuth_reading_arcmin: float, platen_azimuth_deg: float = 0.0
) -> float:
    """The table's 0° line east of north as an aligned platform sees it, ′ (wrapped to ±180°).

    Parameters
    ----------
    azimuth_reading_arcmin : float
        The azimuth synchro (case clockwise of the stable element), arc minutes.
    platen_azimuth_deg : float
        The platen's rotation on the table, degrees clockwise from above.

    Returns
    -------
    float
        δ, arc minutes, positive east of north.

    Raises
    ------
    ValueError
        For a non-finite input.

    Examples
    --------
    >>> difference_angle_arcmin(5412.0, 90.0)
    12.0
    """
    if not (math.isfinite(azimuth_reading_arcmin) and math.isfinite(platen_azimuth_deg)):
        raise ValueError("the azimuth reading and the platen azimuth must be finite")
    delta = azimuth_reading_arcmin - platen_azimuth_deg * 60.0
    return (delta + 10800.0) % 21600.0 - 10800.0


@dataclass(frozen=True)
class BarrelCorrection:
    """What to do to the barrel for a difference angle δ.

    Attributes
    ----------
    difference_arcmin : float
        δ, the table's 0° line east of north, arc minutes.
    method : {"none", "rotate", "tap"}
        ``none`` within the tolerance; ``rotate`` by hand while the turn is larger than a hand
        makes better than taps; ``tap`` otherwise.
    rotate_deg : float
        The hand turn, degrees (positive clockwise seen from above): ``−δ``; 0 unless rotating.
    tap_direction : {"cw", "ccw"} or None
        The direction to tap (``ccw`` when the 0° line is east of north).
    taps : int
        Taps expected to bring it within the tolerance (the mean tap), at least 1 when tapping.
    expected_error_arcmin : float
        1σ of where the turn leaves the 0° line (the hand's error), or half the mean tap.
    tolerance_arcmin : float
        The |δ| accepted as on north.
    """

    difference_arcmin: float
    method: Literal["none", "rotate", "tap"]
    rotate_deg: float
    tap_direction: Literal["cw", "ccw"] | None
    taps: int
    expected_error_arcmin: float
    tolerance_arcmin: float


def barrel_correction(
    difference_arcmin: float,
    *,
    tolerance_arcmin: float = 0.5,
    hand_error_fraction: float = 0.01,
    hand_error_floor_arcmin: float = 3.0,
    tap_min_arcmin: float = 0.3,
    tap_max_arcmin: float = 1.5,
) -> BarrelCorrection:
    """The barrel turn or taps that bring the table's 0° line onto north (VI.B).

    A hand turn is chosen while it leaves the 0° line closer, on average, than tapping the
    whole way would be worth: when ``|δ|`` exceeds three times the hand's error floor (with
    the defaults, 9′, about ten taps); below that, taps of the mean size
    ``(tap_min + tap_max) / 2``.

    Parameters
    ----------
    difference_arcmin : float
        δ (:func:`difference_angle_arcmin`), arc minutes east of north.
    tolerance_arcmin : float
        |δ| accepted as on north (default 0.5′, 30″: the facility spec, thesis II).
    hand_error_fraction : float
        The hand turn's 1σ error is this fraction of the turn, combined with the floor.
    hand_error_floor_arcmin : float
        The hand turn's error floor, arc minutes (3′, VI.B).
    tap_min_arcmin : float
        The smallest turn of one tap, arc minutes (0.3′).
    tap_max_arcmin : float
        The largest turn of one tap, arc minutes (1.5′; not less than the smallest).

    Returns
    -------
    BarrelCorrection

    Raises
    ------
    ValueError
        For a non-finite δ or a non-positive tolerance, error floor or tap size.

    Examples
    --------
    >>> barrel_correction(0.3).method
    'none'
    >>> c = barrel_correction(-2.1)
    >>> c.method, c.tap_direction, c.taps
    ('tap', 'cw', 2)
    """
    if not math.isfinite(difference_arcmin):
        raise ValueError("difference_arcmin must be finite")
    for name, value in (
        ("tolerance_arcmin", tolerance_arcmin),
        ("hand_error_floor_arcmin", hand_error_floor_arcmin),
        ("tap_min_arcmin", tap_min_arcmin),
        ("tap_max_arcmin", tap_max_arcmin),
    ):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} must be positive")
    if not (math.isfinite(hand_error_fraction) and hand_error_fraction >= 0.0):
        raise ValueError("hand_error_fraction must not be negative")
    if tap_max_arcmin < tap_min_arcmin:
        raise ValueError("tap_max_arcmin must not be less than tap_min_arcmin")
    delta = float(difference_arcmin)
    size = abs(delta)
    if size <= tolerance_arcmin:
        return BarrelCorrection(delta, "none", 0.0, None, 0, 0.0, tolerance_arcmin)
    if size > 3.0 * hand_error_floor_arcmin:
        error = math.hypot(hand_error_fraction * size, hand_error_floor_arcmin)
        return BarrelCorrection(delta, "rotate", -delta / 60.0, None, 0, error, tolerance_arcmin)
    mean_tap = 0.5 * (tap_min_arcmin + tap_max_arcmin)
    taps = max(1, math.ceil((size - tolerance_arcmin) / mean_tap))
    direction: Literal["cw", "ccw"] = "ccw" if delta > 0 else "cw"
    return BarrelCorrection(delta, "tap", 0.0, direction, taps, 0.5 * mean_tap, tolerance_arcmin)
