"""The JSON API under ``/api/v1``: one router per resource, all included here."""

from __future__ import annotations

from fastapi import APIRouter, Depends

from app.api.query_check import no_unknown_query
from app.api.routes import analysis, audit, benches, logbook, me, procedures, shelf, sites, users
from app.api.schemas import ERROR_RESPONSES

__all__ = ["router"]

router = APIRouter(
    prefix="/api/v1", responses=ERROR_RESPONSES, dependencies=[Depends(no_unknown_query)]
)
router.include_router(me.router)
router.include_router(users.router)
router.include_router(sites.router)
router.include_router(benches.router)
router.include_router(shelf.router)
router.include_router(logbook.router)
router.include_router(audit.router)
router.include_router(analysis.router)
router.include_router(procedures.router)
