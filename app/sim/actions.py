"""The technician's actions on a bench: names, parameters, ranges and validation.

:data:`ACTIONS` maps each action name to an :class:`ActionSpec` (parameters with types,
ranges or choices, units, the simulated time the action takes and the thesis section it
implements). :func:`validate_params` checks a parameter dict against it and raises
:class:`InvalidAction` (HTTP 422) naming the parameter and what is allowed; the bench raises
:class:`ActionNotAllowed` (HTTP 409) when the action needs another mode or step first.

Examples
--------
>>> validate_params("tap_barrel", {"direction": "cw"})
{'direction': 'cw'}
>>> try:
...     validate_params("tap_barrel", {"direction": "up"})
... except InvalidAction as e:
...     print(e.message)
tap_barrel: direction must be one of 'cw', 'ccw'; got 'up'
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal

from app.sim.platform import PLATFORM_MODELS

__all__ = [
    "ACTIONS",
    "ActionNotAllowed",
    "ActionSpec",
    "BenchError",
    "InvalidAction",
    "ParamSpec",
    "actions_table",
    "validate_params",
]


class BenchError(Exception):
    """Base of the bench's client errors; ``message`` is the text to show."""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


class ActionNotAllowed(BenchError):
    """The bench is not in the mode/state the action needs (HTTP 409); says what comes first."""


class InvalidAction(BenchError, ValueError):
    """Unknown action or bad parameter (HTTP 422); names the parameter and what is allowed.

    Parameters
    ----------
    message : str
        The text to show.
    field : str, optional
        The parameter at fault, when the bench (not the parameter's spec) refused its value
        (e.g. a ``serial`` not on the shelf).
    """

    def __init__(self, message: str, *, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


@dataclass(frozen=True)
class ParamSpec:
    """One action parameter.

    Parameters
    ----------
    name : str
        Parameter name.
    kind : str
        ``"number"``, ``"string"`` or ``"choice"``.
    description : str
        What it means.
    unit : str, optional
        Unit of a number.
    minimum, maximum : float, optional
        Inclusive range of a number.
    choices : tuple, optional
        Allowed values of a choice.
    required : bool, optional
        Whether it must be given (default True).
    default : object, optional
        Value used when an optional parameter is omitted.
    max_length : int, optional
        Longest string.
    aliases : dict, optional
        Extra accepted spellings of choices (e.g. ``"a"`` for screw 1).
    """

    name: str
    kind: str
    description: str
    unit: str | None = None
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[Any, ...] = ()
    required: bool = True
    default: Any = None
    max_length: int | None = None
    aliases: Mapping[Any, Any] = field(default_factory=dict)

    def allowed(self) -> str:
        """Human description of the allowed values."""
        if self.kind == "choice":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind == "number":
            unit = f" {self.unit}" if self.unit else ""
            return f"a number in [{self.minimum:g}, {self.maximum:g}]{unit}"
        return f"a non-empty string of at most {self.max_length} characters"

    def to_dict(self) -> dict[str, Any]:
        """JSON form for the page controls and 422 messages."""
        out: dict[str, Any] = {
            "name": self.name,
            "kind": self.kind,
            "description": self.description,
            "required": self.required,
        }
        if self.unit is not None:
            out["unit"] = self.unit
        if self.kind == "number":
            out["minimum"] = self.minimum
            out["maximum"] = self.maximum
        if self.choices:
            out["choices"] = list(self.choices)
        if self.default is not None:
            out["default"] = self.default
        if self.max_length is not None:
            out["max_length"] = self.max_length
        return out


@dataclass(frozen=True)
class ActionSpec:
    """One action.

    Parameters
    ----------
    name : str
        Action name.
    description : str
        What the technician does.
    params : tuple of ParamSpec
        Its parameters.
    time_s : float or None
        Simulated time the action takes, s (None: given by ``duration_s``).
    thesis : str
        Thesis section the action implements.
    subsystem : {"platform", "table", "instruments"}
        Where its handler lives: ``HANDLERS`` of :mod:`app.sim.bench.platform`,
        :mod:`app.sim.bench.table` or :mod:`app.sim.bench.instruments` (bound once in
        :mod:`app.sim.bench.handlers`).
    role : {"technician", "supervisor"}
        Who may take it: ``"supervisor"`` actions (stocking the shelf) are refused to a
        technician by the services (403); the bench itself applies any action it replays.
    """

    name: str
    description: str
    params: tuple[ParamSpec, ...] = ()
    time_s: float | None = 10.0
    thesis: str = ""
    subsystem: Literal["platform", "table", "instruments"] = "platform"
    role: Literal["technician", "supervisor"] = "technician"

    def param(self, name: str) -> ParamSpec | None:
        """The parameter called ``name``, or None."""
        return next((p for p in self.params if p.name == name), None)

    def to_dict(self) -> dict[str, Any]:
        """JSON form for the page controls."""
        return {
            "name": self.name,
            "description": self.description,
            "params": [p.to_dict() for p in self.params],
            "time_s": self.time_s,
            "thesis": self.thesis,
            "role": self.role,
        }


_AXIS = ParamSpec("axis", "choice", "Accelerometer axis", choices=("north", "east", "vertical"))
_GYRO = ParamSpec("gyro", "choice", "Gyro", choices=("north", "east", "azimuth"))
_TURNS_POT = ParamSpec(
    "turns",
    "number",
    "Potentiometer turns (positive raises the test-point reading the pot is labelled with: "
    "the accelerometer's output, or the gyro drift run's chart slope)",
    "turn",
    -10.0,
    10.0,
)
_MODES = ("manual", "caged", "align", "navigate")

_SPECS: tuple[ActionSpec, ...] = (
    ActionSpec(
        "mount_platform",
        "Bolt a platform to the adapter plate (mounting repeatability ≤ 20″) and power it, caged.",
        (
            ParamSpec("model", "choice", "Platform model", choices=tuple(PLATFORM_MODELS)),
            ParamSpec("serial", "string", "Serial number of a unit on the shelf", max_length=64),
        ),
        600.0,
        "VI.E",
        subsystem="platform",
    ),
    ActionSpec(
        "unmount_platform",
        "Shut the platform down and remove it.",
        (),
        300.0,
        "VI.E",
        subsystem="platform",
    ),
    ActionSpec(
        "add_shelf_unit",
        "Put another repaired unit on the bench's shelf (a supervisor's action).",
        (
            ParamSpec("model", "choice", "Platform model", choices=tuple(PLATFORM_MODELS)),
            ParamSpec("serial", "string", "Serial number", max_length=64),
        ),
        0.0,
        "III.B",
        subsystem="platform",
        role="supervisor",
    ),
    ActionSpec(
        "set_table",
        "Set the platen rotation (vernier 5″) and/or tilt (0–90°, read to 15″).",
        (
            ParamSpec(
                "azimuth_deg", "number", "Platen rotation", "deg", -360.0, 360.0, required=False
            ),
            ParamSpec("tilt_deg", "number", "Platen tilt", "deg", 0.0, 90.0, required=False),
        ),
        60.0,
        "III.A",
        subsystem="table",
    ),
    ActionSpec(
        "set_mode",
        "Switch the platform mode: manual gimbals (gyros off), caged to case, align, navigate.",
        (ParamSpec("mode", "choice", "Platform mode", choices=_MODES),),
        10.0,
        "IV, VI.A",
        subsystem="platform",
    ),
    ActionSpec(
        "read_accelerometer",
        "Read one accelerometer's test point with the DVM (manual mode: two others nulled, "
        "this one up or down, g cos β + A_B).",
        (
            _AXIS,
            ParamSpec(
                "orientation",
                "choice",
                "Sense of gravity on the axis (manual mode)",
                choices=("up", "down"),
                required=False,
                default="up",
            ),
        ),
        10.0,
        "VI.A.1, Figs 14–15",
        subsystem="instruments",
    ),
    ActionSpec(
        "adjust_bias_pot",
        "Turn an accelerometer bias potentiometer.",
        (_AXIS, _TURNS_POT),
        20.0,
        "VI.A.1",
        subsystem="platform",
    ),
    ActionSpec(
        "align",
        "Level and gyrocompass for a while (starts the loops if they are off).",
        (ParamSpec("duration_s", "number", "Alignment time", "s", 1.0, 172800.0),),
        None,
        "IV, V",
        subsystem="platform",
    ),
    ActionSpec(
        "navigate",
        "Switch an aligned platform to navigate.",
        (),
        10.0,
        "VI.A.2, VI.B",
        subsystem="platform",
    ),
    ActionSpec(
        "drift_run",
        "Record a gyro drift run: S1 to gyro bias, strip chart of the test point.",
        (
            _GYRO,
            ParamSpec("duration_s", "number", "Run length", "s", 60.0, 14400.0),
        ),
        None,
        "VI.A.2, Figs 16–18",
        subsystem="platform",
    ),
    ActionSpec(
        "adjust_drift_pot",
        "Turn a gyro drift-trim (bias) potentiometer.",
        (_GYRO, _TURNS_POT),
        20.0,
        "VI.A.2",
        subsystem="platform",
    ),
    ActionSpec(
        "slew_azimuth",
        "Slew the navigating platform 90° in azimuth, gyrocompass input removed (east gyro "
        "test), or back.",
        (ParamSpec("degrees", "choice", "Slew", "deg", choices=(90, -90)),),
        60.0,
        "VI.A.2.b, eqs 6.1–6.2",
        subsystem="platform",
    ),
    ActionSpec(
        "read_synchros",
        "Read the gimbal pickoff synchros on the site's readout device.",
        (),
        10.0,
        "VI.B–VI.C",
        subsystem="instruments",
    ),
    ActionSpec(
        "read_control_transformer",
        "Read the azimuth control transformer output (nulled at the end of alignment).",
        (),
        10.0,
        "VI.A.2.c, Fig 18",
        subsystem="platform",
    ),
    ActionSpec(
        "rotate_barrel",
        "Turn the whole table assembly on its barrel by hand.",
        (ParamSpec("degrees", "number", "Rotation, clockwise from above", "deg", -360.0, 360.0),),
        120.0,
        "VI.B",
        subsystem="table",
    ),
    ActionSpec(
        "tap_barrel",
        "Tap the barrel edge with a lead hammer (a small random turn).",
        (ParamSpec("direction", "choice", "Direction seen from above", choices=("cw", "ccw")),),
        5.0,
        "VI.B",
        subsystem="table",
    ),
    ActionSpec(
        "turn_leveling_screw",
        "Turn a leveling screw of the leveling plate (positive raises it).",
        (
            ParamSpec(
                "screw",
                "choice",
                "Screw (1 at north, 2 at 120°, 3 at 240°)",
                choices=(1, 2, 3),
                aliases=MappingProxyType({"1": 1, "2": 2, "3": 3, "a": 1, "b": 2, "c": 3}),
            ),
            ParamSpec("turns", "number", "Turns", "turn", -5.0, 5.0),
        ),
        30.0,
        "VI.B, VII.A",
        subsystem="table",
    ),
    ActionSpec(
        "read_spirit_level",
        "Set the platen to an azimuth and read the spirit level lying along its 0° line.",
        (ParamSpec("azimuth_deg", "number", "Platen rotation", "deg", -360.0, 360.0),),
        60.0,
        "VII.A.2",
        subsystem="instruments",
    ),
    ActionSpec(
        "read_compass",
        "Read the magnetic heading (corrected for variation) of the platen's 0° line.",
        (),
        60.0,
        "IV",
        subsystem="instruments",
    ),
    ActionSpec(
        "wait",
        "Let time pass with nothing touched: the clock advances, the loops keep running and "
        "the drifts keep acting (let a trim age or a loop settle).",
        (ParamSpec("duration_s", "number", "Time to wait", "s", 1.0, 172800.0),),
        None,
        "VI.A.2",
        subsystem="platform",
    ),
    # -- acceptance tests of a repaired platform (thesis VII.A) ------------------------------
    ActionSpec(
        "accel_scale_factor_test",
        "Accelerometer scale factor test: with the platform caged to the case, set the table "
        "(tilt lowers the 0° side; rotation clockwise) and read all three accelerometers with "
        "the DVM. At 30° tilt, 0° rotation the north one is pitched down: −g sin 30° = −0.5 g.",
        (
            ParamSpec(
                "tilt_deg", "number", "Table tilt (30° and 60° in VII.A.2)", "deg", 0.0, 90.0
            ),
            ParamSpec(
                "azimuth_deg",
                "number",
                "Platen rotation, clockwise (0, 90, 180, 270 in VII.A.2)",
                "deg",
                -360.0,
                360.0,
            ),
        ),
        90.0,
        "VII.A.2",
        subsystem="instruments",
    ),
    ActionSpec(
        "synchro_null_test",
        "Synchro null test: with the platform aligned at north, set the table to zero azimuth "
        "and level and read each gimbal pickoff synchro on the site's readout device.",
        (),
        70.0,
        "VII.A.4",
        subsystem="instruments",
    ),
    ActionSpec(
        "synchro_linearity_test",
        "Synchro linearity test: with the platform aligned at north, set the table to an angle "
        "and read the gimbal pickoff synchros against the table's rotation and tilt scales.",
        (
            ParamSpec(
                "tilt_deg", "number", "Table tilt (to 60°, the thesis's largest)", "deg", 0.0, 60.0
            ),
            ParamSpec("azimuth_deg", "number", "Platen rotation, clockwise", "deg", -360.0, 360.0),
        ),
        70.0,
        "VII.A.5",
        subsystem="instruments",
    ),
    ActionSpec(
        "gyro_drift_test",
        "Gyro drift test: read the azimuth pickoff against the table (the platform's heading), "
        "record a drift run, read the pickoff again, so Earth rate is not taken for drift. "
        "Needs the platen level (tilt 0).",
        (
            _GYRO,
            ParamSpec("duration_s", "number", "Run length", "s", 60.0, 14400.0),
        ),
        None,
        "VII.A.3, VI.A.2, eqs 6.1–6.2",
        subsystem="platform",
    ),
)

ACTIONS: Mapping[str, ActionSpec] = MappingProxyType({s.name: s for s in _SPECS})
"""Every action, by name (read-only)."""


def actions_table() -> list[dict[str, Any]]:
    """JSON list of every action and its parameters (for page controls and docs)."""
    return [s.to_dict() for s in _SPECS]


def _bad(action: str, p: ParamSpec, value: Any) -> InvalidAction:
    return InvalidAction(f"{action}: {p.name} must be {p.allowed()}; got {value!r}")


def _check(action: str, p: ParamSpec, value: Any) -> Any:
    if p.kind == "number":
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise _bad(action, p, value)
        v = float(value)
        if not math.isfinite(v) or p.minimum is None or p.maximum is None:
            raise _bad(action, p, value)
        if not p.minimum <= v <= p.maximum:
            raise _bad(action, p, value)
        return v
    if p.kind == "choice":
        if isinstance(value, bool):
            raise _bad(action, p, value)
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if isinstance(value, str | int) and value in p.aliases:
            return p.aliases[value]
        if isinstance(value, str | int) and value in p.choices:
            return value
        raise _bad(action, p, value)
    if not isinstance(value, str) or not value.strip() or len(value) > (p.max_length or 0):
        raise _bad(action, p, value)
    return value.strip()


def validate_params(action: str, params: Mapping[str, Any] | None) -> dict[str, Any]:
    """Check an action's parameters and return them normalised (defaults filled in).

    Parameters
    ----------
    action : str
        Action name (a key of :data:`ACTIONS`).
    params : mapping or None
        The parameters given.

    Returns
    -------
    dict
        Validated parameters (numbers as float, choices canonical, defaults for omitted
        optional parameters; optional parameters without default are left out).

    Raises
    ------
    InvalidAction
        Unknown action, unknown or missing parameter, wrong type or out of range.
    """
    spec = ACTIONS.get(action) if isinstance(action, str) else None
    if spec is None:
        raise InvalidAction(f"unknown action {action!r}; allowed: {', '.join(ACTIONS)}")
    if params is None:
        params = {}
    if not isinstance(params, Mapping):
        raise InvalidAction(f"{action}: parameters must be an object, got {type(params).__name__}")
    names = {p.name for p in spec.params}
    unknown = sorted(str(k) for k in params if k not in names)
    if unknown:
        allowed = ", ".join(sorted(names)) or "none"
        raise InvalidAction(
            f"{action}: unknown parameter {', '.join(unknown)}; allowed parameters: {allowed}"
        )
    out: dict[str, Any] = {}
    for p in spec.params:
        if p.name not in params or params[p.name] is None:
            if p.required:
                raise InvalidAction(f"{action}: parameter {p.name} is required ({p.allowed()})")
            if p.default is not None:
                out[p.name] = p.default
            continue
        out[p.name] = _check(action, p, params[p.name])
    return out
