"""Every request schema's limits, walked from the models' JSON Schema (one parametrised test).

For each request model under ``app/schemas`` (every :class:`RequestModel` subclass, the bench
actions' generated ones included) and each numeric bound (``minimum``, ``maximum`` and the
exclusive ones) and length bound (``minLength``/``maxLength``, ``minItems``/``maxItems``) of
its fields, Hypothesis draws values just inside and just outside the bound into an otherwise
valid body: inside is accepted (or refused only by a rule between fields the model lists in
``RULES``), outside is refused with an error located at the field and a message (the one the
API's 422 carries, :func:`app.schemas.messages.validation_message`) that names the field and
states the allowed range. Hypothesis runs under the suite's profile (``tests/conftest.py``).
"""

from __future__ import annotations

import importlib
import math
import pkgutil
import re
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import BaseModel, ValidationError

# Every module that defines request models: the schemas, and the API's routes (a few models
# live beside their route, e.g. the audit checkpoint). Imported here, so the set of cases is
# the same whatever else a worker has imported.
import app.api.routes
import app.schemas
from app.schemas.base import RequestModel
from app.schemas.messages import validation_message

for _package in (app.schemas, app.api.routes):
    for _module in pkgutil.iter_modules(_package.__path__):
        importlib.import_module(f"{_package.__name__}.{_module.name}")


def _request_models() -> list[type[RequestModel]]:
    found: dict[str, type[RequestModel]] = {}
    todo = list(RequestModel.__subclasses__())
    while todo:
        model = todo.pop()
        todo.extend(model.__subclasses__())
        if model.model_fields:
            found[f"{model.__module__}.{model.__qualname__}"] = model
    return [found[name] for name in sorted(found)]


def _resolve(node: dict[str, Any], defs: dict[str, Any]) -> dict[str, Any]:
    while "$ref" in node:
        node = defs[node["$ref"].rsplit("/", 1)[-1]]
    return node


def _non_null(prop: dict[str, Any], defs: dict[str, Any]) -> dict[str, Any]:
    """The property's schema without its ``null`` branch (an optional field's)."""
    prop = _resolve(prop, defs)
    if "anyOf" in prop:
        branches = [b for b in prop["anyOf"] if b.get("type") != "null"]
        if len(branches) == 1:
            return {
                **{k: v for k, v in prop.items() if k != "anyOf"},
                **_resolve(branches[0], defs),
            }
    return prop


def _value(prop: dict[str, Any], defs: dict[str, Any]) -> Any:
    """A value the property's own schema allows, built from its constraints."""
    prop = _non_null(prop, defs)
    if "default" in prop and prop["default"] is not None:
        return prop["default"]
    if "const" in prop:
        return prop["const"]
    if "enum" in prop:
        return prop["enum"][0]
    kind = prop.get("type")
    if kind in ("number", "integer"):
        low = prop.get("minimum", prop.get("exclusiveMinimum"))
        high = prop.get("maximum", prop.get("exclusiveMaximum"))
        if low is not None and high is not None:
            value = (low + high) / 2
        elif low is not None:
            value = low + 1
        elif high is not None:
            value = high - 1
        else:
            value = 0
        return math.ceil(value) if kind == "integer" else float(value)
    if kind == "string":
        n = max(prop.get("minLength", 1), 1)
        pattern = prop.get("pattern")
        if pattern is None:
            return "x" * n
        sized = re.search(r"\{(\d+)\}", pattern)  # a fixed length such as ^[0-9a-f]{64}$
        for text in ("x" * n, "0" * int(sized.group(1)) if sized else "0" * n, "A" * n):
            if re.search(pattern, text):
                return text
        raise NotImplementedError(f"no filler value for the pattern {pattern!r}")
    if kind == "boolean":
        return False
    if kind == "array":
        return [_value(prop.get("items", {}), defs)] * prop.get("minItems", 0)
    if kind == "object" or "properties" in prop:
        return _body(prop, defs)
    raise NotImplementedError(prop)


def _body(schema: dict[str, Any], defs: dict[str, Any]) -> dict[str, Any]:
    """The required fields of ``schema``, each with an allowed value."""
    props = schema.get("properties", {})
    return {name: _value(props[name], defs) for name in schema.get("required", [])}


_BOUNDS = ("minimum", "exclusiveMinimum", "maximum", "exclusiveMaximum")
_LENGTHS = ("minLength", "maxLength", "minItems", "maxItems")


def _cases() -> list[Any]:
    cases = []
    for model in _request_models():
        schema = model.model_json_schema()
        defs = schema.get("$defs", {})
        for field, raw in schema.get("properties", {}).items():
            prop = _non_null(raw, defs)
            for bound in (*_BOUNDS, *_LENGTHS):
                if bound in prop:
                    name = f"{model.__name__}.{field}.{bound}"
                    cases.append(pytest.param(model, field, bound, id=name))
    return cases


