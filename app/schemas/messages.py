"""Validation messages that name each field and what is allowed.

Used by the error handlers (``app/errors.py``) and by pages that show a form's errors beside its
fields, so both say the same thing. Pure pydantic: no HTTP.
"""

from __future__ import annotations

import math
from typing import Any

from pydantic import BaseModel

__all__ = [
    "RANGE_ERROR_TYPES",
    "body_model_of",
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


def body_model_of(route: Any) -> type[BaseModel] | None:
    """The pydantic model of a route's JSON body, if it has one."""
    body_field = getattr(route, "body_field", None)
    annotation = getattr(getattr(body_field, "field_info", None), "annotation", None)
    for candidate in (annotation, *getattr(annotation, "__args__", ())):
        if isinstance(candidate, type) and issubclass(candidate, BaseModel):
            return candidate
    return None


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
    for meta in field_info.metadata:
        for attr, symbol in (("ge", "≤"), ("gt", "<")):
            if getattr(meta, attr, None) is not None:
                low = f"{getattr(meta, attr):g} {symbol} "
        for attr, symbol in (("le", "≤"), ("lt", "<")):
            if getattr(meta, attr, None) is not None:
                high = f" {symbol} {getattr(meta, attr):g}"
    if not low and not high:
        return ""
    return f" (allowed: {low}{parts[-1]}{high})"


def validation_message(errors: list[dict[str, Any]], model: type[BaseModel] | None = None) -> str:
    """One line naming each invalid field, its problem and its allowed range."""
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
        name = _field_name(loc)
        extra = range_text(model, loc) if kind in RANGE_ERROR_TYPES else _allowed(error)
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
            elif not isinstance(value, str | int | float | bool | None):
                item.pop("input")
        clean.append(item)
    return clean


def _plain(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value if isinstance(value, int | float | str) else str(value)
