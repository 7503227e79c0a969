"""Regenerate the stored fixture bench: ``python -m tests.sim.make_fixture``.

The fixture (``tests/sim/fixtures/replay_bench.json``) is a stored bench: its configuration
and seed, a realistic session of actions touching every subsystem (spirit-level reversal and
leveling, a leveling-screw reversal and a turn below the screw's resolution, compass and
barrel, bias nulling, tilted reading, alignment, waits while aligning and navigating, drift
runs with the east-gyro slew, control transformer, synchros, the acceptance tests of VII.A, a
re-alignment from 25° off on the nonlinear loops, unmount), the simulation version it was made
with and the SHA-256 of the canonical JSON of every reading. ``tests/sim/test_fixture.py``
replays the stored actions and fails when the readings change while
:data:`app.sim.SIMULATION_VERSION` has not: bump the version, then run this script.

The session is built adaptively (the technician's turns follow the readings), then stored as
plain events: the test replays the stored events, never this script's logic.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path
from typing import Any

from app.physics.units import STANDARD_GRAVITY_M_S2
from app.sim import SIMULATION_VERSION, Bench, BenchConfig
from app.sim.platform import PLATFORM_MODELS

__all__ = ["FIXTURE", "build_fixture", "canonical_json", "replay", "sha256"]

FIXTURE = Path(__file__).with_name("fixtures") / "replay_bench.json"
CONFIG = BenchConfig(latitude_deg=38.9, seed=1971, readout_device="synchro_bridge")
#: The first unit on the fixture bench's shelf, and the unit a supervisor adds to it.
SERIAL = str(Bench.new(CONFIG).shelf()[0]["serial"])
ADDED_SERIAL = "12-3714"


def canonical_json(value: Any) -> str:
    """The one JSON text of a value: sorted keys, no spaces, UTF-8, no NaN."""
    return json.dumps(
        value, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False
    )


def sha256(value: Any) -> str:
    """SHA-256 (hex) of the canonical JSON of ``value``."""
    return hashlib.sha256(canonical_json(value).encode("utf-8")).hexdigest()


def replay(config: dict[str, Any], events: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Replay stored events on a new bench; one record per event with its readings."""
    bench = Bench.new(BenchConfig(**config))
    out = []
    for e in events:
        r = bench.apply(e["action"], e["params"], e["sequence"])
        out.append(
            {
                "sequence": e["sequence"],
                "action": e["action"],
                "sim_time_s": r.sim_time_s,
                "readings": r.readings,
            }
        )
    return out


class _Session:
    def __init__(self) -> None:
        self.bench = Bench.new(CONFIG)
        self.events: list[dict[str, Any]] = []

    def __call__(self, action: str, **params: Any) -> dict[str, Any]:
        sequence = len(self.events) + 1
        # what storage keeps: the params as sent, after a JSON round trip
        params = json.loads(json.dumps(params))
        self.events.append({"sequence": sequence, "action": action, "params": params})
        return self.bench.apply(action, params, sequence).readings


