"""Angle, rate and acceleration units used by the physics layer.

Everything inside :mod:`app.physics` is SI with angles in radians; these constants
translate at the edges (thesis and API units: degrees, arc minutes, arc seconds,
degrees per hour, g).

The ``g`` used as a *unit* of accelerometer bias (thesis Table I, "0.00001 g") is the
standard gravity :data:`STANDARD_GRAVITY_M_S2` = 9.80665 m/s², independent of the Earth
model's local gravity.

Examples
--------
>>> from app.physics.units import ARCSEC_RAD, format_dms
>>> round(1e-5 / ARCSEC_RAD, 3)
2.063
>>> format_dms(30.02)
'30°01.2′'
"""

from __future__ import annotations

import math

__all__ = [
    "ARCMIN_RAD",
    "ARCSEC_RAD",
    "DEG_PER_H_RAD_S",
    "DEG_RAD",
    "STANDARD_GRAVITY_M_S2",
    "format_arcmin",
    "format_arcsec",
    "format_dms",
    "format_dms_seconds",
]

DEG_RAD: float = math.pi / 180.0
"""One degree in radians."""
ARCMIN_RAD: float = DEG_RAD / 60.0
"""One arc minute in radians."""
ARCSEC_RAD: float = DEG_RAD / 3600.0
"""One arc second in radians."""
DEG_PER_H_RAD_S: float = DEG_RAD / 3600.0
"""One degree per hour in radians per second (numerically equal to one arcsec per second)."""
STANDARD_GRAVITY_M_S2: float = 9.80665
"""Standard gravity g_n (the unit "g" of accelerometer bias), m/s²."""


def _check_finite(value: float, name: str) -> None:
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")


def format_dms(angle_deg: float, minute_decimals: int = 1) -> str:
    """Format an angle as degrees and decimal arc minutes, e.g. ``30°01.2′``.

    The style of the thesis (VII.A.2: "arcsin(0.500 + 0.0003) is 30° 1.2′"). Minutes are
    zero-padded to two digits and rounding carries into the degrees (29.99999° gives
    ``30°00.0′``). Negative angles get a leading ``-``.

    Parameters
    ----------
    angle_deg : float
        Angle in degrees (finite).
    minute_decimals : int, optional
        Decimals of the arc minutes (default 1, ≥ 0).

    Returns
    -------
    str
        The formatted angle.

    Examples
    --------
    >>> format_dms(30.02)
    '30°01.2′'
    >>> format_dms(-0.5)
    '-0°30.0′'
    >>> format_dms(59.99999)
    '60°00.0′'
    """
    _check_finite(angle_deg, "angle_deg")
    if minute_decimals < 0:
        raise ValueError(f"minute_decimals must be >= 0, got {minute_decimals}")
    sign = "-" if angle_deg < 0 else ""
    scale = 10**minute_decimals
    total = round(abs(angle_deg) * 60.0 * scale)
    degrees, minutes_scaled = divmod(total, 60 * scale)
    if total == 0:
        sign = ""
    width = 2 + (minute_decimals + 1 if minute_decimals else 0)
    minutes = minutes_scaled / scale
    return f"{sign}{degrees}°{minutes:0{width}.{minute_decimals}f}′"


def format_dms_seconds(angle_deg: float, second_decimals: int = 1) -> str:
    """Format an angle as degrees, arc minutes and decimal arc seconds, e.g. ``30°01′12.0″``.

    Parameters
    ----------
    angle_deg : float
        Angle in degrees (finite).
    second_decimals : int, optional
        Decimals of the arc seconds (default 1, ≥ 0).

    Returns
    -------
    str
        The formatted angle; rounding carries into minutes and degrees.

    Examples
    --------
    >>> format_dms_seconds(30.02)
    '30°01′12.0″'
    >>> format_dms_seconds(-1 / 3600)
    '-0°00′01.0″'
    """
    _check_finite(angle_deg, "angle_deg")
    if second_decimals < 0:
        raise ValueError(f"second_decimals must be >= 0, got {second_decimals}")
    sign = "-" if angle_deg < 0 else ""
    scale = 10**second_decimals
    total = round(abs(angle_deg) * 3600.0 * scale)
    if total == 0:
        sign = ""
    degrees, rest = divmod(total, 3600 * scale)
    minutes, seconds_scaled = divmod(rest, 60 * scale)
    width = 2 + (second_decimals + 1 if second_decimals else 0)
    seconds = seconds_scaled / scale
    return f"{sign}{degrees}°{minutes:02d}′{seconds:0{width}.{second_decimals}f}″"


def format_arcmin(angle_arcmin: float, decimals: int = 1) -> str:
    """Format an angle given in arc minutes, e.g. ``8.5′``.

    Parameters
    ----------
    angle_arcmin : float
        Angle in arc minutes (finite).
    decimals : int, optional
        Decimals shown (default 1).

    Returns
    -------
    str
        The formatted angle with the prime sign.

    Examples
    --------
    >>> format_arcmin(8.4853)
    '8.5′'
    """
    _check_finite(angle_arcmin, "angle_arcmin")
    return f"{angle_arcmin:.{decimals}f}′"


def format_arcsec(angle_arcsec: float, decimals: int = 2) -> str:
    """Format an angle given in arc seconds, e.g. ``2.06″``.

    Parameters
    ----------
    angle_arcsec : float
        Angle in arc seconds (finite).
    decimals : int, optional
        Decimals shown (default 2).

    Returns
    -------
    str
        The formatted angle with the double-prime sign.

    Examples
    --------
    >>> format_arcsec(2.0626)
    '2.06″'
    """
    _check_finite(angle_arcsec, "angle_arcsec")
    return f"{angle_arcsec:.{decimals}f}″"
