"""How analyses write their numbers: a sign always, a sense for angles, true minus signs, one
precision per unit (so a quantity reads the same in every figure and advice of a page), fixed
notation (never ``1e-05``), and procedures by their titles.

=========  ========================================================================
unit       digits
=========  ========================================================================
′          :data:`ARCMIN_DIGITS` (2); from a degree up in degrees and minutes
°/h        :data:`RATE_DIGITS` (4)
=========  ========================================================================
"""

from __future__ import annotations

import math

from app.procedures.catalog import PROCEDURES

__all__ = [
    "ARCMIN_DIGITS",
    "RATE_DIGITS",
    "and_list",
    "angle_arcmin",
    "degrees_minutes",
    "east_of_north",
    "plural",
    "procedure_title",
    "rate",
    "signed",
    "signed_rate",
    "small_arcmin",
    "turns_text",
]

ARCMIN_DIGITS = 2
"""Decimals of an angle in minutes of arc, on every page."""

RATE_DIGITS = 4
"""Decimals of a drift rate in °/h, on every page."""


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


def east_of_north(arcmin: float, digits: int = ARCMIN_DIGITS, what: str = "north") -> str:
    """``+0.53′ east of north`` / ``−0.53′ west of north`` (positive clockwise from above);
    from 60′ up in degrees and minutes.

    Examples
    --------
    >>> east_of_north(-7.571)
    '−7.57′ west of north'
    >>> east_of_north(75.0)
    '+1° 15.00′ east of north'
    """
    sense = "east" if arcmin >= 0 else "west"
    text = (
        angle_arcmin(arcmin)
        if math.isfinite(arcmin) and round(abs(arcmin), digits) >= 60.0
        else signed(arcmin, "′", digits)
    )
    return f"{text} {sense} of {what}"


def degrees_minutes(deg: float, *, sign: bool = True) -> str:
    """A large angle in degrees and minutes with its sign: ``+12° 34.50′`` (under a degree,
    minutes alone); ``sign=False`` for a magnitude (``|error|``).

    Examples
    --------
    >>> degrees_minutes(-1.5)
    '−1° 30.00′'
    >>> degrees_minutes(-0.5)
    '−30.00′'
    >>> degrees_minutes(1.25, sign=False)
    '1° 15.00′'
    """
    if not math.isfinite(deg):
        return "—"
    if round(abs(deg) * 60.0, ARCMIN_DIGITS) < 60.0:  # minutes alone, not "−0° 30.00′"
        text = signed(deg * 60.0, "′", ARCMIN_DIGITS)
        return text if sign else text[1:]
    mark = ("−" if deg < 0 else "+") if sign else ""
    whole = abs(deg)
    d = int(whole)
    m = (whole - d) * 60.0
    if round(m, ARCMIN_DIGITS) >= 60.0:
        d, m = d + 1, 0.0
    return f"{mark}{d}° {m:.{ARCMIN_DIGITS}f}′"


def angle_arcmin(arcmin: float, *, sign: bool = True) -> str:
    """An angle given in minutes: ``+0.53′``, or from 60′ up ``+1° 15.00′``.

    Examples
    --------
    >>> angle_arcmin(-0.531), angle_arcmin(75.0), angle_arcmin(75.0, sign=False)
    ('−0.53′', '+1° 15.00′', '1° 15.00′')
    """
    return degrees_minutes(arcmin / 60.0, sign=sign)


def small_arcmin(arcmin: float) -> str:
    """A size under a minute or so (an error budget's term) in minutes and seconds of arc:
    ``0.02′ (1.0″)``.

    Examples
    --------
    >>> small_arcmin(0.0168)
    '0.02′ (1.0″)'
    """
    return f"{arcmin:.{ARCMIN_DIGITS}f}′ ({arcmin * 60.0:.1f}″)"


def rate(value: float) -> str:
    """A drift rate's size (an uncertainty, a per-turn step): ``0.0340 °/h``.

    Examples
    --------
    >>> rate(0.034), rate(0.00001)
    ('0.0340 °/h', '0.0000 °/h')
    """
    if not math.isfinite(value):
        return "—"
    return f"{value:.{RATE_DIGITS}f} °/h"


def signed_rate(value: float) -> str:
    """A drift rate with its sign: ``−0.0002 °/h``.

    Examples
    --------
    >>> signed_rate(-0.00021), signed_rate(3.5e-5)
    ('−0.0002 °/h', '+0.0000 °/h')
    """
    return signed(value, " °/h", RATE_DIGITS)


def plural(n: int, noun: str, many: str | None = None) -> str:
    """A count with its noun, singular or plural: ``1 platform``, ``4 platforms``.

    Examples
    --------
    >>> plural(1, "platform"), plural(0, "result"), plural(2, "accelerometer")
    ('1 platform', '0 results', '2 accelerometers')
    >>> plural(3, "entry", "entries")
    '3 entries'
    """
    return f"{n} {noun if n == 1 else (many or noun + 's')}"


def and_list(items: list[str]) -> str:
    """Names in running text: ``a``, ``a and b``, ``a, b and c``.

    Examples
    --------
    >>> and_list(["north"]), and_list(["north", "east"]), and_list(["a", "b", "c"])
    ('north', 'north and east', 'a, b and c')
    """
    if len(items) <= 1:
        return "".join(items)
    return f"{', '.join(items[:-1])} and {items[-1]}"


def procedure_title(name: str) -> str:
    """A procedure as the technician knows it, by its catalog title.

    Examples
    --------
    >>> procedure_title("multi_platform_averaging")
    'Averaging the difference angles of several validated platforms'
    """
    return PROCEDURES[name].title


def turns_text(turns: float, up: str, down: str) -> str:
    """A pot or screw turn with what it does: ``+1.32 turns (raises the reading)``.

    Examples
    --------
    >>> turns_text(-0.25, "raises the reading", "lowers the reading")
    '−0.25 turns (lowers the reading)'
    """
    return f"{signed(turns, ' turns')} ({up if turns >= 0 else down})"
