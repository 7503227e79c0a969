"""The audit page (supervisor or admin): verify the keyed chain that every record enters, with
or without a checkpoint kept outside the database, and download a checkpoint to keep.

The same services as ``GET/POST /api/v1/audit/verify`` and ``GET /api/v1/audit/checkpoint``
(DESIGN.md §9): these routes parse, call and render. Verifying walks every entry (about a
second per 10 000 on PostgreSQL), so it runs when asked, not on every visit.
"""

from __future__ import annotations

import json
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Form, Request
from fastapi.responses import Response

from app.db.audit import AuditVerification, Checkpoint
from app.db.models import Role, User
from app.deps import SessionDep, csrf_guard, require_page_role
from app.services import audit as svc
from app.services.errors import Conflict
from app.web.templating import render

router = APIRouter(include_in_schema=False, dependencies=[Depends(csrf_guard)])

SupervisorPage = Annotated[User, Depends(require_page_role(Role.supervisor))]

_CHECKPOINT_FIELDS = ("entries", "head", "issued_at", "key_id", "signature")


def _page(
    request: Request,
    *,
    result: AuditVerification | None = None,
    against: Checkpoint | None = None,
    error: str | None = None,
    pasted: str = "",
    error_checkpoint: str | None = None,
    status_code: int = 200,
) -> Response:
    return render(
        request,
        "audit.html",
        {
            "title": "Audit",
            "result": result,
            "against": against,
            "error": error,
            "pasted": pasted,
            "error_checkpoint": error_checkpoint,
        },
        status_code=status_code,
    )


@router.get("/logbook/audit")
def audit_page(request: Request, user: SupervisorPage) -> Response:
    return _page(request)


def _parse_checkpoint(text: str) -> Checkpoint:
    """A checkpoint from its JSON (as downloaded), or ValueError saying what is wrong."""
    try:
        data: Any = json.loads(text)
    except ValueError:
        raise ValueError(
            "the checkpoint is not JSON: paste the file as it was downloaded"
        ) from None
    if not isinstance(data, dict):
        raise ValueError(
            "the checkpoint must be a JSON object with " + ", ".join(_CHECKPOINT_FIELDS)
        )
    missing = [f for f in _CHECKPOINT_FIELDS if f not in data]
    if missing:
        raise ValueError("the checkpoint lacks " + ", ".join(missing))
    entries = data["entries"]
    if not isinstance(entries, int) or isinstance(entries, bool) or entries < 0:
        raise ValueError("entries: a whole number, 0 or more")
    texts = {f: data[f] for f in _CHECKPOINT_FIELDS[1:]}
    if not all(isinstance(v, str) and len(v) <= 100 for v in texts.values()):
        raise ValueError("head, issued_at, key_id and signature must be short texts")
    return Checkpoint(entries=entries, **texts)


@router.post("/logbook/audit/verify")
def audit_verify_page(
    request: Request,
    user: SupervisorPage,
    session: SessionDep,
    checkpoint: Annotated[str, Form(max_length=2000)] = "",
) -> Response:
    pasted = checkpoint.strip()
    if not pasted:
        return _page(request, result=svc.verify(session))
    try:
        cp = _parse_checkpoint(pasted)
    except ValueError as exc:
        return _page(request, error=str(exc), pasted=pasted, status_code=422)
    return _page(request, result=svc.verify_against(session, cp), against=cp, pasted=pasted)


@router.get("/logbook/audit/checkpoint.json")
def audit_checkpoint_download(
    request: Request, user: SupervisorPage, session: SessionDep
) -> Response:
    try:
        cp = svc.checkpoint(session)
    except Conflict as exc:  # the chain does not verify: say so on the page, no file
        return _page(request, error_checkpoint=exc.message, status_code=409)
    return Response(
        json.dumps(cp.as_dict(), indent=2) + "\n",
        media_type="application/json",
        headers={
            "Content-Disposition": f'attachment; filename="surveyless-checkpoint-{cp.entries}.json"',
            "Cache-Control": "no-store",
        },
    )
