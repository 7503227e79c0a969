"""Verification of the tamper-evident audit chain."""

from __future__ import annotations

from fastapi import APIRouter

from app.api.schemas import AuditVerifyPublic
from app.db.audit import verify_audit
from app.deps import ApiUser, SessionDep

router = APIRouter(tags=["audit"])


@router.get(
    "/audit/verify",
    response_model=AuditVerifyPublic,
    summary="Recompute the audit hash chain and report the first bad entry",
)
def audit_verify(_user: ApiUser, session: SessionDep) -> AuditVerifyPublic:
    result = verify_audit(session)
    return AuditVerifyPublic(
        ok=result.ok, entries=result.entries, first_bad_entry=result.first_bad_entry
    )
