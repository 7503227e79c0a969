"""Base classes of every request and response schema."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict

__all__ = ["MAX_ID", "ApiModel", "RequestModel"]

#: Largest record id: every id column is a 32-bit integer on both databases, so a larger id in
#: a path or a query cannot name a record (and would overflow PostgreSQL's ``integer``).
MAX_ID = 2**31 - 1


class RequestModel(BaseModel):
    """Every request body: unknown fields rejected, numbers finite (API.md), types strict (a
    JSON ``true`` or ``"38"`` is not a number). Page forms, whose values are text, validate with
    ``model_validate(..., strict=False)``."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)


class ApiModel(BaseModel):
    """Every response body."""

    model_config = ConfigDict(from_attributes=True)
