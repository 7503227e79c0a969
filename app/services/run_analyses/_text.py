"""How analyses write their numbers: a sign always, a sense for angles, true minus signs."""

from __future__ import annotations

import math

__all__ = ["degrees_minutes", "east_of_north", "signed", "turns_text"]


def signed(value: float, unit: str, digits: int = 2) -> str:
    """``+0.53′`` / ``−1.20 µg``: the value with its sign (a true minus) and unit.

    Examples
    --------
    >>> signed(-0.5301, "′")
    '−0.53′'
    >>> signed(12.0, " µg", 1)
    '+12.0 µg'
    """
    if not math.isfinite(value):
        return "—"
    text = f"{value:+.{digits}f}".replace("-", "−")
    return f"{text}{unit}"


def east_of_north(arcmin: float, digits: int = 2, what: str = "north") -> str:
    """``+0.53′ east of north`` / ``−0.53′ west of north`` (positive clockwise from above).

    Examples
    --------
    >>> east_of_north(-7.571)
    '−7.57′ west of north'
    """
    sense = "east" if arcmin >= 0 else "west"
    return f"{signed(arcmin, '′', digits)} {sense} of {what}"


def degrees_minutes(deg: float) -> str:
    """A large angle in degrees and minutes with its sign: ``+12° 34.5′`` (under a degree,
    minutes alone).

    Examples
    --------
    >>> degrees_minutes(-1.5)
    '−1° 30.0′'
    >>> degrees_minutes(-0.5)
    '−30.0′'
    """
    if abs(deg) < 1.0:  # under a degree: minutes alone ("−30.0′", not "−0° 30.0′")
        return signed(deg * 60.0, "′", 1)
    sign = "−" if deg < 0 else "+"
    whole = abs(deg)
    d = int(whole)
    m = (whole - d) * 60.0
    if round(m, 1) >= 60.0:
        d, m = d + 1, 0.0
    return f"{sign}{d}° {m:.1f}′"


def turns_text(turns: float, up: str, down: str) -> str:
    """A pot or screw turn with what it does: ``+1.32 turns (raises the reading)``.

    Examples
    --------
    >>> turns_text(-0.25, "raises the reading", "lowers the reading")
    '−0.25 turns (lowers the reading)'
    """
    return f"{signed(turns, ' turns')} ({up if turns >= 0 else down})"
