"""The bench pages: the list of benches with a create form, and one page per bench.

A bench page shows the tilt table drawn to scale (from above and from the side), the mounted
platform, the instruments' last readings, the event log, a strip chart of a drift run played
back in simulated time, and controls for every action of :data:`app.sim.ACTIONS`, generated
from its parameter specs. Supervisors also see the hidden truth and a grade.

Every action form posts to ``POST /benches/{id}/actions``; htmx swaps the ``live`` block of
``benches/bench.html`` (the same block the full page renders) and the acting form's feedback
out of band. Errors come back as the ``action_error`` block with ``HX-Retarget`` to the form's
feedback box (409: what must come first or a stale page; 422: a bad parameter).

The numbers come from :mod:`app.services.benches` and :mod:`app.sim`, the same code as the
REST API. Technicians never get the truth: it is computed only for supervisor+ requests.
"""

from __future__ import annotations

import json
import math
import secrets
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Form, HTTPException, Request
from fastapi.responses import RedirectResponse, Response
from pydantic import ValidationError
from sqlalchemy.orm import Session

from app.csvout import csv_response
from app.db.bench_models import BenchEvent, BenchRecord
from app.db.benches import list_benches, list_events
from app.db.models import ReadoutDevice, Role, Site, User
from app.db.sites import list_sites
from app.deps import PageUser, SessionDep, csrf_guard, require_page_role
from app.errors import status_for
from app.physics.earth import PRESETS
from app.schemas.benches import MAX_SEED, BenchCreate
from app.services import benches as svc
from app.services.errors import DomainError, Invalid, NotFound, Stale
from app.sim import ACTIONS, ActionSpec, ParamSpec
from app.web.templating import render

__all__ = [
    "ACTION_GROUPS",
    "GRADE_LIMITS",
    "format_hms",
    "grade",
    "key_readings",
    "parse_action_form",
    "router",
    "table_drawing",
]

router = APIRouter(include_in_schema=False, dependencies=[Depends(csrf_guard)])

SupervisorPage = Annotated[User, Depends(require_page_role(Role.supervisor))]

READOUT_LABELS = {
    ReadoutDevice.synchro_bridge.value: "Synchro bridge (10″)",
    ReadoutDevice.angle_indicator.value: "Precision angle indicator (6′)",
}
EARTH_LABELS = {"wgs84": "WGS-84", "bott1971": "Bott 1971 (thesis constants)"}

#: Events shown on the page (the CSV has them all).
LOG_ROWS = 100

# --- the controls, generated from app.sim.ACTIONS ---------------------------------------------

#: How the controls are grouped on the page; an action missing here lands in "Other", so every
#: action of ACTIONS always has a control.
ACTION_GROUPS: tuple[tuple[str, tuple[str, ...]], ...] = (
    (
        "Platform",
        ("mount_platform", "unmount_platform", "set_mode", "align", "navigate", "slew_azimuth"),
    ),
    ("Accelerometers (DVM)", ("read_accelerometer", "adjust_bias_pot")),
    ("Gyros (strip chart)", ("drift_run", "adjust_drift_pot", "read_control_transformer")),
    ("Synchro readout", ("read_synchros",)),
    (
        "Tilt table",
        (
            "set_table",
            "rotate_barrel",
            "tap_barrel",
            "turn_leveling_screw",
            "read_spirit_level",
            "read_compass",
        ),
    ),
)

#: Input step and starting value of number parameters, by (action, parameter); others get
#: step "any" and no starting value.
_STEPS: dict[str, float] = {"s": 1.0, "turn": 0.01}
_PARAM_UI: dict[tuple[str, str], dict[str, Any]] = {
    ("align", "duration_s"): {"value": 3600},
    ("drift_run", "duration_s"): {"value": 900},
    ("set_table", "azimuth_deg"): {"step": 0.0001},
    ("set_table", "tilt_deg"): {"step": 0.001},
    ("rotate_barrel", "degrees"): {"step": 0.1, "value": 0},
    ("read_spirit_level", "azimuth_deg"): {"step": 0.0001, "value": 0},
    ("adjust_bias_pot", "turns"): {"value": 0},
    ("adjust_drift_pot", "turns"): {"value": 0},
    ("turn_leveling_screw", "turns"): {"value": 0},
}


