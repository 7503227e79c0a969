"""Rotation helpers for the bench geometry (frames of :mod:`app.physics.loops`).

World frame L: north, east, down (NED). Rotations are right-handed; a heading (azimuth) is a
rotation about down, positive clockwise seen from above (east of north). Small level errors
are rotation angles about the north axis (θ_N, "north/south") and the east axis
(θ_E, "east/west"), as in :mod:`app.physics.loops`.

Examples
--------
>>> import numpy as np
>>> c = zyx_dcm(0.1, 0.02, -0.03)
>>> np.round(zyx_angles(c), 12).tolist()
[0.1, 0.02, -0.03]
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

__all__ = ["rot_x", "rot_y", "rot_z", "wrap_pi", "zyx_angles", "zyx_dcm"]

FloatArray = npt.NDArray[np.float64]


def rot_x(angle_rad: float) -> FloatArray:
    """Rotation matrix about x (north) by ``angle_rad``."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle_rad: float) -> FloatArray:
    """Rotation matrix about y (east) by ``angle_rad``."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle_rad: float) -> FloatArray:
    """Rotation matrix about z (down) by ``angle_rad`` (a heading change, clockwise)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def zyx_dcm(yaw_rad: float, pitch_rad: float, roll_rad: float) -> FloatArray:
    """Direction cosine matrix R_z(yaw) R_y(pitch) R_x(roll) (body → reference).

    Parameters
    ----------
    yaw_rad : float
        Rotation about down (heading / azimuth ψ), rad.
    pitch_rad : float
        Rotation about east (θ_E), rad.
    roll_rad : float
        Rotation about north (θ_N), rad.

    Returns
    -------
    numpy.ndarray
        The 3×3 matrix.
    """
    return rot_z(yaw_rad) @ rot_y(pitch_rad) @ rot_x(roll_rad)


def zyx_angles(dcm: FloatArray) -> tuple[float, float, float]:
    """Z-Y-X Euler angles (yaw, pitch, roll) of a direction cosine matrix.

    Parameters
    ----------
    dcm : numpy.ndarray
        Body → reference rotation matrix.

    Returns
    -------
    tuple of float
        (yaw, pitch, roll), rad; yaw in (−π, π].
    """
    pitch = math.asin(max(-1.0, min(1.0, -float(dcm[2, 0]))))
    roll = math.atan2(float(dcm[2, 1]), float(dcm[2, 2]))
    yaw = math.atan2(float(dcm[1, 0]), float(dcm[0, 0]))
    return yaw, pitch, roll


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle to [−π, π).

    Examples
    --------
    >>> round(wrap_pi(3 * math.pi / 2), 12)
    -1.570796326795
    """
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi
