"""The bench page's controls: one form per action of :data:`app.sim.ACTIONS`, generated from
its parameter specs, and the parsing of a submitted form back into an action.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from app.sim import ACTIONS, ActionSpec, ParamSpec
from app.web.benches.formatting import format_hms

__all__ = [
    "ACTION_GROUPS",
    "ACTION_NOTES",
    "ActionControl",
    "ActionFormError",
    "ParamControl",
    "action_groups",
    "action_title",
    "controls_for",
    "page_message",
    "parse_action_form",
]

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
    ("Shelf (supervisor)", ("add_shelf_unit",)),
    (
        "Acceptance tests (VII.A)",
        (
            "accel_scale_factor_test",
            "synchro_null_test",
            "synchro_linearity_test",
            "gyro_drift_test",
        ),
    ),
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
    ("Clock", ("wait",)),
)

#: Starting value of number parameters, by (action, parameter); others get no starting value.
#: Every number input takes step "any": the browser accepts what the API accepts (−0.274 turn),
#: the sim validates the range and the instruments their own resolution.
_PARAM_UI: dict[tuple[str, str], dict[str, Any]] = {
    ("align", "duration_s"): {"value": 3600},
    ("drift_run", "duration_s"): {"value": 900},
    ("gyro_drift_test", "duration_s"): {"value": 900},
    ("accel_scale_factor_test", "tilt_deg"): {"value": 30},
    ("accel_scale_factor_test", "azimuth_deg"): {"value": 0},
    ("synchro_linearity_test", "tilt_deg"): {"value": 0},
    ("synchro_linearity_test", "azimuth_deg"): {"value": 90},
    ("rotate_barrel", "degrees"): {"value": 0},
    ("read_spirit_level", "azimuth_deg"): {"value": 0},
    ("adjust_bias_pot", "turns"): {"value": 0},
    ("adjust_drift_pot", "turns"): {"value": 0},
    ("turn_leveling_screw", "turns"): {"value": 0},
    ("wait", "duration_s"): {"value": 600},
}
#: Parameters prefilled from the bench's state (its table settings, the shelf's units): refreshed
#: after every action (out of band), so they show the bench as it now is.
_FROM_TABLE = frozenset({("set_table", "azimuth_deg"), ("set_table", "tilt_deg")})
_FROM_SHELF = frozenset({("mount_platform", "serial")})
#: Choice parameters that default to the bench's current setting (the public state's key), when
#: it is one of the choices: refreshed out of band like the table settings.
_FROM_STATE_CHOICE = {("set_mode", "mode"): "mode"}

#: What a control must say before the technician tries (the handler's precondition, as its
#: refusal says it): shown under the action's description.
ACTION_NOTES: dict[str, str] = {
    "read_spirit_level": (
        "The level sits on the clear platen: unmount the platform first, and set the platen "
        "to 0° tilt."
    ),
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
    from_state: bool = False

    @property
    def label(self) -> str:
        return self.spec.description

    @property
    def help(self) -> str:
        if (self.action, self.spec.name) in _FROM_SHELF:
            n = len(self.options)
            return f"One of the {n} unit{'s' if n != 1 else ''} on the shelf (see Shelf below)."
        required = "" if self.spec.required else "Optional. "
        if self.spec.kind == "choice" and self.options:
            words = ", ".join(label for _value, label in self.options)
            return f"{required}One of: {words}."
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
        return action_title(self.spec.name)

    @property
    def note(self) -> str:
        return ACTION_NOTES.get(self.spec.name, "")

    @property
    def takes(self) -> str:
        if self.spec.time_s is None:
            return "takes its duration"
        t = self.spec.time_s
        return f"takes {t:g} s" if t < 60 else f"takes {format_hms(t)}"


def action_title(name: str) -> str:
    """The title of an action's control (its heading and button): ``unmount_platform`` →
    "Unmount platform"."""
    return name.replace("_", " ").capitalize()


#: Every action name as a whole word, longest first (``set_table`` before ``set``-anything).
_ACTION_NAME = re.compile(
    r"\b(" + "|".join(sorted(map(re.escape, ACTIONS), key=len, reverse=True)) + r")\b"
)


def page_message(message: str) -> str:
    """A refusal's message as the page shows it: each action name written as its control's
    title (“Unmount platform” first). For display only: the API answers the message as it is,
    and nothing is decided from its text."""
    return _ACTION_NAME.sub(lambda m: f"“{action_title(m.group(1))}”", message)


def _num(value: float) -> str:
    return f"{value:g}"


def _param_control(
    action: str,
    p: ParamSpec,
    table: Mapping[str, Any],
    shelf: Sequence[Mapping[str, Any]],
    state: Mapping[str, Any],
) -> ParamControl:
    ui = _PARAM_UI.get((action, p.name), {})
    step = "any"
    value: Any = ui.get("value", "")
    from_state = (action, p.name) in _FROM_TABLE
    if from_state and p.name in table:
        value = table[p.name]
    options: tuple[tuple[str, str], ...] = ()
    if (action, p.name) in _FROM_SHELF:
        # a select of the units on the shelf (the only ones the bench mounts)
        on_shelf = [u for u in shelf if u.get("location") == "shelf"]
        options = tuple((str(u["serial"]), f"{u['serial']} ({u['model']})") for u in on_shelf)
        return ParamControl(
            action=action,
            spec=p,
            input_id=f"{action}-{p.name}",
            step="any",
            value=options[0][0] if options else "",
            options=options,
            from_state=True,
        )
    if p.kind == "choice":
        options = tuple(
            (str(c), f"{c:+g} {p.unit}" if p.unit else str(c).replace("_", " ")) for c in p.choices
        )
        value = str(p.default if p.default is not None else p.choices[0])
        key = _FROM_STATE_CHOICE.get((action, p.name))
        if key is not None:
            from_state = True
            current = state.get(key)
            if current is not None and str(current) in {str(c) for c in p.choices}:
                value = str(current)
    return ParamControl(
        action=action,
        spec=p,
        input_id=f"{action}-{p.name}",
        step=step,
        value=_num(value) if isinstance(value, float | int) else str(value),
        options=options,
        from_state=from_state,
    )


def action_groups(
    table: Mapping[str, Any],
    shelf: Sequence[Mapping[str, Any]] = (),
    *,
    supervisor: bool = False,
    state: Mapping[str, Any] | None = None,
) -> list[tuple[str, list[ActionControl]]]:
    """The controls of every action in ACTIONS, grouped; ``table`` prefills set_table,
    ``shelf`` (the bench's units) the mount form's select of serials, ``state`` (the public
    state's settings: ``mode``) the choices that have a current setting. A supervisor's action
    (``add_shelf_unit``) has a control only for a supervisor or admin (``supervisor``)."""
    seen: set[str] = set()
    groups: list[tuple[str, list[ActionControl]]] = []

    def allowed(name: str) -> bool:
        return name in ACTIONS and (supervisor or ACTIONS[name].role != "supervisor")

    def control(name: str) -> ActionControl:
        spec = ACTIONS[name]
        return ActionControl(
            spec,
            tuple(_param_control(name, p, table, shelf, state or {}) for p in spec.params),
        )

    for title, names in ACTION_GROUPS:
        items = [control(n) for n in names if allowed(n)]
        seen.update(names)
        if items:
            groups.append((title, items))
    rest = [control(n) for n in ACTIONS if n not in seen and allowed(n)]
    if rest:
        groups.append(("Other", rest))
    return groups


def controls_for(
    names: Sequence[str],
    table: Mapping[str, Any],
    shelf: Sequence[Mapping[str, Any]] = (),
    *,
    state: Mapping[str, Any] | None = None,
    supervisor: bool = False,
) -> list[ActionControl]:
    """The controls of the actions ``names`` (a procedure step's), in that order, prefilled
    as :func:`action_groups` prefills them."""
    return [
        ActionControl(
            ACTIONS[n],
            tuple(_param_control(n, p, table, shelf, state or {}) for p in ACTIONS[n].params),
        )
        for n in names
        if n in ACTIONS and (supervisor or ACTIONS[n].role != "supervisor")
    ]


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
