"""The caller's own account and API tokens."""

from __future__ import annotations

from datetime import datetime, timedelta

from fastapi import APIRouter, HTTPException, status
from pydantic import Field, model_validator

from app.api.schemas import ApiModel, RequestModel, UserPublic
from app.deps import ApiUser, SessionDep, TokenIdPath
from app.schemas.base import Line
from app.services import accounts

router = APIRouter(tags=["account"])


class TokenCreate(RequestModel):
    label: Line = Field(default="", max_length=200)
    #: Absent: :data:`~app.services.accounts.TOKEN_DEFAULT_DAYS` (90).
    expires_in_days: int | None = Field(default=None, ge=1, le=accounts.TOKEN_MAX_DAYS)
    #: A read-only token may only GET and HEAD: every other request is a 403.
    read_only: bool = False


class TokenPublic(ApiModel):
    id: int
    label: str
    prefix: str
    created_at: datetime
    #: Always set: a token stored without one expires 90 days after it was made.
    expires_at: datetime | None
    revoked_at: datetime | None
    last_used_at: datetime | None
    read_only: bool

    @model_validator(mode="after")
    def _default_expiry(self) -> TokenPublic:
        if self.expires_at is None:
            self.expires_at = self.created_at + timedelta(days=accounts.TOKEN_DEFAULT_DAYS)
        return self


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


#: Why ``POST /me/tokens`` is refused to every bearer token.
TOKENS_NOT_FROM_TOKENS = (
    "a token may not issue tokens: tokens are issued from a signed-in browser session "
    "(your account page, /account) or the CLI (surveyless token add NAME)"
)


@router.post(
    "/me/tokens",
    response_model=TokenCreated,
    status_code=status.HTTP_201_CREATED,
    summary="Issue a new token: refused to tokens (403); use the account page or the CLI",
    responses={403: {"description": TOKENS_NOT_FROM_TOKENS}},
)
def add_token(body: TokenCreate, user: ApiUser) -> TokenCreated:
    """Always a 403 once the body is valid: every API request carries a token, and a token
    that could mint tokens would outlive its own expiry and revocation through its children
    (issue 11). The body is still validated first, so a bad one is a 422 naming its field."""
    raise HTTPException(status_code=status.HTTP_403_FORBIDDEN, detail=TOKENS_NOT_FROM_TOKENS)


@router.delete(
    "/me/tokens/{token_id}", response_model=TokenPublic, summary="Revoke one of your tokens"
)
def delete_token(token_id: TokenIdPath, user: ApiUser, session: SessionDep) -> TokenPublic:
    return TokenPublic.model_validate(accounts.revoke_own_token(session, user, token_id))
