"""The bench pages' read-outs built from bounded queries: each instrument's last reading, the
newest rows of the event log, the strip chart of one drift run, and each bench's mounted
platform on the list page. None of them reads the whole event log (issue 7 §1: a page's cost
must not grow with the bench's history)."""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from sqlalchemy.orm import Session

from app.db import benches as store
from app.db.bench_models import BenchEvent
from app.db.bench_queries import latest_events_by_bench
from app.web.benches.formatting import format_hms, key_readings, params_text

__all__ = [
    "INSTRUMENT_ACTIONS",
    "LOG_ROWS",
    "LogRow",
    "instruments",
    "log_rows",
    "mounted_platforms",
    "strip_chart",
]

#: Events shown on the page (the CSV has them all).
LOG_ROWS = 100

#: Instrument → the action whose readings it displays.
INSTRUMENT_ACTIONS = {
    "dvm": "read_accelerometer",
    "synchros": "read_synchros",
    "spirit_level": "read_spirit_level",
    "compass": "read_compass",
    "control_transformer": "read_control_transformer",
}

#: The actions that mount or unmount a platform or change its mode; each one's readings carry
#: the platform's ``mode`` after it (app.sim.bench), and mount/unmount its model and serial.
_PLATFORM_ACTIONS = ("mount_platform", "unmount_platform", "set_mode", "align", "navigate")


@dataclass(frozen=True)
class LogRow:
    sequence: int
    action: str
    params: str
    readings: list[tuple[str, str]]
    user: str | None
    sim_time: str
    is_drift_run: bool


def instruments(session: Session, bench_id: int) -> dict[str, Any]:
    """Each instrument's last reading: {name: {"readings", "sequence", "sim_time"}} (one
    indexed query: the newest event of each instrument's action)."""
    newest = store.latest_events_of(session, bench_id, INSTRUMENT_ACTIONS.values())
    out: dict[str, Any] = {}
    for name, action in INSTRUMENT_ACTIONS.items():
        event = newest.get(action)
        if event is not None:
            out[name] = {
                "readings": json.loads(event.readings),
                "sequence": event.sequence,
                "sim_time": format_hms(event.sim_time_s),
            }
    return out


def log_rows(events: Iterable[BenchEvent]) -> list[LogRow]:
    """Log rows of ``events`` (given newest first, as :func:`app.db.benches.recent_events`)."""
    return [
        LogRow(
            sequence=e.sequence,
            action=e.action,
            params=params_text(json.loads(e.params)),
            readings=key_readings(json.loads(e.readings)),
            user=e.user,
            sim_time=format_hms(e.sim_time_s),
            is_drift_run=e.action == "drift_run",
        )
        for e in events
    ]


def strip_chart(event: BenchEvent | None) -> dict[str, Any] | None:
    """The strip chart of one drift run event; ``spec`` is the JSON the page's script plays."""
    if event is None:
        return None
    readings = json.loads(event.readings)
    samples = readings.get("samples") or {}
    time_s = [float(t) for t in samples.get("time_s", [])]
    volts = [float(v) for v in samples.get("volts", [])]
    duration = float(readings.get("duration_s") or (time_s[-1] if time_s else 0.0))
    return {
        "sequence": event.sequence,
        "gyro": readings.get("gyro"),
        "duration": format_hms(duration),
        "duration_s": duration,
        "started": format_hms(event.sim_time_s - duration),
        "test_point": readings.get("test_point"),
        "drift_deg_per_h": readings.get("drift_estimate_deg_per_h"),
        "slope_v_per_s": readings.get("slope_v_per_s"),
        "scale_v_per_cm": readings.get("scale_v_per_cm"),
        "speed_mm_per_s": readings.get("speed_mm_per_s"),
        "samples": len(time_s),
        "spec": {
            "sequence": event.sequence,
            "gyro": readings.get("gyro"),
            "duration_s": duration,
            "time_s": time_s,
            "millivolts": [v * 1e3 for v in volts],
            "test_point": readings.get("test_point"),
        },
    }


def mounted_platforms(session: Session) -> dict[int, dict[str, Any]]:
    """bench id → {model, serial, mode} of the platform mounted now (benches without one are
    left out).

    Read from the newest mount/unmount event and the newest mode-changing event of every bench,
    in one query (:func:`app.db.bench_queries.latest_events_by_bench`), instead of rebuilding
    each bench's state: the list page costs the same however many benches and events exist.
    """
    out: dict[int, dict[str, Any]] = {}
    for bench_id, newest in latest_events_by_bench(session, _PLATFORM_ACTIONS).items():
        mount, unmount = newest.get("mount_platform"), newest.get("unmount_platform")
        if mount is None or (unmount is not None and unmount.sequence > mount.sequence):
            continue
        last = max(newest.values(), key=lambda e: e.sequence)
        params: Mapping[str, Any] = json.loads(mount.params)
        mode = json.loads(last.readings).get("mode")
        out[bench_id] = {"model": params.get("model"), "serial": params.get("serial"), "mode": mode}
    return out
