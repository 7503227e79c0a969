"""The keyed audit chain: verify it, with or without a checkpoint, and issue checkpoints."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends
from pydantic import Field

from app.api.schemas import ApiModel, AuditVerifyPublic, RequestModel
from app.db.audit import AuditVerification, Checkpoint
from app.db.models import Role
from app.db.users import Principal
from app.deps import ApiUser, SessionDep, require_api_role
from app.services import audit as svc

router = APIRouter(tags=["audit"])

_HEX64 = r"^[0-9a-f]{64}$"


class CheckpointPublic(ApiModel):
    """A signed statement of the chain's head: keep it outside the database."""

    entries: int = Field(ge=0, description="Entries in the chain when it was issued")
    head: str = Field(pattern=_HEX64, description="The MAC of entry `entries` (hex)")
    issued_at: str = Field(
        max_length=40, description="When it was issued (UTC, ISO 8601); signed with the rest"
    )
    key_id: str = Field(
        pattern=r"^[0-9a-f]{16}$", description="Names the key it is signed with (not the key)"
    )
    signature: str = Field(
        pattern=_HEX64, description="HMAC-SHA256 of the other fields with the chain's key"
    )


class CheckpointIn(RequestModel, CheckpointPublic):
    pass


class VerifyRequest(RequestModel):
    checkpoint: CheckpointIn


def _public(result: AuditVerification) -> AuditVerifyPublic:
    return AuditVerifyPublic(
        ok=result.ok,
        entries=result.entries,
        first_bad_entry=result.first_bad_entry,
        reason=result.reason,
    )


@router.get(
    "/audit/verify",
    response_model=AuditVerifyPublic,
    summary="Recompute the audit chain from the stored records and report the first bad entry",
)
def audit_verify(_user: ApiUser, session: SessionDep) -> AuditVerifyPublic:
    return _public(svc.verify(session))


@router.post(
    "/audit/verify",
    response_model=AuditVerifyPublic,
    summary="Verify the chain and that it still reaches a checkpoint",
)
def audit_verify_checkpoint(
    body: VerifyRequest, _user: ApiUser, session: SessionDep
) -> AuditVerifyPublic:
    cp = body.checkpoint
    checkpoint = Checkpoint(
        entries=cp.entries,
        head=cp.head,
        issued_at=cp.issued_at,
        key_id=cp.key_id,
        signature=cp.signature,
    )
    return _public(svc.verify_against(session, checkpoint))


@router.get(
    "/audit/checkpoint",
    response_model=CheckpointPublic,
    summary="A signed statement of the chain's head (supervisor or admin)",
)
def audit_checkpoint(
    _user: Annotated[Principal, Depends(require_api_role(Role.supervisor))],
    session: SessionDep,
) -> CheckpointPublic:
    return CheckpointPublic(**svc.checkpoint(session).as_dict())
