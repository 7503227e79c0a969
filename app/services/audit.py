"""Audit use cases: verify the tamper-evident chain (the logbook's trust model, DESIGN.md §9)."""

from __future__ import annotations

from sqlalchemy.orm import Session

from app.db.audit import AuditVerification, verify_audit
from app.db.session import end_read

__all__ = ["verify"]


def verify(session: Session) -> AuditVerification:
    """Recompute the chain from the stored entries; the first bad entry, if any."""
    result = verify_audit(session)
    end_read(session)
    return result
