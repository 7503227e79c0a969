"""Validation messages that name each field and what is allowed.

Used by the error handlers (``app/errors.py``) and by pages that show a form's errors beside its
fields, so both say the same thing. Pure pydantic: no HTTP.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Annotated, Any, Literal, get_args, get_origin

from pydantic import BaseModel

__all__ = [
    "RANGE_ERROR_TYPES",
    "body_models_of",
    "jsonable_errors",
    "range_text",
    "validation_message",
]


def _field_name(loc: tuple[Any, ...] | list[Any]) -> str:
    parts = [str(p) for p in loc if p not in ("body", "query", "path", "header", "form")]
    return ".".join(parts) or "body"


def _allowed(error: dict[str, Any]) -> str:
    ctx = error.get("ctx") or {}
    kind = error.get("type", "")
    if kind in {"greater_than_equal", "greater_than", "less_than_equal", "less_than"}:
        return ""  # pydantic's message already states the bound
    if kind == "extra_forbidden":
        return " (unknown field; see the OpenAPI schema for the allowed fields)"
    if kind == "finite_number":
        return " (numbers must be finite)"
    if "expected" in ctx:
        return f" (allowed: {ctx['expected']})"
    return ""


def body_models_of(route: Any) -> tuple[type[BaseModel], ...]:
    """The pydantic models a route's JSON body may be: one, or each member of a union (through
    ``Annotated``, ``Optional`` and discriminated unions)."""
    body_field = getattr(route, "body_field", None)
    annotation = getattr(getattr(body_field, "field_info", None), "annotation", None)
    found: list[type[BaseModel]] = []

    def walk(tp: Any) -> None:
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            found.append(tp)
            return
        for arg in get_args(tp):
            walk(arg)

    walk(annotation)
    return tuple(found)


def _literal_values(annotation: Any) -> tuple[Any, ...]:
    return get_args(annotation) if get_origin(annotation) is Literal else ()


def _member_for(
    models: Sequence[type[BaseModel]], loc: list[Any]
) -> tuple[type[BaseModel] | None, list[Any]]:
    """The model an error's location lies in, and the location within it: a discriminated
    union's errors are located under the tag (``["body", "align", "duration_s"]``)."""
    inner = [p for p in loc if p != "body"]
    for model in models:
        if inner and inner[0] in model.model_fields:
            return model, inner
    for model in models:
        tags = [a for f in model.model_fields.values() for a in _literal_values(f.annotation)]
        if len(inner) > 1 and inner[0] in tags and inner[1] in model.model_fields:
            return model, inner[1:]
    return (models[0] if models else None), inner


def _constraints(field_info: Any) -> list[Any]:
    """The field's constraints, with those of an optional field's ``Annotated`` member
    (``Annotated[float, Field(ge=0)] | None`` keeps its bounds inside the union)."""
    found = list(field_info.metadata)
    for arg in get_args(field_info.annotation):
        if get_origin(arg) is Annotated:
            for meta in get_args(arg)[1:]:
                found.extend(getattr(meta, "metadata", [meta]))
    return found


def range_text(model: type[BaseModel] | None, loc: tuple[Any, ...] | list[Any]) -> str:
    """'allowed: -85 ≤ latitude_deg ≤ 85' from the schema's constraints, if it has them."""
    parts = [p for p in loc if p != "body"]
    field_info = None
    for part in parts:
        if model is None or not isinstance(part, str) or part not in model.model_fields:
            return ""
        field_info = model.model_fields[part]
        inner = field_info.annotation
        model = inner if isinstance(inner, type) and issubclass(inner, BaseModel) else None
    if field_info is None:
        return ""
    low = high = ""
    for meta in _constraints(field_info):
        for attr, symbol in (("ge", "≤"), ("gt", "<")):
            if getattr(meta, attr, None) is not None:
                low = f"{getattr(meta, attr):g} {symbol} "
        for attr, symbol in (("le", "≤"), ("lt", "<")):
            if getattr(meta, attr, None) is not None:
                high = f" {symbol} {getattr(meta, attr):g}"
    if not low and not high:
        return ""
    return f" (allowed: {low}{parts[-1]}{high})"


def validation_message(
    errors: list[dict[str, Any]], models: Sequence[type[BaseModel]] | type[BaseModel] = ()
) -> str:
    """One line naming each invalid field, its problem and its allowed range."""
    if isinstance(models, type):
        models = (models,)
    parts = []
    for error in errors:
        loc = list(error.get("loc", ()))
        kind = error.get("type", "")
        msg = str(error.get("msg", "invalid")).removeprefix("Value error, ")
        if kind == "json_invalid":
            position = loc[1] if len(loc) > 1 else "?"
            parts.append(f"body: not valid JSON (error at character {position})")
            continue
        if loc == ["body"] and kind in {"model_attributes_type", "dict_type", "model_type"}:
            parts.append("body: must be a JSON object sent with Content-Type: application/json")
            continue
        if loc == ["body"] and kind == "value_error":
            parts.append(msg)  # a cross-field check: its message starts with the field name
            continue
        ctx = error.get("ctx") or {}
        if kind in {"too_long", "too_short"} and isinstance(error.get("input"), str):
            # a length checked after a text validator: pydantic says "items after validation"
            most = kind == "too_long"
            count = ctx.get("max_length" if most else "min_length")
            msg = f"Text should have at {'most' if most else 'least'} {count} characters"
        model, inner = _member_for(models, loc)
        name = _field_name(inner)
        extra = range_text(model, inner) if kind in RANGE_ERROR_TYPES else _allowed(error)
        parts.append(f"{name}: {msg}{extra}")
    return "; ".join(parts)


RANGE_ERROR_TYPES = {"greater_than_equal", "greater_than", "less_than_equal", "less_than"}


def jsonable_errors(errors: list[Any]) -> list[dict[str, Any]]:
    clean = []
    for error in errors:
        item = {k: v for k, v in dict(error).items() if k in ("loc", "msg", "type", "input")}
        ctx = error.get("ctx")
        if ctx:
            item["ctx"] = {k: _plain(v) for k, v in ctx.items()}
        if "input" in item:
            value = item["input"]
            if isinstance(value, float) and not math.isfinite(value):
                item["input"] = str(value)
            elif isinstance(value, str):
                item["input"] = excerpt(value)
            elif not isinstance(value, int | float | bool | None):
                item.pop("input")
        if "msg" in item and isinstance(item["msg"], str):
            item["msg"] = excerpt(item["msg"], INPUT_EXCERPT * 2)
        clean.append(item)
    return clean


#: The most of a rejected input a 422 echoes back, in characters.
INPUT_EXCERPT = 80


def excerpt(text: str, limit: int = INPUT_EXCERPT) -> str:
    """At most ``limit`` characters of ``text`` (with "…" and the full length when cut), lone
    surrogates shown as ``\\udXXX`` so the answer is valid UTF-8."""
    if len(text) > limit:
        text = f"{text[:limit]}… ({len(text)} characters)"
    return text.encode("utf-8", "backslashreplace").decode("utf-8")


def _plain(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value if isinstance(value, int | float | str) else str(value)
