"""Typed bench action bodies: generated from the specs, the same JSON validate_params takes."""

from __future__ import annotations

import math
import random
from typing import Any

import pytest
from pydantic import ValidationError

from app.schemas.bench_actions import (
    ACTION_MODELS,
    BENCH_ACTION_ADAPTER,
    BenchActionBody,
    to_call,
)
from app.sim import ACTIONS, InvalidAction, ParamSpec, validate_params


def _schema_of(prop: dict[str, Any]) -> dict[str, Any]:
    """The non-null branch of an optional property."""
    if "anyOf" in prop:
        (branch,) = [b for b in prop["anyOf"] if b.get("type") != "null"]
        return {**prop, **branch}
    return prop


def test_every_action_spec_has_a_model_with_its_parameters() -> None:
    assert set(ACTION_MODELS) == set(ACTIONS)
    for name, spec in ACTIONS.items():
        model = ACTION_MODELS[name]
        assert issubclass(model, BenchActionBody)
        expected = {"action", "expected_sequence", *(p.name for p in spec.params)}
        assert set(model.model_fields) == expected
        assert model.model_config["extra"] == "forbid"


def test_the_union_schema_documents_every_action_with_ranges_and_choices() -> None:
    schema = BENCH_ACTION_ADAPTER.json_schema()
    mapping = schema["discriminator"]["mapping"]
    assert schema["discriminator"]["propertyName"] == "action"
    assert set(mapping) == set(ACTIONS)
    for name, spec in ACTIONS.items():
        model = schema["$defs"][mapping[name].rsplit("/", 1)[1]]
        assert model["additionalProperties"] is False
        assert spec.description.rstrip(".") in model["description"]
        props = model["properties"]
        assert props["action"]["const"] == name
        assert set(model["required"]) == {"action"} | {p.name for p in spec.params if p.required}
        for p in spec.params:
            prop = _schema_of(props[p.name])
            assert prop["description"].startswith(p.description)
            if p.kind == "number":
                assert (prop["type"], prop["minimum"], prop["maximum"]) == (
                    "number",
                    p.minimum,
                    p.maximum,
                )
            elif p.kind == "choice":
                allowed = prop["enum"] if "enum" in prop else [prop["const"]]
                assert set(allowed) == set(p.choices) | set(p.aliases)
            else:
                assert (prop["type"], prop["maxLength"]) == ("string", p.max_length)
            if p.default is not None:
                assert props[p.name]["default"] == p.default


def _valid_values(p: ParamSpec) -> list[Any]:
    if p.kind == "number":
        assert p.minimum is not None and p.maximum is not None
        mid = (p.minimum + p.maximum) / 2
        return [p.minimum, p.maximum, mid, int(mid), round(mid, 3) + 0.125]
    if p.kind == "choice":
        return [*p.choices, *p.aliases]
    return ["SN-1001", " padded ", "x" * (p.max_length or 1)]


def _valid_bodies() -> list[dict[str, Any]]:
    bodies: list[dict[str, Any]] = []
    for name, spec in ACTIONS.items():
        bodies.append({"action": name, **{p.name: _valid_values(p)[0] for p in spec.params}})
        for p in spec.params:
            for value in _valid_values(p):
                body = {"action": name, **{q.name: _valid_values(q)[0] for q in spec.params}}
                body[p.name] = value
                bodies.append(body)
            if not p.required:
                body = {"action": name, **{q.name: _valid_values(q)[0] for q in spec.params}}
                del body[p.name]
                bodies.append(body)
                bodies.append({**body, p.name: None})
    return bodies


@pytest.mark.parametrize("body", _valid_bodies(), ids=lambda b: b["action"])
def test_a_valid_body_round_trips_to_the_same_params(body: dict[str, Any]) -> None:
    for expected in (None, 0, 12):
        sent = dict(body) if expected is None else {**body, "expected_sequence": expected}
        model = BENCH_ACTION_ADAPTER.validate_python(sent)
        assert type(model) is ACTION_MODELS[body["action"]]
        action, params, sequence = to_call(model)
        raw = {k: v for k, v in body.items() if k != "action"}
        assert (action, sequence) == (body["action"], expected)
        assert validate_params(action, params) == validate_params(body["action"], raw)
        # the JSON text validates the same way (the route receives JSON)
        again = BENCH_ACTION_ADAPTER.validate_json(model.model_dump_json(exclude_unset=True))
        assert to_call(again) == (action, params, sequence)


