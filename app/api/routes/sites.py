"""Sites (DESIGN.md §1.1): where a test facility stands, with its latitude and readout device."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, Query, status

from app.csvout import csv_response
from app.db.models import Role
from app.db.users import Principal
from app.deps import ApiUser, SessionDep, require_api_role
from app.schemas.sites import SiteCreate, SitePublic, SitesPublic
from app.services import sites as svc

router = APIRouter(tags=["sites"])

SupervisorUser = Annotated[Principal, Depends(require_api_role(Role.supervisor))]


@router.get(
    "/sites",
    response_model=SitesPublic,
    summary="All sites, by name",
    responses={200: {"content": {"text/csv": {}}}},
)
def get_sites(
    _user: ApiUser,
    session: SessionDep,
    format: Annotated[Literal["json", "csv"], Query()] = "json",
) -> Any:
    data = svc.list_sites(session)
    if format == "csv":
        return csv_response(data, list(SitePublic.model_fields), "sites.csv")
    return SitesPublic(data=data, count=len(data))


@router.post(
    "/sites",
    response_model=SitePublic,
    status_code=status.HTTP_201_CREATED,
    summary="Create a site (supervisor or admin)",
)
def post_site(body: SiteCreate, user: SupervisorUser, session: SessionDep) -> SitePublic:
    return svc.create_site(session, body, actor=user)


__all__ = ["router"]
