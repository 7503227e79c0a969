"""How the bench pages write numbers: simulated time, readings with their units.

Registered as Jinja filters on :data:`app.web.templating.templates` when this module is
imported (the bench routes import it): ``hms`` (:func:`format_hms`), ``reading``
(``{{ value|reading(key) }}``, :func:`format_value`) and ``key_readings``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from app.web.templating import templates

__all__ = [
    "format_grade_value",
    "format_hms",
    "format_limit",
    "format_value",
    "key_readings",
    "param_items",
    "params_text",
    "reading_label",
]


def format_hms(seconds: float | None) -> str:
    """Simulated time as h:mm:ss (hours not wrapped at 24)."""
    if seconds is None or not math.isfinite(seconds):
        return "—"
    total = round(seconds)
    sign = "−" if total < 0 else ""
    total = abs(total)
    return f"{sign}{total // 3600}:{total % 3600 // 60:02d}:{total % 60:02d}"


_SUFFIX_UNITS = (  # longest first: "_v_per_s" is not "_s"
    ("_deg_per_h", "°/h"),
    ("_v_per_s", " V/s"),
    ("_v_per_cm", " V/cm"),
    ("_mm_per_s", " mm/s"),
    ("_volts", " V"),
    ("_arcmin", "′"),
    ("_arcsec", "″"),
    ("_deg", "°"),
    ("_g", " g"),
    ("_s", " s"),
    ("_turns", " turn"),
)
_KEY_UNITS = {
    "volts": " V",
    "divisions": " div",
    "turns": " turn",
    "v_per_deg": " V/°",
    "range_v": " V",
}
_HIDDEN_READINGS = {"samples", "action_time_s"}
#: Keys of spreads and standard errors: magnitudes, written without a sign.
_UNSIGNED_MARKERS = ("std_error", "sigma", "wander", "spread", "uncertainty")
#: Labels that the key alone does not spell well (the unit suffix is dropped from every key:
#: the formatted value carries the unit).
_LABELS = {
    "accel_g": "Acceleration",
    "turns": "Turned by",
    "knob_turns": "Knob at",
    "screw_turns": "Screw at",
    "duration_s": "Duration",
    "aligned_time_s": "Aligned for",
    "time_in_align_s": "Time in align",
    "ready_after_s": "Ready after",
    "slope_v_per_s": "Slope",
    "slope_std_error_v_per_s": "Slope standard error",
    "drift_estimate_deg_per_h": "Drift estimate",
    "drift_estimate_std_error_deg_per_h": "Drift estimate standard error",
    "drift_wander_std_error_deg_per_h": "Drift wander (standard error)",
    "scale_v_per_cm": "Chart scale",
    "speed_mm_per_s": "Chart speed",
    "v_per_deg": "Sensitivity",
    "range_v": "Range",
    "readout_device": "Readout device",
    "control_transformer_nulled": "Control transformer nulled",
    "shelf_units": "Units on the shelf",
    "volts": "Voltage",
    "divisions": "Bubble",
    "level_north_south_arcmin": "N/S level",
    "level_east_west_arcmin": "E/W level",
}
_LABEL_SUFFIXES = tuple(sorted({s for s, _ in _SUFFIX_UNITS} | {"_volts"}, key=len, reverse=True))


def reading_label(key: str) -> str:
    """A reading's or parameter's key in words, without its unit suffix: ``time_in_align_s`` →
    "Time in align" (the formatted value carries the unit)."""
    if key in _LABELS:
        return _LABELS[key]
    stem = next((key[: -len(s)] for s in _LABEL_SUFFIXES if key.endswith(s) and key != s[1:]), key)
    if stem.endswith("_accel"):
        stem = stem.removesuffix("_accel") + "_acceleration"
    if key.endswith("_volts"):
        stem += "_voltage"
    words = stem.replace("_", " ").strip()
    return words[:1].upper() + words[1:]


def _unsigned(key: str) -> bool:
    return any(marker in key for marker in _UNSIGNED_MARKERS)


def format_value(key: str, value: Any) -> str:
    """One reading with its unit, from the key's unit suffix (DESIGN.md 7)."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    unit = _KEY_UNITS.get(key, "")
    if not unit:
        unit = next((u for suffix, u in _SUFFIX_UNITS if key.endswith(suffix)), "")
    if unit == " s" and isinstance(value, int | float):
        return format_hms(float(value)) if value >= 60 else f"{value:g} s"
    if isinstance(value, float) and _unsigned(key):
        return f"{abs(value):.3g}{' ' if unit.strip() in ('°/h',) else ''}{unit}"
    if isinstance(value, float):
        if key == "volts" or key.endswith("_volts"):
            return f"{value:+.5f} V"
        if key.endswith("_g"):
            return f"{value:+.6f} g"
        if key.endswith("_deg_per_h"):
            return f"{value:+.4f} °/h"
        if key.endswith(("_arcmin", "_arcsec")):
            return f"{value:+.6g}{unit}"  # an angle says its sign (its sense: docs/api.md)
        text = f"{value:.6g}"
        return f"{text}{unit}"
    if isinstance(value, int):
        return f"{value}{unit}"
    if isinstance(value, dict):
        return ", ".join(f"{k} {format_value(k, v)}" for k, v in value.items())
    if isinstance(value, str) and not unit:
        return value.replace("_", " ")  # a choice in words: "synchro bridge"
    return f"{value}{unit}"


def key_readings(readings: Mapping[str, Any]) -> list[tuple[str, str]]:
    """The readings of one event worth a log line (the strip chart samples are left out)."""
    return [
        (reading_label(k), format_value(k, v))
        for k, v in readings.items()
        if k not in _HIDDEN_READINGS
    ]


def param_items(params: Mapping[str, Any]) -> list[tuple[str, str]]:
    """An action's parameters as (label, value with its unit) pairs, as readings are shown."""
    return [(reading_label(k), format_value(k, v)) for k, v in params.items()]


def params_text(params: Mapping[str, Any]) -> str:
    """An action's parameters on one line: ``gyro=north, duration_s=900``."""
    return ", ".join(
        f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in params.items()
    )


def _reading_filter(value: Any, key: str) -> str:
    return format_value(key, value)


def format_grade_value(value: float | None, unit: str) -> str:
    """A graded true value with its unit, as the truth panel shows it."""
    if value is None:
        return "—"
    if unit == "g":
        return f"{value:+.2e} g"
    if unit == "°/h":
        return f"{value:+.4f} °/h"
    return f"{value:+.2f}{unit}"


def format_limit(limit: float, unit: str) -> str:
    """``±limit`` with its unit (angles written without a space)."""
    text = f"{limit:.10f}".rstrip("0").rstrip(".") if unit == "g" else f"{limit:g}"
    return f"±{text}{'' if unit in ('′', '″') else ' '}{unit}"


templates.env.filters.update(
    hms=format_hms,
    reading=_reading_filter,
    key_readings=key_readings,
    grade_value=format_grade_value,
    limit=format_limit,
)