def test_an_action_without_parameters_takes_just_its_name() -> None:
    assert to_call(BENCH_ACTION_ADAPTER.validate_json('{"action": "navigate"}')) == (
        "navigate",
        {},
        None,
    )


def _error(body: Any) -> tuple[list[tuple[Any, ...]], str]:
    with pytest.raises(ValidationError) as info:
        BENCH_ACTION_ADAPTER.validate_python(body)
    errors = info.value.errors()
    return [tuple(e["loc"]) for e in errors], " ".join(e["msg"] for e in errors)


def test_bad_bodies_fail_naming_the_field() -> None:
    locs, msg = _error({"action": "fly"})
    assert "'fly'" in msg and "'action'" in msg and "navigate" in msg
    locs, msg = _error({"duration_s": 60})
    assert "'action'" in msg
    locs, msg = _error({"action": "tap_barrel", "direction": "cw", "speed": 2})
    assert locs == [("tap_barrel", "speed")] and "Extra inputs" in msg
    locs, msg = _error({"action": "align", "duration_s": 172800.5})
    assert locs == [("align", "duration_s")] and "less than or equal to 172800" in msg
    locs, msg = _error({"action": "set_table", "tilt_deg": -1})
    assert locs == [("set_table", "tilt_deg")]
    locs, _ = _error({"action": "align"})
    assert locs == [("align", "duration_s")]
    locs, _ = _error({"action": "read_accelerometer", "axis": "up"})
    assert locs == [("read_accelerometer", "axis")]
    locs, _ = _error({"action": "turn_leveling_screw", "screw": True, "turns": 1})
    assert locs == [("turn_leveling_screw", "screw")]
    locs, _ = _error({"action": "align", "duration_s": "60"})
    assert locs == [("align", "duration_s")]
    locs, _ = _error({"action": "align", "duration_s": math.inf})
    assert locs == [("align", "duration_s")]
    locs, _ = _error({"action": "mount_platform", "model": "LN-12", "serial": "  "})
    assert locs == [("mount_platform", "serial")]
    # 2.0 is an integer to JSON Schema (and is taken as 2): 2.5 is not
    for bad in (-1, True, 2.5, "3"):
        locs, _ = _error({"action": "navigate", "expected_sequence": bad})
        assert locs[0] == ("navigate", "expected_sequence")


_POOL: list[Any] = [
    None,
    True,
    False,
    0,
    1,
    2,
    3,
    4,
    90,
    -90,
    90.0,
    2.0,
    1.5,
    -5,
    5.0,
    -5.0001,
    60,
    59.9,
    3600,
    172800,
    172801,
    -360.0,
    360.0001,
    14400,
    "",
    " ",
    "a",
    "b",
    "d",
    "1",
    "cw",
    "ccw",
    "up",
    "down",
    "north",
    "east",
    "vertical",
    "azimuth",
    "manual",
    "caged",
    "align",
    "navigate",
    "LN-12",
    "SN-7",
    "x" * 64,
    "y" * 65,
    [],
    {},
]


def test_random_bodies_are_accepted_exactly_when_validate_params_accepts_them() -> None:
    """Same JSON as the API accepts today: the model and validate_params agree on ~6000 bodies."""
    rng = random.Random(7)
    names = list(ACTIONS)
    checked = accepted = 0
    for _ in range(6000):
        name = rng.choice(names)
        spec = ACTIONS[name]
        params: dict[str, Any] = {}
        for p in spec.params:
            roll = rng.random()
            if roll < 0.15:
                continue  # omitted
            if roll < 0.55:
                params[p.name] = rng.choice(_valid_values(p))
            else:
                params[p.name] = rng.choice(_POOL)
        if rng.random() < 0.05:
            params[rng.choice(["speed", "mode", "axis", "turns"])] = 1
        try:
            expected = validate_params(name, params)
        except InvalidAction:
            expected = None
        try:
            model = BENCH_ACTION_ADAPTER.validate_python({"action": name, **params})
        except ValidationError:
            got = None
        else:
            action, sent, _ = to_call(model)
            got = validate_params(action, sent)
        assert got == expected, (name, params)
        checked += 1
        accepted += expected is not None
    assert checked == 6000 and 1000 < accepted < 5000
