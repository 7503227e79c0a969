"""The users page (admin only): every user with their role and state; change a role,
deactivate or activate a user, and see and revoke a user's API tokens and browser sessions.

The same services as ``/api/v1/users…`` and ``surveyless user …`` (every change audited);
these routes parse, call and render. Every form carries the session's CSRF token.
"""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import APIRouter, Depends, Form, Path, Request
from fastapi.responses import RedirectResponse, Response

from app.db.base import utcnow
from app.db.models import Role, User
from app.db.users import USERNAME_PATTERN
from app.deps import SessionDep, TokenIdPath, csrf_guard, require_page_role
from app.schemas.base import MAX_ID
from app.services import accounts
from app.services.errors import Conflict
from app.web.templating import render

router = APIRouter(include_in_schema=False, dependencies=[Depends(csrf_guard)])

AdminPage = Annotated[User, Depends(require_page_role(Role.admin))]
UsernamePath = Annotated[str, Path(pattern=USERNAME_PATTERN, max_length=64)]
SessionIdPath = Annotated[int, Path(ge=1, le=MAX_ID)]


def _page(
    request: Request,
    session: SessionDep,
    *,
    selected: str | None = None,
    error: str | None = None,
    status_code: int = 200,
) -> Response:
    users = accounts.list_users(session)
    context: dict[str, object] = {
        "title": "Users",
        "users": users,
        "roles": [r.value for r in Role],
        "selected": None,
        "tokens": [],
        "sessions": [],
        "error": error,
        "now": utcnow(),
    }
    if selected is not None:
        context["selected"] = accounts.get_user(session, selected)
        context["tokens"] = accounts.list_user_tokens(session, selected)
        context["sessions"] = accounts.list_user_sessions(session, selected)
        context["title"] = f"User {selected}"
    return render(request, "users.html", context, status_code=status_code)


def _back(username: str | None = None) -> Response:
    return RedirectResponse(f"/users/{username}" if username else "/users", status_code=303)


@router.get("/users")
def users_page(request: Request, _admin: AdminPage, session: SessionDep) -> Response:
    return _page(request, session)


@router.get("/users/{username}")
def user_page(
    request: Request, username: UsernamePath, _admin: AdminPage, session: SessionDep
) -> Response:
    return _page(request, session, selected=username)


@router.post("/users/{username}/role")
def user_role(
    request: Request,
    username: UsernamePath,
    admin: AdminPage,
    session: SessionDep,
    role: Annotated[Literal["technician", "supervisor", "admin"], Form()],
) -> Response:
    try:
        accounts.change_role(session, username, Role(role), actor=admin.username)
    except Conflict as exc:
        return _page(request, session, error=exc.message, status_code=409)
    return _back()


@router.post("/users/{username}/active")
def user_active(
    request: Request,
    username: UsernamePath,
    admin: AdminPage,
    session: SessionDep,
    active: Annotated[Literal["0", "1"], Form()],
) -> Response:
    try:
        accounts.set_active(session, username, active == "1", actor=admin.username)
    except Conflict as exc:
        return _page(request, session, error=exc.message, status_code=409)
    return _back()


@router.post("/users/{username}/tokens/{token_id}/revoke")
def user_token_revoke(
    username: UsernamePath, token_id: TokenIdPath, admin: AdminPage, session: SessionDep
) -> Response:
    accounts.revoke_user_token(session, username, token_id, actor=admin.username)
    return _back(username)


@router.post("/users/{username}/sessions/{session_id}/revoke")
def user_session_revoke(
    username: UsernamePath, session_id: SessionIdPath, admin: AdminPage, session: SessionDep
) -> Response:
    accounts.revoke_user_session(session, username, session_id, actor=admin.username)
    return _back(username)


@router.post("/users/{username}/sessions/revoke")
def user_sessions_revoke(username: UsernamePath, admin: AdminPage, session: SessionDep) -> Response:
    accounts.revoke_user_sessions(session, username, actor=admin.username)
    return _back(username)
