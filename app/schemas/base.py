"""Base classes of every request and response schema."""

from __future__ import annotations

import re
from typing import Annotated, Any

from pydantic import AfterValidator, BaseModel, ConfigDict, model_validator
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


#: One line of text: a name, a serial, a label.
Line = Annotated[str, AfterValidator(no_control)]
#: One line that says something: not only spaces.
NonBlankLine = Annotated[str, AfterValidator(no_control), AfterValidator(_not_blank)]
#: Free text (notes, reasons): several lines allowed, never NUL (PostgreSQL refuses it).
Text = Annotated[str, AfterValidator(_no_nul)]
#: Free text that says something.
NonBlankText = Annotated[str, AfterValidator(_no_nul), AfterValidator(_not_blank)]

#: Largest record id: every id column is a 32-bit integer on both databases, so a larger id in
#: a path or a query cannot name a record (and would overflow PostgreSQL's ``integer``).
MAX_ID = 2**31 - 1


class RequestModel(BaseModel):
    """Every request body: unknown fields rejected, numbers finite (API.md), types strict (a
    JSON ``true`` or ``"38"`` is not a number). Page forms, whose values are text, validate with
    ``model_validate(..., strict=False)``."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)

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


class ApiModel(BaseModel):
    """Every response body."""

    model_config = ConfigDict(from_attributes=True)
