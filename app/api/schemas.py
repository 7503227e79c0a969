"""Schema base classes and shared response models of the JSON API."""

from __future__ import annotations

from datetime import datetime

from pydantic import BaseModel, ConfigDict

from app.errors import ErrorBody

__all__ = ["ERROR_RESPONSES", "ApiModel", "AuditVerifyPublic", "RequestModel", "UserPublic"]


class RequestModel(BaseModel):
    """Every request body: unknown fields rejected, numbers finite (API.md)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class ApiModel(BaseModel):
    """Every response body."""

    model_config = ConfigDict(from_attributes=True)


ERROR_RESPONSES: dict[int | str, dict[str, object]] = {
    401: {"model": ErrorBody, "description": "Missing, unknown, revoked or expired bearer token"},
    403: {"model": ErrorBody, "description": "Your role may not do this"},
    404: {"model": ErrorBody, "description": "No such resource"},
    409: {
        "model": ErrorBody,
        "description": "Conflict with the current state (e.g. stale version)",
    },
    422: {
        "model": ErrorBody,
        "description": "Invalid input: the message names the field and its range",
    },
}


class UserPublic(ApiModel):
    id: int
    username: str
    full_name: str
    role: str
    created_at: datetime


class AuditVerifyPublic(ApiModel):
    ok: bool
    entries: int
    first_bad_entry: int | None
