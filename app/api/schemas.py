"""Schema base classes and shared response models of the JSON API."""

from __future__ import annotations

from datetime import datetime

from app.errors import ErrorBody
from app.schemas.base import ApiModel, RequestModel

__all__ = ["ERROR_RESPONSES", "ApiModel", "AuditVerifyPublic", "RequestModel", "UserPublic"]


ERROR_RESPONSES: dict[int | str, dict[str, object]] = {
    400: {
        "model": ErrorBody,
        "description": "The body cannot be read: not JSON, not UTF-8, or a number of more than "
        "4300 digits",
    },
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
    503: {
        "model": ErrorBody,
        "description": "The database is busy or cannot be reached: retry after the "
        "`Retry-After` seconds",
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
    #: Why not ok, in words (None when ok).
    reason: str | None = None