@dataclass(frozen=True)
class ParamControl:
    """One input of an action form."""

    action: str
    spec: ParamSpec
    input_id: str
    step: str
    value: str
    options: tuple[tuple[str, str], ...]

    @property
    def label(self) -> str:
        return self.spec.description

    @property
    def help(self) -> str:
        required = "" if self.spec.required else "Optional. "
        allowed = self.spec.allowed()
        return f"{required}{allowed[:1].upper()}{allowed[1:]}."


@dataclass(frozen=True)
class ActionControl:
    """One action form."""

    spec: ActionSpec
    params: tuple[ParamControl, ...]

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def title(self) -> str:
        return self.spec.name.replace("_", " ").capitalize()

    @property
    def takes(self) -> str:
        if self.spec.time_s is None:
            return "takes its duration"
        t = self.spec.time_s
        return f"takes {t:g} s" if t < 60 else f"takes {format_hms(t)}"


def _num(value: float) -> str:
    return f"{value:g}"


def _param_control(action: str, p: ParamSpec, table: Mapping[str, Any]) -> ParamControl:
    ui = _PARAM_UI.get((action, p.name), {})
    step = ui.get("step", _STEPS.get(p.unit or "", "any"))
    value: Any = ui.get("value", "")
    if action == "set_table" and p.name in table:
        value = table[p.name]
    options: tuple[tuple[str, str], ...] = ()
    if p.kind == "choice":
        options = tuple((str(c), f"{c:+g} {p.unit}" if p.unit else str(c)) for c in p.choices)
        value = str(p.default if p.default is not None else p.choices[0])
    return ParamControl(
        action=action,
        spec=p,
        input_id=f"{action}-{p.name}",
        step=_num(step) if isinstance(step, float | int) else str(step),
        value=_num(value) if isinstance(value, float | int) else str(value),
        options=options,
    )


def action_groups(table: Mapping[str, Any]) -> list[tuple[str, list[ActionControl]]]:
    """The controls of every action in ACTIONS, grouped."""
    seen: set[str] = set()
    groups: list[tuple[str, list[ActionControl]]] = []

    def control(name: str) -> ActionControl:
        spec = ACTIONS[name]
        return ActionControl(spec, tuple(_param_control(name, p, table) for p in spec.params))

    for title, names in ACTION_GROUPS:
        items = [control(n) for n in names if n in ACTIONS]
        seen.update(c.name for c in items)
        if items:
            groups.append((title, items))
    rest = [control(n) for n in ACTIONS if n not in seen]
    if rest:
        groups.append(("Other", rest))
    return groups


class ActionFormError(Exception):
    """A form that cannot become an action (422)."""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


def _convert(action: str, p: ParamSpec, raw: str) -> Any:
    if p.kind == "number":
        try:
            value = float(raw)
        except ValueError:
            raise ActionFormError(
                f"{action}: {p.name} must be {p.allowed()}; got {raw!r}"
            ) from None
        return value
    if p.kind == "choice":
        for choice in p.choices:
            if str(choice) == raw:
                return choice
        return raw  # aliases and bad values: the sim validates and names what is allowed
    return raw


def parse_action_form(form: Mapping[str, str]) -> tuple[str, dict[str, Any], int | None]:
    """Form fields → (action, params converted per its ParamSpecs, expected_sequence).

    Empty fields are left out (optional parameters); fields that are no parameter of the
    action (the CSRF token, other forms' inputs) are ignored.

    Raises
    ------
    ActionFormError
        Unknown action, a number that does not parse, or a bad expected_sequence.
    """
    action = (form.get("action") or "").strip()
    spec = ACTIONS.get(action)
    if spec is None:
        raise ActionFormError(f"unknown action {action!r}; allowed: {', '.join(ACTIONS)}")
    params: dict[str, Any] = {}
    for p in spec.params:
        raw = (form.get(p.name) or "").strip()
        if raw:
            params[p.name] = _convert(action, p, raw)
    expected: int | None = None
    raw_seq = (form.get("expected_sequence") or "").strip()
    if raw_seq:
        if not raw_seq.isdigit():
            raise ActionFormError("expected_sequence: must be a whole number ≥ 0")
        expected = int(raw_seq)
    return action, params, expected


