"""The application factory: settings, database, middleware, routers, static files and the
offline API docs (Swagger UI served from ``static/vendor``, never a CDN).
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Callable, Iterable
from contextlib import asynccontextmanager, suppress
from typing import Any

import anyio.to_thread
from fastapi import Depends, FastAPI, Request
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.responses import HTMLResponse, JSONResponse, RedirectResponse, Response
from fastapi.routing import iter_route_contexts
from fastapi.staticfiles import StaticFiles
from sqlalchemy import Engine, text
from starlette.routing import BaseRoute, compile_path
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.config import Settings, get_settings, resolve_secret_key
from app.db import audit
from app.db.lookups import close_async_lookups, open_async_lookups
from app.db.session import (
    WORKER_THREADS,
    is_database_busy,
    is_database_unreachable,
    make_engine,
    make_session_factory,
)
from app.deps import SessionDep, page_auth
from app.errors import install_error_handlers
from app.idempotency import IdempotencyMiddleware

__all__ = ["create_app"]

DESCRIPTION = """Align a rotary tilt table to north and level without a survey crew, using the
inertial platforms under test as the reference (M. E. Bott, 1971), and keep it accurate through
a logbook of every platform's gyrocompass result.

Everything under `/api/v1` needs `Authorization: Bearer <token>` (create one with
`surveyless token add NAME`)."""


class BodyLimitMiddleware:
    """Refuse request bodies over ``max_bytes`` with 413 (declared or streamed)."""

    def __init__(self, app: ASGIApp, max_bytes: int) -> None:
        self.app = app
        self.max_bytes = max_bytes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = dict(scope.get("headers") or [])
        declared = headers.get(b"content-length")
        if declared is not None and (not declared.isdigit() or int(declared) > self.max_bytes):
            await self._too_large(send)
            return
        received = 0
        too_large = False

        async def limited_receive() -> Message:
            nonlocal received, too_large
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > self.max_bytes:
                    too_large = True
                    raise _BodyTooLarge()
            return message

        async def guarded_send(message: Message) -> None:
            # The app may have caught the refusal while reading the body (FastAPI turns any
            # body error into a 400): once the body is too large, only the 413 goes out.
            if not too_large:
                await send(message)

        with suppress(_BodyTooLarge):
            await self.app(scope, limited_receive, guarded_send)
        if too_large:
            await self._too_large(send)

    async def _too_large(self, send: Send) -> None:
        response = JSONResponse(
            status_code=413,
            content={
                "detail": f"request body larger than {self.max_bytes} bytes",
                "message": f"request body larger than {self.max_bytes} bytes",
            },
        )
        await response({"type": "http"}, _empty_receive, send)


CSP = (
    "default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; "
    "img-src 'self' data:; connect-src 'self'; frame-ancestors 'none'; base-uri 'self'; "
    "form-action 'self'"
)
#: Swagger UI starts from one inline script that FastAPI writes.
CSP_DOCS = CSP.replace("script-src 'self'", "script-src 'self' 'unsafe-inline'")


class SecurityHeadersMiddleware:
    """Everything is served from this machine, so the policy can be strict (no CDN, ever)."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        policy = CSP_DOCS if scope.get("path") == "/docs" else CSP

        path = str(scope.get("path", ""))
        https = scope.get("scheme") == "https"

        async def send_with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = list(message.get("headers", []))
                headers += [
                    (b"content-security-policy", policy.encode()),
                    (b"x-content-type-options", b"nosniff"),
                    (b"referrer-policy", b"same-origin"),
                    (b"x-frame-options", b"DENY"),
                ]
                # Pages and answers show the logbook, new tokens, the hidden truth: never kept
                # by a browser's or a proxy's cache (the static files are, they are public).
                if not path.startswith("/static/") and not any(
                    k.lower() == b"cache-control" for k, _ in headers
                ):
                    headers.append((b"cache-control", b"no-store"))
                if https:
                    headers.append((b"strict-transport-security", b"max-age=31536000"))
                message["headers"] = headers
            await send(message)

        await self.app(scope, receive, send_with_headers)


