"""Request dependencies shared by the JSON API and the pages: database session, settings,
the authenticated principal (bearer token for ``/api/v1``, session cookie for pages), role
checks and CSRF protection.
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Callable, Coroutine
from dataclasses import dataclass
from typing import Annotated, Any
from urllib.parse import quote

from fastapi import Depends, HTTPException, Path, Request, status
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session
from starlette.concurrency import run_in_threadpool

from app.config import Settings
from app.db.models import Role, User, WebSession
from app.db.session import end_read
from app.db.users import Principal, check_session_async
from app.schemas.base import MAX_ID
from app.security import constant_time_equal
from app.services import accounts

__all__ = [
    "CSRF_COOKIE",
    "CSRF_FIELD",
    "CSRF_HEADER",
    "SESSION_COOKIE",
    "ApiUser",
    "BenchIdPath",
    "LoginRequired",
    "PageAuth",
    "PageUser",
    "ResultIdPath",
    "SessionDep",
    "SettingsDep",
    "TokenIdPath",
    "cookie_session",
    "csrf_guard",
    "get_db",
    "require_api_role",
    "require_page_role",
]


SESSION_COOKIE = "surveyless_session"
CSRF_COOKIE = "surveyless_csrf"
CSRF_FIELD = "csrf_token"
CSRF_HEADER = "x-csrf-token"
UNSAFE_METHODS = frozenset({"POST", "PUT", "PATCH", "DELETE"})
#: What a read-only API token may send; any other method is a 403.
READ_METHODS = frozenset({"GET", "HEAD"})


async def get_db(request: Request) -> AsyncIterator[Session]:
    """The request's database session (no connection is taken until it is first used).

    The dependencies of this module are ``async``, so FastAPI does not hop to a worker thread
    for each of them; their one database lookup (the token or the session cookie) runs where
    is awaited on the loop without blocking it (``Lookup.one_or_none_async``).
    """
    session: Session = request.app.state.session_factory()
    try:
        yield session
    except BaseException:
        session.rollback()
        raise
    finally:
        session.close()


async def get_app_settings(request: Request) -> Settings:
    settings: Settings = request.app.state.settings
    return settings


SessionDep = Annotated[Session, Depends(get_db)]

#: Record ids in paths: 1 to :data:`~app.schemas.base.MAX_ID` (a larger one cannot name a record
#: and would overflow PostgreSQL's ``integer``): outside, a 422 naming the parameter and range.
BenchIdPath = Annotated[int, Path(ge=1, le=MAX_ID, description="the bench's id")]
TokenIdPath = Annotated[int, Path(ge=1, le=MAX_ID, description="the token's id")]
ResultIdPath = Annotated[int, Path(ge=1, le=MAX_ID, description="the result's id")]
SettingsDep = Annotated[Settings, Depends(get_app_settings)]


# --- API: bearer tokens ---------------------------------------------------------------


def _unauthorized(message: str) -> HTTPException:
    return HTTPException(
        status_code=status.HTTP_401_UNAUTHORIZED,
        detail=message,
        headers={"WWW-Authenticate": "Bearer"},
    )


#: Declares the bearer scheme in the OpenAPI schema (so /docs can "Authorize"); the header is
#: parsed below so every failure gets its own clear message.
bearer_scheme = HTTPBearer(
    auto_error=False, description="An API token from `surveyless token add NAME`."
)


async def api_user(
    request: Request,
    session: SessionDep,
    _credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer_scheme)],
) -> Principal:
    header = request.headers.get("authorization")
    if not header:
        raise _unauthorized("missing Authorization: Bearer <token> header")
    scheme, _, token = header.partition(" ")
    if scheme.lower() != "bearer" or not token.strip():
        raise _unauthorized("Authorization header must be 'Bearer <token>'")
    # the handler may compute for a while: the lookup holds no snapshot afterwards
    bearer = await accounts.authenticate_token_async(session, token.strip())
    if bearer is None:
        raise _unauthorized("token is unknown, revoked or expired")
    if bearer.read_only and request.method not in READ_METHODS:
        raise HTTPException(
            status_code=status.HTTP_403_FORBIDDEN,
            detail="this token is read-only: it may only GET and HEAD",
        )
    if accounts.token_use_due(bearer):  # at most every ten minutes per token: a short write
        await run_in_threadpool(accounts.record_token_use, session, bearer)
    request.state.user = bearer.principal
    return bearer.principal


ApiUser = Annotated[Principal, Depends(api_user)]


def require_api_role(role: Role) -> Callable[[Principal], Coroutine[Any, Any, Principal]]:
    """Dependency: the bearer's user, with at least ``role`` (403 otherwise)."""

    async def check(user: ApiUser) -> Principal:
        if not user.role.at_least(role):
            raise HTTPException(
                status_code=status.HTTP_403_FORBIDDEN,
                detail=f"this needs the {role.value} role or higher; you are {user.role.value}",
            )
        return user

    return check