def _session() -> list[dict[str, Any]]:
    d = _Session()
    # A supervisor puts the thesis's unit on the shelf (the one added unit).
    d("add_shelf_unit", model="LN-12", serial=ADDED_SERIAL)
    # Level the plate by spirit-level reversal (VII.A.2), platen clear.
    r = {az: d("read_spirit_level", azimuth_deg=az)["divisions"] for az in (0, 180, 90, 270)}
    arcsec_per_div = 5.0
    rise_0 = (r[0] - r[180]) / 2 * arcsec_per_div  # toward the 0° line, arcsec
    rise_90 = (r[90] - r[270]) / 2 * arcsec_per_div
    arcsec_per_turn = 8.2 * 60
    d("turn_leveling_screw", screw=1, turns=round(-rise_0 / arcsec_per_turn, 3))
    d("turn_leveling_screw", screw="b", turns=round(-rise_90 / arcsec_per_turn / 1.15, 3))
    d("read_spirit_level", azimuth_deg=0)
    # Screw 3 up and back down (the reversal takes up the backlash), then a turn finer than
    # the screw's resolution (does nothing).
    d("turn_leveling_screw", screw=3, turns=0.25)
    d("turn_leveling_screw", screw=3, turns=-0.25)
    d("turn_leveling_screw", screw=3, turns=0.002)
    d("read_spirit_level", azimuth_deg=0)
    # Rough azimuth by compass (IV), then a tap.
    heading = d("read_compass")["heading_deg"]
    d("rotate_barrel", degrees=round(-((heading + 180.0) % 360.0 - 180.0), 1))
    d("tap_barrel", direction="cw")
    # Mount, null the north accelerometer's bias by reversal (VI.A.1).
    d("mount_platform", model="LN-12", serial=SERIAL)
    d("set_mode", mode="manual")
    up = d("read_accelerometer", axis="north", orientation="up")["accel_g"]
    down = d("read_accelerometer", axis="north", orientation="down")["accel_g"]
    d("adjust_bias_pot", axis="north", turns=round(-((up + down) / 2) / 1e-5, 3))
    d("read_accelerometer", axis="vertical")
    # Caged: the tilted-table accelerometer check (VII.A.2), back to level.
    d("set_mode", mode="caged")
    d("set_table", tilt_deg=30, azimuth_deg=90)
    d("read_accelerometer", axis="north")
    # The accelerometer scale factor test at opposite senses (VII.A.2).
    d("accel_scale_factor_test", tilt_deg=30, azimuth_deg=0)
    d("accel_scale_factor_test", tilt_deg=30, azimuth_deg=180)
    d("set_table", tilt_deg=0, azimuth_deg=0)
    # Align, navigate, drift runs and trims (VI.A.2), the east gyro slewed (6.1-6.2).
    d("align", duration_s=3 * 3600)
    d("wait", duration_s=600)  # the loops keep aligning
    d("read_synchros")
    # Synchro null and linearity tests against the table (VII.A.4-5).
    d("synchro_null_test")
    d("synchro_linearity_test", tilt_deg=20, azimuth_deg=90)
    d("set_table", tilt_deg=0, azimuth_deg=0)
    d("navigate")
    # The north pot raises the chart slope (it lowers ε_N): turns = −slope / (slope per turn),
    # the data sheet's slope per turn: 4.9475 V/g × g per rad × 0.1 °/h.
    spec = PLATFORM_MODELS["LN-12"]
    per_turn = spec.accel_volts_per_m_s2 * STANDARD_GRAVITY_M_S2 * spec.drift_pot_rad_s_per_turn
    slope = d("drift_run", gyro="north", duration_s=600)["slope_v_per_s"]
    d("adjust_drift_pot", gyro="north", turns=round(-slope / per_turn, 3))
    d("wait", duration_s=900)  # let the trim age, navigating
    d("slew_azimuth", degrees=90)
    d("drift_run", gyro="east", duration_s=300)
    # The gyro drift test: heading read against the table around the run (VII.A.3).
    d("gyro_drift_test", gyro="east", duration_s=300)
    d("slew_azimuth", degrees=-90)
    d("drift_run", gyro="azimuth", duration_s=300)
    d("read_control_transformer")
    d("read_synchros")
    # Re-aligned from a rough azimuth 25° off: finite angles, the nonlinear loops (issue 8).
    d("set_mode", mode="caged")
    d("rotate_barrel", degrees=25)
    d("align", duration_s=1800)
    d("read_synchros")
    d("navigate")
    d("drift_run", gyro="north", duration_s=120)
    d("unmount_platform")
    # The added unit: mounted and its vertical accelerometer read.
    d("mount_platform", model="LN-12", serial=ADDED_SERIAL)
    d("read_accelerometer", axis="vertical")
    return d.events


def build_fixture() -> dict[str, Any]:
    """The fixture: configuration, events, simulation version and the readings' digests."""
    config = dataclasses.asdict(CONFIG)
    events = _session()
    records = replay(config, events)
    return {
        "about": "Stored fixture bench; regenerate with: python -m tests.sim.make_fixture",
        "simulation_version": SIMULATION_VERSION,
        "config": config,
        "events": events,
        "readings_sha256": sha256(records),
        "event_readings_sha256": [sha256(rec) for rec in records],
    }


def main() -> None:
    """Write the fixture file."""
    fixture = build_fixture()
    FIXTURE.parent.mkdir(parents=True, exist_ok=True)
    FIXTURE.write_text(json.dumps(fixture, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    print(
        f"wrote {FIXTURE} (simulation version {SIMULATION_VERSION}, {len(fixture['events'])} events)"
    )


if __name__ == "__main__":
    main()
