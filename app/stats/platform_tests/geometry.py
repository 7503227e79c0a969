"""The tilt table's geometry: what a caged platform should read at a table setting (VII.A).

The table's convention (defined in :mod:`app.sim.table`): the platen turns by A clockwise
seen from above, and the cradle tilts it by T lowering the base's 0° side. A level, aligned
table with the platform caged to it then puts the specific force

    north = −g sin T cos A,   east = +g sin T sin A,   vertical = +g cos T

on the accelerometers (VII.A.2: at T = 30°, A = 0° the north accelerometer reads
−g sin 30° = −0.5 g and the vertical g cos 30° = 0.866 g), and the gimbal pickoffs read the
case against the stable element: the Z-Y-X angles (azimuth, level E/W, level N/S) of
R_y(−T) R_z(A), e.g. azimuth A at T = 0, level E/W −T at A = 0.

These are :func:`expected_specific_force_g` (VII.A.2) and :func:`expected_gimbal_angles_deg`
(VII.A.5).

Examples
--------
>>> [round(x, 4) for x in expected_specific_force_g(60.0, 180.0)]
[0.866, 0.0, 0.5]
"""

from __future__ import annotations

import math

from app.physics.units import DEG_RAD
from app.stats._validation import check_finite, check_positive

__all__ = [
    "ACCEL_AXES",
    "SYNCHRO_CHANNELS",
    "expected_gimbal_angles_deg",
    "expected_specific_force_g",
]

ACCEL_AXES: tuple[str, str, str] = ("north", "east", "vertical")
"""Accelerometer axes, in the order of :func:`expected_specific_force_g`."""
SYNCHRO_CHANNELS: tuple[str, str, str] = ("azimuth", "level_north_south", "level_east_west")
"""Gimbal pickoff channels, in the order of :func:`expected_gimbal_angles_deg`."""


def _table_angles_rad(tilt_deg: float, azimuth_deg: float) -> tuple[float, float]:
    """The table setting (T, A), checked finite, in radians."""
    return (
        check_finite("tilt_deg", tilt_deg) * DEG_RAD,
        check_finite("azimuth_deg", azimuth_deg) * DEG_RAD,
    )


def expected_specific_force_g(
    tilt_deg: float, azimuth_deg: float, local_gravity_g: float = 1.0
) -> tuple[float, float, float]:
    """What the caged accelerometers should read at a table setting (VII.A.2).

    Parameters
    ----------
    tilt_deg : float
        Platen tilt T, degrees (lowering the base's 0° side).
    azimuth_deg : float
        Platen rotation A, degrees clockwise seen from above.
    local_gravity_g : float, optional
        Local gravity in the g of the scale factor (default 1: the bench's gravity is
        standard gravity; a real site's normal gravity differs by up to 0.3 %, ten times the
        test's ±0.0003 g, so a real shop must enter its own).

    Returns
    -------
    tuple of float
        (north, east, vertical) = g (−sin T cos A, sin T sin A, cos T), g.

    Examples
    --------
    >>> [round(x, 4) for x in expected_specific_force_g(30.0, 0.0)]
    [-0.5, 0.0, 0.866]
    >>> [round(x, 4) for x in expected_specific_force_g(30.0, 270.0)]
    [0.0, -0.5, 0.866]
    """
    t, a = _table_angles_rad(tilt_deg, azimuth_deg)
    g = check_positive("local_gravity_g", local_gravity_g)
    # + 0.0 turns a −0.0 into 0.0 (a reading shown as "−0.000000" would mislead)
    return (
        -g * math.sin(t) * math.cos(a) + 0.0,
        g * math.sin(t) * math.sin(a) + 0.0,
        g * math.cos(t) + 0.0,
    )


def expected_gimbal_angles_deg(tilt_deg: float, azimuth_deg: float) -> tuple[float, float, float]:
    """What the gimbal pickoffs of an aligned platform should read at a table setting (VII.A.5).

    The Z-Y-X angles of the case against the stable element, R_y(−T) R_z(A) on a level table
    whose 0° line is on north (:mod:`app.sim.table`): azimuth (case clockwise of the stable
    element), level about north (case east side down positive) and level about east (case
    north side up positive).

    Parameters
    ----------
    tilt_deg : float
        Platen tilt T, degrees.
    azimuth_deg : float
        Platen rotation A, degrees clockwise.

    Returns
    -------
    tuple of float
        (azimuth, level_north_south, level_east_west), degrees; azimuth in (−180, 180].

    Examples
    --------
    >>> [round(x, 9) + 0.0 for x in expected_gimbal_angles_deg(20.0, 0.0)]
    [0.0, 0.0, -20.0]
    >>> [round(x, 9) + 0.0 for x in expected_gimbal_angles_deg(20.0, 90.0)]
    [90.0, -20.0, 0.0]
    """
    t, a = _table_angles_rad(tilt_deg, azimuth_deg)
    st, ct, sa, ca = math.sin(t), math.cos(t), math.sin(a), math.cos(a)
    # R_y(−T) R_z(A): rows [[ct ca, −ct sa, −st], [sa, ca, 0], [st ca, −st sa, ct]]
    yaw = math.atan2(sa, ct * ca)
    pitch = math.asin(max(-1.0, min(1.0, -st * ca)))
    roll = math.atan2(-st * sa, ct)
    return yaw / DEG_RAD + 0.0, roll / DEG_RAD + 0.0, pitch / DEG_RAD + 0.0
