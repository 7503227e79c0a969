"""Instrument readings: accelerometer test points, gimbal synchros, spirit level, compass, and
the instrument set-ups of the acceptance tests of thesis VII.A (scale factor, synchro null and
linearity).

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
from app.sim.bench.table import set_platen_azimuth, set_platen_tilt
from app.sim.geometry import wrap_pi
from app.sim.instruments import COMPASS, DVM, SPIRIT_LEVEL, quantize
from app.sim.platform import ACCEL_AXES, PICKOFF_CHANNELS, pickoff_error_rad

if TYPE_CHECKING:
    from app.sim.bench.handlers import Handler

__all__ = [
    "HANDLERS",
    "accel_scale_factor_test",
    "read_accelerometer",
    "read_compass",
    "read_spirit_level",
    "read_synchros",
    "specific_force",
    "synchro_linearity_test",
    "synchro_null_test",
    "synchro_readings",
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


def _dvm_accel(
    rig: Rig, axis: int, true_accel_m_s2: float, bias_m_s2: float, rng: np.random.Generator
) -> tuple[float, float]:
    """The DVM's reading of one test point (V) and that reading over the nominal V/g (g).

    The output carries the unit's true scale factor error
    (:attr:`~app.sim.platform.PlatformUnit.accel_scale_factor_error`), so a unit out of the
    ±0.0003 g of VII.A.2 shows it in the readings.
    """
    volts = DVM.read(_accel_output_v(rig, axis, true_accel_m_s2, bias_m_s2, rng), rng)
    return volts, float(volts / rig.spec().accel_volts_per_g)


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
    volts, accel_g = _dvm_accel(rig, axis, a_true, bias[axis], rng)
    return {
        "axis": p["axis"],
        "orientation": orientation if s.mode == "manual" else None,
        "mode": s.mode,
        "volts": volts,
        "accel_g": float(accel_g),
    }


def synchro_readings(rig: Rig, rng: np.random.Generator) -> dict[str, float]:
    """The three pickoff synchros as the site's readout device shows them now, arc minutes.

    Each channel is the true gimbal angle plus the unit's own pickoff error at that angle
    (:attr:`~app.sim.platform.PlatformUnit.pickoff_coefficients_rad`, so a unit with a synchro
    out of its null tolerance shows it), plus the readout device's error and noise, wrapped to
    ±180° and rounded to the device's resolution. Senses (:mod:`app.sim.table`): azimuth, the
    case clockwise of the stable element seen from above; level N/S, the case's east side down;
    level E/W, the case's north side up.
    """
    angles = rig.gimbal_angles()
    unit = rig.unit()
    dev = rig.device
    dev_coeffs = rig.site.readout_coefficients_rad[dev.name]
    out: dict[str, float] = {}
    for name, angle, coeffs in zip(
        PICKOFF_CHANNELS, angles, unit.pickoff_coefficients_rad, strict=True
    ):
        synchro = angle + pickoff_error_rad(coeffs, angle)
        shown = synchro + pickoff_error_rad(dev_coeffs, synchro)
        shown += dev.noise_sigma_rad * float(rng.standard_normal())
        shown = wrap_pi(shown)
        out[f"{name}_arcmin"] = quantize(float(shown / ARCMIN_RAD), dev.resolution_rad / ARCMIN_RAD)
    return out


def read_synchros(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Read the gimbal pickoff synchros on the site's readout device (VI.B–VI.C)."""
    rig.need_mounted(spec.name)
    s = rig.state
    if s.mode == "manual":
        raise ActionNotAllowed(
            "read_synchros needs the gimbals caged or stabilised: set_mode caged or align first"
        )
    rig.advance(spec.time_s or 0.0)
    out: dict[str, Any] = {"mode": s.mode, "readout_device": rig.device.name}
    out.update(synchro_readings(rig, rng))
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


# -- acceptance tests of a repaired platform (thesis VII.A) -----------------------------------


def _set_test_table(
    rig: Rig, azimuth_deg: float, tilt_deg: float, rng: np.random.Generator
) -> None:
    """Set the platen as ``set_table`` does (rotation first, then tilt; same setting errors)."""
    set_platen_azimuth(rig, azimuth_deg, rng)
    set_platen_tilt(rig, tilt_deg, rng)


