"""Error responses, in one place: every client mistake gets a clear message and the right
status (a 500 means a server fault, logged).

- Validation errors keep FastAPI's ``detail`` list (``loc``, ``msg``, ``type``) and add a
  one-line ``message`` naming each field and what is allowed (``app/schemas/messages.py``).
- Domain errors of the services (``app/services/errors.py``) map to a status by their type
  (:func:`status_for`): pages use the same function for their inline messages.
- A database that cannot be had in time (SQLite's write lock, an exhausted pool) is a 503 with
  ``Retry-After``: the same request will succeed shortly.
- A database that cannot be reached at all (an outage: refused or dropped connections) is a
  503 saying so, as an HTML page on pages, with one log line per outage (not one traceback per
  request); the server keeps running and answers again as soon as the database is back.
- A database that cannot store a write — read-only (its file, folder or file system made
  read-only, a read-only engine or transaction), a full disk, a failed disk write — is a 503
  (read-only) or a 507 (full, I/O error) saying that nothing of the request was stored and
  reads still work, with one log line per fault (:func:`storage_fault_response`).
- A write refused by an append-only table's trigger (``app/db/append_only.py``) is a 409 that
  says so, never a 500 showing SQL (no route updates such a table; this is the guard).

API paths answer JSON; pages answer the error page (or its fragment for htmx).
"""

from __future__ import annotations

import logging
import time

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, RedirectResponse, Response
from pydantic import BaseModel
from sqlalchemy.exc import DBAPIError, OperationalError
from sqlalchemy.exc import TimeoutError as PoolTimeoutError
from starlette.exceptions import HTTPException as StarletteHTTPException

from app.db import append_only
from app.db.session import (
    StorageFault,
    is_database_busy,
    is_database_unreachable,
    storage_fault,
)
from app.deps import CsrfError, LoginRequired, PageForbidden
from app.schemas.messages import body_models_of, jsonable_errors, validation_message
from app.services.errors import (
    Conflict,
    DomainError,
    Forbidden,
    Invalid,
    NotFound,
    Throttled,
    Unauthenticated,
)
from app.web.templating import render_error

__all__ = ["ErrorBody", "install_error_handlers", "status_for", "storage_fault_response"]

log = logging.getLogger("surveyless")

#: Seconds a client is asked to wait after a 503 for a busy database.
BUSY_RETRY_AFTER_S = 1
#: Seconds a client is asked to wait after a 503 for an unreachable database.
OUTAGE_RETRY_AFTER_S = 5
#: An outage is one when failures come closer together than this: one log line for it.
OUTAGE_QUIET_S = 60.0
OUTAGE_MESSAGE = (
    "the database cannot be reached just now; nothing you entered before was lost. Try again "
    "in a moment: the server reconnects by itself when the database is back."
)


class _Outage:
    """When the current outage's last failure was (monotonic), to log each outage once."""

    last: float | None = None

    @classmethod
    def note(cls, request: Request, exc: BaseException) -> None:
        now = time.monotonic()
        if cls.last is None or now - cls.last > OUTAGE_QUIET_S:
            first = (
                str(exc).strip().splitlines()[0][:200] if str(exc).strip() else type(exc).__name__
            )
            log.error(
                "database unreachable (first seen on %s %s): %s — answering 503 until it is back",
                request.method,
                request.url.path,
                first,
            )
        cls.last = now


def database_unreachable_response(request: Request, exc: BaseException) -> Response:
    """The 503 of an outage (and its one log line)."""
    _Outage.note(request, exc)
    return _respond(
        request,
        503,
        OUTAGE_MESSAGE,
        title="Database unavailable",
        headers={"Retry-After": str(OUTAGE_RETRY_AFTER_S)},
    )


