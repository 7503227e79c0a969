"""The pages of every area. Areas that later work fills say plainly what they will hold."""

from __future__ import annotations

import math
from typing import Annotated

from fastapi import APIRouter, Depends, Form, Request
from fastapi.responses import RedirectResponse, Response

from app.db.base import utcnow
from app.db.models import ReadoutDevice, Role, User
from app.deps import PageUser, SessionDep, TokenIdPath, csrf_guard, require_page_role
from app.physics.defaults import MAX_LATITUDE_DEG
from app.schemas.sites import SiteCreate
from app.services import accounts, sites
from app.services import benches as bench_service
from app.services.errors import Conflict, Invalid
from app.sim import READOUT_LABELS
from app.web.templating import render

router = APIRouter(include_in_schema=False, dependencies=[Depends(csrf_guard)])

SupervisorPage = Annotated[User, Depends(require_page_role(Role.supervisor))]


@router.get("/")
def dashboard(request: Request, user: PageUser, session: SessionDep) -> Response:
    return render(
        request,
        "dashboard.html",
        {
            "title": "Dashboard",
            "sites": sites.list_sites(session),
            "benches": bench_service.list_summaries(session),
            "readout_labels": READOUT_LABELS,
        },
    )


def _sites_page(
    request: Request,
    session: SessionDep,
    *,
    errors: dict[str, str] | None = None,
    values: dict[str, str] | None = None,
    status_code: int = 200,
) -> Response:
    return render(
        request,
        "sites.html",
        {
            "title": "Sites",
            "sites": sites.list_sites(session),
            "errors": errors or {},
            "values": values or {},
            "readout_labels": READOUT_LABELS,
            "max_latitude": MAX_LATITUDE_DEG,
        },
        status_code=status_code,
        hx_block="content",
    )


@router.get("/sites")
def sites_page(request: Request, user: PageUser, session: SessionDep) -> Response:
    return _sites_page(request, session)


def _parse_float(raw: str, field: str, low: float, high: float, errors: dict[str, str]) -> float:
    try:
        value = float(raw)
    except ValueError:
        errors[field] = f"Enter a number from {low:g} to {high:g}."
        return math.nan
    if not math.isfinite(value) or not low <= value <= high:
        errors[field] = f"Must be from {low:g} to {high:g}."
    return value


@router.post("/sites")
def sites_create(
    request: Request,
    user: SupervisorPage,
    session: SessionDep,
    name: Annotated[str, Form(max_length=200)] = "",
    latitude_deg: Annotated[str, Form(max_length=50)] = "",
    latitude_uncertainty_arcmin: Annotated[str, Form(max_length=50)] = "1",
    readout_device: Annotated[str, Form(max_length=50)] = "synchro_bridge",
    table_model: Annotated[str, Form(max_length=200)] = "Société Genevoise PI-2",
    platform_model: Annotated[str, Form(max_length=200)] = "",
) -> Response:
    errors: dict[str, str] = {}
    values = {
        "name": name,
        "latitude_deg": latitude_deg,
        "latitude_uncertainty_arcmin": latitude_uncertainty_arcmin,
        "readout_device": readout_device,
        "table_model": table_model,
        "platform_model": platform_model,
    }
    name = name.strip()
    if not name:
        errors["name"] = "Give the site a name."
    lat = _parse_float(
        latitude_deg,
        "latitude_deg",
        -MAX_LATITUDE_DEG,
        MAX_LATITUDE_DEG,
        errors,
    )
    unc = _parse_float(latitude_uncertainty_arcmin, "latitude_uncertainty_arcmin", 0, 60, errors)
    try:
        device = ReadoutDevice(readout_device)
    except ValueError:
        errors["readout_device"] = "Choose the synchro bridge or the angle indicator."
        device = ReadoutDevice.synchro_bridge
    if not errors:
        try:
            body = SiteCreate(
                name=name,
                latitude_deg=lat,
                latitude_uncertainty_arcmin=unc,
                readout_device=device,
                table_model=table_model.strip(),
                platform_model=platform_model.strip(),
            )
            sites.create_site(session, body, actor=user)
            return RedirectResponse("/sites", status_code=303)
        except Conflict as exc:  # the one conflict: the name is taken
            errors["name"] = exc.message
        except Invalid as exc:
            errors[exc.field or "name"] = exc.message
    return _sites_page(request, session, errors=errors, values=values, status_code=422)


def _account_page(
    request: Request,
    user: User,
    session: SessionDep,
    new_token: str | None = None,
    status_code: int = 200,
    error: str | None = None,
) -> Response:
    tokens = accounts.list_tokens(session, user)
    return render(
        request,
        "account.html",
        {
            "title": "Account",
            "tokens": tokens,
            "new_token": new_token,
            "error": error,
            "now": utcnow(),
        },
        status_code=status_code,
        hx_block="content",
    )


@router.get("/account")
def account_page(request: Request, user: PageUser, session: SessionDep) -> Response:
    return _account_page(request, user, session)


@router.post("/account/tokens")
def account_token_create(
    request: Request,
    user: PageUser,
    session: SessionDep,
    label: Annotated[str, Form(max_length=200)] = "",
    expires_in_days: Annotated[str, Form(max_length=10)] = "",
    read_only: Annotated[str, Form(max_length=10)] = "",
) -> Response:
    days = None
    if expires_in_days.strip():
        if (
            not expires_in_days.strip().isdigit()
            or not 1 <= int(expires_in_days) <= accounts.TOKEN_MAX_DAYS
        ):
            return _account_page(
                request,
                user,
                session,
                status_code=422,
                error=f"Expiry must be a whole number of days from 1 to {accounts.TOKEN_MAX_DAYS}.",
            )
        days = int(expires_in_days)
    try:
        issued = accounts.issue_token(
            session, user, label=label.strip(), expires_in_days=days, read_only=bool(read_only)
        )
    except Invalid as exc:
        return _account_page(request, user, session, status_code=422, error=exc.message)
    return _account_page(request, user, session, new_token=issued.token)


@router.post("/account/tokens/{token_id}/revoke")
def account_token_revoke(
    request: Request, token_id: TokenIdPath, user: PageUser, session: SessionDep
) -> Response:
    accounts.revoke_own_token(session, user, token_id)
    return _account_page(request, user, session)
