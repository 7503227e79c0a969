"""The bench's configuration, its mutable state record and the snapshot format.

:class:`BenchConfig` is fixed for a bench's life; :class:`BenchState` is everything the
actions change, a small JSON-serialisable record (:func:`state_to_snapshot`,
:func:`state_from_snapshot`). Hidden truth is never stored: it is redrawn from the seed.

Examples
--------
>>> snap = state_to_snapshot(BenchState(sim_time_s=60.0))
>>> snap["version"], state_from_snapshot(snap).sim_time_s
(1, 60.0)
"""

from __future__ import annotations

import copy
import math
from dataclasses import asdict, dataclass, field
from typing import Any

from app.physics.earth import PRESETS
from app.physics.loops import MAX_LATITUDE_DEG
from app.sim.faults import FAULT_KINDS
from app.sim.instruments import DEFAULT_READOUT_DEVICE, READOUT_DEVICES
from app.sim.shelf import DEFAULT_SHELF_SIZE, MAX_SHELF_SIZE
from app.sim.table import TABLE_MODELS

__all__ = [
    "SNAPSHOT_VERSION",
    "ActionResult",
    "BenchConfig",
    "BenchState",
    "UnitSettings",
    "copy_json",
    "copy_state",
    "state_from_snapshot",
    "state_to_snapshot",
    "zeros3",
]

