"""Users, for administrators: list them, change a role, deactivate or activate one, and list
and revoke any user's API tokens and browser sessions (every change audited)."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Literal

from fastapi import APIRouter, Depends, Path

from app.api.routes.me import TokenPublic, TokensPublic
from app.api.schemas import ApiModel, RequestModel, UserPublic
from app.db.models import Role
from app.db.users import USERNAME_PATTERN, Principal
from app.deps import SessionDep, TokenIdPath, require_api_role
from app.schemas.base import MAX_ID
from app.services import accounts

router = APIRouter(tags=["users"])

Admin = Annotated[Principal, Depends(require_api_role(Role.admin))]
UsernamePath = Annotated[
    str, Path(pattern=USERNAME_PATTERN, max_length=64, description="the user's username")
]
SessionIdPath = Annotated[int, Path(ge=1, le=MAX_ID, description="the session's id")]


class UserAccount(UserPublic):
    #: False once deactivated: the user's tokens and sessions are refused.
    is_active: bool


class UsersPublic(ApiModel):
    data: list[UserAccount]
    count: int


class UserChange(RequestModel):
    """What to change; an absent field stays as it is."""

    role: Literal["technician", "supervisor", "admin"] | None = None
    is_active: bool | None = None


class SessionPublic(ApiModel):
    id: int
    created_at: datetime
    expires_at: datetime
    revoked_at: datetime | None


class SessionsPublic(ApiModel):
    data: list[SessionPublic]
    count: int


class SessionsRevoked(ApiModel):
    revoked: int


@router.get("/users", response_model=UsersPublic, summary="All users (admin only)")
def list_users(_admin: Admin, session: SessionDep) -> UsersPublic:
    data = [UserAccount.model_validate(u) for u in accounts.list_users(session)]
    return UsersPublic(data=data, count=len(data))


@router.get("/users/{username}", response_model=UserAccount, summary="One user (admin only)")
def read_user(username: UsernamePath, _admin: Admin, session: SessionDep) -> UserAccount:
    return UserAccount.model_validate(accounts.get_user(session, username))


@router.patch(
    "/users/{username}",
    response_model=UserAccount,
    summary="Change a user's role or deactivate/activate them (admin only, audited)",
)
def change_user(
    username: UsernamePath, body: UserChange, admin: Admin, session: SessionDep
) -> UserAccount:
    user = accounts.change_user(
        session,
        username,
        role=None if body.role is None else Role(body.role),
        active=body.is_active,
        actor=admin.username,
    )
    return UserAccount.model_validate(user)


@router.get("/users/{username}/tokens", response_model=TokensPublic, summary="A user's API tokens")
def list_user_tokens(username: UsernamePath, _admin: Admin, session: SessionDep) -> TokensPublic:
    rows = reversed(accounts.list_user_tokens(session, username))  # oldest first
    data = [TokenPublic.model_validate(r) for r in rows]
    return TokensPublic(data=data, count=len(data))


@router.delete(
    "/users/{username}/tokens/{token_id}",
    response_model=TokenPublic,
    summary="Revoke a user's token (admin only)",
)
def revoke_user_token(
    username: UsernamePath, token_id: TokenIdPath, admin: Admin, session: SessionDep
) -> TokenPublic:
    record = accounts.revoke_user_token(session, username, token_id, actor=admin.username)
    return TokenPublic.model_validate(record)


@router.get(
    "/users/{username}/sessions",
    response_model=SessionsPublic,
    summary="A user's browser sessions",
)
def list_user_sessions(
    username: UsernamePath, _admin: Admin, session: SessionDep
) -> SessionsPublic:
    rows = reversed(accounts.list_user_sessions(session, username))  # oldest first
    data = [SessionPublic.model_validate(r) for r in rows]
    return SessionsPublic(data=data, count=len(data))


@router.delete(
    "/users/{username}/sessions",
    response_model=SessionsRevoked,
    summary="End every live browser session of a user (admin only)",
)
def revoke_user_sessions(
    username: UsernamePath, admin: Admin, session: SessionDep
) -> SessionsRevoked:
    return SessionsRevoked(
        revoked=accounts.revoke_user_sessions(session, username, actor=admin.username)
    )


@router.delete(
    "/users/{username}/sessions/{session_id}",
    response_model=SessionPublic,
    summary="End one browser session of a user (admin only)",
)
def revoke_user_session(
    username: UsernamePath, session_id: SessionIdPath, admin: Admin, session: SessionDep
) -> SessionPublic:
    record = accounts.revoke_user_session(session, username, session_id, actor=admin.username)
    return SessionPublic.model_validate(record)