# --- formatting ---------------------------------------------------------------------------------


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
    ("_arcmin", "′"),
    ("_arcsec", "″"),
    ("_deg", "°"),
    ("_g", " g"),
    ("_s", " s"),
    ("_turns", " turn"),
)
_KEY_UNITS = {"volts": " V", "divisions": " div", "turns": " turn", "v_per_deg": " V/°"}
_HIDDEN_READINGS = {"samples", "action_time_s"}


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
    if isinstance(value, float):
        if key == "volts":
            return f"{value:+.5f} V"
        if key.endswith("_g"):
            return f"{value:+.6f} g"
        if key.endswith("_deg_per_h"):
            return f"{value:+.4f} °/h"
        text = f"{value:.6g}"
        return f"{text}{unit}"
    if isinstance(value, int):
        return f"{value}{unit}"
    if isinstance(value, dict):
        return ", ".join(f"{k} {format_value(k, v)}" for k, v in value.items())
    return f"{value}{unit}"


def key_readings(readings: Mapping[str, Any]) -> list[tuple[str, str]]:
    """The readings of one event worth a log line (the strip chart samples are left out)."""
    return [
        (k.replace("_", " "), format_value(k, v))
        for k, v in readings.items()
        if k not in _HIDDEN_READINGS
    ]


def _params_text(params: Mapping[str, Any]) -> str:
    return ", ".join(
        f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in params.items()
    )


# --- the drawing --------------------------------------------------------------------------------

#: PI-2 envelope (thesis III.A): 17 in wide × 12 5/8 in deep × 7 in high when level.
TABLE_WIDTH_IN = 17.0
TABLE_DEPTH_IN = 12.625
TABLE_HEIGHT_IN = 7.0
PLATEN_DIAMETER_IN = 7.875
#: Leveling-screw circle of the simulated leveling plate (app.sim.table: 0.25 m radius).
SCREW_RADIUS_IN = 0.25 / 0.0254
SCREW_PITCH_IN_PER_TURN = 0.5e-3 / 0.0254
SCREW_AZIMUTHS_DEG = (0.0, 120.0, 240.0)
#: Screw heights (and the tilt they give) are drawn this many times larger than they are.
SCREW_EXAGGERATION = 10.0
#: Platform outline: the thesis gives only the 10 in spacing of the three mounting holes (VI.E).
PLATFORM_OUTLINE_IN = 12.0
MOUNT_HOLE_SPACING_IN = 10.0
PLATE_THICKNESS_IN = 0.75


def table_drawing(table: Mapping[str, Any], mounted: bool) -> dict[str, Any]:
    """Numbers for the SVG views (inches; SVG x east, y south; angles clockwise from above).

    The base's 0° line is drawn along its 12 5/8 in depth, the tilt axis (its 90°–270° line,
    app.sim.table) along the 17 in width. North is drawn as the table was installed: its 0°
    line on north when the barrel scale reads 0 (the hidden installation error is what the
    alignment finds). The platen pivots about the tilt axis at its 0° edge; the 0° side goes
    down as it tilts (thesis VII.A.2: tilting pitches the north accelerometer down).
    """
    barrel = float(table.get("barrel_scale_deg") or 0.0)
    platen = float(table.get("azimuth_deg") or 0.0)
    tilt = float(table.get("tilt_deg") or 0.0)
    cos_t = math.cos(math.radians(tilt))
    r = PLATEN_DIAMETER_IN / 2
    turns_map = table.get("leveling_screw_turns") or {}
    turns = [float(turns_map.get(str(i + 1), 0.0)) for i in range(3)]
    heights = [t * SCREW_PITCH_IN_PER_TURN * SCREW_EXAGGERATION for t in turns]
    # Plane through the (exaggerated) screw tops: z = c + gx·north + gy·east.
    pts = [
        (
            SCREW_RADIUS_IN * math.cos(math.radians(a)),
            SCREW_RADIUS_IN * math.sin(math.radians(a)),
        )
        for a in SCREW_AZIMUTHS_DEG
    ]
    gx, gy = _plane_slopes(pts, heights)
    b = math.radians(barrel)
    slope_along = gx * math.cos(b) + gy * math.sin(b)
    lift = sum(heights) / 3
    screws: list[dict[str, Any]] = []
    for i, (a, h) in enumerate(zip(SCREW_AZIMUTHS_DEG, heights, strict=True)):
        side_s = SCREW_RADIUS_IN * math.cos(math.radians(a - barrel))
        screws.append(
            {
                "n": i + 1,
                "x": SCREW_RADIUS_IN * math.sin(math.radians(a)),
                "y": -SCREW_RADIUS_IN * math.cos(math.radians(a)),
                "side_s": side_s,
                # SVG y of the plate's underside above this screw in the side view
                "side_top": PLATE_THICKNESS_IN - lift - side_s * slope_along,
                "height": h,
                "turns": turns[i],
            }
        )
    # screws seen one behind the other in the side view share one label ("2, 3")
    for sc in screws:
        same = [o["n"] for o in screws if abs(o["side_s"] - sc["side_s"]) < 0.8]
        sc["side_label"] = ", ".join(map(str, same)) if sc["n"] == same[0] else ""
    return {
        "plate_lift": lift,
        "barrel_deg": barrel,
        "platen_deg": platen,
        "tilt_deg": tilt,
        "cos_tilt": cos_t,
        "platen_r": r,
        "platen_shift": -r * (1 - cos_t),
        "width": TABLE_WIDTH_IN,
        "depth": TABLE_DEPTH_IN,
        "height": TABLE_HEIGHT_IN,
        "screw_r": SCREW_RADIUS_IN,
        "screws": screws,
        "screw_exaggeration": SCREW_EXAGGERATION,
        "plate_tilt_deg": math.degrees(math.atan(slope_along)),
        "mounted": mounted,
        "platform": PLATFORM_OUTLINE_IN,
        "holes": [
            (
                MOUNT_HOLE_SPACING_IN / math.sqrt(3) * math.sin(math.radians(a)),
                -MOUNT_HOLE_SPACING_IN / math.sqrt(3) * math.cos(math.radians(a)),
            )
            for a in (0.0, 120.0, 240.0)
        ],
    }


