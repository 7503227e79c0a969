"""Login, logout and the first-run page (create the first admin on an empty database)."""

from __future__ import annotations

import re
import secrets
from typing import Annotated, TypedDict

from fastapi import APIRouter, Depends, Form, Request
from fastapi.responses import RedirectResponse, Response
from sqlalchemy.orm import Session

from app.config import Settings
from app.db.session import end_read
from app.db.users import resolve_session
from app.deps import CSRF_COOKIE, SESSION_COOKIE, SessionDep, SettingsDep, csrf_guard
from app.services import accounts
from app.services.accounts import MIN_PASSWORD_LENGTH, USERNAME_PATTERN
from app.services.errors import Conflict, Invalid, Throttled, Unauthenticated
from app.web.templating import render

router = APIRouter(include_in_schema=False, dependencies=[Depends(csrf_guard)])


def _is_https(request: Request) -> bool:
    """Whether the browser reached us over https. ``X-Forwarded-Proto`` counts only from a
    trusted proxy: uvicorn applies it to the scheme then (``SURVEYLESS_FORWARDED_ALLOW_IPS``,
    see :func:`app.cli.uvicorn_options`), and it is never read here."""
    return request.url.scheme == "https"


def _safe_next(next_url: str | None) -> str:
    if (
        not next_url
        or not next_url.startswith("/")
        or next_url.startswith("//")
        or "\\" in next_url
    ):
        return "/"
    return next_url


def _anonymous_csrf(request: Request, session: Session) -> tuple[str, bool]:
    """The token a login or first-run form must carry: the session's when one is live
    (re-login), else a double-submit cookie's (made fresh when absent)."""
    cookie = request.cookies.get(SESSION_COOKIE)
    record = resolve_session(session, cookie) if cookie else None
    end_read(session)
    if record is not None:
        return record.csrf_token, False
    token = request.cookies.get(CSRF_COOKIE)
    if token and len(token) >= 20:
        return token, False
    return secrets.token_urlsafe(32), True


def _with_csrf_cookie(request: Request, response: Response, token: str, fresh: bool) -> Response:
    if fresh:
        response.set_cookie(
            CSRF_COOKIE,
            token,
            httponly=True,
            samesite="strict",
            secure=_is_https(request),
            path="/",
        )
    return response


def _login_form(
    request: Request,
    session: Session,
    *,
    error: str | None = None,
    held: bool = False,
    username: str = "",
    next_url: str = "/",
    status_code: int = 200,
) -> Response:
    token, fresh = _anonymous_csrf(request, session)
    response = render(
        request,
        "login.html",
        {
            "error": error,
            "held": held,
            "username": username,
            "next_url": next_url,
            "form_csrf": token,
            "title": "Log in",
        },
        status_code=status_code,
    )
    return _with_csrf_cookie(request, response, token, fresh)


def _client_address(request: Request) -> str:
    """The peer's address; a trusted proxy's ``X-Forwarded-For`` has been applied to it by
    uvicorn (only with ``SURVEYLESS_FORWARDED_ALLOW_IPS``), and it is never read here."""
    return request.client.host if request.client else "unknown"


class _Limits(TypedDict):
    max_failures: int
    window_s: int
    lifetime_s: int
    global_max_failures: int
    global_window_s: int
    known_s: int


def _limits(settings: Settings) -> _Limits:
    """The login throttle's settings, as :func:`app.services.accounts.log_in` takes them."""
    return {
        "max_failures": settings.login_max_failures,
        "window_s": settings.login_window_s,
        "lifetime_s": settings.session_lifetime_s,
        "global_max_failures": settings.login_global_max_failures,
        "global_window_s": settings.login_global_window_s,
        "known_s": settings.login_known_days * 86400,
    }


def _held_back(
    request: Request, session: Session, exc: Throttled, *, username: str, next_url: str
) -> Response:
    """The login page saying why and until when a login is held back (429, Retry-After)."""
    response = _login_form(
        request,
        session,
        error=exc.message,
        held=True,
        username=username,
        next_url=next_url,
        status_code=429,
    )
    response.headers["Retry-After"] = str(exc.wait_s)
    return response


@router.get("/login")
def login_page(request: Request, session: SessionDep, next: str = "/") -> Response:
    if accounts.user_count(session) == 0:
        return RedirectResponse("/setup", status_code=303)
    return _login_form(request, session, next_url=_safe_next(next))