# --- pages: session cookie ------------------------------------------------------------


class LoginRequired(Exception):
    """Raised by page dependencies; the handler redirects to the login page."""

    def __init__(self, next_url: str) -> None:
        self.next_url = next_url


class PageForbidden(Exception):
    def __init__(self, role: Role) -> None:
        self.role = role


@dataclass(frozen=True)
class PageAuthInfo:
    user: User
    web_session: WebSession


async def cookie_session(request: Request, session: Session) -> WebSession | None:
    """The live browser session of the request's cookie (with its user), or None."""
    cookie = request.cookies.get(SESSION_COOKIE)
    if not cookie:
        return None
    record = await check_session_async(session, cookie)
    end_read(session)  # never hold the database while the page computes
    return record


async def page_auth(request: Request, session: SessionDep) -> PageAuthInfo:
    record = await cookie_session(request, session)
    if record is None:
        target = request.url.path + (f"?{request.url.query}" if request.url.query else "")
        raise LoginRequired(quote(target, safe="/?=&"))
    info = PageAuthInfo(user=record.user, web_session=record)
    request.state.user = Principal.of(record.user)
    request.state.csrf_token = record.csrf_token
    return info


PageAuth = Annotated[PageAuthInfo, Depends(page_auth)]


async def page_user(auth: PageAuth) -> User:
    return auth.user


PageUser = Annotated[User, Depends(page_user)]


def require_page_role(role: Role) -> Callable[[User], Coroutine[Any, Any, User]]:
    async def check(user: PageUser) -> User:
        if not user.role.at_least(role):
            raise PageForbidden(role)
        return user

    return check


# --- CSRF -----------------------------------------------------------------------------


async def _submitted_csrf(request: Request) -> str | None:
    header = request.headers.get(CSRF_HEADER)
    if header:
        return header
    content_type = request.headers.get("content-type", "")
    if content_type.startswith(("application/x-www-form-urlencoded", "multipart/form-data")):
        form = await request.form()
        value = form.get(CSRF_FIELD)
        return value if isinstance(value, str) else None
    return None


class CsrfError(Exception):
    pass


async def csrf_guard(request: Request, session: SessionDep) -> None:
    """Reject a state-changing page request whose CSRF token does not match.

    Logged-in requests must carry the session's token (form field ``csrf_token`` or header
    ``X-CSRF-Token``, which the base layout adds to every htmx request). Anonymous forms
    (login, first run) use a double-submit cookie.
    """
    if request.method not in UNSAFE_METHODS:
        return
    submitted = await _submitted_csrf(request)
    if not submitted:
        raise CsrfError()
    record = await cookie_session(request, session)
    expected: str | None = record.csrf_token if record is not None else None
    if expected is None:
        expected = request.cookies.get(CSRF_COOKIE)
    if not expected or not constant_time_equal(expected, submitted):
        raise CsrfError()
