"""The simulated bench: a platform on a rotary tilt table with its instruments, event-sourced.

A :class:`Bench` is a pure function of its :class:`BenchConfig` and the ordered actions
applied to it (DESIGN.md §2). It holds no random generator between actions: every draw comes
from :mod:`app.sim.rng` streams keyed by the bench seed and the unit serial, the run number
or the event sequence. Its mutable state is a small JSON-serialisable record
(:meth:`Bench.to_snapshot`); a unit's true errors and the site's truth are redrawn from the
seed when a bench is restored (:meth:`Bench.from_snapshot`).

Simulated time advances only with actions: ``align`` and ``drift_run`` by their duration,
every other action by the fixed time in :data:`app.sim.actions.ACTIONS`. While the loops run
(align, navigate) the platform's errors evolve through every action
(:mod:`app.sim.dynamics`, exact solutions of the physics loop models).

Runs. A *run* starts when the loops are started from caged or manual gimbals (a turn-on, or
"shut down and re-aligned", thesis VI.B) and ends when the platform is caged, put in manual
or unmounted. The short-term random gyro drift of Table II and the turn-on bias change are
drawn per run and are constant within it.

Examples
--------
>>> b = Bench.new(BenchConfig(latitude_deg=40.0, seed=1))
>>> r = b.apply("mount_platform", {"model": "LN-12", "serial": "12-3714"}, 1)
>>> b.public_state()["mode"]
'caged'
>>> r = b.apply("align", {"duration_s": 3600}, 2)
>>> sorted(b.apply("read_synchros", {}, 3).readings)[1:3]
['azimuth_arcmin', 'level_east_west_arcmin']
"""

from __future__ import annotations

import copy
import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from app.physics.earth import PRESETS, earth_model
from app.physics.loops import MAX_LATITUDE_DEG, design_loop_gains, steady_state
from app.physics.units import (
    ARCMIN_RAD,
    ARCSEC_RAD,
    DEG_PER_H_RAD_S,
    DEG_RAD,
    STANDARD_GRAVITY_M_S2,
)
from app.sim.actions import (
    ACTIONS,
    ActionNotAllowed,
    InvalidAction,
    validate_params,
)
from app.sim.dynamics import GyroErrors, LoopMatrices, evolve, trajectory, world_inputs
from app.sim.geometry import rot_x, rot_y, rot_z, wrap_pi, zyx_angles
from app.sim.instruments import (
    COMPASS,
    DVM,
    READOUT_DEVICES,
    SPIRIT_LEVEL,
    STRIP_CHART,
    quantize,
)
from app.sim.platform import (
    ACCEL_AXES,
    GYRO_AXES,
    PICKOFF_CHANNELS,
    PLATFORM_MODELS,
    PlatformUnit,
    RunErrors,
    backlash_update,
    pickoff_error_rad,
)
from app.sim.rng import event_rng, run_rng, site_rng, unit_rng
from app.sim.table import TABLE_MODELS, case_dcm, draw_site, level_dcm, screw_tilt_rad

__all__ = [
    "MAX_ROUGH_AZIMUTH_DEG",
    "MAX_ROUGH_TILT_DEG",
    "SEGMENT_S",
    "SNAPSHOT_VERSION",
    "ActionResult",
    "Bench",
    "BenchConfig",
]

SNAPSHOT_VERSION: int = 1
"""Version of the :meth:`Bench.to_snapshot` format."""
SEGMENT_S: float = 600.0
"""Longest stretch evolved with constant inputs; the ψ²-dependent input of 5.2 is refreshed
between stretches."""
MAX_ROUGH_AZIMUTH_DEG: float = 10.0
"""Largest azimuth error a self-alignment may start from (small-angle loops, thesis IV)."""
MAX_ROUGH_TILT_DEG: float = 1.0
"""Largest case tilt a self-alignment may start from (rough level slaved to the case, IV)."""

_READOUT_DEVICES = tuple(READOUT_DEVICES)
_LOOP_MODES = ("align", "navigate")