def accel_scale_factor_test(
    rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator
) -> Readings:
    """Set the table and read the three caged accelerometers with the DVM (VII.A.2).

    The platform is caged to the case "in both level and azimuth", so the accelerometers tilt
    with the platen: each reads the specific force along its axis for the case attitude
    (:func:`specific_force` of :meth:`Rig.case_dcm`, the table's true setting, leveling-plate
    tilt and mounting error included) through its true scale factor, bias and noise. At
    30° tilt and 0° rotation the north accelerometer is pitched down and reads ≈ −0.5 g
    (:mod:`app.sim.table` for every position). Readings, not a verdict: the analysis is
    :func:`app.stats.platform_tests.accel_scale_factor_test`.
    """
    rig.need_mounted(spec.name)
    s = rig.state
    if s.mode != "caged":
        raise ActionNotAllowed(
            f"{spec.name} needs the platform caged to the case in level and azimuth "
            f"(thesis VII.A.2; it is {s.mode}): set_mode caged first"
        )
    _set_test_table(rig, p["azimuth_deg"], p["tilt_deg"], rng)
    rig.advance(spec.time_s or 0.0)
    g = rig.earth.gravity_m_s2
    force = specific_force(g, rig.case_dcm())
    bias = rig.accel_bias_m_s2()
    out: dict[str, Any] = {
        "tilt_deg": s.platen_tilt_set_deg,
        "azimuth_deg": s.platen_azimuth_set_deg,
        "mode": s.mode,
    }
    for i, axis in enumerate(ACCEL_AXES):
        volts, accel_g = _dvm_accel(rig, i, float(force[i]), bias[i], rng)
        out[f"{axis}_volts"] = volts
        out[f"{axis}_accel_g"] = accel_g
    return out


def _need_aligned_at_north(rig: Rig, action: str) -> None:
    rig.need_loops(action)
    if rig.state.slew_deg != 0.0:
        raise ActionNotAllowed(
            f"{action} needs the platform at its north heading "
            f"(it is slewed {rig.state.slew_deg:g}°): slew_azimuth -90 first"
        )


def _synchro_test_readings(rig: Rig, spec: ActionSpec, rng: np.random.Generator) -> Readings:
    s = rig.state
    rig.advance(spec.time_s or 0.0)
    out: dict[str, Any] = {
        "tilt_deg": s.platen_tilt_set_deg,
        "azimuth_deg": s.platen_azimuth_set_deg,
        "mode": s.mode,
        "readout_device": rig.device.name,
    }
    out.update(synchro_readings(rig, rng))
    return out


def synchro_null_test(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Set the table to zero azimuth and level and read each pickoff synchro (VII.A.4).

    The platform must be aligned (align or navigate) at its north heading: each pickoff then
    reads its null error plus the platform's and the table's alignment errors. The analysis
    is :func:`app.stats.platform_tests.synchro_null_test`.
    """
    _need_aligned_at_north(rig, spec.name)
    _set_test_table(rig, 0.0, 0.0, rng)
    return _synchro_test_readings(rig, spec, rng)


def synchro_linearity_test(
    rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator
) -> Readings:
    """Set the table to an angle and read the pickoffs against it (VII.A.5).

    The stable element holds level and north while the case turns with the platen, so the
    pickoffs should read the table's angles (:mod:`app.sim.table`: azimuth +A; level E/W −T at
    A = 0°, level N/S −T at 90°). The analysis is
    :func:`app.stats.platform_tests.synchro_linearity_test`.
    """
    _need_aligned_at_north(rig, spec.name)
    _set_test_table(rig, p["azimuth_deg"], p["tilt_deg"], rng)
    return _synchro_test_readings(rig, spec, rng)


HANDLERS: Mapping[str, Handler] = {
    "read_accelerometer": read_accelerometer,
    "read_synchros": read_synchros,
    "read_spirit_level": read_spirit_level,
    "read_compass": read_compass,
    "accel_scale_factor_test": accel_scale_factor_test,
    "synchro_null_test": synchro_null_test,
    "synchro_linearity_test": synchro_linearity_test,
}
"""This subsystem's handlers by action name (bound to the specs in :mod:`app.sim.bench.handlers`)."""
