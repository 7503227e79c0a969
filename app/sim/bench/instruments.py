"""Instrument readings: accelerometer test points, gimbal synchros, spirit level, compass.

Handlers take the :class:`~app.sim.bench.rig.Rig`, the action's
:class:`~app.sim.actions.ActionSpec`, the validated parameters and the action's random
generator, and return what the instrument shows (never the truth behind it); bound to their
specs in :mod:`app.sim.bench.handlers`.

Examples
--------
>>> import numpy as np
>>> from app.sim.actions import ACTIONS
>>> from app.sim.bench.rig import Rig
>>> from app.sim.bench.state import BenchConfig
>>> rig = Rig(BenchConfig(latitude_deg=40.0, seed=1))
>>> sorted(read_compass(rig, ACTIONS["read_compass"], {}, np.random.default_rng(0)))
['heading_deg']
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from app.physics.units import ARCMIN_RAD, DEG_RAD
from app.sim.actions import ActionNotAllowed, ActionSpec
from app.sim.bench.rig import Rig
from app.sim.bench.table import set_platen_azimuth
from app.sim.geometry import wrap_pi
from app.sim.instruments import COMPASS, DVM, SPIRIT_LEVEL, quantize
from app.sim.platform import ACCEL_AXES, PICKOFF_CHANNELS, pickoff_error_rad

if TYPE_CHECKING:
    from app.sim.bench.handlers import Handler

__all__ = [
    "HANDLERS",
    "read_accelerometer",
    "read_compass",
    "read_spirit_level",
    "read_synchros",
    "specific_force",
]

Params = dict[str, Any]
Readings = dict[str, Any]


def _accel_output_v(
    rig: Rig, axis: int, true_accel_m_s2: float, bias_m_s2: float, rng: np.random.Generator
) -> float:
    spec, unit = rig.spec(), rig.unit()
    thr = spec.accel_threshold_m_s2
    a_in = round(true_accel_m_s2 / thr) * thr
    noise = spec.accel_noise_sigma_m_s2 * float(rng.standard_normal())
    v_per = spec.accel_volts_per_m_s2 * (1.0 + unit.accel_scale_factor_error[axis])
    return v_per * (a_in + bias_m_s2 + noise)


def specific_force(gravity_m_s2: float, dcm: np.ndarray) -> np.ndarray:
    """Accelerometer inputs (north, east, vertical-up sense) for a platform rotation.

    Parameters
    ----------
    gravity_m_s2 : float
        Local gravity, m/s².
    dcm : numpy.ndarray
        Platform → world (NED) rotation.

    Returns
    -------
    numpy.ndarray
        The three inputs, m/s² (a level platform reads (0, 0, g)).

    Examples
    --------
    >>> specific_force(9.8, np.eye(3)).tolist()
    [0.0, 0.0, 9.8]
    """
    f = dcm.T @ np.array([0.0, 0.0, -gravity_m_s2])
    return np.array([f[0], f[1], -f[2]])


def read_accelerometer(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Read one accelerometer's test point with the DVM (VI.A.1, Figs 14–15)."""
    rig.need_mounted(spec.name)
    s = rig.state
    axis = ACCEL_AXES.index(p["axis"])
    orientation = p.get("orientation", "up")
    rig.advance(spec.time_s or 0.0)
    bias = rig.accel_bias_m_s2()
    g = rig.earth.gravity_m_s2
    if s.mode == "manual":
        # Thesis VI.A.1, Fig 15: the other two are nulled (they read 0), so the tested
        # axis is off vertical by β with sin² β = Σ (A_B,other/g)².
        others = [bias[i] for i in range(3) if i != axis]
        cos_beta = math.sqrt(max(0.0, 1.0 - sum((b / g) ** 2 for b in others)))
        a_true = (1.0 if orientation == "up" else -1.0) * g * cos_beta
    else:
        if orientation == "down":
            raise ActionNotAllowed(
                "read_accelerometer: orientation 'down' needs manual gimbals "
                "(set_mode manual first); in other modes the table sets the orientation"
            )
        dcm = rig.case_dcm() if s.mode == "caged" else rig.se_dcm()
        a_true = float(specific_force(g, dcm)[axis])
    volts = DVM.read(_accel_output_v(rig, axis, a_true, bias[axis], rng), rng)
    accel_g = volts / rig.spec().accel_volts_per_g
    return {
        "axis": p["axis"],
        "orientation": orientation if s.mode == "manual" else None,
        "mode": s.mode,
        "volts": volts,
        "accel_g": float(accel_g),
    }