@dataclass(frozen=True)
class BenchConfig:
    """Configuration of a bench (fixed for its life; with the actions it defines the state).

    Parameters
    ----------
    latitude_deg : float
        Site latitude as entered (the *set* latitude), degrees; |latitude_deg| ≤ 85. The true
        latitude differs by the site's hidden latitude error (σ 1′).
    seed : int
        Seed of every random draw of the bench.
    readout_device : {"synchro_bridge", "angle_indicator"}
        The site's synchro readout device (thesis VI.C).
    earth_preset : {"wgs84", "bott1971"}
        Earth constants (:mod:`app.physics.earth`).
    table_model : str
        Rotary tilt table model (``"PI-2"``).

    Raises
    ------
    ValueError
        For an impossible configuration.

    Examples
    --------
    >>> BenchConfig(latitude_deg=40.0, seed=3).readout_device
    'synchro_bridge'
    """

    latitude_deg: float
    seed: int
    readout_device: str = "synchro_bridge"
    earth_preset: str = "wgs84"
    table_model: str = "PI-2"

    def __post_init__(self) -> None:
        lat = self.latitude_deg
        if isinstance(lat, bool) or not isinstance(lat, int | float) or not math.isfinite(lat):
            raise ValueError(f"latitude_deg must be a finite number, got {lat!r}")
        if abs(lat) > MAX_LATITUDE_DEG:
            raise ValueError(
                f"latitude_deg must be within [-{MAX_LATITUDE_DEG:g}, {MAX_LATITUDE_DEG:g}], "
                f"got {lat:g}: a platform cannot gyrocompass near the pole"
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise ValueError(f"seed must be an integer, got {self.seed!r}")
        if self.readout_device not in READOUT_DEVICES:
            raise ValueError(
                f"readout_device must be one of {', '.join(map(repr, _READOUT_DEVICES))}, "
                f"got {self.readout_device!r}"
            )
        if self.earth_preset not in PRESETS:
            raise ValueError(
                f"earth_preset must be one of {', '.join(map(repr, PRESETS))}, "
                f"got {self.earth_preset!r}"
            )
        if self.table_model not in TABLE_MODELS:
            raise ValueError(
                f"table_model must be one of {', '.join(map(repr, TABLE_MODELS))}, "
                f"got {self.table_model!r}"
            )


@dataclass(frozen=True)
class ActionResult:
    """What one action returns.

    Parameters
    ----------
    sim_time_s : float
        Bench clock after the action, s.
    readings : dict
        The instrument readings and settings the technician sees (JSON-serialisable).
    """

    sim_time_s: float
    readings: dict[str, Any]


def _zeros3() -> list[float]:
    return [0.0, 0.0, 0.0]


@dataclass
class _UnitSettings:
    """Potentiometer positions of one unit (they stay with the unit when it is unmounted)."""

    bias_knob: list[float] = field(default_factory=_zeros3)
    bias_wiper: list[float] = field(default_factory=_zeros3)
    drift_knob: list[float] = field(default_factory=_zeros3)
    drift_wiper: list[float] = field(default_factory=_zeros3)


@dataclass
class _State:
    """The bench's mutable state (JSON-serialisable; see :meth:`Bench.to_snapshot`)."""

    sim_time_s: float = 0.0
    mode: str = "unmounted"
    platform_model: str | None = None
    platform_serial: str | None = None
    mount_error_rad: list[float] = field(default_factory=_zeros3)
    run_index: int = 0
    aligned_time_s: float = 0.0
    slew_deg: float = 0.0
    x_ns: list[float] = field(default_factory=lambda: [0.0, 0.0])
    x_ew: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    ct_null_yaw_rad: float | None = None
    units: dict[str, _UnitSettings] = field(default_factory=dict)
    platen_azimuth_set_deg: float = 0.0
    platen_azimuth_rad: float = 0.0
    platen_tilt_set_deg: float = 0.0
    platen_tilt_rad: float = 0.0
    barrel_turned_rad: float = 0.0
    barrel_scale_deg: float = 0.0
    screw_turns: list[float] = field(default_factory=_zeros3)
    last_action: str | None = None
    last_sequence: int | None = None
    last_readings: dict[str, Any] = field(default_factory=dict)


def _copy_json(value: Any) -> Any:
    """Copy of a JSON-like value (dicts, lists, scalars); fast for long lists of floats."""
    if isinstance(value, dict):
        return {k: _copy_json(v) for k, v in value.items()}
    if isinstance(value, list):
        if value and all(type(v) is float for v in value[:4]):
            return list(value)
        return [_copy_json(v) for v in value]
    return value


def _copy_state(state: _State) -> _State:
    """Copy of the state for rollback (``last_readings`` is replaced, never mutated)."""
    out = copy.copy(state)
    for name in ("mount_error_rad", "x_ns", "x_ew", "screw_turns"):
        setattr(out, name, list(getattr(state, name)))
    out.units = {
        k: _UnitSettings(
            list(u.bias_knob), list(u.bias_wiper), list(u.drift_knob), list(u.drift_wiper)
        )
        for k, u in state.units.items()
    }
    return out


def _arcmin(x: float) -> float:
    return float(x / ARCMIN_RAD)


def _arcsec(x: float) -> float:
    return float(x / ARCSEC_RAD)


class Bench:
    """A simulated bench (see the module docstring). Build with :meth:`new`.

    Parameters
    ----------
    config : BenchConfig
        The configuration.
    state : _State, optional
        Internal: a restored state.
    """

    def __init__(self, config: BenchConfig, state: _State | None = None) -> None:
        self.config = config
        self.platform_specs = PLATFORM_MODELS
        self.table_spec = TABLE_MODELS[config.table_model]
        self.earth = earth_model(config.earth_preset)
        self.gains = design_loop_gains(self.earth)
        self.site = draw_site(site_rng(config.seed), self.table_spec)
        true_lat = config.latitude_deg - self.site.latitude_error_rad / DEG_RAD
        self.true_latitude_deg = max(-MAX_LATITUDE_DEG, min(MAX_LATITUDE_DEG, true_lat))
        self.matrices = LoopMatrices.build(self.true_latitude_deg, self.gains)
        self.device = READOUT_DEVICES[config.readout_device]
        self._state = state if state is not None else _State()
        self._units: dict[str, PlatformUnit] = {}
        self._runs: dict[tuple[str, int], RunErrors] = {}

    # ----------------------------------------------------------------------------------------
    # construction and persistence
    # ----------------------------------------------------------------------------------------

    @classmethod
    def new(cls, config: BenchConfig) -> Bench:
        """A fresh bench: table installed, nothing mounted, clock at 0.

        Parameters
        ----------
        config : BenchConfig
            The configuration.

        Returns
        -------
        Bench
            The bench.
        """
        return cls(config)

    def to_snapshot(self) -> dict[str, Any]:
        """The mutable state as a JSON-serialisable dict (truth is redrawn from the seed)."""
        return {"version": SNAPSHOT_VERSION, "state": _copy_json(asdict(self._state))}

    @classmethod
    def from_snapshot(cls, config: BenchConfig, snapshot: dict[str, Any]) -> Bench:
        """Restore a bench from :meth:`to_snapshot` output (also after a JSON round trip).

        Parameters
        ----------
        config : BenchConfig
            The bench's configuration (the snapshot does not repeat it).
        snapshot : dict
            A snapshot.

        Returns
        -------
        Bench
            A bench whose future equals the snapshotted bench's.

        Raises
        ------
        ValueError
            For a snapshot of another version or shape.
        """
        if not isinstance(snapshot, dict) or snapshot.get("version") != SNAPSHOT_VERSION:
            raise ValueError(f"unsupported bench snapshot (want version {SNAPSHOT_VERSION})")
        raw = copy.deepcopy(snapshot["state"])
        units = {k: _UnitSettings(**v) for k, v in raw.pop("units", {}).items()}
        try:
            state = _State(**raw, units=units)
        except TypeError as exc:
            raise ValueError(f"malformed bench snapshot: {exc}") from None
        return cls(config, state)

    # ----------------------------------------------------------------------------------------
    # hidden truth helpers
    # ----------------------------------------------------------------------------------------

    @property
    def _key(self) -> str:
        s = self._state
        return f"{s.platform_model}:{s.platform_serial}"

    def _unit(self) -> PlatformUnit:
        key = self._key
        unit = self._units.get(key)
        if unit is None:
            s = self._state
            assert s.platform_model is not None and s.platform_serial is not None
            spec = self.platform_specs[s.platform_model]
            unit = spec.draw(
                unit_rng(self.config.seed, s.platform_model, s.platform_serial),
                s.platform_model,
                s.platform_serial,
            )
            self._units[key] = unit
        return unit

    def _run(self) -> RunErrors:
        s = self._state
        k = (self._key, s.run_index)
        run = self._runs.get(k)
        if run is None:
            assert s.platform_model is not None and s.platform_serial is not None
            spec = self.platform_specs[s.platform_model]
            run = spec.draw_run(
                run_rng(self.config.seed, s.platform_model, s.platform_serial, s.run_index)
            )
            self._runs[k] = run
        return run

    def _settings(self) -> _UnitSettings:
        return self._state.units.setdefault(self._key, _UnitSettings())

    def _spec(self) -> Any:
        model = self._state.platform_model
        assert model is not None
        return self.platform_specs[model]

    def _accel_bias_m_s2(self) -> tuple[float, float, float]:
        unit, run, st, spec = self._unit(), self._run(), self._settings(), self._spec()
        return tuple(
            unit.accel_bias_m_s2[i]
            + run.accel_bias_m_s2[i]
            + unit.bias_pot_gain[i] * spec.bias_pot_m_s2_per_turn * st.bias_wiper[i]
            for i in range(3)
        )

    def _gyro_drift_rad_s(self) -> tuple[float, float, float]:
        unit, run, st, spec = self._unit(), self._run(), self._settings(), self._spec()
        return tuple(
            unit.gyro_fixed_drift_rad_s[i]
            + run.gyro_drift_rad_s[i]
            + unit.drift_pot_gain[i] * spec.drift_pot_rad_s_per_turn * st.drift_wiper[i]
            for i in range(3)
        )

    def _errors(self) -> GyroErrors:
        return GyroErrors(
            accel_bias_m_s2=self._accel_bias_m_s2(),
            gyro_drift_rad_s=self._gyro_drift_rad_s(),
            gyro_misalignment_rad=self._unit().gyro_misalignment_rad,
            latitude_error_rad=self.site.latitude_error_rad,
        )

    def _tilt_rad(self) -> tuple[float, float]:
        sn, se = screw_tilt_rad(self._state.screw_turns, self.table_spec)
        return (
            self.site.base_tilt_north_south_rad + sn,
            self.site.base_tilt_east_west_rad + se,
        )

    def _heading_rad(self) -> float:
        return wrap_pi(self.site.table_heading_rad + self._state.barrel_turned_rad)

    def _case_dcm(self, mounted: bool = True) -> np.ndarray:
        s = self._state
        mount = tuple(s.mount_error_rad) if mounted else (0.0, 0.0, 0.0)
        return case_dcm(
            level_dcm(*self._tilt_rad()),
            self._heading_rad(),
            s.platen_tilt_rad,
            s.platen_azimuth_rad,
            mount,  # type: ignore[arg-type]
        )

    def _se_dcm(self) -> np.ndarray:
        """Stable element → world rotation in align/navigate (world-frame small tilts)."""
        s = self._state
        return rot_x(s.x_ns[1]) @ rot_y(s.x_ew[1]) @ rot_z(s.slew_deg * DEG_RAD + s.x_ew[2])

    # ----------------------------------------------------------------------------------------
    # time
    # ----------------------------------------------------------------------------------------

    def _advance(self, dt_s: float) -> None:
        s = self._state
        if dt_s <= 0:
            return
        if s.mode in _LOOP_MODES:
            m = self.matrices
            ns_model = m.align_ns if s.mode == "align" else m.navigate_ns
            ew_model = m.align_ew if s.mode == "align" else m.navigate_ew
            errors = self._errors()
            remaining = dt_s
            x_ns = np.array(s.x_ns)
            x_ew = np.array(s.x_ew)
            while remaining > 0:
                step = min(SEGMENT_S, remaining)
                u_ns, u_ew = world_inputs(
                    self.true_latitude_deg, errors, s.slew_deg * DEG_RAD, float(x_ew[2]), self.gains
                )
                x_ns = evolve(ns_model, x_ns, u_ns, step)
                x_ew = evolve(ew_model, x_ew, u_ew, step)
                remaining -= step
            s.x_ns = [float(v) for v in x_ns]
            s.x_ew = [float(v) for v in x_ew]
            if s.mode == "align":
                s.aligned_time_s += dt_s
        s.sim_time_s += dt_s

    # ----------------------------------------------------------------------------------------
    # the action entry point
    # ----------------------------------------------------------------------------------------

    def apply(self, action: str, params: dict[str, Any] | None, sequence: int) -> ActionResult:
        """Apply one technician action.

        Parameters
        ----------
        action : str
            Action name (:data:`app.sim.actions.ACTIONS`).
        params : dict
            Its parameters.
        sequence : int
            The event's sequence number: seeds the action's randomness.

        Returns
        -------
        ActionResult
            Clock after the action and the readings.

        Raises
        ------
        InvalidAction
            Unknown action or bad parameter (nothing changes).
        ActionNotAllowed
            The bench is not in the state the action needs (nothing changes).
        """
        p = validate_params(action, params)
        if isinstance(sequence, bool) or not isinstance(sequence, int):
            raise InvalidAction(f"sequence must be an integer, got {sequence!r}")
        saved = _copy_state(self._state)
        try:
            rng = event_rng(self.config.seed, sequence)
            handler = getattr(self, f"_do_{action}")
            readings: dict[str, Any] = handler(p, rng)
            spec = ACTIONS[action]
            if spec.time_s is not None:
                readings.setdefault("action_time_s", spec.time_s)
        except Exception:
            self._state = saved
            raise
        s = self._state
        s.last_action = action
        s.last_sequence = sequence
        s.last_readings = readings
        return ActionResult(sim_time_s=float(s.sim_time_s), readings=_copy_json(readings))

    # ----------------------------------------------------------------------------------------
    # preconditions
    # ----------------------------------------------------------------------------------------

    def _need_mounted(self, action: str) -> None:
        if self._state.platform_serial is None:
            raise ActionNotAllowed(f"{action} needs a platform: mount_platform first")

    def _need_loops(self, action: str) -> None:
        self._need_mounted(action)
        if self._state.mode not in _LOOP_MODES:
            raise ActionNotAllowed(
                f"{action} needs the platform aligning or navigating "
                f"(it is {self._state.mode}): run align first"
            )

    def _end_run(self) -> None:
        s = self._state
        s.aligned_time_s = 0.0
        s.slew_deg = 0.0
        s.ct_null_yaw_rad = None
        s.x_ns = [0.0, 0.0]
        s.x_ew = [0.0, 0.0, 0.0]

    def _start_run(self, action: str) -> None:
        """Close the loops from caged/manual: rough alignment slaved to the case (thesis IV)."""
        s = self._state
        if s.platen_tilt_set_deg > MAX_ROUGH_TILT_DEG:
            raise ActionNotAllowed(
                f"{action} needs the platen level for the rough alignment "
                f"(it is tilted {s.platen_tilt_set_deg:g}°): set_table tilt_deg=0 first"
            )
        c = self._case_dcm()
        yaw, _, _ = zyx_angles(c)
        psi0 = wrap_pi(yaw - s.platen_azimuth_set_deg * DEG_RAD)
        if abs(psi0) > MAX_ROUGH_AZIMUTH_DEG * DEG_RAD:
            raise ActionNotAllowed(
                f"{action}: the rough azimuth alignment (table 0° line assumed north) is "
                f"{abs(psi0) / DEG_RAD:.0f}° off, beyond the ±{MAX_ROUGH_AZIMUTH_DEG:g}° the "
                "small-angle self-alignment handles: read_compass and rotate_barrel toward "
                "north first"
            )
        _, pitch, roll = zyx_angles(c @ rot_z(-yaw))
        if max(abs(pitch), abs(roll)) > MAX_ROUGH_TILT_DEG * DEG_RAD:
            raise ActionNotAllowed(
                f"{action}: the case is tilted more than {MAX_ROUGH_TILT_DEG:g}°: level the "
                "table with the leveling screws first"
            )
        s.run_index += 1
        s.aligned_time_s = 0.0
        s.slew_deg = 0.0
        s.ct_null_yaw_rad = None
        s.x_ns = [0.0, float(roll)]
        s.x_ew = [0.0, float(pitch), float(psi0)]
        s.mode = "align"

    # ----------------------------------------------------------------------------------------
    # platform actions
    # ----------------------------------------------------------------------------------------

    def _do_mount_platform(self, p: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
        s = self._state
        if s.platform_serial is not None:
            raise ActionNotAllowed(
                f"a platform ({s.platform_model} {s.platform_serial}) is already mounted: "
                "unmount_platform first"
            )
        rep = self.table_spec.mounting_repeatability_rad
        s.platform_model = p["model"]
        s.platform_serial = p["serial"]
        s.mount_error_rad = [float(x) for x in rng.uniform(-rep, rep, 3)]
        self._settings()
        self._end_run()
        s.mode = "caged"
        self._advance(ACTIONS["mount_platform"].time_s or 0.0)
        return {"model": p["model"], "serial": p["serial"], "mode": "caged"}

    def _do_unmount_platform(self, p: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
        self._need_mounted("unmount_platform")
        s = self._state
        model, serial = s.platform_model, s.platform_serial
        self._end_run()
        s.mode = "unmounted"
        s.platform_model = None
        s.platform_serial = None
        s.mount_error_rad = _zeros3()
        self._advance(ACTIONS["unmount_platform"].time_s or 0.0)
        return {"model": model, "serial": serial, "mode": "unmounted"}

    def _set_mode(self, mode: str, action: str) -> None:
        s = self._state
        self._need_mounted(action)
        if mode in ("manual", "caged"):
            if s.mode != mode:
                self._end_run()
            s.mode = mode
        elif mode == "align":
            if s.mode in _LOOP_MODES:
                if s.slew_deg != 0.0:
                    raise ActionNotAllowed(
                        f"{action}: the platform is slewed {s.slew_deg:g}° for the east gyro "
                        "test: slew_azimuth -90 first"
                    )
                s.mode = "align"
            else:
                self._start_run(action)
        elif mode == "navigate":
            if s.mode not in _LOOP_MODES or s.aligned_time_s <= 0.0:
                raise ActionNotAllowed(
                    f"{action}: navigate needs an aligned platform: run align first"
                )
            s.mode = "navigate"

    def _do_set_mode(self, p: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
        self._set_mode(p["mode"], "set_mode")
        self._advance(ACTIONS["set_mode"].time_s or 0.0)
        return {"mode": self._state.mode}

    def _do_navigate(self, p: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
        self._set_mode("navigate", "navigate")
        self._advance(ACTIONS["navigate"].time_s or 0.0)
        return {"mode": "navigate"}

    def _do_align(self, p: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
        self._set_mode("align", "align")
        self._advance(p["duration_s"])
        s = self._state
        s.ct_null_yaw_rad = self._gimbal_angles()[0]
        return {
            "mode": "align",
            "duration_s": p["duration_s"],
            "aligned_time_s": s.aligned_time_s,
            "control_transformer_nulled": True,
        }

    # -- accelerometers ------------------------------------------------------------------------

    def _accel_output_v(
        self, axis: int, true_accel_m_s2: float, bias_m_s2: float, rng: np.random.Generator
    ) -> float:
        spec, unit = self._spec(), self._unit()
        thr = spec.accel_threshold_m_s2
        a_in = round(true_accel_m_s2 / thr) * thr
        noise = spec.accel_noise_sigma_m_s2 * float(rng.standard_normal())
        v_per = spec.accel_volts_per_m_s2 * (1.0 + unit.accel_scale_factor_error[axis])
        return v_per * (a_in + bias_m_s2 + noise)

    def _specific_force(self, dcm: np.ndarray) -> np.ndarray:
        """Accelerometer inputs (north, east, vertical-up sense) for a platform rotation."""
        g = self.earth.gravity_m_s2
        f = dcm.T @ np.array([0.0, 0.0, -g])
        return np.array([f[0], f[1], -f[2]])

    def _do_read_accelerometer(self, p: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
        self._need_mounted("read_accelerometer")
        s = self._state
        axis = ACCEL_AXES.index(p["axis"])
        orientation = p.get("orientation", "up")
        self._advance(ACTIONS["read_accelerometer"].time_s or 0.0)
        bias = self._accel_bias_m_s2()
        g = self.earth.gravity_m_s2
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
            dcm = self._case_dcm() if s.mode == "caged" else self._se_dcm()
            a_true = float(self._specific_force(dcm)[axis])
        volts = DVM.read(self._accel_output_v(axis, a_true, bias[axis], rng), rng)
        accel_g = volts / self._spec().accel_volts_per_g
        return {
            "axis": p["axis"],
            "orientation": orientation if s.mode == "manual" else None,
            "mode": s.mode,
            "volts": volts,
            "accel_g": float(accel_g),
        }

    def _turn_pot(
        self, knob: list[float], wiper: list[float], i: int, turns: float, backlash: float
    ) -> tuple[float, bool]:
        rng_turns = self._spec().pot_range_turns
        target = knob[i] + turns
        new = max(-rng_turns, min(rng_turns, target))
        knob[i] = float(new)
        wiper[i] = float(backlash_update(wiper[i], new, backlash))
        return float(new), new != target

    def _do_adjust_bias_pot(self, p: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
        self._need_mounted("adjust_bias_pot")
        st = self._settings()
        i = ACCEL_AXES.index(p["axis"])
        # Settle the loops with the old setting first, then turn the pot.
        self._advance(ACTIONS["adjust_bias_pot"].time_s or 0.0)
        knob, at_stop = self._turn_pot(
            st.bias_knob, st.bias_wiper, i, p["turns"], self._spec().bias_pot_backlash_turns
        )
        return {"axis": p["axis"], "turns": p["turns"], "knob_turns": knob, "at_stop": at_stop}

    def _do_adjust_drift_pot(self, p: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
        self._need_mounted("adjust_drift_pot")
        st = self._settings()
        i = GYRO_AXES.index(p["gyro"])
        self._advance(ACTIONS["adjust_drift_pot"].time_s or 0.0)
        knob, at_stop = self._turn_pot(
            st.drift_knob, st.drift_wiper, i, p["turns"], self._spec().drift_pot_backlash_turns
        )
        return {"gyro": p["gyro"], "turns": p["turns"], "knob_turns": knob, "at_stop": at_stop}

    # -- gyro drift runs -----------------------------------------------------------------------

    def _do_drift_run(self, p: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
        self._need_mounted("drift_run")
        s = self._state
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
        spec, unit = self._spec(), self._unit()
        m = self.matrices
        errors = self._errors()
        heading = s.slew_deg * DEG_RAD
        x_ns0, x_ew0 = np.array(s.x_ns), np.array(s.x_ew)
        u_ns, u_ew = world_inputs(
            self.true_latitude_deg, errors, heading, float(x_ew0[2]), self.gains
        )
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
        xs_ns = trajectory(open_ns, x_ns0, u_ns, dt, n)
        xs_ew = trajectory(open_ew, x_ew0, u_ew, dt, n)
        theta_n, theta_e, psi = xs_ns[:, 1], xs_ew[:, 1], xs_ew[:, 2]
        g = self.earth.gravity_m_s2
        v_nom = spec.accel_volts_per_m_s2
        bias = errors.accel_bias_m_s2
        if gyro == "azimuth":
            # Fig 18: CT nulled before gyro bias; its output follows the azimuth gimbal angle.
            k = spec.control_transformer_v_per_rad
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
            thr = spec.accel_threshold_m_s2
            a_in = np.round(a_true / thr) * thr
            v_true = v_nom * (1.0 + unit.accel_scale_factor_error[axis])
            true_v = v_true * (a_in + bias[axis])
        volts = true_v + STRIP_CHART.noise_sigma_v * rng.standard_normal(n)
        slope, _ = np.polyfit(t, volts, 1)
        estimate_rad_s = float(slope) / sensitivity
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
            "slope_v_per_s": float(slope),
            "drift_estimate_deg_per_h": estimate_rad_s / DEG_PER_H_RAD_S,
            "scale_v_per_cm": STRIP_CHART.scale_v_per_cm,
            "speed_mm_per_s": STRIP_CHART.speed_mm_per_s,
            "slewed_deg": s.slew_deg,
        }

    def _do_slew_azimuth(self, p: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
        self._need_mounted("slew_azimuth")
        s = self._state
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
        s.x_ew[2] += deg * DEG_RAD * self._unit().torquer_scale_factor_error
        s.slew_deg = new
        self._advance(ACTIONS["slew_azimuth"].time_s or 0.0)
        return {"slewed_deg": new}

    # -- synchros ------------------------------------------------------------------------------

    def _gimbal_angles(self) -> tuple[float, float, float]:
        """True gimbal angles (azimuth, level about north, level about east), rad."""
        s = self._state
        if s.mode in _LOOP_MODES:
            rel = self._se_dcm().T @ self._case_dcm()
            yaw, pitch, roll = zyx_angles(rel)
            return yaw, roll, pitch
        return 0.0, 0.0, 0.0

    def _do_read_synchros(self, p: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
        self._need_mounted("read_synchros")
        s = self._state
        if s.mode == "manual":
            raise ActionNotAllowed(
                "read_synchros needs the gimbals caged or stabilised: set_mode caged or align first"
            )
        self._advance(ACTIONS["read_synchros"].time_s or 0.0)
        angles = self._gimbal_angles()
        unit = self._unit()
        dev = self.device
        dev_coeffs = self.site.readout_coefficients_rad[dev.name]
        out: dict[str, Any] = {"mode": s.mode, "readout_device": dev.name}
        for name, angle, coeffs in zip(
            PICKOFF_CHANNELS, angles, unit.pickoff_coefficients_rad, strict=True
        ):
            synchro = angle + pickoff_error_rad(coeffs, angle)
            shown = synchro + pickoff_error_rad(dev_coeffs, synchro)
            shown += dev.noise_sigma_rad * float(rng.standard_normal())
            shown = wrap_pi(shown)
            out[f"{name}_arcmin"] = quantize(_arcmin(shown), dev.resolution_rad / ARCMIN_RAD)
        return out

    def _do_read_control_transformer(
        self, p: dict[str, Any], rng: np.random.Generator
    ) -> dict[str, Any]:
        self._need_loops("read_control_transformer")
        s = self._state
        if s.ct_null_yaw_rad is None:
            raise ActionNotAllowed(
                "read_control_transformer: the CT is nulled at the end of alignment: run align first"
            )
        self._advance(ACTIONS["read_control_transformer"].time_s or 0.0)
        k = self._spec().control_transformer_v_per_rad
        volts = k * wrap_pi(s.ct_null_yaw_rad - self._gimbal_angles()[0])
        volts += STRIP_CHART.noise_sigma_v * float(rng.standard_normal())
        return {"volts": DVM.read(volts, rng), "v_per_deg": k * DEG_RAD}

    # ----------------------------------------------------------------------------------------
    # table actions
    # ----------------------------------------------------------------------------------------

    def _do_set_table(self, p: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
        if "azimuth_deg" not in p and "tilt_deg" not in p:
            raise InvalidAction(
                "set_table: give azimuth_deg (a number in [-360, 360] deg) and/or tilt_deg "
                "(a number in [0, 90] deg)"
            )
        s = self._state
        ts = self.table_spec
        if "azimuth_deg" in p:
            az = float(p["azimuth_deg"]) % 360.0
            err = float(rng.uniform(-ts.azimuth_setting_error_rad, ts.azimuth_setting_error_rad))
            s.platen_azimuth_set_deg = az
            s.platen_azimuth_rad = az * DEG_RAD + err
        if "tilt_deg" in p:
            tilt = float(p["tilt_deg"])
            err = float(rng.uniform(-ts.tilt_setting_error_rad, ts.tilt_setting_error_rad))
            if tilt == 0.0:
                err = 0.0  # the 0° reference stop
            if tilt == 90.0:
                err = min(err, 0.0)
            s.platen_tilt_set_deg = tilt
            s.platen_tilt_rad = tilt * DEG_RAD + err
        self._advance(ACTIONS["set_table"].time_s or 0.0)
        return {"azimuth_deg": s.platen_azimuth_set_deg, "tilt_deg": s.platen_tilt_set_deg}

    def _do_rotate_barrel(self, p: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
        s = self._state
        ts = self.table_spec
        d = float(p["degrees"]) * DEG_RAD
        sigma = math.hypot(ts.barrel_error_fraction * abs(d), ts.barrel_error_floor_rad)
        s.barrel_turned_rad = wrap_pi(
            s.barrel_turned_rad + d + sigma * float(rng.standard_normal())
        )
        s.barrel_scale_deg = quantize(
            (s.barrel_scale_deg + float(p["degrees"])) % 360.0, ts.barrel_scale_resolution_deg
        )
        self._advance(ACTIONS["rotate_barrel"].time_s or 0.0)
        return {"barrel_scale_deg": s.barrel_scale_deg}

    def _do_tap_barrel(self, p: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
        s = self._state
        ts = self.table_spec
        step = float(rng.uniform(ts.tap_min_rad, ts.tap_max_rad))
        s.barrel_turned_rad = wrap_pi(
            s.barrel_turned_rad + (step if p["direction"] == "cw" else -step)
        )
        self._advance(ACTIONS["tap_barrel"].time_s or 0.0)
        return {"direction": p["direction"]}

    def _do_turn_leveling_screw(
        self, p: dict[str, Any], rng: np.random.Generator
    ) -> dict[str, Any]:
        s = self._state
        i = int(p["screw"]) - 1
        lim = self.table_spec.screw_range_turns
        target = s.screw_turns[i] + float(p["turns"])
        s.screw_turns[i] = float(max(-lim, min(lim, target)))
        self._advance(ACTIONS["turn_leveling_screw"].time_s or 0.0)
        return {
            "screw": i + 1,
            "turns": float(p["turns"]),
            "screw_turns": s.screw_turns[i],
            "at_stop": s.screw_turns[i] != target,
        }

    def _do_read_spirit_level(self, p: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
        s = self._state
        if s.platform_serial is not None:
            raise ActionNotAllowed("read_spirit_level needs a clear platen: unmount_platform first")
        if s.platen_tilt_set_deg != 0.0:
            raise ActionNotAllowed(
                "read_spirit_level needs the platen at 0° tilt: set_table tilt_deg=0 first"
            )
        ts = self.table_spec
        az = float(p["azimuth_deg"]) % 360.0
        err = float(rng.uniform(-ts.azimuth_setting_error_rad, ts.azimuth_setting_error_rad))
        s.platen_azimuth_set_deg = az
        s.platen_azimuth_rad = az * DEG_RAD + err
        self._advance(ACTIONS["read_spirit_level"].time_s or 0.0)
        d = self._case_dcm(mounted=False) @ np.array([1.0, 0.0, 0.0])
        rise = math.asin(max(-1.0, min(1.0, -float(d[2]))))
        div, off = SPIRIT_LEVEL.read(rise, self.site.vial_zero_div, rng)
        out: dict[str, Any] = {"azimuth_deg": az, "divisions": div}
        if off is not None:
            out["off_scale"] = off
        return out

    def _do_read_compass(self, p: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
        s = self._state
        self._advance(ACTIONS["read_compass"].time_s or 0.0)
        heading = self._heading_rad() + s.platen_azimuth_rad + self.site.compass_error_rad
        heading += COMPASS.noise_sigma_rad * float(rng.standard_normal())
        shown = quantize((heading / DEG_RAD) % 360.0, COMPASS.resolution_rad / DEG_RAD) % 360.0
        return {"heading_deg": shown}

    # ----------------------------------------------------------------------------------------
    # views
    # ----------------------------------------------------------------------------------------

    def public_state(self) -> dict[str, Any]:
        """What a technician may see (settings, modes, clock, last readings; never truth).

        Returns
        -------
        dict
            JSON-serialisable view.
        """
        s = self._state
        platform = None
        if s.platform_serial is not None:
            st = self._settings()
            platform = {
                "model": s.platform_model,
                "serial": s.platform_serial,
                "mode": s.mode,
                "aligned_time_s": s.aligned_time_s,
                "slewed_deg": s.slew_deg,
                "bias_pot_turns": dict(zip(ACCEL_AXES, st.bias_knob, strict=True)),
                "drift_pot_turns": dict(zip(GYRO_AXES, st.drift_knob, strict=True)),
            }
        return {
            "sim_time_s": s.sim_time_s,
            "latitude_deg": self.config.latitude_deg,
            "readout_device": self.config.readout_device,
            "table_model": self.config.table_model,
            "mode": s.mode,
            "platform": platform,
            "table": {
                "azimuth_deg": s.platen_azimuth_set_deg,
                "tilt_deg": s.platen_tilt_set_deg,
                "barrel_scale_deg": s.barrel_scale_deg,
                "leveling_screw_turns": {str(i + 1): t for i, t in enumerate(s.screw_turns)},
            },
            "last_action": s.last_action,
            "last_sequence": s.last_sequence,
            "last_readings": _copy_json(s.last_readings),
        }

    def truth(self) -> dict[str, Any]:
        """The hidden true values now in effect (supervisor/trainer view, API.md).

        Returns
        -------
        dict
            ``accel_bias_g``, ``gyro_drift_deg_per_h`` (fixed plus the short-term part acting
            now), ``table_azimuth_misalignment_arcmin``, ``table_level_error_arcsec`` and the
            site's and mounted unit's other hidden errors; unit values are None when no
            platform is mounted.
        """
        s = self._state
        tn, te = self._tilt_rad()
        out: dict[str, Any] = {
            "accel_bias_g": dict.fromkeys(ACCEL_AXES),
            "gyro_drift_deg_per_h": dict.fromkeys(GYRO_AXES),
            "table_azimuth_misalignment_arcmin": _arcmin(self._heading_rad()),
            "table_level_error_arcsec": {"north_south": _arcsec(tn), "east_west": _arcsec(te)},
            "true_latitude_deg": self.true_latitude_deg,
            "latitude_error_arcmin": _arcmin(self.site.latitude_error_rad),
            "spirit_level_vial_zero_div": self.site.vial_zero_div,
            "compass_error_deg": self.site.compass_error_rad / DEG_RAD,
            "readout_device_error_arcmin_at_zero": {
                name: _arcmin(pickoff_error_rad(c, 0.0))
                for name, c in self.site.readout_coefficients_rad.items()
            },
            "platen_azimuth_error_arcsec": _arcsec(
                wrap_pi(s.platen_azimuth_rad - s.platen_azimuth_set_deg * DEG_RAD)
            ),
            "platen_tilt_error_arcsec": _arcsec(
                s.platen_tilt_rad - s.platen_tilt_set_deg * DEG_RAD
            ),
            "platform": None,
        }
        if s.platform_serial is None:
            return out
        unit, run = self._unit(), self._run()
        bias = self._accel_bias_m_s2()
        drift = self._gyro_drift_rad_s()
        g_n = STANDARD_GRAVITY_M_S2
        out["accel_bias_g"] = {a: bias[i] / g_n for i, a in enumerate(ACCEL_AXES)}
        out["gyro_drift_deg_per_h"] = {
            a: drift[i] / DEG_PER_H_RAD_S for i, a in enumerate(GYRO_AXES)
        }
        names = (("lambda_a", "lambda_e"), ("lambda_a", "lambda_n"), ("lambda_e", "lambda_n"))
        platform: dict[str, Any] = {
            "model": unit.model,
            "serial": unit.serial,
            "run_index": s.run_index,
            "accel_bias_fixed_g": {
                a: unit.accel_bias_m_s2[i] / g_n for i, a in enumerate(ACCEL_AXES)
            },
            "accel_bias_run_g": {a: run.accel_bias_m_s2[i] / g_n for i, a in enumerate(ACCEL_AXES)},
            "accel_scale_factor_error": dict(
                zip(ACCEL_AXES, unit.accel_scale_factor_error, strict=True)
            ),
            "bias_pot_gain": dict(zip(ACCEL_AXES, unit.bias_pot_gain, strict=True)),
            "gyro_drift_fixed_deg_per_h": {
                a: unit.gyro_fixed_drift_rad_s[i] / DEG_PER_H_RAD_S for i, a in enumerate(GYRO_AXES)
            },
            "gyro_drift_short_term_deg_per_h": {
                a: run.gyro_drift_rad_s[i] / DEG_PER_H_RAD_S for i, a in enumerate(GYRO_AXES)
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
        if s.mode in _LOOP_MODES:
            platform["attitude_error"] = {
                "level_north_south_arcsec": _arcsec(s.x_ns[1]),
                "level_east_west_arcsec": _arcsec(s.x_ew[1]),
                "azimuth_arcmin": _arcmin(s.x_ew[2]),
                "slewed_deg": s.slew_deg,
            }
        if s.slew_deg == 0.0:
            u_ns, u_ew = world_inputs(
                self.true_latitude_deg, self._errors(), 0.0, s.x_ew[2], self.gains
            )
            x_ns = steady_state(self.matrices.align_ns, u_ns)
            x_ew = steady_state(self.matrices.align_ew, u_ew)
            platform["alignment_steady_state"] = {
                "level_north_south_arcsec": _arcsec(float(x_ns[1])),
                "level_east_west_arcsec": _arcsec(float(x_ew[1])),
                "azimuth_arcmin": _arcmin(float(x_ew[2])),
            }
        out["platform"] = platform
        return out
