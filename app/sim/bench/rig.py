"""The physical bench the handlers act on: configuration, hidden truth, state and time.

A :class:`Rig` joins a :class:`~app.sim.bench.state.BenchConfig`, the site's hidden truth
(redrawn from the seed), the mounted unit's true errors (drawn per serial and run, cached) and
the mutable :class:`~app.sim.bench.state.BenchState`. Its methods answer the questions every
action handler asks (the case attitude, the errors acting now, preconditions) and advance the
bench clock, evolving the alignment loops while they run (:mod:`app.sim.dynamics`).

Examples
--------
>>> from app.sim.bench.state import BenchConfig
>>> rig = Rig(BenchConfig(latitude_deg=40.0, seed=1))
>>> rig.advance(60.0)
>>> rig.state.sim_time_s, rig.state.mode
(60.0, 'unmounted')
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from app.physics.earth import earth_model
from app.physics.loops import MAX_LATITUDE_DEG, design_loop_gains
from app.physics.units import DEG_RAD
from app.sim.actions import ActionNotAllowed
from app.sim.bench.state import BenchConfig, BenchState, UnitSettings
from app.sim.dynamics import (
    GyroErrors,
    LoopMatrices,
    drift_input_maps,
    evolve_piecewise,
    needs_nonlinear,
    nonlinear_evolve,
    world_inputs,
)
from app.sim.geometry import rot_x, rot_y, rot_z, wrap_pi, zyx_angles
from app.sim.instruments import READOUT_DEVICES
from app.sim.platform import PLATFORM_MODELS, PlatformSpec, PlatformUnit, RunErrors
from app.sim.rng import drift_rng, run_rng, site_rng, unit_rng
from app.sim.shelf import ShelfUnit, initial_shelf
from app.sim.table import TABLE_MODELS, case_dcm, draw_site, level_dcm, screw_tilt_rad
from app.stats.gauss_markov import GaussMarkovStep, gauss_markov_step

__all__ = ["DRIFT_STEP_S", "LOOP_MODES", "SEGMENT_S", "Rig"]

SEGMENT_S: float = 600.0
"""Longest stretch evolved with the same Earth-rate inputs; the ψ²-dependent input of 5.2 is
refreshed between stretches."""
DRIFT_STEP_S: float = 60.0
"""Longest sub-step over which the short-term drift is held at its (exact) sub-step average
for the loops: small against the process's correlation time (≈ 9.6 min) and against the
gyrocompass loop's 900 s time constant (the level loops, τ = 10 s, follow each sub-step's
average; the integrated drift is exact at every sub-step end)."""
LOOP_MODES: tuple[str, ...] = ("align", "navigate")
"""Modes in which the alignment loops run (the stable element is not caged to the case)."""


class Rig:
    """A bench's hardware, truth and state (see the module docstring).

    Parameters
    ----------
    config : BenchConfig
        The configuration.
    state : BenchState, optional
        A restored state (default: a fresh bench, nothing mounted, clock at 0).
    """

    def __init__(self, config: BenchConfig, state: BenchState | None = None) -> None:
        self.config = config
        self.table_spec = TABLE_MODELS[config.table_model]
        self.earth = earth_model(config.earth_preset)
        self.gains = design_loop_gains(self.earth)
        self.site = draw_site(site_rng(config.seed), self.table_spec)
        true_lat = config.latitude_deg - self.site.latitude_error_rad / DEG_RAD
        self.true_latitude_deg = max(-MAX_LATITUDE_DEG, min(MAX_LATITUDE_DEG, true_lat))
        self.matrices = LoopMatrices.build(self.true_latitude_deg, self.gains)
        self.device = READOUT_DEVICES[config.readout_device]
        self.state = state if state is not None else BenchState()
        self._units: dict[str, PlatformUnit] = {}
        self._runs: dict[tuple[str, int], RunErrors] = {}
        self._stock: tuple[ShelfUnit, ...] | None = None

    # -- the mounted unit ------------------------------------------------------------------------

    @property
    def key(self) -> str:
        """``"model:serial"`` of the mounted unit (keys its pot settings)."""
        s = self.state
        return f"{s.platform_model}:{s.platform_serial}"

    def unit(self) -> PlatformUnit:
        """The mounted unit's fixed true errors (drawn from the seed and serial)."""
        s = self.state
        assert s.platform_model is not None and s.platform_serial is not None
        return self.unit_of(s.platform_model, s.platform_serial)

    def unit_of(self, model: str, serial: str) -> PlatformUnit:
        """A shelf unit's fixed true errors and faults (drawn from the seed and serial; a
        stock unit of a ``shelf_one_of_each_fault`` bench with its guaranteed fault)."""
        key = f"{model}:{serial}"
        unit = self._units.get(key)
        if unit is None:
            entry = self.shelf_unit(model, serial)
            unit = PLATFORM_MODELS[model].draw(
                unit_rng(self.config.seed, model, serial),
                model,
                serial,
                faults=entry.faults if entry is not None else None,
            )
            self._units[key] = unit
        return unit

    # -- the shelf -------------------------------------------------------------------------------

    def shelf(self) -> tuple[ShelfUnit, ...]:
        """The units on hand: the stock drawn from the configuration, then those added."""
        if self._stock is None:
            c = self.config
            self._stock = initial_shelf(
                c.seed, c.shelf_size, one_of_each_fault=c.shelf_one_of_each_fault
            )
        added = tuple(ShelfUnit(m, sn, "added") for m, sn in self.state.shelf_added)
        return self._stock + added

    def shelf_unit(self, model: str, serial: str) -> ShelfUnit | None:
        """The shelf entry of a unit, or None when it is not on this bench's shelf."""
        return next((u for u in self.shelf() if u.model == model and u.serial == serial), None)

    def run(self) -> RunErrors:
        """The random parts of the mounted unit's current power-on run."""
        s = self.state
        k = (self.key, s.run_index)
        run = self._runs.get(k)
        if run is None:
            assert s.platform_model is not None and s.platform_serial is not None
            run = self.spec().draw_run(
                run_rng(self.config.seed, s.platform_model, s.platform_serial, s.run_index),
                self.unit(),
            )
            self._runs[k] = run
        return run

    def settings(self) -> UnitSettings:
        """The mounted unit's potentiometer settings (created centred on first mount)."""
        return self.state.units.setdefault(self.key, UnitSettings())

    def spec(self) -> PlatformSpec:
        """The mounted unit's model spec sheet."""
        model = self.state.platform_model
        assert model is not None
        return PLATFORM_MODELS[model]

    def accel_bias_m_s2(self) -> tuple[float, float, float]:
        """Accelerometer biases acting now (fixed + run + bias pots), m/s²."""
        unit, run, st, spec = self.unit(), self.run(), self.settings(), self.spec()
        b = [
            unit.accel_bias_m_s2[i]
            + run.accel_bias_m_s2[i]
            + spec.bias_pot_sense[i]
            * unit.bias_pot_gain[i]
            * spec.bias_pot_m_s2_per_turn
            * st.bias_wiper[i]
            for i in range(3)
        ]
        return b[0], b[1], b[2]

    def gyro_drift_rad_s(self, short_term: bool = True) -> tuple[float, float, float]:
        """Gyro drifts acting now (fixed + drift-trim pots + the short-term process), rad/s.

        ``short_term=False`` leaves the short-term process out (the loops add it per
        sub-step, :meth:`advance`).
        """
        unit, st, spec = self.unit(), self.settings(), self.spec()
        m = self.state.short_term_drift_rad_s if short_term else (0.0, 0.0, 0.0)
        d = [
            unit.gyro_fixed_drift_rad_s[i]
            + spec.drift_pot_sense[i]
            * unit.drift_pot_gain[i]
            * spec.drift_pot_rad_s_per_turn
            * st.drift_wiper[i]
            + m[i]
            for i in range(3)
        ]
        return d[0], d[1], d[2]

    def errors(self, short_term: bool = True) -> GyroErrors:
        """The error sources driving the loops now (see :meth:`gyro_drift_rad_s`)."""
        return GyroErrors(
            accel_bias_m_s2=self.accel_bias_m_s2(),
            gyro_drift_rad_s=self.gyro_drift_rad_s(short_term),
            gyro_misalignment_rad=self.unit().gyro_misalignment_rad,
            latitude_error_rad=self.site.latitude_error_rad,
        )

    # -- geometry ----------------------------------------------------------------------------------

    def tilt_rad(self) -> tuple[float, float]:
        """True leveling-plate tilt (θ_N, θ_E): installation plus the screws, rad."""
        sn, se = screw_tilt_rad(self.state.screw_rise_turns, self.table_spec)
        return (
            self.site.base_tilt_north_south_rad + sn,
            self.site.base_tilt_east_west_rad + se,
        )

    def heading_rad(self) -> float:
        """True heading of the table's 0° line east of north (the azimuth misalignment), rad."""
        return wrap_pi(self.site.table_heading_rad + self.state.barrel_turned_rad)

    def case_dcm(self, mounted: bool = True) -> np.ndarray:
        """Case → world rotation (with the mounting error unless ``mounted`` is False)."""
        s = self.state
        mount = (
            (s.mount_error_rad[0], s.mount_error_rad[1], s.mount_error_rad[2])
            if mounted
            else (0.0, 0.0, 0.0)
        )
        return case_dcm(
            level_dcm(*self.tilt_rad()),
            self.heading_rad(),
            s.platen_tilt_rad,
            s.platen_azimuth_rad,
            mount,
        )

    def se_dcm(self) -> np.ndarray:
        """Stable element → world rotation in align/navigate (world-frame small tilts)."""
        s = self.state
        return rot_x(s.x_ns[1]) @ rot_y(s.x_ew[1]) @ rot_z(s.slew_deg * DEG_RAD + s.x_ew[2])

    def gimbal_angles(self) -> tuple[float, float, float]:
        """True gimbal angles (azimuth, level about north, level about east), rad."""
        if self.state.mode in LOOP_MODES:
            rel = self.se_dcm().T @ self.case_dcm()
            yaw, pitch, roll = zyx_angles(rel)
            return yaw, roll, pitch
        return 0.0, 0.0, 0.0

    # -- time ----------------------------------------------------------------------------------

    def start_short_term_drift(self) -> None:
        """Start the run's short-term drift process at turn-on (stationary draw, Table II)."""
        s = self.state
        s.short_term_drift_rad_s = [float(x) for x in self.run().gyro_drift_rad_s]
        s.drift_draws = 0

    def stop_short_term_drift(self) -> None:
        """The run ends: the short-term drift process stops (it restarts at the next run)."""
        self.state.short_term_drift_rad_s = [0.0, 0.0, 0.0]
        self.state.drift_draws = 0

    def short_term_drift_path(self, steps_s: float | np.ndarray, count: int) -> GaussMarkovStep:
        """Advance the short-term drift process over ``count`` consecutive sub-steps (exact).

        ``steps_s`` is one sub-step length or one per sub-step. Updates the state to the last
        sub-step's end and returns each sub-step's exact average (what the loops integrate)
        and end value, shape (count, 3), rad/s.
        """
        s = self.state
        unit = self.unit()
        assert s.platform_model is not None and s.platform_serial is not None
        rng = drift_rng(
            self.config.seed, s.platform_model, s.platform_serial, s.run_index, s.drift_draws
        )
        s.drift_draws += 1
        path = gauss_markov_step(
            s.short_term_drift_rad_s,
            unit.short_term_drift_sigma_rad_s,
            self.spec().short_term_drift_correlation_time_s,
            steps_s,
            rng.standard_normal((count, 3, 2)),
        )
        if count:
            s.short_term_drift_rad_s = [float(x) for x in path.end[-1]]
        return path

    def advance(self, dt_s: float) -> None:
        """Advance the clock by ``dt_s``; the loops evolve while they run (exact solutions).

        While the loops run, the short-term drift process advances in sub-steps of at most
        :data:`DRIFT_STEP_S` (exact Gauss–Markov draws) and the loops see each sub-step's
        exact average drift, held over the sub-step (:func:`app.sim.dynamics.evolve_piecewise`).
        Beyond the small-angle thresholds of :mod:`app.sim.dynamics` (e.g. a rough alignment 25°
        off) the nonlinear loops are integrated instead, segment by segment, until the angles
        are back within them.
        """
        s = self.state
        if dt_s <= 0:
            return
        if s.mode in LOOP_MODES:
            m = self.matrices
            ns_model = m.align_ns if s.mode == "align" else m.navigate_ns
            ew_model = m.align_ew if s.mode == "align" else m.navigate_ew
            n = max(1, math.ceil(dt_s / DRIFT_STEP_S - 1e-9))
            h = dt_s / n
            drift = self.short_term_drift_path(h, n).average
            heading = s.slew_deg * DEG_RAD
            l_ns, l_ew = drift_input_maps(heading)
            du_ns, du_ew = drift @ l_ns.T, drift @ l_ew.T
            errors = self.errors(short_term=False)
            per_segment = max(1, int(SEGMENT_S / h + 1e-9))
            x_ns = np.array(s.x_ns)
            x_ew = np.array(s.x_ew)
            k = 0
            while k < n:
                j = min(n, k + per_segment)
                if needs_nonlinear(x_ns, x_ew):  # finite angles (dynamics.NONLINEAR_AZIMUTH_RAD)
                    # The nonlinear loops, sub-step by sub-step, each with its average drift.
                    base = np.asarray(errors.gyro_drift_rad_s, dtype=np.float64)
                    for i in range(k, j):
                        x_ns, x_ew = nonlinear_evolve(
                            ns_model,
                            ew_model,
                            self.true_latitude_deg,
                            dataclasses.replace(
                                errors, gyro_drift_rad_s=tuple(float(v) for v in base + drift[i])
                            ),
                            heading,
                            self.gains,
                            x_ns,
                            x_ew,
                            h,
                        )
                    k = j
                    continue
                u_ns, u_ew = world_inputs(
                    self.true_latitude_deg, errors, heading, float(x_ew[2]), self.gains
                )
                x_ns = evolve_piecewise(ns_model, x_ns, u_ns + du_ns[k:j], h)
                x_ew = evolve_piecewise(ew_model, x_ew, u_ew + du_ew[k:j], h)
                k = j
            s.x_ns = [float(v) for v in x_ns]
            s.x_ew = [float(v) for v in x_ew]
            if s.mode == "align":
                s.aligned_time_s += dt_s
        s.sim_time_s += dt_s

    # -- preconditions -------------------------------------------------------------------------

    def need_mounted(self, action: str) -> None:
        """Raise :class:`ActionNotAllowed` unless a platform is mounted."""
        if self.state.platform_serial is None:
            raise ActionNotAllowed(f"{action} needs a platform: mount_platform first")

    def need_loops(self, action: str) -> None:
        """Raise :class:`ActionNotAllowed` unless the platform is aligning or navigating."""
        self.need_mounted(action)
        if self.state.mode not in LOOP_MODES:
            raise ActionNotAllowed(
                f"{action} needs the platform aligning or navigating "
                f"(it is {self.state.mode}): run align first"
            )
