"""Rows and queries of sites."""

from __future__ import annotations

from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.audit import append_record, register_audited
from app.db.models import ReadoutDevice, Site
from app.db.users import Identity

__all__ = ["get_site", "get_site_by_name", "insert_site", "list_sites"]


def list_sites(session: Session) -> list[Site]:
    return list(session.execute(select(Site).order_by(Site.name)).scalars())


def get_site(session: Session, site_id: int) -> Site | None:
    return session.get(Site, site_id)


def get_site_by_name(session: Session, name: str) -> Site | None:
    return session.execute(select(Site).where(Site.name == name)).scalar_one_or_none()


def insert_site(
    session: Session,
    *,
    name: str,
    latitude_deg: float,
    readout_device: ReadoutDevice,
    latitude_uncertainty_arcmin: float = 1.0,
    table_model: str = "Société Genevoise PI-2",
    platform_model: str = "",
    actor: Identity | None = None,
) -> Site:
    """Insert a site row (with its audit entry); the service has validated it."""
    site = Site(
        name=name,
        latitude_deg=latitude_deg,
        latitude_uncertainty_arcmin=latitude_uncertainty_arcmin,
        readout_device=readout_device,
        table_model=table_model,
        platform_model=platform_model,
        created_by_id=actor.id if actor else None,
    )
    session.add(site)
    session.flush()
    append_record(
        session,
        actor=actor.username if actor else None,
        action="site.create",
        entity="sites",
        record=site,
    )
    return site


def _site_content(row: Any) -> dict[str, Any]:
    """What the audit chain holds of a site (every column)."""
    return {
        "name": row.name,
        "latitude_deg": row.latitude_deg,
        "latitude_uncertainty_arcmin": row.latitude_uncertainty_arcmin,
        "readout_device": row.readout_device,
        "table_model": row.table_model,
        "platform_model": row.platform_model,
        "created_at": row.created_at,
        "created_by_id": row.created_by_id,
    }


register_audited("sites", Site, _site_content)
