"""Verification of the tamper-evident audit chain."""

from __future__ import annotations

from fastapi import APIRouter

from app.api.schemas import AuditVerifyPublic
from app.deps import ApiUser, SessionDep
from app.services import audit as svc

router = APIRouter(tags=["audit"])


@router.get(
    "/audit/verify",
    response_model=AuditVerifyPublic,
    summary="Recompute the audit hash chain and report the first bad entry",
)
def audit_verify(_user: ApiUser, session: SessionDep) -> AuditVerifyPublic:
    result = svc.verify(session)
    return AuditVerifyPublic(
        ok=result.ok, entries=result.entries, first_bad_entry=result.first_bad_entry
    )
