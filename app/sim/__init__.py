"""Simulated equipment: inertial platform, rotary tilt table, instruments and the bench.

Pure Python/numpy/scipy (DESIGN.md §2). The bench is event-sourced: its state is a pure
function of a :class:`BenchConfig` and the ordered actions applied to it; every random draw
comes from a seeded stream (:mod:`app.sim.rng`). The alignment loops are the physics models
of :mod:`app.physics` (:mod:`app.sim.dynamics` adapts them to the bench's modes).
:data:`SIMULATION_VERSION` numbers the rules a stored bench's events were applied under
(:mod:`app.sim.version`); the spec limits are in :mod:`app.sim.limits`.

Examples
--------
>>> bench = Bench.new(BenchConfig(latitude_deg=40.0, seed=7))
>>> bench.apply("read_compass", {}, 1).sim_time_s
60.0
"""

from app.sim.actions import (
    ACTIONS,
    ActionNotAllowed,
    ActionSpec,
    BenchError,
    InvalidAction,
    ParamSpec,
    actions_table,
    validate_params,
)
from app.sim.bench import ActionResult, Bench, BenchConfig
from app.sim.instruments import DEFAULT_READOUT_DEVICE, READOUT_DEVICES, READOUT_LABELS
from app.sim.limits import FACILITY_SPEC, SPEC_LIMITS, TABLE_I, TABLE_II, SpecLimit
from app.sim.platform import PLATFORM_MODELS, PlatformSpec, PlatformUnit, RunErrors
from app.sim.table import PI2_GEOMETRY, TABLE_MODELS, SiteTruth, TableGeometry, TableSpec
from app.sim.version import (
    SIMULATION_VERSION,
    UnsupportedSimulationVersion,
    check_simulation_version,
)

__all__ = [
    "ACTIONS",
    "DEFAULT_READOUT_DEVICE",
    "FACILITY_SPEC",
    "PI2_GEOMETRY",
    "PLATFORM_MODELS",
    "READOUT_DEVICES",
    "READOUT_LABELS",
    "SIMULATION_VERSION",
    "SPEC_LIMITS",
    "TABLE_I",
    "TABLE_II",
    "TABLE_MODELS",
    "ActionNotAllowed",
    "ActionResult",
    "ActionSpec",
    "Bench",
    "BenchConfig",
    "BenchError",
    "InvalidAction",
    "ParamSpec",
    "PlatformSpec",
    "PlatformUnit",
    "RunErrors",
    "SiteTruth",
    "SpecLimit",
    "TableGeometry",
    "TableSpec",
    "UnsupportedSimulationVersion",
    "actions_table",
    "check_simulation_version",
    "validate_params",
]
