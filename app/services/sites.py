"""Site use cases: list the sites, create one (the API and the Sites page)."""

from __future__ import annotations

from sqlalchemy.orm import Session

from app.db import sites as store
from app.db.session import end_read, writing
from app.db.users import Identity
from app.schemas.sites import SiteCreate, SitePublic
from app.services.errors import Conflict

__all__ = ["create_site", "get_site", "list_sites"]


def list_sites(session: Session) -> list[SitePublic]:
    data = [SitePublic.model_validate(s) for s in store.list_sites(session)]
    end_read(session)
    return data


def get_site(session: Session, site_id: int) -> SitePublic | None:
    """The site, or None when there is none with that id."""
    site = store.get_site(session, site_id)
    end_read(session)
    return SitePublic.model_validate(site) if site is not None else None


def create_site(session: Session, body: SiteCreate, *, actor: Identity) -> SitePublic:
    """Create a site.

    Raises
    ------
    Conflict
        A site of that name exists.
    """
    with writing(session):
        if store.get_site_by_name(session, body.name) is not None:
            raise Conflict(f"a site named {body.name!r} already exists")
        site = store.insert_site(
            session,
            name=body.name,
            latitude_deg=body.latitude_deg,
            latitude_uncertainty_arcmin=body.latitude_uncertainty_arcmin,
            readout_device=body.readout_device,
            table_model=body.table_model,
            platform_model=body.platform_model,
            actor=actor,
        )
    return SitePublic.model_validate(site)
