"""Schemas of the bench endpoints (API.md, "Benches")."""

from __future__ import annotations

from datetime import datetime
from typing import Any, ClassVar, Literal

from pydantic import Field

from app.physics.defaults import MAX_LATITUDE_DEG
from app.schemas.base import ApiModel, Line, RequestModel
from app.sim import PLATFORM_MODELS
from app.sim.shelf import DEFAULT_SHELF_SIZE, MAX_SHELF_SIZE

__all__ = [
    "ActionOut",
    "BenchCreate",
    "BenchCreated",
    "BenchDataSheet",
    "BenchEventPublic",
    "BenchEventsPublic",
    "BenchPublic",
    "BenchSummary",
    "BenchesPublic",
    "DataSheet",
    "DataSheetRow",
    "DataSheetSection",
    "PlatformModelsPublic",
    "PlatformPublic",
    "ShelfPublic",
    "ShelfUnitCreate",
    "ShelfUnitPublic",
    "ShelfUnitView",
]

MAX_SEED = 2**63 - 1
"""Largest seed: a signed 64-bit integer (the ``BigInteger`` column on SQLite and PostgreSQL).
2⁶³ seeds cannot be searched by replaying a log offline (2³¹ could, in days on a laptop)."""


class BenchCreate(RequestModel):
    RULES: ClassVar[dict[str, str]] = {
        "site_id": "an existing site's id (GET /api/v1/sites)",
        "latitude_deg": "required unless site_id gives the latitude",
    }

    name: Line = Field(min_length=1, max_length=200)
    latitude_deg: float | None = Field(
        default=None,
        ge=-MAX_LATITUDE_DEG,
        le=MAX_LATITUDE_DEG,
        description=f"set latitude; beyond ±{MAX_LATITUDE_DEG:g}° sec φ diverges; optional with a "
        "site_id (the site's latitude is used)",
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
    shelf_size: int = Field(
        default=DEFAULT_SHELF_SIZE,
        ge=0,
        le=MAX_SHELF_SIZE,
        description="units on the bench's shelf at creation (serials drawn from the seed)",
    )
    shelf_one_of_each_fault: bool = Field(
        default=False,
        description="give one distinct stock unit each fault kind (a training shelf; needs "
        "shelf_size ≥ 5); which unit has which fault stays hidden",
    )


class ShelfUnitPublic(ApiModel):
    """One unit on a bench's shelf: what a technician may know of it (never its faults)."""

    model: str
    serial: str
    location: Literal["shelf", "mounted"]
    origin: Literal["stock", "added"]
    bias_pot_turns: dict[str, float] | None = Field(
        description="knob positions left on the unit (north/east/vertical), turns; null when "
        "never mounted on this bench"
    )
    drift_pot_turns: dict[str, float] | None = Field(
        description="knob positions left on the unit (north/east/azimuth), turns; null when "
        "never mounted on this bench"
    )


class ShelfUnitView(ShelfUnitPublic):
    """A unit in ``GET /benches/{id}/shelf``: ``faults`` filled for a supervisor or admin."""

    faults: list[str] | None = Field(
        default=None,
        description="the unit's hidden faults: only in a supervisor's or admin's view, null "
        "for a technician",
    )


class ShelfPublic(ApiModel):
    data: list[ShelfUnitView]
    count: int


class ShelfUnitCreate(RequestModel):
    """A unit a supervisor puts on the shelf (stored as an ``add_shelf_unit`` bench event)."""

    model: Literal[tuple(PLATFORM_MODELS)]  # type: ignore[valid-type]
    serial: Line = Field(min_length=1, max_length=64, pattern=r"\S")


class DataSheetRow(ApiModel):
    key: str
    quantity: str
    value: float | str
    unit: str
    note: str


class DataSheetSection(ApiModel):
    key: str
    title: str
    rows: list[DataSheetRow]


class DataSheet(ApiModel):
    """A data sheet as a maintenance manual gives it, read from the spec sheets."""

    model: str
    kind: Literal["platform", "table"]
    title: str
    sections: list[DataSheetSection]


class PlatformModelsPublic(ApiModel):
    data: list[DataSheet]
    count: int


class BenchDataSheet(ApiModel):
    table: DataSheet
    platforms: list[DataSheet]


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
    platforms_on_hand: list[PlatformPublic] = Field(
        description="units mounted on this bench at least once (the logbook's record)"
    )
    shelf: list[ShelfUnitPublic] = Field(
        default_factory=list, description="the units on hand (GET /benches/{id}/shelf)"
    )
    seed: int | None = Field(default=None, description=SEED_DESCRIPTION)


class ActionOut(ApiModel):
    event_id: int
    sequence: int
    action: str
    sim_time_s: float
    readings: dict[str, Any]

    @classmethod
    def of(cls, event: Any, readings: dict[str, Any]) -> ActionOut:
        """The answer to a stored action: its event row (``id``, ``sequence``, ``action``,
        ``sim_time_s``) and the readings it produced."""
        return cls(
            event_id=event.id,
            sequence=event.sequence,
            action=event.action,
            sim_time_s=event.sim_time_s,
            readings=readings,
        )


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
