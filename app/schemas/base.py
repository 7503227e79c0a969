"""Base classes of every request and response schema."""

from __future__ import annotations

import re
from typing import Annotated, Any, ClassVar

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator
from pydantic_core import PydanticCustomError

__all__ = [
    "CONTROL_CHARACTERS",
    "MAX_ID",
    "ApiModel",
    "Line",
    "NonBlankLine",
    "NonBlankText",
    "RequestModel",
    "Text",
    "no_bool",
    "no_control",
]

#: NUL and the other control characters: never in a name, serial or label (PostgreSQL refuses
#: NUL in text, and none of them has a place in one line of text).
_SURROGATE = re.compile("[\ud800-\udfff]")
CONTROL_CHARACTERS = re.compile(r"[\x00-\x1f\x7f]")


def no_control(value: str) -> str:
    """``value`` unless it holds a control character (a ValueError saying so, for a 422)."""
    if CONTROL_CHARACTERS.search(value):
        raise ValueError("must not contain control characters (such as NUL, tab or newline)")
    return value


def _no_nul(value: str) -> str:
    if "\x00" in value:
        raise ValueError("must not contain NUL characters")
    return value


def _not_blank(value: str) -> str:
    if not value.strip():
        raise ValueError("must not be blank")
    return value


def _pattern(regex: str) -> Any:
    """The rule a text validator applies, stated in the JSON Schema (``pattern``) for tools;
    validation stays the validator's, with its message naming the field."""
    return Field(json_schema_extra={"pattern": regex})


_LINE = r"[^\x00-\x1f\x7f]"
_TEXT = r"[^\x00]"
#: One line of text: a name, a serial, a label.
Line = Annotated[str, AfterValidator(no_control), _pattern(f"^{_LINE}*$")]
#: One line that says something: not only spaces.
NonBlankLine = Annotated[
    str,
    AfterValidator(no_control),
    AfterValidator(_not_blank),
    _pattern(rf"^{_LINE}*[^\x00-\x1f\x7f\s]{_LINE}*$"),
]
#: Free text (notes, reasons): several lines allowed, never NUL (PostgreSQL refuses it).
Text = Annotated[str, AfterValidator(_no_nul), _pattern(f"^{_TEXT}*$")]
#: Free text that says something.
NonBlankText = Annotated[
    str,
    AfterValidator(_no_nul),
    AfterValidator(_not_blank),
    _pattern(rf"^{_TEXT}*[^\x00\s]{_TEXT}*$"),
]

#: Largest record id: every id column is a 32-bit integer on both databases, so a larger id in
#: a path or a query cannot name a record (and would overflow PostgreSQL's ``integer``).
MAX_ID = 2**31 - 1


def no_bool(value: Any) -> Any:
    """``value`` unless a JSON ``true``/``false`` (Python takes them for 1/0: ``Literal[1]``
    would accept ``true``)."""
    if isinstance(value, bool):
        raise ValueError("a boolean is not one of the choices")
    return value


def _rules_in_schema(schema: dict[str, Any], cls: type) -> None:
    """A model's :attr:`RequestModel.RULES` in its JSON Schema: ``x-rules`` (field → rule) and
    a line of the description, for tools and readers."""
    rules: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        rules |= getattr(klass, "__dict__", {}).get("RULES", {})
    if not rules:
        return
    schema["x-rules"] = dict(rules)
    lines = "; ".join(f"{field}: {rule}" for field, rule in rules.items())
    text = "Rules the schema cannot state (a 422 naming the field): " + lines
    description = schema.get("description")
    schema["description"] = f"{description}\n\n{text}" if description else text


class RequestModel(BaseModel):
    """Every request body: unknown fields rejected, numbers finite (API.md), types strict (a
    JSON ``true`` or ``"38"`` is not a number). Page forms, whose values are text, validate with
    ``model_validate(..., strict=False)``.

    :attr:`RULES` names the rules between fields (or on the stored state) that a JSON Schema
    cannot state, field → rule; they are published in the schema as ``x-rules`` and the
    description, and a request breaking one gets a 422 whose message starts with the field.
    """

    #: Cross-field rules, field → rule (see the class docstring); a subclass adds its own.
    RULES: ClassVar[dict[str, str]] = {}

    model_config = ConfigDict(
        extra="forbid", allow_inf_nan=False, strict=True, json_schema_extra=_rules_in_schema
    )

    @model_validator(mode="before")
    @classmethod
    def _no_lone_surrogates(cls, data: Any) -> Any:
        """A lone UTF-16 surrogate (``"\\ud800"`` in JSON) is no character: refused naming its
        field, before it can reach a codec or the database."""
        if isinstance(data, dict):
            for key, value in data.items():
                if isinstance(value, str) and _SURROGATE.search(value):
                    raise PydanticCustomError(
                        "lone_surrogate",
                        "{field}: contains a lone UTF-16 surrogate, which is not a character; "
                        "send the text as valid Unicode",
                        {"field": str(key)[:64]},
                    )
        return data

    @model_validator(mode="before")
    @classmethod
    def _integral_numbers(cls, data: Any) -> Any:
        """A JSON number with a zero fraction (``503.0``) is an integer (JSON Schema's
        ``integer`` includes it): taken for an ``int`` field as strict mode would not. Float
        fields take the int as before; ``true``/``false`` stay booleans."""
        if isinstance(data, dict):
            return {key: _integral(value) for key, value in data.items()}
        return data


def _integral(value: Any) -> Any:
    if isinstance(value, float) and value.is_integer() and abs(value) < 2**64:
        return int(value)
    if isinstance(value, list):
        return [_integral(v) for v in value]
    return value


class ApiModel(BaseModel):
    """Every response body."""

    model_config = ConfigDict(from_attributes=True)
