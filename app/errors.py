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

__all__ = [
    "RANGE_ERROR_TYPES",
    "ErrorBody",
    "install_error_handlers",
    "range_text",
    "validation_message",
]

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


def _body_model(request: Request | None) -> type[BaseModel] | None:
    route = request.scope.get("route") if request is not None else None
    body_field = getattr(route, "body_field", None)
    annotation = getattr(getattr(body_field, "field_info", None), "annotation", None)
    for candidate in (annotation, *getattr(annotation, "__args__", ())):
        if isinstance(candidate, type) and issubclass(candidate, BaseModel):
            return candidate
    return None


def range_text(model: type[BaseModel] | None, loc: tuple[Any, ...] | list[Any]) -> str:
    """'allowed: -85 ≤ latitude_deg ≤ 85' from the schema's constraints, if it has them."""
    parts = [p for p in loc if p != "body"]
    field_info = None
    for part in parts:
        if model is None or not isinstance(part, str) or part not in model.model_fields:
            return ""
        field_info = model.model_fields[part]
        inner = field_info.annotation
        model = inner if isinstance(inner, type) and issubclass(inner, BaseModel) else None
    if field_info is None:
        return ""
    low = high = ""
    for meta in field_info.metadata:
        for attr, symbol in (("ge", "≤"), ("gt", "<")):
            if getattr(meta, attr, None) is not None:
                low = f"{getattr(meta, attr):g} {symbol} "
        for attr, symbol in (("le", "≤"), ("lt", "<")):
            if getattr(meta, attr, None) is not None:
                high = f" {symbol} {getattr(meta, attr):g}"
    if not low and not high:
        return ""
    return f" (allowed: {low}{parts[-1]}{high})"


def validation_message(errors: list[dict[str, Any]], request: Request | None = None) -> str:
    model = _body_model(request)
    parts = []
    for error in errors:
        loc = list(error.get("loc", ()))
        kind = error.get("type", "")
        msg = str(error.get("msg", "invalid")).removeprefix("Value error, ")
        if kind == "json_invalid":
            position = loc[1] if len(loc) > 1 else "?"
            parts.append(f"body: not valid JSON (error at character {position})")
            continue
        if loc == ["body"] and kind in {"model_attributes_type", "dict_type", "model_type"}:
            parts.append("body: must be a JSON object sent with Content-Type: application/json")
            continue
        if loc == ["body"] and kind == "value_error":
            parts.append(msg)  # a cross-field check: its message starts with the field name
            continue
        name = _field_name(loc)
        extra = range_text(model, loc) if kind in RANGE_ERROR_TYPES else _allowed(error)
        parts.append(f"{name}: {msg}{extra}")
    return "; ".join(parts)


RANGE_ERROR_TYPES = {"greater_than_equal", "greater_than", "less_than_equal", "less_than"}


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
        message = validation_message(errors, request)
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

    @app.exception_handler(ArithmeticError)
    async def _arithmetic(request: Request, exc: ArithmeticError) -> Response:
        # Inputs inside the schema's ranges should never get here; if a combination does,
        # it is still the input that cannot be computed, not a server fault.
        log.warning("arithmetic error on %s: %s", request.url.path, exc)
        message = (
            "these inputs cannot be computed (numeric overflow or division by zero); "
            "move them towards their defaults"
        )
        if _is_api(request):
            return JSONResponse(status_code=422, content={"detail": message, "message": message})
        from app.web.templating import render_error

        return render_error(request, 422, "The input could not be computed", message)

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