def read_synchros(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Read the gimbal pickoff synchros on the site's readout device (VI.B–VI.C)."""
    rig.need_mounted(spec.name)
    s = rig.state
    if s.mode == "manual":
        raise ActionNotAllowed(
            "read_synchros needs the gimbals caged or stabilised: set_mode caged or align first"
        )
    rig.advance(spec.time_s or 0.0)
    angles = rig.gimbal_angles()
    unit = rig.unit()
    dev = rig.device
    dev_coeffs = rig.site.readout_coefficients_rad[dev.name]
    out: dict[str, Any] = {"mode": s.mode, "readout_device": dev.name}
    for name, angle, coeffs in zip(
        PICKOFF_CHANNELS, angles, unit.pickoff_coefficients_rad, strict=True
    ):
        synchro = angle + pickoff_error_rad(coeffs, angle)
        shown = synchro + pickoff_error_rad(dev_coeffs, synchro)
        shown += dev.noise_sigma_rad * float(rng.standard_normal())
        shown = wrap_pi(shown)
        out[f"{name}_arcmin"] = quantize(float(shown / ARCMIN_RAD), dev.resolution_rad / ARCMIN_RAD)
    return out


def read_spirit_level(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Set the platen to an azimuth and read the spirit level along its 0° line (VII.A.2).

    The platen stays where this sets it: the readings say its rotation before
    (``platen_azimuth_before_deg``) and now (``platen_azimuth_deg``, also ``azimuth_deg``) and
    whether it moved (``platen_moved``).
    """
    s = rig.state
    if s.platform_serial is not None:
        raise ActionNotAllowed("read_spirit_level needs a clear platen: unmount_platform first")
    if s.platen_tilt_set_deg != 0.0:
        raise ActionNotAllowed(
            "read_spirit_level needs the platen at 0° tilt: set_table tilt_deg=0 first"
        )
    before = s.platen_azimuth_set_deg
    az = set_platen_azimuth(rig, p["azimuth_deg"], rng)
    rig.advance(spec.time_s or 0.0)
    d = rig.case_dcm(mounted=False) @ np.array([1.0, 0.0, 0.0])
    rise = math.asin(max(-1.0, min(1.0, -float(d[2]))))
    div, off = SPIRIT_LEVEL.read(rise, rig.site.vial_zero_div, rng)
    out: dict[str, Any] = {
        "azimuth_deg": az,
        "divisions": div,
        "platen_azimuth_deg": az,
        "platen_azimuth_before_deg": before,
        "platen_moved": az != before,
    }
    if off is not None:
        out["off_scale"] = off
    return out


def read_compass(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Read the magnetic heading (corrected for variation) of the platen's 0° line (IV)."""
    s = rig.state
    rig.advance(spec.time_s or 0.0)
    heading = rig.heading_rad() + s.platen_azimuth_rad + rig.site.compass_error_rad
    heading += COMPASS.noise_sigma_rad * float(rng.standard_normal())
    shown = quantize((heading / DEG_RAD) % 360.0, COMPASS.resolution_rad / DEG_RAD) % 360.0
    return {"heading_deg": shown}


HANDLERS: Mapping[str, Handler] = {
    "read_accelerometer": read_accelerometer,
    "read_synchros": read_synchros,
    "read_spirit_level": read_spirit_level,
    "read_compass": read_compass,
}
"""This subsystem's handlers by action name (bound to the specs in :mod:`app.sim.bench.handlers`)."""
