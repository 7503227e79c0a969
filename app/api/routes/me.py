"""The caller's own account and API tokens."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated

from fastapi import APIRouter, Depends, status
from pydantic import Field

from app.api.schemas import ApiModel, RequestModel, UserPublic
from app.db.models import Role
from app.db.users import Principal
from app.deps import ApiUser, SessionDep, TokenIdPath, require_api_role
from app.schemas.base import Line
from app.services import accounts

router = APIRouter(tags=["account"])


class TokenCreate(RequestModel):
    label: Line = Field(default="", max_length=200)
    expires_in_days: int | None = Field(default=None, ge=1, le=3650)
    #: A read-only token may only GET and HEAD: every other request is a 403.
    read_only: bool = False


class TokenPublic(ApiModel):
    id: int
    label: str
    prefix: str
    created_at: datetime
    expires_at: datetime | None
    revoked_at: datetime | None
    last_used_at: datetime | None
    read_only: bool


class TokenCreated(TokenPublic):
    token: str


class TokensPublic(ApiModel):
    data: list[TokenPublic]
    count: int


@router.get("/me", response_model=UserPublic, summary="Who the token belongs to")
def read_me(user: ApiUser) -> UserPublic:
    return UserPublic.model_validate(user)


@router.get("/me/tokens", response_model=TokensPublic, summary="Your API tokens")
def list_tokens(user: ApiUser, session: SessionDep) -> TokensPublic:
    rows = reversed(accounts.list_tokens(session, user))  # oldest first
    data = [TokenPublic.model_validate(r) for r in rows]
    return TokensPublic(data=data, count=len(data))


@router.post(
    "/me/tokens",
    response_model=TokenCreated,
    status_code=status.HTTP_201_CREATED,
    summary="Issue a new token (shown once)",
)
def add_token(body: TokenCreate, user: ApiUser, session: SessionDep) -> TokenCreated:
    issued = accounts.issue_token(
        session,
        user,
        label=body.label,
        expires_in_days=body.expires_in_days,
        read_only=body.read_only,
    )
    return TokenCreated(
        **TokenPublic.model_validate(issued.record).model_dump(), token=issued.token
    )


@router.delete(
    "/me/tokens/{token_id}", response_model=TokenPublic, summary="Revoke one of your tokens"
)
def delete_token(token_id: TokenIdPath, user: ApiUser, session: SessionDep) -> TokenPublic:
    return TokenPublic.model_validate(accounts.revoke_own_token(session, user, token_id))


class UsersPublic(ApiModel):
    data: list[UserPublic]
    count: int


@router.get("/users", response_model=UsersPublic, summary="All users (admin only)")
def list_users(
    _admin: Annotated[Principal, Depends(require_api_role(Role.admin))], session: SessionDep
) -> UsersPublic:
    data = [UserPublic.model_validate(u) for u in accounts.list_users(session)]
    return UsersPublic(data=data, count=len(data))