class HeadAsGetMiddleware:
    """``HEAD`` answered as ``GET`` without the body (RFC 9110 §9.3.2): FastAPI's routes list
    only ``GET``, so a monitor's or a proxy's ``HEAD`` was a 405."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope.get("method") != "HEAD":
            await self.app(scope, receive, send)
            return

        async def no_body(message: Message) -> None:
            if message["type"] == "http.response.body":
                message = {**message, "body": b""}
            await send(message)

        await self.app({**scope, "method": "GET"}, receive, no_body)


class AllowedMethodsMiddleware:
    """``OPTIONS`` answered 204 with ``Allow`` listing every method of the resource, and a 405's
    ``Allow`` made to list them all (RFC 9110 §9.3.7, §15.5.6).

    Starlette answers an unrouted method from the first route of the path alone, so on a path
    with ``GET`` and ``POST`` (two routes) a 405 said ``Allow: GET`` and ``OPTIONS`` was a 405.
    ``HEAD`` is allowed wherever ``GET`` is (:class:`HeadAsGetMiddleware`). No authentication:
    the methods are the public contract (docs/api.md), nothing of the data.
    """

    def __init__(self, app: ASGIApp, routes: Callable[[], Iterable[BaseRoute]]) -> None:
        self.app = app
        self.routes = routes

    def allowed(self, scope: Scope) -> list[str]:
        path = str(scope.get("path", ""))
        methods: set[str] = set()
        for route in iter_route_contexts(list(self.routes())):
            if route.methods and route.path and compile_path(route.path)[0].match(path):
                methods |= set(route.methods)
        if not methods:
            return []
        if "GET" in methods:
            methods.add("HEAD")
        methods.add("OPTIONS")
        return sorted(methods)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        if scope.get("method") == "OPTIONS":
            allowed = self.allowed(scope)
            if allowed:
                response = Response(status_code=204, headers={"Allow": ", ".join(allowed)})
                await response(scope, receive, send)
                return

        async def full_allow(message: Message) -> None:
            if message["type"] == "http.response.start" and message["status"] == 405:
                allowed = self.allowed(scope)
                if allowed:
                    headers = [
                        (k, v) for k, v in message.get("headers", []) if k.lower() != b"allow"
                    ]
                    headers.append((b"allow", ", ".join(allowed).encode()))
                    message = {**message, "headers": headers}
            await send(message)

        await self.app(scope, receive, full_allow)


class _BodyTooLarge(Exception):
    pass


async def _empty_receive() -> Message:
    return {"type": "http.disconnect"}


@asynccontextmanager
async def _lifespan(app: FastAPI) -> AsyncIterator[None]:
    # The pool is sized for exactly these threads and the event loop (app.db.session).
    anyio.to_thread.current_default_thread_limiter().total_tokens = WORKER_THREADS
    # PostgreSQL: the token, session and bench-stamp lookups awaited on this loop.
    await open_async_lookups(app.state.engine)
    try:
        yield
    finally:
        await close_async_lookups(app.state.engine)


def create_app(settings: Settings | None = None, *, engine: Engine | None = None) -> FastAPI:
    """Build the ASGI app for ``settings`` (default: from the environment).

    ``engine`` may be handed in (tests share one per database); otherwise one is made from
    ``settings.database_url``.
    """
    settings = settings or get_settings()
    secret_key = resolve_secret_key(settings)
    app = FastAPI(
        lifespan=_lifespan,
        title="Surveyless",
        version="0.1.0",
        description=DESCRIPTION,
        docs_url=None,
        redoc_url=None,
        openapi_url=None,
    )
    app.state.settings = settings
    app.state.secret_key = secret_key
    audit.use_secret(secret_key)  # the audit chain's MAC key is derived from it (DESIGN.md §9)
    engine = engine or make_engine(settings.database_url, echo=settings.sql_echo)
    app.state.engine = engine
    app.state.session_factory = make_session_factory(engine)

    install_error_handlers(app)
    app.add_middleware(IdempotencyMiddleware)  # innermost: inside the body limit
    app.add_middleware(BodyLimitMiddleware, max_bytes=settings.max_body_bytes)
    app.add_middleware(AllowedMethodsMiddleware, routes=lambda: app.router.routes)
    app.add_middleware(SecurityHeadersMiddleware)
    app.add_middleware(HeadAsGetMiddleware)

    from app.api import router as api_router
    from app.paths import STATIC_DIR
    from app.web.router import router as web_router

    app.include_router(api_router)
    app.include_router(web_router)
    app.mount("/static", StaticFiles(directory=str(STATIC_DIR)), name="static")

    @app.get("/favicon.ico", include_in_schema=False)
    def favicon() -> RedirectResponse:
        return RedirectResponse("/static/favicon.svg", status_code=308)

    @app.get("/health", tags=["health"], summary="Liveness check (no auth)")
    def health() -> dict[str, str]:
        return {"status": "ok"}

    @app.get(
        "/health/ready",
        tags=["health"],
        summary="Readiness check: the database answers (no auth)",
        responses={503: {"description": "the database cannot be reached"}},
    )
    def ready() -> Response:
        try:
            with engine.connect() as connection:
                connection.execute(text("SELECT 1"))
        except Exception as exc:
            if not (is_database_unreachable(exc) or is_database_busy(exc)):
                raise
            return JSONResponse(
                status_code=503,
                content={"status": "unavailable", "database": "unreachable"},
                headers={"Retry-After": "5"},
            )
        return JSONResponse({"status": "ready", "database": "ok"})

    @app.get("/openapi.json", include_in_schema=False)
    async def openapi(request: Request, session: SessionDep) -> dict[str, Any]:
        await _require_any_auth(request, session)
        return app.openapi()

    @app.get("/docs", include_in_schema=False, dependencies=[Depends(page_auth)])
    def docs() -> HTMLResponse:
        return get_swagger_ui_html(
            openapi_url="/openapi.json",
            title="Surveyless API",
            swagger_js_url="/static/vendor/swagger-ui/swagger-ui-bundle.js",
            swagger_css_url="/static/vendor/swagger-ui/swagger-ui.css",
            swagger_favicon_url="/static/vendor/swagger-ui/favicon-32x32.png",
        )

    return app


async def _require_any_auth(request: Request, session: Any) -> None:
    """The schema is for logged-in users and token holders alike."""
    from fastapi import HTTPException

    from app.deps import api_user, cookie_session

    if await cookie_session(request, session) is not None:
        return
    if request.headers.get("authorization"):
        await api_user(request, session, None)
        return
    raise HTTPException(
        status_code=401,
        detail="log in or send Authorization: Bearer <token>",
        headers={"WWW-Authenticate": "Bearer"},
    )
