"""Every page router, included in one place."""

from __future__ import annotations

from fastapi import APIRouter

from app.web import analysis, audit, auth, logbook, pages, procedures, run_links, users
from app.web.benches.routes import router as benches_router

__all__ = ["router"]

router = APIRouter()
router.include_router(auth.router)
router.include_router(pages.router)
router.include_router(analysis.router)
router.include_router(audit.router)
router.include_router(logbook.router)
router.include_router(benches_router)
router.include_router(procedures.router)
router.include_router(run_links.router)
router.include_router(users.router)