def _plane_slopes(pts: Sequence[tuple[float, float]], z: Sequence[float]) -> tuple[float, float]:
    (x1, y1), (x2, y2), (x3, y3) = pts
    z1, z2, z3 = z
    det = (x2 - x1) * (y3 - y1) - (x3 - x1) * (y2 - y1)
    gx = ((z2 - z1) * (y3 - y1) - (z3 - z1) * (y2 - y1)) / det
    gy = ((x2 - x1) * (z3 - z1) - (x3 - x1) * (z2 - z1)) / det
    return gx, gy


# --- instruments, log, strip chart --------------------------------------------------------------

#: Instrument → the action whose readings it displays.
INSTRUMENT_ACTIONS = {
    "dvm": "read_accelerometer",
    "synchros": "read_synchros",
    "spirit_level": "read_spirit_level",
    "compass": "read_compass",
    "control_transformer": "read_control_transformer",
}


@dataclass(frozen=True)
class LogRow:
    sequence: int
    action: str
    params: str
    readings: list[tuple[str, str]]
    user: str | None
    sim_time: str
    is_drift_run: bool


def _loaded_events(events: Sequence[BenchEvent]) -> list[tuple[BenchEvent, dict[str, Any]]]:
    return [(e, json.loads(e.readings)) for e in events]


def instruments(events: Sequence[tuple[BenchEvent, dict[str, Any]]]) -> dict[str, Any]:
    """Each instrument's last reading: {name: {"readings", "sequence", "sim_time"}}."""
    out: dict[str, Any] = {}
    wanted = {v: k for k, v in INSTRUMENT_ACTIONS.items()}
    for event, readings in reversed(events):
        name = wanted.get(event.action)
        if name and name not in out:
            out[name] = {
                "readings": readings,
                "sequence": event.sequence,
                "sim_time": format_hms(event.sim_time_s),
            }
        if len(out) == len(wanted):
            break
    return out


def log_rows(events: Sequence[tuple[BenchEvent, dict[str, Any]]]) -> list[LogRow]:
    """The newest LOG_ROWS events, newest first."""
    return [
        LogRow(
            sequence=e.sequence,
            action=e.action,
            params=_params_text(json.loads(e.params)),
            readings=key_readings(readings),
            user=e.user,
            sim_time=format_hms(e.sim_time_s),
            is_drift_run=e.action == "drift_run",
        )
        for e, readings in reversed(events[-LOG_ROWS:])
    ]