SNAPSHOT_VERSION: int = 1
"""Version of the snapshot format (:func:`state_to_snapshot`)."""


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
    shelf_size : int
        Units on the bench's shelf when it is created (:mod:`app.sim.shelf`).
    shelf_one_of_each_fault : bool
        Give one distinct stock unit each fault kind (the demo bench; :mod:`app.sim.shelf`).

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
    readout_device: str = DEFAULT_READOUT_DEVICE
    earth_preset: str = "wgs84"
    table_model: str = "PI-2"
    shelf_size: int = DEFAULT_SHELF_SIZE
    shelf_one_of_each_fault: bool = False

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
                f"readout_device must be one of {', '.join(map(repr, READOUT_DEVICES))}, "
                f"got {self.readout_device!r}"
            )
        if self.earth_preset not in PRESETS:
            raise ValueError(
                f"earth_preset must be one of {', '.join(map(repr, PRESETS))}, "
                f"got {self.earth_preset!r}"
            )
        size = self.shelf_size
        if isinstance(size, bool) or not isinstance(size, int) or not 0 <= size <= MAX_SHELF_SIZE:
            raise ValueError(
                f"shelf_size must be an integer in [0, {MAX_SHELF_SIZE}], got {size!r}"
            )
        if not isinstance(self.shelf_one_of_each_fault, bool):
            raise ValueError("shelf_one_of_each_fault must be true or false")
        if self.shelf_one_of_each_fault and size < len(FAULT_KINDS):
            raise ValueError(
                f"shelf_size must be at least {len(FAULT_KINDS)} (one unit per fault kind) "
                f"with shelf_one_of_each_fault, got {size}"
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


def zeros3() -> list[float]:
    """A fresh ``[0.0, 0.0, 0.0]``."""
    return [0.0, 0.0, 0.0]


@dataclass
class UnitSettings:
    """Potentiometer positions of one unit (they stay with the unit when it is unmounted).

    Parameters
    ----------
    bias_knob, bias_wiper : list of float
        Knob and wiper positions of the (north, east, vertical) accelerometer bias pots, turns.
    drift_knob, drift_wiper : list of float
        Knob and wiper positions of the (north, east, azimuth) gyro drift-trim pots, turns.
    """

    bias_knob: list[float] = field(default_factory=zeros3)
    bias_wiper: list[float] = field(default_factory=zeros3)
    drift_knob: list[float] = field(default_factory=zeros3)
    drift_wiper: list[float] = field(default_factory=zeros3)


@dataclass
class BenchState:
    """The bench's mutable state (JSON-serialisable; see :func:`state_to_snapshot`).

    Parameters
    ----------
    sim_time_s : float
        Bench clock, s.
    mode : str
        ``"unmounted"``, ``"manual"``, ``"caged"``, ``"align"`` or ``"navigate"``.
    platform_model, platform_serial : str or None
        The mounted unit.
    mount_error_rad : list of float
        Mounting rotation drawn at the mount (about case down, east, north), rad.
    run_index : int
        Number of the power-on run of the mounted unit.
    aligned_time_s : float
        Time spent aligning in this run, s.
    short_term_drift_rad_s : list of float
        The run's short-term drift process now (north, east, azimuth gyros), rad/s; zero
        outside a run.
    drift_draws : int
        Advances of the process so far in this run (numbers its random stream).
    slew_deg : float
        Azimuth slew of the stable element (0 or 90), degrees.
    x_ns, x_ew : list of float
        Loop states (N/S: velocity, θ_N; E/W: velocity, θ_E, ψ), SI and rad.
    ct_null_yaw_rad : float or None
        Azimuth gimbal angle at which the control transformer was nulled, rad.
    units : dict
        :class:`UnitSettings` per ``"model:serial"``.
    platen_azimuth_set_deg, platen_tilt_set_deg : float
        Platen rotation and tilt as set, degrees.
    platen_azimuth_rad, platen_tilt_rad : float
        True platen rotation and tilt, rad.
    barrel_turned_rad : float
        True barrel rotation since installation, rad.
    barrel_scale_deg : float
        Barrel rotation ring reading, degrees.
    screw_turns : list of float
        Leveling-screw knob counts (the turns given, summed, within the stops), turns.
    screw_rise_turns : list of float
        Leveling-screw rises since installation (what tilts the plate: the knob counts less
        the play taken up, :func:`app.sim.table.screw_rise_turns`), turns.
    shelf_added : list of list of str
        ``[model, serial]`` of each unit a supervisor added to the shelf, in order.
    last_action, last_sequence, last_readings
        The last action applied and what it returned.
    """

    sim_time_s: float = 0.0
    mode: str = "unmounted"
    platform_model: str | None = None
    platform_serial: str | None = None
    mount_error_rad: list[float] = field(default_factory=zeros3)
    run_index: int = 0
    aligned_time_s: float = 0.0
    short_term_drift_rad_s: list[float] = field(default_factory=zeros3)
    drift_draws: int = 0
    slew_deg: float = 0.0
    x_ns: list[float] = field(default_factory=lambda: [0.0, 0.0])
    x_ew: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    ct_null_yaw_rad: float | None = None
    units: dict[str, UnitSettings] = field(default_factory=dict)
    platen_azimuth_set_deg: float = 0.0
    platen_azimuth_rad: float = 0.0
    platen_tilt_set_deg: float = 0.0
    platen_tilt_rad: float = 0.0
    barrel_turned_rad: float = 0.0
    barrel_scale_deg: float = 0.0
    screw_turns: list[float] = field(default_factory=zeros3)
    screw_rise_turns: list[float] = field(default_factory=zeros3)
    shelf_added: list[list[str]] = field(default_factory=list)
    last_action: str | None = None
    last_sequence: int | None = None
    last_readings: dict[str, Any] = field(default_factory=dict)


def copy_json(value: Any) -> Any:
    """Copy of a JSON-like value (dicts, lists, scalars); fast for long lists of floats."""
    if isinstance(value, dict):
        return {k: copy_json(v) for k, v in value.items()}
    if isinstance(value, list):
        if value and all(type(v) is float for v in value[:4]):
            return list(value)
        return [copy_json(v) for v in value]
    return value


def copy_state(state: BenchState) -> BenchState:
    """Copy of the state for rollback (``last_readings`` is replaced, never mutated)."""
    out = copy.copy(state)
    for name in (
        "mount_error_rad",
        "x_ns",
        "x_ew",
        "screw_turns",
        "screw_rise_turns",
        "short_term_drift_rad_s",
    ):
        setattr(out, name, list(getattr(state, name)))
    out.shelf_added = [list(x) for x in state.shelf_added]
    out.units = {
        k: UnitSettings(
            list(u.bias_knob), list(u.bias_wiper), list(u.drift_knob), list(u.drift_wiper)
        )
        for k, u in state.units.items()
    }
    return out


def state_to_snapshot(state: BenchState) -> dict[str, Any]:
    """The state as a JSON-serialisable snapshot ``{"version": ..., "state": {...}}``."""
    return {"version": SNAPSHOT_VERSION, "state": copy_json(asdict(state))}


def state_from_snapshot(snapshot: dict[str, Any]) -> BenchState:
    """The state of a :func:`state_to_snapshot` output (also after a JSON round trip).

    Parameters
    ----------
    snapshot : dict
        A snapshot.

    Returns
    -------
    BenchState
        The state.

    Raises
    ------
    ValueError
        For a snapshot of another version or shape.
    """
    if not isinstance(snapshot, dict) or snapshot.get("version") != SNAPSHOT_VERSION:
        raise ValueError(f"unsupported bench snapshot (want version {SNAPSHOT_VERSION})")
    raw = copy.deepcopy(snapshot["state"])
    units = {k: UnitSettings(**v) for k, v in raw.pop("units", {}).items()}
    try:
        return BenchState(**raw, units=units)
    except TypeError as exc:
        raise ValueError(f"malformed bench snapshot: {exc}") from None
