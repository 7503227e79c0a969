"""What can be seen of a bench: the technician's view and the supervisor's truth.

:func:`public_state` holds settings, modes, the clock and the last readings, never hidden
truth. :func:`truth` holds the hidden true values now in effect (API.md ``/truth``).

Examples
--------
>>> from app.sim.bench.rig import Rig
>>> from app.sim.bench.state import BenchConfig
>>> rig = Rig(BenchConfig(latitude_deg=40.0, seed=1))
>>> public_state(rig)["platform"] is None, truth(rig)["platform"] is None
(True, True)
"""

from __future__ import annotations

from typing import Any

from app.physics.loops import steady_state
from app.physics.units import (
    ARCMIN_RAD,
    ARCSEC_RAD,
    DEG_PER_H_RAD_S,
    DEG_RAD,
    STANDARD_GRAVITY_M_S2,
)
from app.sim.bench.platform import alignment_readiness
from app.sim.bench.rig import LOOP_MODES, Rig
from app.sim.bench.state import copy_json
from app.sim.dynamics import world_inputs
from app.sim.geometry import wrap_pi
from app.sim.platform import ACCEL_AXES, GYRO_AXES, PICKOFF_CHANNELS, pickoff_error_rad

__all__ = ["public_state", "shelf", "truth"]


def _arcmin(x: float) -> float:
    return float(x / ARCMIN_RAD)


def _arcsec(x: float) -> float:
    return float(x / ARCSEC_RAD)


def public_state(rig: Rig) -> dict[str, Any]:
    """What a technician may see (settings, modes, clock, last readings; never truth).

    Parameters
    ----------
    rig : Rig
        The bench.

    Returns
    -------
    dict
        JSON-serialisable view.
    """
    s = rig.state
    platform = None
    if s.platform_serial is not None:
        st = rig.settings()
        platform = {
            "model": s.platform_model,
            "serial": s.platform_serial,
            "mode": s.mode,
            "aligned_time_s": s.aligned_time_s,
            **alignment_readiness(rig),
            "slewed_deg": s.slew_deg,
            "bias_pot_turns": dict(zip(ACCEL_AXES, st.bias_knob, strict=True)),
            "drift_pot_turns": dict(zip(GYRO_AXES, st.drift_knob, strict=True)),
            "bias_pot_at_stop": {
                a: abs(t) >= rig.spec().pot_range_turns
                for a, t in zip(ACCEL_AXES, st.bias_knob, strict=True)
            },
            "drift_pot_at_stop": {
                a: abs(t) >= rig.spec().pot_range_turns
                for a, t in zip(GYRO_AXES, st.drift_knob, strict=True)
            },
        }
    return {
        "sim_time_s": s.sim_time_s,
        "latitude_deg": rig.config.latitude_deg,
        "readout_device": rig.config.readout_device,
        "table_model": rig.config.table_model,
        "mode": s.mode,
        "platform": platform,
        "table": {
            "azimuth_deg": s.platen_azimuth_set_deg,
            "tilt_deg": s.platen_tilt_set_deg,
            "barrel_scale_deg": s.barrel_scale_deg,
            "leveling_screw_turns": {str(i + 1): t for i, t in enumerate(s.screw_turns)},
            "leveling_screw_backlash_turns": rig.table_spec.screw_backlash_turns,
            "leveling_screw_resolution_turns": rig.table_spec.screw_resolution_turns,
        },
        "shelf": shelf(rig),
        "last_action": s.last_action,
        "last_sequence": s.last_sequence,
        "last_readings": copy_json(s.last_readings),
    }


