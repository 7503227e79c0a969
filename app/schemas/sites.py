"""Sites (DESIGN.md §1.1): where a test facility stands."""

from __future__ import annotations

from datetime import datetime

from pydantic import Field

from app.db.models import ReadoutDevice
from app.physics.defaults import MAX_LATITUDE_DEG
from app.schemas.base import ApiModel, Line, RequestModel

__all__ = ["SiteCreate", "SitePublic", "SitesPublic"]


class SiteCreate(RequestModel):
    name: Line = Field(min_length=1, max_length=200)
    latitude_deg: float = Field(
        ge=-MAX_LATITUDE_DEG,
        le=MAX_LATITUDE_DEG,
        description="site latitude, north positive; beyond ±85° a platform cannot gyrocompass",
    )
    latitude_uncertainty_arcmin: float = Field(
        default=1.0, ge=0, le=60, description="how well the latitude is known (1′ ≈ 1 mile)"
    )
    readout_device: ReadoutDevice = Field(
        default=ReadoutDevice.synchro_bridge,
        strict=False,  # JSON carries the value: "synchro_bridge" or "angle_indicator"
        description="synchro_bridge (10″) or angle_indicator (6′), thesis VI.C",
    )
    table_model: Line = Field(default="Société Genevoise PI-2", max_length=200)
    platform_model: Line = Field(default="", max_length=200)


class SitePublic(ApiModel):
    id: int
    name: str
    latitude_deg: float
    latitude_uncertainty_arcmin: float
    readout_device: ReadoutDevice
    table_model: str
    platform_model: str
    created_at: datetime


class SitesPublic(ApiModel):
    data: list[SitePublic]
    count: int
