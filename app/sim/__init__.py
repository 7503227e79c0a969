"""Simulated equipment: inertial platform, rotary tilt table, instruments and the bench.

Pure Python/numpy/scipy (DESIGN.md §2). The bench is event-sourced: its state is a pure
function of a :class:`BenchConfig` and the ordered actions applied to it; every random draw
comes from a seeded stream (:mod:`app.sim.rng`). The alignment loops are the physics models
of :mod:`app.physics` (:mod:`app.sim.dynamics` adapts them to the bench's modes).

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
from app.sim.platform import PLATFORM_MODELS, PlatformSpec, PlatformUnit, RunErrors
from app.sim.table import TABLE_MODELS, SiteTruth, TableSpec

__all__ = [
    "ACTIONS",
    "PLATFORM_MODELS",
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
    "TableSpec",
    "actions_table",
    "validate_params",
]