#: Per storage fault: the status, the page title and what the client is told.
STORAGE_FAULTS: dict[StorageFault, tuple[int, str, str]] = {
    "read-only": (
        503,
        "Database read-only",
        "the database is read-only just now (its file or disk cannot be written): nothing of "
        "this request was stored; everything stored before is kept and can still be read. "
        "Tell the administrator.",
    ),
    "full": (
        507,
        "Disk full",
        "the server's disk is full: nothing of this request was stored; everything stored "
        "before is kept and can still be read. Tell the administrator.",
    ),
    "io-error": (
        507,
        "Disk write failed",
        "the database could not write to its disk (an I/O error: a full disk, a file-size "
        "limit or a failing device): nothing of this request was stored; everything stored "
        "before is kept and can still be read. Tell the administrator.",
    ),
}
#: Seconds a client is asked to wait after a storage fault (it needs an administrator).
STORAGE_RETRY_AFTER_S = 60


class _StorageFaults:
    """When each storage fault was last seen (monotonic), to log each episode once."""

    last: dict[StorageFault, float] = {}  # noqa: RUF012 (process-wide, like _Outage.last)

    @classmethod
    def note(cls, request: Request, fault: StorageFault, exc: BaseException) -> None:
        now = time.monotonic()
        last = cls.last.get(fault)
        if last is None or now - last > OUTAGE_QUIET_S:
            text = str(getattr(exc, "orig", None) or exc).strip().splitlines()
            log.error(
                "database %s (first seen on %s %s): %s — writes answer %d until it is fixed",
                fault,
                request.method,
                request.url.path,
                text[0][:200] if text else type(exc).__name__,
                STORAGE_FAULTS[fault][0],
            )
        cls.last[fault] = now


def storage_fault_response(request: Request, exc: BaseException, fault: StorageFault) -> Response:
    """The answer to a write the database could not store (and the fault's one log line)."""
    _StorageFaults.note(request, fault, exc)
    status_code, title, message = STORAGE_FAULTS[fault]
    return _respond(
        request,
        status_code,
        message,
        title=title,
        headers={"Retry-After": str(STORAGE_RETRY_AFTER_S)},
    )


class ErrorBody(BaseModel):
    """The body of every error response."""

    detail: object
    message: str | None = None


def status_for(exc: DomainError) -> int:
    """The HTTP status of a domain error (the one mapping, for the API and the pages)."""
    if isinstance(exc, NotFound):
        return 404
    if isinstance(exc, Invalid):
        return 422
    if isinstance(exc, Forbidden):
        return 403
    if isinstance(exc, Conflict):
        return 409
    if isinstance(exc, Unauthenticated):
        return 401
    if isinstance(exc, Throttled):
        return 429
    return 400


def _title(code: int) -> str:
    return {
        400: "Bad request",
        401: "Login required",
        403: "Not allowed",
        404: "Not found",
        405: "Method not allowed",
        409: "Conflict",
        413: "Too large",
        422: "The input could not be accepted",
        429: "Too many tries",
        503: "Busy, try again",
    }.get(code, "Error")


def _is_api(request: Request) -> bool:
    return request.url.path.startswith("/api/") or request.url.path in (
        "/health",
        "/openapi.json",
    )


def _respond(
    request: Request,
    status_code: int,
    message: str,
    *,
    detail: object = None,
    title: str | None = None,
    headers: dict[str, str] | None = None,
) -> Response:
    if _is_api(request):
        return JSONResponse(
            status_code=status_code,
            content={"detail": message if detail is None else detail, "message": message},
            headers=headers,
        )
    return render_error(request, status_code, title or _title(status_code), message, headers)