def strip_chart(
    events: Sequence[tuple[BenchEvent, dict[str, Any]]], sequence: int | None = None
) -> dict[str, Any] | None:
    """The drift run to chart: the one at ``sequence``, or the newest."""
    runs = [(e, r) for e, r in events if e.action == "drift_run"]
    if sequence is not None:
        runs = [(e, r) for e, r in runs if e.sequence == sequence]
    if not runs:
        return None
    event, readings = runs[-1]
    samples = readings.get("samples") or {}
    time_s = [float(t) for t in samples.get("time_s", [])]
    volts = [float(v) for v in samples.get("volts", [])]
    duration = float(readings.get("duration_s") or (time_s[-1] if time_s else 0.0))
    spec = {
        "sequence": event.sequence,
        "gyro": readings.get("gyro"),
        "duration_s": duration,
        "time_s": time_s,
        "millivolts": [v * 1e3 for v in volts],
        "test_point": readings.get("test_point"),
    }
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
        "json": json.dumps(spec, allow_nan=False),
    }


# --- truth and grade (supervisor+) -------------------------------------------------------------


@dataclass(frozen=True)
class GradeRow:
    item: str
    value: float | None
    limit: float
    unit: str
    source: str

    @property
    def passed(self) -> bool | None:
        if self.value is None or not math.isfinite(self.value):
            return None
        return abs(self.value) <= self.limit


#: The limits the grade uses: (limit, unit, where it comes from).
GRADE_LIMITS: dict[str, tuple[float, str, str]] = {
    "accel_bias_g": (1e-5, "g", "zero stability, Table I"),
    "gyro_drift_level_deg_per_h": (0.02, "°/h", "short-term drift, Table II"),
    "gyro_drift_azimuth_deg_per_h": (0.03, "°/h", "short-term drift, Table II"),
    "table_azimuth_spec_arcmin": (0.5, "′", "±30″ facility spec (thesis II)"),
    "table_azimuth_floor_arcmin": (1.0, "′", "±1′: the latitude-error floor (VI.E)"),
    "table_level_arcsec": (30.0, "″", "±30″ facility spec (thesis II)"),
}


def grade(truth: Mapping[str, Any]) -> list[GradeRow]:
    """Pass/fail of each residual error against its spec (None when not measurable now)."""
    rows: list[GradeRow] = []
    limit, unit, source = GRADE_LIMITS["accel_bias_g"]
    for axis, value in (truth.get("accel_bias_g") or {}).items():
        rows.append(GradeRow(f"{axis.capitalize()} accelerometer bias", value, limit, unit, source))
    for gyro, value in (truth.get("gyro_drift_deg_per_h") or {}).items():
        key = "gyro_drift_azimuth_deg_per_h" if gyro == "azimuth" else "gyro_drift_level_deg_per_h"
        limit, unit, source = GRADE_LIMITS[key]
        rows.append(GradeRow(f"{gyro.capitalize()} gyro drift", value, limit, unit, source))
    az = truth.get("table_azimuth_misalignment_arcmin")
    for key in ("table_azimuth_spec_arcmin", "table_azimuth_floor_arcmin"):
        limit, unit, source = GRADE_LIMITS[key]
        rows.append(GradeRow("Table azimuth misalignment", az, limit, unit, source))
    limit, unit, source = GRADE_LIMITS["table_level_arcsec"]
    for axis, value in (truth.get("table_level_error_arcsec") or {}).items():
        label = (
            axis.replace("_", "/").upper().replace("NORTH/SOUTH", "N/S").replace("EAST/WEST", "E/W")
        )
        rows.append(GradeRow(f"Table level {label}", value, limit, unit, source))
    return rows


def _truth_context(session: Session, record: BenchRecord) -> dict[str, Any]:
    truth = svc.truth(session, record)
    return {"truth": truth, "grade": grade(truth)}


# --- pages --------------------------------------------------------------------------------------


def _bench_context(
    request: Request,
    session: Session,
    record: BenchRecord,
    user: User,
    *,
    chart_sequence: int | None = None,
    feedback: Mapping[str, dict[str, Any]] | None = None,
    autoplay: bool = False,
) -> dict[str, Any]:
    public = svc.bench_public(session, record)
    events = _loaded_events(list_events(session, record.id))
    table = public.table or {}
    platform = public.platform
    context: dict[str, Any] = {
        "title": record.name,
        "bench": public,
        "record": record,
        "site": session.get(Site, record.site_id) if record.site_id else None,
        "readout_labels": READOUT_LABELS,
        "earth_labels": EARTH_LABELS,
        "clock": format_hms(public.sim_time_s),
        "drawing": table_drawing(table, platform is not None),
        "platform": platform,
        "instruments": instruments(events),
        "log": log_rows(events),
        "event_count": len(events),
        "log_limit": LOG_ROWS,
        "chart": strip_chart(events, chart_sequence),
        "autoplay": autoplay,
        "groups": action_groups(table),
        "feedback": feedback or {},
        "fmt": format_value,
        "hms": format_hms,
        "show_truth": user.role.at_least(Role.supervisor),
    }
    if context["show_truth"]:
        context.update(_truth_context(session, record))
    session.commit()  # everything is read: do not hold the database while the page renders
    return context


