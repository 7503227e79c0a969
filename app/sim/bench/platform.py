"""Platform actions: mount, modes, alignment, navigate, potentiometers, drift runs, slew, CT.

Each handler takes the :class:`~app.sim.bench.rig.Rig`, its
:class:`~app.sim.actions.ActionSpec`, the validated parameters and the action's random
generator, changes the rig's state and returns the readings. They are bound to their specs in
:mod:`app.sim.bench.handlers`.

Runs. A *run* starts when the loops are started from caged or manual gimbals (a turn-on, or
"shut down and re-aligned", thesis VI.B) and ends when the platform is caged, put in manual
or unmounted. The turn-on bias change is drawn per run and constant within it; the
short-term gyro drift of Table II is a Gauss–Markov process that starts at each turn-on from
its stationary distribution and wanders within the run (:mod:`app.sim.platform`), so a drift
run's chart shows it, its slope estimates the drift averaged over the run, and a trim ages.

Examples
--------
>>> import numpy as np
>>> from app.sim.actions import ACTIONS
>>> from app.sim.bench.rig import Rig
>>> from app.sim.bench.state import BenchConfig
>>> rig = Rig(BenchConfig(latitude_deg=40.0, seed=1))
>>> spec = ACTIONS["mount_platform"]
>>> params = {"model": "LN-12", "serial": rig.shelf()[0].serial}
>>> mount_platform(rig, spec, params, np.random.default_rng(0))["mode"]
'caged'
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from app.physics.readiness import READY_FRACTION, alignment_ready_after_s
from app.physics.units import DEG_PER_H_RAD_S, DEG_RAD
from app.sim.actions import ActionNotAllowed, ActionSpec, InvalidAction
from app.sim.bench.instruments import synchro_readings
from app.sim.bench.rig import DRIFT_STEP_S, LOOP_MODES, Rig
from app.sim.bench.state import zeros3
from app.sim.dynamics import (
    drift_input_maps,
    needs_nonlinear,
    nonlinear_trajectory,
    trajectory_piecewise,
    world_inputs,
)
from app.sim.geometry import rot_z, wrap_pi, zyx_angles
from app.sim.instruments import DVM, STRIP_CHART
from app.sim.platform import ACCEL_AXES, GYRO_AXES, backlash_update
from app.stats.drift import fit_drift
from app.stats.gauss_markov import slope_average_variance

if TYPE_CHECKING:
    from app.sim.bench.handlers import Handler

__all__ = [
    "HANDLERS",
    "MAX_ROUGH_TILT_DEG",
    "add_shelf_unit",
    "adjust_bias_pot",
    "adjust_drift_pot",
    "align",
    "alignment_readiness",
    "drift_run",
    "gyro_drift_test",
    "mount_platform",
    "navigate",
    "read_control_transformer",
    "set_mode",
    "slew_azimuth",
    "unmount_platform",
    "wait",
]

MAX_ROUGH_TILT_DEG: float = 1.0
"""Largest platen tilt *setting* from which the loops may be started: the rough alignment
slaves the gimbals to a level case (thesis IV). It checks the technician's own setting of the
table, never a hidden value; a self-alignment starts from any case attitude (a rough azimuth
far from north, an unleveled table) and the nonlinear loops of :mod:`app.sim.dynamics` take
it from there."""

Params = dict[str, Any]
Readings = dict[str, Any]


# -- runs and modes -------------------------------------------------------------------------------


def _end_run(rig: Rig) -> None:
    s = rig.state
    rig.stop_short_term_drift()
    s.aligned_time_s = 0.0
    s.slew_deg = 0.0
    s.ct_null_yaw_rad = None
    s.x_ns = [0.0, 0.0]
    s.x_ew = [0.0, 0.0, 0.0]


def _start_run(rig: Rig, action: str) -> None:
    """Close the loops from caged/manual: rough alignment slaved to the case (thesis IV)."""
    s = rig.state
    if s.platen_tilt_set_deg > MAX_ROUGH_TILT_DEG:
        raise ActionNotAllowed(
            f"{action} needs the platen level for the rough alignment "
            f"(it is tilted {s.platen_tilt_set_deg:g}°): set_table tilt_deg=0 first"
        )
    # The gimbals were slaved to the case: the stable element starts at the case attitude,
    # however far that is from level and north. A real platform does not know its error and
    # does not refuse: from a large one it aligns along the nonlinear dynamics and may end the
    # alignment wrong (app.sim.dynamics, NONLINEAR_AZIMUTH_RAD); the readings show it.
    c = rig.case_dcm()
    yaw, _, _ = zyx_angles(c)
    psi0 = wrap_pi(yaw - s.platen_azimuth_set_deg * DEG_RAD)
    _, pitch, roll = zyx_angles(c @ rot_z(-yaw))
    s.run_index += 1
    rig.start_short_term_drift()
    s.aligned_time_s = 0.0
    s.slew_deg = 0.0
    s.ct_null_yaw_rad = None
    s.x_ns = [0.0, float(roll)]
    s.x_ew = [0.0, float(pitch), float(psi0)]
    s.mode = "align"


def _switch_mode(rig: Rig, mode: str, action: str) -> None:
    s = rig.state
    rig.need_mounted(action)
    if mode in ("manual", "caged"):
        if s.mode != mode:
            _end_run(rig)
        s.mode = mode
    elif mode == "align":
        if s.mode in LOOP_MODES:
            if s.slew_deg != 0.0:
                raise ActionNotAllowed(
                    f"{action}: the platform is slewed {s.slew_deg:g}° for the east gyro "
                    "test: slew_azimuth -90 first"
                )
            s.mode = "align"
        else:
            _start_run(rig, action)
    elif mode == "navigate":
        if s.mode not in LOOP_MODES or s.aligned_time_s <= 0.0:
            raise ActionNotAllowed(f"{action}: navigate needs an aligned platform: run align first")
        s.mode = "navigate"


# -- the platform's ready indication -------------------------------------------------------------


@lru_cache(maxsize=8)
def _ready_after_s(level_tau_s: float, gyrocompass_tau_s: float) -> float:
    return float(math.ceil(alignment_ready_after_s(level_tau_s, gyrocompass_tau_s, READY_FRACTION)))


def alignment_readiness(rig: Rig) -> dict[str, Any]:
    """The platform's own "ready" indication: time in align against the design's settling time.

    ``ready_after_s`` is the alignment time after which the designed transients of the level and
    gyrocompass loops have decayed to :data:`~app.physics.readiness.READY_FRACTION` of the
    rough alignment (:func:`app.physics.readiness.alignment_ready_after_s`, thesis IV, V.D,
    5.65–5.70), rounded up to the second; ``time_in_align_s`` the time this run has spent in
    align (0 outside a run); ``ready`` whether it is at least ``ready_after_s``. It depends only
    on what the platform knows (its clock and its design), never on its true errors.
    """
    s = rig.state
    g = rig.gains  # designed by design_loop_gains: both time constants are set
    after = _ready_after_s(g.level_time_constant_s, g.gyrocompass_time_constant_s)
    t = float(s.aligned_time_s) if s.mode in LOOP_MODES else 0.0
    return {
        "ready": s.mode in LOOP_MODES and t >= after,
        "time_in_align_s": t,
        "ready_after_s": after,
    }


def _hms(seconds: float) -> str:
    """h:mm:ss of a duration, as the clocks on the page show it (e.g. ``1:56:18``)."""
    whole = round(seconds)
    return f"{whole // 3600}:{whole % 3600 // 60:02d}:{whole % 60:02d}"


def _navigate_readings(rig: Rig) -> Readings:
    """Readiness when navigate is entered, with a warning when it is entered early."""
    r = alignment_readiness(rig)
    if not r["ready"]:
        r["warning"] = (
            f"navigating before the platform's ready indication: aligned "
            f"{_hms(r['time_in_align_s'])} of the {_hms(r['ready_after_s'])} its loops need to "
            "settle (at the technician's risk: align longer for a full alignment)"
        )
    return r


@lru_cache(maxsize=256)
def _wander_std_error_deg_per_h(
    sigma_rad_s: float, correlation_time_s: float, run_s: float
) -> float:
    """Spread of a run's slope about the gyro's long-run mean drift (data-sheet process)."""
    var = slope_average_variance(sigma_rad_s, correlation_time_s, run_s)
    return math.sqrt(var) / DEG_PER_H_RAD_S


# -- handlers -------------------------------------------------------------------------------------


def _shelf_list(rig: Rig) -> str:
    on_shelf = [u for u in rig.shelf() if u.serial != rig.state.platform_serial]
    if not on_shelf:
        return "none (the shelf is empty: a supervisor may add a unit)"
    return ", ".join(f"{u.model} {u.serial}" for u in on_shelf)


def mount_platform(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Bolt a unit from the shelf to the adapter plate (a new mounting error) and power it,
    caged (VI.E). Only a unit on the bench's shelf can be mounted (:mod:`app.sim.shelf`)."""
    s = rig.state
    model, serial = p["model"], p["serial"]
    if s.platform_serial is not None:
        if (s.platform_model, s.platform_serial) == (model, serial):
            raise ActionNotAllowed(
                f"{model} {serial} is already mounted on this bench: it is not on the shelf"
            )
        raise ActionNotAllowed(
            f"a platform ({s.platform_model} {s.platform_serial}) is already mounted: "
            "unmount_platform first"
        )
    if rig.shelf_unit(model, serial) is None:
        raise InvalidAction(
            f"mount_platform: serial must be a unit on this bench's shelf; got {model} "
            f"{serial!r}. On the shelf: {_shelf_list(rig)}",
            field="serial",
        )
    rep = rig.table_spec.mounting_repeatability_rad
    s.platform_model = model
    s.platform_serial = serial
    s.mount_error_rad = [float(x) for x in rng.uniform(-rep, rep, 3)]
    rig.settings()
    _end_run(rig)
    s.mode = "caged"
    rig.advance(spec.time_s or 0.0)
    return {"model": model, "serial": serial, "mode": "caged"}