def install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(RequestValidationError)
    async def _validation(request: Request, exc: RequestValidationError) -> Response:
        errors = jsonable_errors(list(exc.errors()))
        message = validation_message(errors, body_models_of(request.scope.get("route")))
        return _respond(
            request, 422, message, detail=errors, title="The form could not be accepted"
        )

    @app.exception_handler(DomainError)
    async def _domain(request: Request, exc: DomainError) -> Response:
        headers = {"Retry-After": str(exc.wait_s)} if isinstance(exc, Throttled) else None
        return _respond(request, status_for(exc), exc.message, headers=headers)

    @app.exception_handler(ValueError)
    async def _value_error(request: Request, exc: ValueError) -> Response:
        # Physics and stats functions raise ValueError naming the field and its range.
        return _respond(request, 422, str(exc))

    @app.exception_handler(ArithmeticError)
    async def _arithmetic(request: Request, exc: ArithmeticError) -> Response:
        # Inputs inside the schema's ranges should never get here; if a combination does,
        # it is still the input that cannot be computed, not a server fault.
        log.warning("arithmetic error on %s: %s", request.url.path, exc)
        message = (
            "these inputs cannot be computed (numeric overflow or division by zero); "
            "move them towards their defaults"
        )
        return _respond(request, 422, message, title="The input could not be computed")

    async def _busy(request: Request, exc: Exception) -> Response:
        if (fault := storage_fault(exc)) is not None:
            return storage_fault_response(request, exc, fault)
        if is_database_unreachable(exc):
            return database_unreachable_response(request, exc)
        if not is_database_busy(exc):
            return await _unexpected(request, exc)
        log.warning("database busy on %s %s: %s", request.method, request.url.path, exc)
        return _respond(
            request,
            503,
            "the database is busy; try again in a moment",
            headers={"Retry-After": str(BUSY_RETRY_AFTER_S)},
        )

    app.add_exception_handler(OperationalError, _busy)
    app.add_exception_handler(PoolTimeoutError, _busy)

    @app.exception_handler(DBAPIError)
    async def _database(request: Request, exc: DBAPIError) -> Response:
        if (fault := storage_fault(exc)) is not None:
            return storage_fault_response(request, exc, fault)
        if is_database_unreachable(exc):
            return database_unreachable_response(request, exc)
        if not append_only.is_violation(exc):
            return await _unexpected(request, exc)
        log.warning("append-only table refused a change on %s %s", request.method, request.url.path)
        return _respond(
            request,
            409,
            "this record is append-only: it is never changed or deleted; record a correction "
            "instead",
        )

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException) -> Response:
        headers = getattr(exc, "headers", None)
        if exc.status_code == 400:  # the framework's only 400: a body it could not parse
            message = (
                "body: cannot be read as JSON (malformed, not UTF-8, or a number of more than "
                "4300 digits); send a JSON object with the fields the schema names"
            )
            return _respond(request, 400, message, detail=message, headers=headers)
        return _respond(
            request, exc.status_code, str(exc.detail), detail=exc.detail, headers=headers
        )

    @app.exception_handler(LoginRequired)
    async def _login(request: Request, exc: LoginRequired) -> Response:
        url = f"/login?next={exc.next_url}"
        if request.headers.get("hx-request"):
            return Response(status_code=200, headers={"HX-Redirect": url})
        return RedirectResponse(url, status_code=303)

    @app.exception_handler(PageForbidden)
    async def _forbidden(request: Request, exc: PageForbidden) -> Response:
        return render_error(
            request, 403, "Not allowed", f"This page needs the {exc.role.value} role or higher."
        )

    @app.exception_handler(CsrfError)
    async def _csrf(request: Request, exc: CsrfError) -> Response:
        return render_error(
            request,
            403,
            "Form expired",
            "The form's security token is missing or does not match this session. "
            "Reload the page and try again.",
        )

    @app.exception_handler(Exception)
    async def _unexpected(request: Request, exc: Exception) -> Response:  # pragma: no cover
        if (fault := storage_fault(exc)) is not None:  # a driver's error not wrapped by SQLAlchemy
            return storage_fault_response(request, exc, fault)
        if is_database_unreachable(exc):  # psycopg's own errors (the event-loop lookups)
            return database_unreachable_response(request, exc)
        log.exception("unhandled error on %s %s", request.method, request.url.path)
        return _respond(
            request,
            500,
            "internal error: the server logged it; try again, and tell the administrator if it "
            "persists",
            detail="internal error",
            title="Server error",
        )
