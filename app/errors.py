"""Error responses: every client mistake gets a clear message and the right status, never a 500.

Validation errors keep FastAPI's ``detail`` list (``loc``, ``msg``, ``type``) and add a
one-line ``message`` naming each field and what is allowed.
"""

from __future__ import annotations

import logging
import math
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, RedirectResponse, Response
from pydantic import BaseModel
from starlette.exceptions import HTTPException as StarletteHTTPException

from app.deps import CsrfError, LoginRequired, PageForbidden

__all__ = ["ErrorBody", "install_error_handlers", "validation_message"]

log = logging.getLogger("surveyless")


class ErrorBody(BaseModel):
    """The body of every error response."""

    detail: Any
    message: str | None = None


def _is_api(request: Request) -> bool:
    return request.url.path.startswith("/api/")


def _field_name(loc: tuple[Any, ...] | list[Any]) -> str:
    parts = [str(p) for p in loc if p not in ("body", "query", "path", "header", "form")]
    return ".".join(parts) or "body"


def _allowed(error: dict[str, Any]) -> str:
    ctx = error.get("ctx") or {}
    kind = error.get("type", "")
    if kind in {"greater_than_equal", "greater_than", "less_than_equal", "less_than"}:
        return ""  # pydantic's message already states the bound
    if kind == "extra_forbidden":
        return " (unknown field; see the OpenAPI schema for the allowed fields)"
    if kind == "finite_number":
        return " (numbers must be finite)"
    if "expected" in ctx:
        return f" (allowed: {ctx['expected']})"
    return ""


def validation_message(errors: list[dict[str, Any]]) -> str:
    parts = []
    for error in errors:
        name = _field_name(error.get("loc", ()))
        parts.append(f"{name}: {error.get('msg', 'invalid')}{_allowed(error)}")
    return "; ".join(parts)


def _jsonable_errors(errors: list[Any]) -> list[dict[str, Any]]:
    clean = []
    for error in errors:
        item = {k: v for k, v in dict(error).items() if k in ("loc", "msg", "type", "input")}
        ctx = error.get("ctx")
        if ctx:
            item["ctx"] = {k: _plain(v) for k, v in ctx.items()}
        if "input" in item:
            value = item["input"]
            if isinstance(value, float) and not math.isfinite(value):
                item["input"] = str(value)
            elif not isinstance(value, str | int | float | bool | None):
                item.pop("input")
        clean.append(item)
    return clean


def _plain(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value if isinstance(value, int | float | str) else str(value)


def install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(RequestValidationError)
    async def _validation(request: Request, exc: RequestValidationError) -> Response:
        errors = _jsonable_errors(list(exc.errors()))
        message = validation_message(errors)
        if _is_api(request):
            return JSONResponse(status_code=422, content={"detail": errors, "message": message})
        from app.web.templating import render_error

        return render_error(request, 422, "The form could not be accepted", message)

    @app.exception_handler(ValueError)
    async def _value_error(request: Request, exc: ValueError) -> Response:
        # Domain functions raise ValueError naming the field and its range.
        if _is_api(request):
            return JSONResponse(status_code=422, content={"detail": str(exc), "message": str(exc)})
        from app.web.templating import render_error

        return render_error(request, 422, "The input could not be accepted", str(exc))

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException) -> Response:
        headers = getattr(exc, "headers", None)
        if _is_api(request) or request.url.path in ("/health", "/openapi.json"):
            return JSONResponse(
                status_code=exc.status_code,
                content={"detail": exc.detail, "message": str(exc.detail)},
                headers=headers,
            )
        from app.web.templating import render_error

        return render_error(
            request, exc.status_code, _title(exc.status_code), str(exc.detail), headers
        )

    @app.exception_handler(LoginRequired)
    async def _login(request: Request, exc: LoginRequired) -> Response:
        url = f"/login?next={exc.next_url}"
        if request.headers.get("hx-request"):
            return Response(status_code=200, headers={"HX-Redirect": url})
        return RedirectResponse(url, status_code=303)

    @app.exception_handler(PageForbidden)
    async def _forbidden(request: Request, exc: PageForbidden) -> Response:
        from app.web.templating import render_error

        return render_error(
            request, 403, "Not allowed", f"This page needs the {exc.role.value} role or higher."
        )

    @app.exception_handler(CsrfError)
    async def _csrf(request: Request, exc: CsrfError) -> Response:
        from app.web.templating import render_error

        return render_error(
            request,
            403,
            "Form expired",
            "The form's security token is missing or does not match this session. "
            "Reload the page and try again.",
        )

    @app.exception_handler(Exception)
    async def _unexpected(request: Request, exc: Exception) -> Response:  # pragma: no cover
        log.exception("unhandled error on %s %s", request.method, request.url.path)
        return JSONResponse(status_code=500, content={"detail": "internal error", "message": None})


def _title(code: int) -> str:
    return {
        400: "Bad request",
        401: "Login required",
        403: "Not allowed",
        404: "Not found",
        405: "Method not allowed",
        409: "Conflict",
        413: "Too large",
        429: "Too many tries",
    }.get(code, "Error")
