"""Base classes of every request and response schema."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict

__all__ = ["ApiModel", "RequestModel"]


class RequestModel(BaseModel):
    """Every request body: unknown fields rejected, numbers finite (API.md)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class ApiModel(BaseModel):
    """Every response body."""

    model_config = ConfigDict(from_attributes=True)