def _session_response(
    request: Request, settings: SettingsDep, cookie_value: str, next_url: str
) -> Response:
    response = RedirectResponse(_safe_next(next_url), status_code=303)
    response.set_cookie(
        SESSION_COOKIE,
        cookie_value,
        max_age=settings.session_lifetime_s,
        httponly=True,
        samesite="lax",
        secure=_is_https(request),
        path="/",
    )
    response.delete_cookie(CSRF_COOKIE, path="/")
    return response


@router.post("/login")
def login_submit(
    request: Request,
    session: SessionDep,
    settings: SettingsDep,
    username: Annotated[str, Form(max_length=200)] = "",
    password: Annotated[str, Form(max_length=1000)] = "",
    next: Annotated[str, Form(max_length=2000)] = "/",
) -> Response:
    username = username.strip()
    address = _client_address(request)
    next_url = _safe_next(next)
    if not username or not password:
        return _login_form(
            request,
            session,
            error="Enter your username and password.",
            username=username,
            next_url=next_url,
            status_code=422,
        )
    try:
        logged_in = accounts.log_in(
            session,
            username=username,
            password=password,
            address=address,
            old_cookie=request.cookies.get(SESSION_COOKIE),
            **_limits(settings),
        )
    except Throttled as exc:
        return _held_back(request, session, exc, username=username, next_url=next_url)
    except Unauthenticated as exc:
        return _login_form(
            request,
            session,
            error=exc.message,
            username=username,
            next_url=next_url,
            status_code=401,
        )
    return _session_response(request, settings, logged_in.cookie_value, next_url)


@router.post("/logout")
def logout(request: Request, session: SessionDep) -> Response:
    accounts.log_out(session, request.cookies.get(SESSION_COOKIE))
    response = RedirectResponse("/login", status_code=303)
    response.delete_cookie(SESSION_COOKIE, path="/")
    return response


def _setup_form(
    request: Request,
    session: Session,
    *,
    errors: dict[str, str] | None = None,
    values: dict[str, str] | None = None,
    status_code: int = 200,
) -> Response:
    token, fresh = _anonymous_csrf(request, session)
    response = render(
        request,
        "setup.html",
        {
            "errors": errors or {},
            "values": values or {},
            "form_csrf": token,
            "min_password": MIN_PASSWORD_LENGTH,
            "title": "First run",
        },
        status_code=status_code,
    )
    return _with_csrf_cookie(request, response, token, fresh)


def _already_set_up(request: Request) -> Response:
    """The answer to a first-run form once the first administrator exists (409): a page that
    says so, with a link to log in."""
    return render(request, "setup_done.html", {"title": "Already set up"}, status_code=409)


@router.get("/setup")
def setup_page(request: Request, session: SessionDep) -> Response:
    if accounts.user_count(session) > 0:
        return RedirectResponse("/login", status_code=303)
    return _setup_form(request, session)


@router.post("/setup")
def setup_submit(
    request: Request,
    session: SessionDep,
    settings: SettingsDep,
    username: Annotated[str, Form(max_length=200)] = "",
    full_name: Annotated[str, Form(max_length=200)] = "",
    password: Annotated[str, Form(max_length=1000)] = "",
    password_repeat: Annotated[str, Form(max_length=1000)] = "",
) -> Response:
    if accounts.user_count(session) > 0:
        return _already_set_up(request)
    username = username.strip()
    errors: dict[str, str] = {}
    if not re.fullmatch(USERNAME_PATTERN, username):
        errors["username"] = "1 to 64 letters, digits, dots, dashes or underscores."
    if len(password) < MIN_PASSWORD_LENGTH:
        errors["password"] = f"At least {MIN_PASSWORD_LENGTH} characters."
    elif password != password_repeat:
        errors["password_repeat"] = "The two passwords differ."
    if not errors:
        try:
            accounts.setup_first_admin(
                session, username=username, full_name=full_name.strip(), password=password
            )
        except Conflict:  # another first run won meanwhile
            return _already_set_up(request)
        except Invalid as exc:
            errors["username"] = exc.message
    if errors:
        return _setup_form(
            request,
            session,
            errors=errors,
            values={"username": username, "full_name": full_name},
            status_code=422,
        )
    try:
        logged_in = accounts.log_in(
            session,
            username=username,
            password=password,
            address=_client_address(request),
            **_limits(settings),
        )
    except Throttled as exc:  # the account exists; logging in waits like any other
        return _held_back(request, session, exc, username=username, next_url="/")
    return _session_response(request, settings, logged_in.cookie_value, "/")