def shelf(rig: Rig, *, with_faults: bool = False) -> list[dict[str, Any]]:
    """The units on the bench's shelf, what a technician may know of each (never its faults,
    unless ``with_faults``: the supervisor's view).

    Parameters
    ----------
    rig : Rig
        The bench.
    with_faults : bool, optional
        Add each unit's hidden ``faults`` (supervisor's view).

    Returns
    -------
    list of dict
        Per unit: ``model``, ``serial``, ``location`` (``"shelf"`` or ``"mounted"``),
        ``origin`` (``"stock"`` or ``"added"``), ``bias_pot_turns`` and ``drift_pot_turns``
        (the knob positions the technician left, or None when never mounted here).
    """
    s = rig.state
    out: list[dict[str, Any]] = []
    for u in rig.shelf():
        mounted = (u.model, u.serial) == (s.platform_model, s.platform_serial)
        st = s.units.get(f"{u.model}:{u.serial}")
        row: dict[str, Any] = {
            "model": u.model,
            "serial": u.serial,
            "location": "mounted" if mounted else "shelf",
            "origin": u.origin,
            "bias_pot_turns": dict(zip(ACCEL_AXES, st.bias_knob, strict=True)) if st else None,
            "drift_pot_turns": dict(zip(GYRO_AXES, st.drift_knob, strict=True)) if st else None,
        }
        if with_faults:
            row["faults"] = list(rig.unit_of(u.model, u.serial).faults)
        out.append(row)
    return out