def add_shelf_unit(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Put another unit on the shelf (a supervisor's event; its truth is drawn from the seed
    and serial, its faults at the model's rates)."""
    model, serial = p["model"], p["serial"]
    if rig.shelf_unit(model, serial) is not None:
        raise ActionNotAllowed(f"{model} {serial} is already on this bench's shelf")
    rig.state.shelf_added.append([model, serial])
    rig.advance(spec.time_s or 0.0)
    return {"model": model, "serial": serial, "shelf_units": len(rig.shelf())}


def unmount_platform(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Shut the platform down and remove it (its pot settings stay with the unit)."""
    rig.need_mounted(spec.name)
    s = rig.state
    model, serial = s.platform_model, s.platform_serial
    _end_run(rig)
    s.mode = "unmounted"
    s.platform_model = None
    s.platform_serial = None
    s.mount_error_rad = zeros3()
    rig.advance(spec.time_s or 0.0)
    return {"model": model, "serial": serial, "mode": "unmounted"}


def set_mode(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Switch the platform mode (thesis IV, VI.A)."""
    _switch_mode(rig, p["mode"], spec.name)
    out: Readings = {"mode": rig.state.mode}
    if p["mode"] == "navigate":
        out.update(_navigate_readings(rig))
    rig.advance(spec.time_s or 0.0)
    return out


def navigate(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Switch an aligned platform to navigate (gyrocompass input removed).

    Allowed before the platform's ready indication (at the technician's risk): the readings
    then say ``ready: false`` and carry a ``warning`` (:func:`alignment_readiness`).
    """
    _switch_mode(rig, "navigate", spec.name)
    out: Readings = {"mode": "navigate", **_navigate_readings(rig)}
    rig.advance(spec.time_s or 0.0)
    return out


def align(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Level and gyrocompass for ``duration_s``; the CT is nulled at the end (IV, V)."""
    _switch_mode(rig, "align", spec.name)
    rig.advance(p["duration_s"])
    s = rig.state
    s.ct_null_yaw_rad = rig.gimbal_angles()[0]
    return {
        "mode": "align",
        "duration_s": p["duration_s"],
        "aligned_time_s": s.aligned_time_s,
        "control_transformer_nulled": True,
        **alignment_readiness(rig),
    }


def _turn_pot(
    rig: Rig, knob: list[float], wiper: list[float], i: int, turns: float, backlash: float
) -> tuple[float, bool]:
    rng_turns = rig.spec().pot_range_turns
    target = knob[i] + turns
    new = max(-rng_turns, min(rng_turns, target))
    knob[i] = float(new)
    wiper[i] = float(backlash_update(wiper[i], new, backlash))
    # at_stop: the knob stands at an end stop (a bias or drift beyond the pot's range shows so)
    return float(new), new != target or abs(new) >= rng_turns


def adjust_bias_pot(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Turn an accelerometer bias potentiometer (backlash, stops; VI.A.1)."""
    rig.need_mounted(spec.name)
    st = rig.settings()
    i = ACCEL_AXES.index(p["axis"])
    # Settle the loops with the old setting first, then turn the pot.
    rig.advance(spec.time_s or 0.0)
    knob, at_stop = _turn_pot(
        rig, st.bias_knob, st.bias_wiper, i, p["turns"], rig.spec().bias_pot_backlash_turns
    )
    return {"axis": p["axis"], "turns": p["turns"], "knob_turns": knob, "at_stop": at_stop}


def adjust_drift_pot(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Turn a gyro drift-trim potentiometer (backlash, stops; VI.A.2)."""
    rig.need_mounted(spec.name)
    st = rig.settings()
    i = GYRO_AXES.index(p["gyro"])
    rig.advance(spec.time_s or 0.0)
    knob, at_stop = _turn_pot(
        rig, st.drift_knob, st.drift_wiper, i, p["turns"], rig.spec().drift_pot_backlash_turns
    )
    return {"gyro": p["gyro"], "turns": p["turns"], "knob_turns": knob, "at_stop": at_stop}


def drift_run(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Record a gyro drift run: S1 to gyro bias, strip chart of the test point (VI.A.2).

    The loop under test is opened (Fig 16); the chart samples the test point (an
    accelerometer for a level gyro, the control transformer for the azimuth gyro, Fig 18).
    The drift estimate and its standard error are the least-squares slope of the samples
    converted with the system scale factor (:func:`app.stats.drift.fit_drift`). The gyro's
    short-term drift wanders during the run (exact Gauss–Markov draws over blocks of at most
    :data:`~app.sim.bench.rig.DRIFT_STEP_S`), so the slope is the drift averaged over the
    run with a parabolic weight, not the drift at any one instant.
    """
    rig.need_mounted(spec.name)
    s = rig.state
    if s.mode != "navigate":
        raise ActionNotAllowed(
            "drift_run needs an aligned platform in navigate mode (thesis VI.A.2): "
            "run align, then navigate first"
        )
    gyro = p["gyro"]
    duration = float(p["duration_s"])
    if gyro == "north" and s.slew_deg != 0.0:
        raise ActionNotAllowed(
            "drift_run north needs the platform at its north heading: slew_azimuth -90 first"
        )
    pspec, unit = rig.spec(), rig.unit()
    m = rig.matrices
    errors = rig.errors(short_term=False)
    heading = s.slew_deg * DEG_RAD
    x_ns0, x_ew0 = np.array(s.x_ns), np.array(s.x_ew)
    u_ns, u_ew = world_inputs(rig.true_latitude_deg, errors, heading, float(x_ew0[2]), rig.gains)
    t = STRIP_CHART.sample_times_s(duration)
    dt = float(t[1] - t[0])
    n = t.size
    # The loop under test is opened by S1 (Fig 16); the other keeps navigating.
    if gyro == "azimuth":
        open_ns, open_ew = m.navigate_ns, m.navigate_ew
    elif gyro == "north" or s.slew_deg != 0.0:
        open_ns, open_ew = m.open_ns, m.navigate_ew
    else:
        open_ns, open_ew = m.navigate_ns, m.open_ew
    # The short-term drift wanders during the run: blocks of chart samples (at most
    # DRIFT_STEP_S long), each driven by the process's exact average over the block.
    per_block = max(1, int(DRIFT_STEP_S / dt + 1e-9))
    edges = [*range(0, n - 1, per_block), n - 1]
    counts = np.diff(edges)
    drift = rig.short_term_drift_path(counts * dt, len(counts)).average
    if needs_nonlinear(x_ns0, x_ew0):  # navigating far off (a short alignment): finite angles
        # The nonlinear loops under the run's average short-term drift (held over the run: the
        # small-angle blocks below follow its wander; far off, the finite angles dominate).
        run_drift = tuple(
            float(a + b) for a, b in zip(errors.gyro_drift_rad_s, drift.mean(axis=0), strict=True)
        )
        xs_ns, xs_ew = nonlinear_trajectory(
            open_ns,
            open_ew,
            rig.true_latitude_deg,
            dataclasses.replace(errors, gyro_drift_rad_s=run_drift),
            heading,
            rig.gains,
            x_ns0,
            x_ew0,
            dt,
            n,
        )
    else:
        l_ns, l_ew = drift_input_maps(heading)
        starts = edges[:-1]
        xs_ns = trajectory_piecewise(open_ns, x_ns0, u_ns, drift @ l_ns.T, starts, dt, n)
        xs_ew = trajectory_piecewise(open_ew, x_ew0, u_ew, drift @ l_ew.T, starts, dt, n)
    theta_n, theta_e, psi = xs_ns[:, 1], xs_ew[:, 1], xs_ew[:, 2]
    g = rig.earth.gravity_m_s2
    v_nom = pspec.accel_volts_per_m_s2
    bias = errors.accel_bias_m_s2
    if gyro == "azimuth":
        # Fig 18: CT nulled before gyro bias; its output follows the azimuth gimbal angle.
        k = pspec.control_transformer_v_per_rad
        true_v = k * (psi - psi[0])
        test_point = "control transformer"
        sensitivity = k
    else:
        if gyro == "north":
            axis, a_true = 1, -g * np.sin(theta_n) * np.cos(theta_e)
            sensitivity = -v_nom * g
            test_point = "east accelerometer (N/S loop)"
        elif s.slew_deg == 0.0:
            axis, a_true = 0, g * np.sin(theta_e) * np.cos(theta_n)
            sensitivity = v_nom * g
            test_point = "north accelerometer (E/W loop)"
        else:
            axis, a_true = 0, -g * np.sin(theta_n)
            sensitivity = v_nom * g
            test_point = "north accelerometer, slewed east (world N/S loop)"
        thr = pspec.accel_threshold_m_s2
        a_in = np.round(a_true / thr) * thr
        v_true = v_nom * (1.0 + unit.accel_scale_factor_error[axis])
        true_v = v_true * (a_in + bias[axis])
    volts = true_v + STRIP_CHART.noise_sigma_v * rng.standard_normal(n)
    # The chart gives samples; the drift and its uncertainty come from the stats function.
    fit = fit_drift(t, volts, scale_v_per_rad=sensitivity)
    # What the run's slope cannot resolve: the short-term drift's wander over the run, from
    # the data sheet's process (Table II footnote), not from this unit's hidden truth.
    wander = _wander_std_error_deg_per_h(
        pspec.gyro_short_term_sigma_rad_s[GYRO_AXES.index(gyro)],
        pspec.short_term_drift_correlation_time_s,
        duration,
    )
    # The run ends: S1 back to normal, loops navigating from where the run left them.
    s.x_ns = [float(v) for v in xs_ns[-1]]
    s.x_ew = [float(v) for v in xs_ew[-1]]
    s.sim_time_s += duration
    return {
        "gyro": gyro,
        "duration_s": duration,
        "test_point": test_point,
        "samples": {
            "time_s": [float(v) for v in t],
            "volts": [float(v) for v in volts],
        },
        "slope_v_per_s": fit.slope_v_per_s,
        "slope_std_error_v_per_s": fit.slope_std_error_v_per_s,
        "drift_estimate_deg_per_h": fit.drift_deg_per_h,
        "drift_estimate_std_error_deg_per_h": fit.drift_std_error_deg_per_h,
        "drift_wander_std_error_deg_per_h": wander,
        "scale_v_per_cm": STRIP_CHART.scale_v_per_cm,
        "speed_mm_per_s": STRIP_CHART.speed_mm_per_s,
        "slewed_deg": s.slew_deg,
    }


def slew_azimuth(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Slew the navigating platform ±90° in azimuth (east gyro test, 6.1–6.2)."""
    rig.need_mounted(spec.name)
    s = rig.state
    if s.mode != "navigate":
        raise ActionNotAllowed(
            "slew_azimuth needs the platform navigating (gyrocompass input removed): "
            "run align, then navigate first"
        )
    deg = float(p["degrees"])
    new = s.slew_deg + deg
    if new not in (0.0, 90.0):
        raise ActionNotAllowed(
            f"slew_azimuth {deg:g}: the platform is at {s.slew_deg:g}°; the east gyro test "
            "slews +90 from north and -90 back"
        )
    s.x_ew[2] += deg * DEG_RAD * rig.unit().torquer_scale_factor_error
    s.slew_deg = new
    rig.advance(spec.time_s or 0.0)
    return {"slewed_deg": new}


def read_control_transformer(
    rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator
) -> Readings:
    """Read the azimuth control transformer output with the DVM (VI.A.2.c, Fig 18).

    ``over_range`` is True when the output is beyond the DVM's ±range (the reading then
    shows full scale with the output's sign, not the output).
    """
    rig.need_loops(spec.name)
    s = rig.state
    if s.ct_null_yaw_rad is None:
        raise ActionNotAllowed(
            "read_control_transformer: the CT is nulled at the end of alignment: run align first"
        )
    rig.advance(spec.time_s or 0.0)
    k = rig.spec().control_transformer_v_per_rad
    volts = k * wrap_pi(s.ct_null_yaw_rad - rig.gimbal_angles()[0])
    volts += STRIP_CHART.noise_sigma_v * float(rng.standard_normal())
    shown, over = DVM.read_flagged(volts, rng)
    return {
        "volts": shown,
        "v_per_deg": k * DEG_RAD,
        "over_range": over,
        "range_v": DVM.range_v,
    }


def wait(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Let ``duration_s`` pass with nothing touched: the clock advances, the loops keep running.

    Whatever acts with time keeps acting (an aligning platform keeps aligning and its time in
    align grows; a navigating one drifts); nothing is read or set.
    """
    rig.advance(float(p["duration_s"]))
    s = rig.state
    out: Readings = {"duration_s": float(p["duration_s"]), "mode": s.mode}
    if s.mode in LOOP_MODES:
        out.update(alignment_readiness(rig))
    return out


def gyro_drift_test(rig: Rig, spec: ActionSpec, p: Params, rng: np.random.Generator) -> Readings:
    """Gyro drift test: the drift run with the platform's heading read against the table (VII.A.3).

    "The heading of the inertial platform must be compared to the rotary tilt table to assure
    that a component of earth rate is not identified as gyro drift." The azimuth pickoff is
    read on the site's readout device before and after a :func:`drift_run` (same strip chart,
    same opened loop); with the table's platen rotation they give the platform's heading, from
    which :func:`app.stats.platform_tests.gyro_drift_test` removes the Earth-rate part
    (6.1–6.2) and judges the drift. The platen must be level (its tilt *setting* 0, the
    technician's own; refused otherwise): on a tilted platen the azimuth pickoff is not the
    platen rotation, and the heading worked out from it would be wrong by degrees.
    """
    rig.need_mounted(spec.name)
    s = rig.state
    if s.mode != "navigate":
        raise ActionNotAllowed(
            f"{spec.name} needs an aligned platform in navigate mode (thesis VI.A.2, VII.A.3): "
            "run align, then navigate first"
        )
    if p["gyro"] == "north" and s.slew_deg != 0.0:
        raise ActionNotAllowed(
            f"{spec.name} north needs the platform at its north heading: slew_azimuth -90 first"
        )
    if s.platen_tilt_set_deg != 0.0:
        # The technician's own setting, never a hidden value: the azimuth pickoff is the platen
        # rotation only on a level table (app.stats.platform_tests.gyro_drift_test).
        raise ActionNotAllowed(
            f"{spec.name} compares the platform's heading with a level table (VII.A.3); the "
            f"platen is tilted {s.platen_tilt_set_deg:g}°: set_table tilt_deg=0 first"
        )
    start = synchro_readings(rig, rng)["azimuth_arcmin"]
    out: dict[str, Any] = {
        "table_azimuth_deg": s.platen_azimuth_set_deg,
        "table_tilt_deg": s.platen_tilt_set_deg,
        "azimuth_synchro_start_arcmin": start,
    }
    out.update(drift_run(rig, spec, p, rng))
    out["azimuth_synchro_end_arcmin"] = synchro_readings(rig, rng)["azimuth_arcmin"]
    return out


HANDLERS: Mapping[str, Handler] = {
    "mount_platform": mount_platform,
    "unmount_platform": unmount_platform,
    "add_shelf_unit": add_shelf_unit,
    "set_mode": set_mode,
    "navigate": navigate,
    "align": align,
    "adjust_bias_pot": adjust_bias_pot,
    "adjust_drift_pot": adjust_drift_pot,
    "drift_run": drift_run,
    "slew_azimuth": slew_azimuth,
    "read_control_transformer": read_control_transformer,
    "wait": wait,
    "gyro_drift_test": gyro_drift_test,
}
"""This subsystem's handlers by action name (bound to the specs in :mod:`app.sim.bench.handlers`)."""
