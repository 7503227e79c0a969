"""Rotary tilt table actions: set the platen, turn or tap the barrel, turn a leveling screw.

Handlers take the :class:`~app.sim.bench.rig.Rig`, the action's
:class:`~app.sim.actions.ActionSpec`, the validated parameters and the action's random
generator (thesis III.A, VI.B, VII.A); bound to their specs in :mod:`app.sim.bench.handlers`.

Examples
--------
>>> import numpy as np
>>> from app.sim.actions import ACTIONS
>>> from app.sim.bench.rig import Rig
>>> from app.sim.bench.state import BenchConfig
>>> rig = Rig(BenchConfig(latitude_deg=40.0, seed=1))
>>> spec = ACTIONS["turn_leveling_screw"]
>>> r = turn_leveling_screw(rig, spec, {"screw": 2, "turns": 0.5}, np.random.default_rng(0))
>>> r["screw_turns"], r["at_stop"], r["below_resolution"]
(0.5, False, False)
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from app.physics.units import DEG_RAD
from app.sim.actions import ActionSpec, InvalidAction
from app.sim.bench.rig import Rig
from app.sim.geometry import wrap_pi
from app.sim.instruments import quantize
from app.sim.table import screw_rise_turns

if TYPE_CHECKING:
    from app.sim.bench.handlers import Handler

__all__ = [
    "HANDLERS",
    "rotate_barrel",
    "set_platen_azimuth",
    "set_platen_tilt",
    "set_table",
    "tap_barrel",
    "turn_leveling_screw",
]

Params = dict[str, Any]
Readings = dict[str, Any]


def set_platen_azimuth(rig: Rig, azimuth_deg: float, rng: np.random.Generator) -> float:
    """Set the platen rotation (vernier setting error drawn from ``rng``); returns it mod 360."""
    s = rig.state
    ts = rig.table_spec
    az = float(azimuth_deg) % 360.0
    err = float(rng.uniform(-ts.azimuth_setting_error_rad, ts.azimuth_setting_error_rad))
    s.platen_azimuth_set_deg = az
    s.platen_azimuth_rad = az * DEG_RAD + err
    return az


def set_platen_tilt(rig: Rig, tilt_deg: float, rng: np.random.Generator) -> float:
    """Set the platen tilt (scale setting error drawn from ``rng``; exact at the 0° stop).

    The tilt lowers the base's 0° side (:mod:`app.sim.table`); returns the tilt as set.
    """
    s = rig.state
    ts = rig.table_spec
    tilt = float(tilt_deg)
    err = float(rng.uniform(-ts.tilt_setting_error_rad, ts.tilt_setting_error_rad))
    if tilt == 0.0:
        err = 0.0  # the 0° reference stop
    if tilt == 90.0:
        err = min(err, 0.0)
    s.platen_tilt_set_deg = tilt
    s.platen_tilt_rad = tilt * DEG_RAD + err
    return tilt


def set_table(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Set the platen rotation (read to 5″) and/or tilt (0–90°, read to 15″)."""
    if "azimuth_deg" not in p and "tilt_deg" not in p:
        raise InvalidAction(
            "set_table: give azimuth_deg (a number in [-360, 360] deg) and/or tilt_deg "
            "(a number in [0, 90] deg)"
        )
    s = rig.state
    if "azimuth_deg" in p:
        set_platen_azimuth(rig, p["azimuth_deg"], rng)
    if "tilt_deg" in p:
        set_platen_tilt(rig, p["tilt_deg"], rng)
    rig.advance(spec.time_s or 0.0)
    return {"azimuth_deg": s.platen_azimuth_set_deg, "tilt_deg": s.platen_tilt_set_deg}


def rotate_barrel(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Turn the whole table on its barrel by hand (error 1 % of the turn + 3′, VI.B)."""
    s = rig.state
    ts = rig.table_spec
    d = float(p["degrees"]) * DEG_RAD
    sigma = math.hypot(ts.barrel_error_fraction * abs(d), ts.barrel_error_floor_rad)
    s.barrel_turned_rad = wrap_pi(s.barrel_turned_rad + d + sigma * float(rng.standard_normal()))
    s.barrel_scale_deg = quantize(
        (s.barrel_scale_deg + float(p["degrees"])) % 360.0, ts.barrel_scale_resolution_deg
    )
    rig.advance(spec.time_s or 0.0)
    return {"barrel_scale_deg": s.barrel_scale_deg}


def tap_barrel(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Tap the barrel edge with a lead hammer: a random 0.3′–1.5′ turn (VI.B)."""
    s = rig.state
    ts = rig.table_spec
    step = float(rng.uniform(ts.tap_min_rad, ts.tap_max_rad))
    s.barrel_turned_rad = wrap_pi(s.barrel_turned_rad + (step if p["direction"] == "cw" else -step))
    rig.advance(spec.time_s or 0.0)
    return {"direction": p["direction"]}


def turn_leveling_screw(
    rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator
) -> Readings:
    """Turn a leveling screw of the leveling plate (positive raises it; stops at the range).

    A turn smaller than the screw's resolution does nothing (``below_resolution``); the knob
    count moves by the turn (within the stops) and the screw's rise follows it through the
    play: after a reversal the first :attr:`~app.sim.table.TableSpec.screw_backlash_turns`
    move nothing (:func:`app.sim.table.screw_rise_turns`; thesis VI.B, VII.A).
    """
    s = rig.state
    ts = rig.table_spec
    i = int(p["screw"]) - 1
    lim = ts.screw_range_turns
    turns = float(p["turns"])
    below = abs(turns) < ts.screw_resolution_turns
    target = s.screw_turns[i] + (0.0 if below else turns)
    s.screw_turns[i] = float(max(-lim, min(lim, target)))
    s.screw_rise_turns[i] = screw_rise_turns(
        s.screw_rise_turns[i], s.screw_turns[i], ts.screw_backlash_turns
    )
    rig.advance(spec.time_s or 0.0)
    return {
        "screw": i + 1,
        "turns": turns,
        "screw_turns": s.screw_turns[i],
        "at_stop": s.screw_turns[i] != target,
        "below_resolution": below,
    }


HANDLERS: Mapping[str, Handler] = {
    "set_table": set_table,
    "rotate_barrel": rotate_barrel,
    "tap_barrel": tap_barrel,
    "turn_leveling_screw": turn_leveling_screw,
}
"""This subsystem's handlers by action name (bound to the specs in :mod:`app.sim.bench.handlers`)."""
