"""The bench page's read-outs, formatted from what ``app.services.bench_views`` read with
bounded queries: each instrument's last reading, the newest rows of the event log and the strip
chart of one drift run. Formatting only: nothing here queries or computes a number."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from app.schemas.benches import BenchEventPublic
from app.services.bench_views import CHART_ACTIONS, MountedUnit
from app.web.benches.formatting import format_hms, key_readings, param_items

__all__ = ["LOG_ROWS", "LogRow", "instruments", "log_rows", "strip_chart"]

#: Events shown on the page, newest first (the CSV link has them all): enough to see the last
#: few procedures' steps; each row costs its formatting and rendering on every page view.
LOG_ROWS = 30


@dataclass(frozen=True)
class LogRow:
    sequence: int
    action: str
    params: list[tuple[str, str]]
    readings: list[tuple[str, str]]
    user: str | None
    sim_time: str
    is_drift_run: bool


def _unit_of(
    sequence: int, units: Mapping[int, MountedUnit], platform: Mapping[str, Any] | None
) -> dict[str, Any] | None:
    """The unit an event was taken on, and whether it is the one mounted now (same model and
    serial); None for a reading that belongs to no unit (the table's instruments)."""
    unit = units.get(sequence)
    if unit is None:
        return None
    current = platform is not None and (platform.get("model"), platform.get("serial")) == (
        unit.model,
        unit.serial,
    )
    return {"model": unit.model, "serial": unit.serial, "current": current}


def instruments(
    newest: Mapping[str, BenchEventPublic],
    units: Mapping[int, MountedUnit] | None = None,
    platform: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Each instrument's last reading: {name: {"readings", "sequence", "sim_time", "unit"}};
    ``unit`` (of the unit instruments) names the unit it was read on and whether it is mounted
    now (``units``: sequence → unit, from :func:`app.services.bench_views.bench_page_data`;
    ``platform``: the mounted platform of the public state, or None)."""
    return {
        name: {
            "readings": event.readings,
            "sequence": event.sequence,
            "sim_time": format_hms(event.sim_time_s),
            "unit": _unit_of(event.sequence, units or {}, platform),
        }
        for name, event in newest.items()
    }


def log_rows(events: Iterable[BenchEventPublic]) -> list[LogRow]:
    """Log rows of ``events`` (given newest first)."""
    return [
        LogRow(
            sequence=e.sequence,
            action=e.action,
            params=param_items(e.params),
            readings=key_readings(e.readings),
            user=e.user,
            sim_time=format_hms(e.sim_time_s),
            is_drift_run=e.action in CHART_ACTIONS,
        )
        for e in events
    ]


def strip_chart(
    event: BenchEventPublic | None,
    units: Mapping[int, MountedUnit] | None = None,
    platform: Mapping[str, Any] | None = None,
) -> dict[str, Any] | None:
    """The strip chart of one drift run or gyro drift test event (its ``samples``); ``spec``
    is the JSON the page's script plays, ``unit`` the unit it ran on (:func:`instruments`)."""
    if event is None:
        return None
    readings = event.readings
    samples = readings.get("samples") or {}
    time_s = [float(t) for t in samples.get("time_s", [])]
    volts = [float(v) for v in samples.get("volts", [])]
    duration = float(readings.get("duration_s") or (time_s[-1] if time_s else 0.0))
    return {
        "sequence": event.sequence,
        "action": event.action,
        "unit": _unit_of(event.sequence, units or {}, platform),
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