@router.get("/benches/{bench_id}")
def bench_page(
    request: Request,
    bench_id: int,
    user: PageUser,
    session: SessionDep,
    run: int | None = None,
) -> Response:
    record = svc.get_bench(session, bench_id)
    return render(
        request,
        "benches/bench.html",
        _bench_context(request, session, record, user, chart_sequence=run),
        hx_block="content",
    )


@router.get("/benches/{bench_id}/strip-chart")
def bench_strip_chart(
    request: Request,
    bench_id: int,
    user: PageUser,
    session: SessionDep,
    sequence: int | None = None,
) -> Response:
    """The strip chart of one drift run (htmx: the ``strip_chart`` block)."""
    record = svc.get_bench(session, bench_id)
    context = _bench_context(request, session, record, user, chart_sequence=sequence)
    if sequence is not None and context["chart"] is None:
        raise HTTPException(
            status_code=404, detail=f"bench {bench_id} has no drift run at sequence {sequence}"
        )
    context["autoplay"] = True
    return render(request, "benches/bench.html", context, hx_block="strip_chart")


@router.get("/benches/{bench_id}/truth")
def bench_truth(
    request: Request, bench_id: int, user: SupervisorPage, session: SessionDep
) -> Response:
    """The hidden truth and the grade (supervisor or admin only)."""
    record = svc.get_bench(session, bench_id)
    return render(
        request,
        "benches/bench.html",
        _bench_context(request, session, record, user),
        block="truth_panel",
    )


@router.get("/benches/{bench_id}/events.csv")
def bench_events_csv(bench_id: int, user: PageUser, session: SessionDep) -> Response:
    """The event log as CSV for the logged-in user (same columns as the REST API's)."""
    svc.get_bench(session, bench_id)
    return csv_response(
        svc.events_public(session, bench_id),
        ["id", "sequence", "action", "params", "readings", "sim_time_s", "user", "at"],
        f"bench-{bench_id}-events.csv",
    )


async def _form_fields(request: Request) -> dict[str, str]:
    form = await request.form()
    return {k: v[:500] for k, v in form.items() if isinstance(v, str)}


FormFields = Annotated[dict[str, str], Depends(_form_fields)]


@router.post("/benches/{bench_id}/actions")
def bench_action(
    request: Request,
    bench_id: int,
    user: PageUser,
    session: SessionDep,
    form: FormFields,
) -> Response:
    """Apply one action from a control form; htmx gets the live block (or the error box)."""
    record = svc.get_bench(session, bench_id)
    name = (form.get("action") or "").strip()
    status = 200
    feedback: dict[str, Any]
    try:
        action, params, expected = parse_action_form(form)
        applied = svc.act(
            session,
            bench_id,
            action=action,
            params=params,
            actor=user.username,
            expected_sequence=expected,
        )
        feedback = {
            "ok": True,
            "sequence": applied.event.sequence,
            "sim_time": format_hms(applied.event.sim_time_s),
            "readings": key_readings(applied.readings),
        }
    except ActionFormError as exc:
        status, feedback = 422, {"ok": False, "status": 422, "message": exc.message}
    except NotFound:
        raise
    except DomainError as exc:
        status = status_for(exc)
        feedback = {"ok": False, "status": status, "message": exc.message}
        if isinstance(exc, Stale):
            feedback["stale"] = True
    record = svc.get_bench(session, bench_id, refresh=True)
    target = name if name in ACTIONS else "general"
    htmx = bool(request.headers.get("hx-request"))
    if not feedback["ok"] and htmx:
        context = {"fb_name": target, "fb": feedback, "record": record}
        return render(
            request,
            "benches/bench.html",
            context,
            block="action_error",
            status_code=status,
            headers={"HX-Retarget": f"#fb-{target}", "HX-Reswap": "innerHTML"},
        )
    context = _bench_context(
        request,
        session,
        record,
        user,
        feedback={target: feedback},
        autoplay=bool(feedback["ok"]) and name == "drift_run",
    )
    context.update({"fb_name": target, "fb": feedback})
    return render(
        request,
        "benches/bench.html",
        context,
        status_code=status,
        hx_block="action_response",
    )