def truth(rig: Rig) -> dict[str, Any]:
    """The hidden true values now in effect (supervisor/trainer view, API.md).

    Parameters
    ----------
    rig : Rig
        The bench.

    Returns
    -------
    dict
        ``accel_bias_g``, ``gyro_drift_deg_per_h`` (fixed plus the short-term part acting
        now), ``gyro_drift_trimmed_deg_per_h`` (fixed plus the trim pots: the drift the
        short-term process wanders about), ``table_azimuth_misalignment_arcmin``,
        ``table_level_error_arcsec`` and the site's and mounted unit's other hidden errors,
        including its ``faults`` (:mod:`app.sim.faults`); unit values are None when no
        platform is mounted. ``shelf`` lists every unit on hand with its faults (:func:`shelf`
        with ``with_faults``).
    """
    s = rig.state
    site = rig.site
    tn, te = rig.tilt_rad()
    out: dict[str, Any] = {
        "accel_bias_g": dict.fromkeys(ACCEL_AXES),
        "gyro_drift_deg_per_h": dict.fromkeys(GYRO_AXES),
        "gyro_drift_trimmed_deg_per_h": dict.fromkeys(GYRO_AXES),
        "table_azimuth_misalignment_arcmin": _arcmin(rig.heading_rad()),
        "table_level_error_arcsec": {"north_south": _arcsec(tn), "east_west": _arcsec(te)},
        "true_latitude_deg": rig.true_latitude_deg,
        "latitude_error_arcmin": _arcmin(site.latitude_error_rad),
        "spirit_level_vial_zero_div": site.vial_zero_div,
        "compass_error_deg": site.compass_error_rad / DEG_RAD,
        "readout_device_error_arcmin_at_zero": {
            name: _arcmin(pickoff_error_rad(c, 0.0))
            for name, c in site.readout_coefficients_rad.items()
        },
        "platen_azimuth_error_arcsec": _arcsec(
            wrap_pi(s.platen_azimuth_rad - s.platen_azimuth_set_deg * DEG_RAD)
        ),
        "platen_tilt_error_arcsec": _arcsec(s.platen_tilt_rad - s.platen_tilt_set_deg * DEG_RAD),
        "leveling_screw_rise_turns": {str(i + 1): t for i, t in enumerate(s.screw_rise_turns)},
        "platform": None,
        "shelf": shelf(rig, with_faults=True),
    }
    if s.platform_serial is None:
        return out
    unit, run = rig.unit(), rig.run()
    bias = rig.accel_bias_m_s2()
    drift = rig.gyro_drift_rad_s()
    g_n = STANDARD_GRAVITY_M_S2
    out["accel_bias_g"] = {a: bias[i] / g_n for i, a in enumerate(ACCEL_AXES)}
    out["gyro_drift_deg_per_h"] = {a: drift[i] / DEG_PER_H_RAD_S for i, a in enumerate(GYRO_AXES)}
    trimmed = rig.gyro_drift_rad_s(short_term=False)
    out["gyro_drift_trimmed_deg_per_h"] = {
        a: trimmed[i] / DEG_PER_H_RAD_S for i, a in enumerate(GYRO_AXES)
    }
    names = (("lambda_a", "lambda_e"), ("lambda_a", "lambda_n"), ("lambda_e", "lambda_n"))
    platform: dict[str, Any] = {
        "model": unit.model,
        "serial": unit.serial,
        "faults": list(unit.faults),
        "in_spec": not unit.faults,
        "short_term_drift_sigma_deg_per_h": {
            a: unit.short_term_drift_sigma_rad_s[i] / DEG_PER_H_RAD_S
            for i, a in enumerate(GYRO_AXES)
        },
        "run_index": s.run_index,
        "accel_bias_fixed_g": {a: unit.accel_bias_m_s2[i] / g_n for i, a in enumerate(ACCEL_AXES)},
        "accel_bias_run_g": {a: run.accel_bias_m_s2[i] / g_n for i, a in enumerate(ACCEL_AXES)},
        "accel_scale_factor_error": dict(
            zip(ACCEL_AXES, unit.accel_scale_factor_error, strict=True)
        ),
        "bias_pot_gain": dict(zip(ACCEL_AXES, unit.bias_pot_gain, strict=True)),
        "gyro_drift_fixed_deg_per_h": {
            a: unit.gyro_fixed_drift_rad_s[i] / DEG_PER_H_RAD_S for i, a in enumerate(GYRO_AXES)
        },
        "gyro_drift_short_term_deg_per_h": {
            a: s.short_term_drift_rad_s[i] / DEG_PER_H_RAD_S for i, a in enumerate(GYRO_AXES)
        },
        "drift_pot_gain": dict(zip(GYRO_AXES, unit.drift_pot_gain, strict=True)),
        "gyro_misalignment_arcsec": {
            a: {names[i][j]: _arcsec(unit.gyro_misalignment_rad[i][j]) for j in range(2)}
            for i, a in enumerate(GYRO_AXES)
        },
        "torquer_scale_factor_error": unit.torquer_scale_factor_error,
        "pickoff_error_arcmin_at_zero": {
            name: _arcmin(pickoff_error_rad(c, 0.0))
            for name, c in zip(PICKOFF_CHANNELS, unit.pickoff_coefficients_rad, strict=True)
        },
        "pickoff_coefficients_arcmin": {
            name: [_arcmin(x) for x in c]
            for name, c in zip(PICKOFF_CHANNELS, unit.pickoff_coefficients_rad, strict=True)
        },
        "mounting_error_arcsec": {
            "azimuth": _arcsec(s.mount_error_rad[0]),
            "pitch": _arcsec(s.mount_error_rad[1]),
            "roll": _arcsec(s.mount_error_rad[2]),
        },
        "attitude_error": None,
        "alignment_steady_state": None,
    }
    if s.mode in LOOP_MODES:
        platform["attitude_error"] = {
            "level_north_south_arcsec": _arcsec(s.x_ns[1]),
            "level_east_west_arcsec": _arcsec(s.x_ew[1]),
            "azimuth_arcmin": _arcmin(s.x_ew[2]),
            "slewed_deg": s.slew_deg,
        }
    if s.slew_deg == 0.0:
        u_ns, u_ew = world_inputs(rig.true_latitude_deg, rig.errors(), 0.0, s.x_ew[2], rig.gains)
        x_ns = steady_state(rig.matrices.align_ns, u_ns)
        x_ew = steady_state(rig.matrices.align_ew, u_ew)
        platform["alignment_steady_state"] = {
            "level_north_south_arcsec": _arcsec(float(x_ns[1])),
            "level_east_west_arcsec": _arcsec(float(x_ew[1])),
            "azimuth_arcmin": _arcmin(float(x_ew[2])),
        }
    out["platform"] = platform
    return out
