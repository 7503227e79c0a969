"""Schemas of the bench endpoints (API.md, "Benches")."""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import Field

from app.physics.defaults import MAX_LATITUDE_DEG
from app.schemas.base import ApiModel, RequestModel

__all__ = [
    "ActionOut",
    "BenchCreate",
    "BenchCreated",
    "BenchEventPublic",
    "BenchEventsPublic",
    "BenchPublic",
    "BenchSummary",
    "BenchesPublic",
    "PlatformPublic",
]

MAX_SEED = 2**63 - 1
"""Largest seed: a signed 64-bit integer (the ``BigInteger`` column on SQLite and PostgreSQL).
2⁶³ seeds cannot be searched by replaying a log offline (2³¹ could, in days on a laptop)."""


class BenchCreate(RequestModel):
    name: str = Field(min_length=1, max_length=200)
    latitude_deg: float = Field(
        ge=-MAX_LATITUDE_DEG,
        le=MAX_LATITUDE_DEG,
        description=f"set latitude; beyond ±{MAX_LATITUDE_DEG:g}° sec φ diverges",
    )
    seed: int | None = Field(
        default=None,
        ge=0,
        le=MAX_SEED,
        description="seed of every hidden draw of this bench (a supervisor's or admin's, for "
        "training replays: a technician who sets it gets 403); without one the server draws it "
        "from a secure random source",
    )
    readout_device: Literal["synchro_bridge", "angle_indicator"] = "synchro_bridge"
    earth_preset: Literal["wgs84", "bott1971"] = "wgs84"
    site_id: int | None = Field(default=None, ge=1)


class PlatformPublic(ApiModel):
    id: int
    model: str
    serial: str


class BenchSummary(ApiModel):
    """A bench as every user sees it. The seed is not shown: with the (open) simulation it
    would give away the hidden truth; supervisors and admins see it (``seed`` of the created
    bench and of ``GET /benches/{id}``, and in /truth), a technician never."""

    id: int
    name: str
    latitude_deg: float
    readout_device: str
    earth_preset: str
    site_id: int | None
    sequence: int
    created_at: datetime
    created_by: str | None


SEED_DESCRIPTION = (
    "the bench's seed, shown to a supervisor or admin (training replays); null for a "
    "technician, who never sees it"
)


class BenchCreated(BenchSummary):
    seed: int | None = Field(default=None, description=SEED_DESCRIPTION)


class BenchesPublic(ApiModel):
    data: list[BenchSummary]
    count: int


class BenchPublic(BenchSummary):
    """What a technician can see; never the hidden truth."""

    sim_time_s: float
    mode: str | None
    platform: dict[str, Any] | None
    table: dict[str, Any]
    last_action: str | None
    last_readings: dict[str, Any] | None
    platforms_on_hand: list[PlatformPublic]
    seed: int | None = Field(default=None, description=SEED_DESCRIPTION)


class ActionOut(ApiModel):
    event_id: int
    sequence: int
    action: str
    sim_time_s: float
    readings: dict[str, Any]


class BenchEventPublic(ApiModel):
    id: int
    sequence: int
    action: str
    params: dict[str, Any]
    readings: dict[str, Any]
    sim_time_s: float
    user: str | None
    at: datetime


class BenchEventsPublic(ApiModel):
    data: list[BenchEventPublic]
    count: int