CASES = _cases()


def _inside_outside(prop: dict[str, Any], bound: str, defs: dict[str, Any]) -> Any:
    """Strategies of a value just inside and just outside ``bound`` of ``prop``."""
    limit = prop[bound]
    integer = prop.get("type") == "integer"
    if bound in _BOUNDS:
        lower = bound in ("minimum", "exclusiveMinimum")
        exclusive = bound.startswith("exclusive")
        if lower:
            other = prop.get("maximum", prop.get("exclusiveMaximum"))
        else:
            other = prop.get("minimum", prop.get("exclusiveMinimum"))
        # the other bound's own side stays out of the way: at most half the gap
        width = 1.0 if other is None else min(1.0, abs(other - limit) / 2)
        if integer:
            step = 1 if lower else -1
            start = limit + step if exclusive else limit
            inside = st.integers(min(start, start + 2 * step), max(start, start + 2 * step))
            if other is not None:
                inside = inside.filter(lambda v: (v <= other) if lower else (v >= other))
            out_start = limit if exclusive else limit - step
            outside = st.integers(
                min(out_start, out_start - 5 * step), max(out_start, out_start - 5 * step)
            )
        elif lower:
            inside = st.floats(limit, limit + width, exclude_min=exclusive)
            outside = st.floats(limit - width, limit, exclude_max=not exclusive)
        else:
            inside = st.floats(limit - width, limit, exclude_max=exclusive)
            outside = st.floats(limit, limit + width, exclude_min=not exclusive)
        return inside, outside
    low = prop.get("minLength" if bound.endswith("Length") else "minItems", 0)
    high = prop.get("maxLength" if bound.endswith("Length") else "maxItems", limit + 3)
    if bound.startswith("min"):
        inside_n = st.integers(limit, min(limit + 2, high))
        outside_n = st.integers(max(limit - 3, 0), limit - 1) if limit > 0 else None
    else:
        inside_n = st.integers(max(limit - 2, low), limit)
        outside_n = st.integers(limit + 1, limit + 3)
    if bound.endswith("Length"):
        make: Any = lambda n: "x" * n  # noqa: E731
    else:
        item = _value(prop.get("items", {}), defs)
        make = lambda n: [item] * n  # noqa: E731
    return inside_n.map(make), None if outside_n is None else outside_n.map(make)


def _refused_only_by_rules(model: type[BaseModel], exc: ValidationError) -> bool:
    rules = getattr(model, "RULES", {})
    return all(
        e["type"] == "value_error"
        and any(str(e["msg"]).removeprefix("Value error, ").startswith(f) for f in rules)
        for e in exc.errors()
    )


def _states_range(message: str, field: str, prop: dict[str, Any], bound: str) -> bool:
    part = next((p for p in message.split("; ") if p.startswith(f"{field}:")), "")
    if not part:
        return False
    limit = prop[bound]
    if bound in _BOUNDS:
        return f"{limit:g}" in part and "allowed:" in part
    if bound == "minLength" and limit == 1 and "must not be blank" in part:
        return True  # a name or serial: the blank text is refused as such
    unit = "character" if bound.endswith("Length") else "item"
    return re.search(rf"\b{limit}\b", part) is not None and unit in part


@pytest.mark.parametrize(("model", "field", "bound"), CASES)
@settings(max_examples=8)
@given(data=st.data())
def test_just_inside_is_accepted_and_just_outside_is_refused_naming_the_field(
    model: type[RequestModel], field: str, bound: str, data: st.DataObject
) -> None:
    schema = model.model_json_schema()
    defs = schema.get("$defs", {})
    prop = _non_null(schema["properties"][field], defs)
    base = _body(schema, defs)
    inside, outside = _inside_outside(prop, bound, defs)

    body = {**base, field: data.draw(inside, label="inside")}
    try:
        model.model_validate(body)
    except ValidationError as exc:
        assert _refused_only_by_rules(model, exc), (body, exc.errors())

    if outside is None:
        return
    body = {**base, field: data.draw(outside, label="outside")}
    with pytest.raises(ValidationError) as caught:
        model.model_validate(body)
    errors = caught.value.errors()
    assert any(e["loc"][:1] == (field,) for e in errors), errors
    message = validation_message([dict(e) for e in errors], model)
    assert _states_range(message, field, prop, bound), message


def test_every_request_model_is_walked() -> None:
    models = {case.values[0] for case in CASES}
    assert len(models) >= 30
    names = {m.__name__ for m in models}
    assert {"BenchCreate", "AcceptanceIn", "RunCreate"} <= names