# --- the list and the create form ----------------------------------------------------------------


def _benches_page(
    request: Request,
    session: Session,
    *,
    errors: dict[str, str] | None = None,
    values: dict[str, str] | None = None,
    status_code: int = 200,
) -> Response:
    rows = []
    for record in list_benches(session):
        state = svc.load(session, record).bench.public_state()
        rows.append({"record": record, "platform": state.get("platform")})
    sites = list_sites(session)
    session.commit()  # everything is read: do not hold the database while the page renders
    defaults = {
        "name": "",
        "latitude_deg": "",
        "seed": str(secrets.randbelow(MAX_SEED + 1)),
        "readout_device": "synchro_bridge",
        "earth_preset": "wgs84",
        "site_id": "",
    }
    return render(
        request,
        "benches/list.html",
        {
            "title": "Benches",
            "rows": rows,
            "sites": sites,
            "site_names": {s.id: s.name for s in sites},
            "errors": errors or {},
            "values": {**defaults, **(values or {})},
            "readout_labels": READOUT_LABELS,
            "earth_labels": {k: EARTH_LABELS.get(k, k) for k in PRESETS},
            "max_seed": MAX_SEED,
        },
        status_code=status_code,
        hx_block="content",
    )


@router.get("/benches")
def benches_page(request: Request, user: PageUser, session: SessionDep) -> Response:
    return _benches_page(request, session)


def _create_errors(exc: ValidationError) -> dict[str, str]:
    errors: dict[str, str] = {}
    for err in exc.errors():
        name = str(err["loc"][0]) if err["loc"] else "name"
        message = err["msg"].removeprefix("Value error, ")
        if name == "latitude_deg" and err["type"] in (
            "greater_than_equal",
            "less_than_equal",
        ):
            message = "Must be from -85 to 85: nearer the poles a platform cannot gyrocompass."
        errors.setdefault(name, message)
    return errors


@router.post("/benches")
def benches_create(
    request: Request,
    user: PageUser,
    session: SessionDep,
    name: Annotated[str, Form(max_length=200)] = "",
    latitude_deg: Annotated[str, Form(max_length=50)] = "",
    seed: Annotated[str, Form(max_length=50)] = "",
    readout_device: Annotated[str, Form(max_length=50)] = "synchro_bridge",
    earth_preset: Annotated[str, Form(max_length=50)] = "wgs84",
    site_id: Annotated[str, Form(max_length=20)] = "",
) -> Response:
    values = {
        "name": name,
        "latitude_deg": latitude_deg,
        "seed": seed,
        "readout_device": readout_device,
        "earth_preset": earth_preset,
        "site_id": site_id,
    }
    errors: dict[str, str] = {}
    site: Site | None = None
    if site_id.strip():
        raw_site = site_id.strip()
        site = (
            session.get(Site, int(raw_site)) if raw_site.isdigit() and len(raw_site) < 10 else None
        )
        if site is None:
            errors["site_id"] = "Choose a site from the list, or none."
    latitude_raw = latitude_deg.strip()
    if not latitude_raw and site is not None:
        latitude_raw = repr(site.latitude_deg)
    payload: dict[str, Any] = {
        "name": name.strip(),
        "latitude_deg": latitude_raw,
        "seed": seed.strip(),
        "readout_device": readout_device,
        "earth_preset": earth_preset,
        "site_id": site.id if site is not None else None,
    }
    body: BenchCreate | None = None
    try:
        body = BenchCreate.model_validate(payload, strict=False)  # form values are text
    except ValidationError as exc:
        for key, message in _create_errors(exc).items():
            errors.setdefault(key, message)
    if not latitude_raw:
        errors["latitude_deg"] = "Enter the latitude in degrees (north positive), or choose a site."
    if body is not None and not errors:
        try:
            record = svc.create_bench(session, body, actor=user.username)
            return RedirectResponse(f"/benches/{record.id}", status_code=303)
        except Invalid as exc:
            key = exc.message.split(":", 1)[0] if ":" in exc.message else "latitude_deg"
            errors[key if key in values else "latitude_deg"] = exc.message
    return _benches_page(request, session, errors=errors, values=values, status_code=422)
