"""``Idempotency-Key`` on the JSON API's writes: a retried request is answered, not done again.

A client that times out does not know whether its write happened; retrying it blindly may do
it twice (issue 11: seven bench actions committed twice under load). With the header, every
``POST``/``PUT``/``PATCH``/``DELETE`` under ``/api/v1`` may be retried safely:

- the first request with a key is handled as usual and its answer (status, body, content type)
  is stored before it is sent;
- a retry with the same key — same caller (bearer token), same method, path, query and body
  (byte for byte) — gets that stored answer, with ``Idempotent-Replayed: true``, and the write
  is not done again;
- the same key with another request is a 422 naming the header (a key names one request);
- a retry while the first is still being handled is a 409 saying so, with ``Retry-After``;
- a key is 1–128 printable ASCII characters (422 naming the header otherwise) and lives 24 h
  (``app/db/idempotency.py``: older rows are ignored, and pruned now and then by the claims
  themselves; no background thread).

The caller is the bearer token (its id): a key is private to the token that sent it, so
another user's (or another token's) request with the same key is an independent request and
never sees someone else's answer. Requests without the header pass straight through: the
middleware reads three values of the ASGI scope and adds no database round trip. With the
header it authenticates the token itself (one indexed lookup, as ``app/deps.py`` does; the
route's dependency checks it again) before anything is stored, so an unknown, revoked or
read-only token gets the route's own 401/403 and claims nothing.

Design: a generic ASGI middleware, not a per-use-case step in the services
-------------------------------------------------------------------------------------------
A per-use-case implementation would store the answer in the same transaction as the write
(exactly-once even across a crash), but every write service — benches, logbook, runs, sites,
tokens, and every one added later — would have to take the key, build its HTTP answer inside
the transaction and share one protocol, and the services speak no HTTP (DESIGN.md §2). The
middleware covers every route, present and future, in one place, and replays the answer
exactly as the client would have received it (it captures the response).

Its price is a gap: the answer is stored in its own short transaction, after the write's
commit. The claim is therefore written first (a ``pending`` row, committed before the handler
runs), and what a retry gets follows from what is stored:

==========================================  ==================================================
state of the key                            the retry gets
==========================================  ==================================================
``done`` (the answer stored)                the stored answer (replayed)
``pending``, younger than                   409 "still being handled", ``Retry-After: 1``
:data:`PENDING_STALE_S`
``pending``, older (the process died        409 "the first attempt's outcome is unknown: reload
between the write's commit and storing      the resource" — never a second write
its answer, or before the write)
``unknown`` (the handler failed with a      the same 409 "outcome unknown"
500: it may have committed first)
released (the handler answered 503: the     a fresh attempt (the database was busy or
database was busy or unreachable, its       unreachable, nothing was written)
transaction did not commit)
==========================================  ==================================================

So a crash can cost a retry its answer, never duplicate the write: after reloading the
resource (the bench's events, the logbook, the run) the client decides, and a new key makes a
new request. Every answer below 500 is stored, 4xx included: a retry is told what the first
attempt was told. The one case a 503 is released although its write committed — a connection
to the database lost during the ``COMMIT`` itself — is one where releasing usually fails too
(the database is gone), leaving the key ``pending``, then "outcome unknown".

On SQLite each of the claim and the answer is a ``BEGIN IMMEDIATE`` transaction of one or two
statements (``app.db.session.writing``), never held across the handler.
"""

from __future__ import annotations

import hashlib
import json
import logging
from collections.abc import Callable
from datetime import timedelta

import anyio
import anyio.to_thread
from sqlalchemy.orm import Session, sessionmaker
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.db import idempotency as store
from app.db.base import utcnow
from app.services import accounts

__all__ = [
    "HEADER",
    "MAX_KEY_LENGTH",
    "PENDING_STALE_S",
    "IdempotencyMiddleware",
    "key_problem",
]

log = logging.getLogger("surveyless")

#: The request header (case-insensitive on the wire).
HEADER = "Idempotency-Key"
_HEADER_BYTES = HEADER.lower().encode()
MAX_KEY_LENGTH = 128
#: A ``pending`` key older than this is taken for a first attempt that died: no request takes
#: so long (the database's busy and pool timeouts are 10 s each).
PENDING_STALE_S = 60.0
#: Seconds a client is asked to wait before retrying a key that is still being handled.
IN_PROGRESS_RETRY_AFTER_S = 1
WRITE_METHODS = frozenset({"POST", "PUT", "PATCH", "DELETE"})
API_PREFIX = "/api/v1/"
#: Response headers stored and replayed with the status and the body.
_KEPT_HEADERS = (b"content-type", b"location")

IN_PROGRESS = (
    "a request with this Idempotency-Key is still being handled; retry after Retry-After "
    "seconds to get its answer"
)
UNKNOWN = (
    "the first attempt with this Idempotency-Key did not finish (the server stopped or failed "
    "while handling it): its outcome is unknown, so it is not repeated; reload the resource to "
    "see whether it happened, and send a new key to do it again"
)
MISMATCH = (
    "Idempotency-Key: this key was first used for a different request (method, path or body); "
    "a retry must repeat the request exactly, a new request needs a new key"
)


def key_problem(values: list[bytes]) -> str | None:
    """What is wrong with the request's ``Idempotency-Key`` header values, or None."""
    if len(values) > 1:
        return "Idempotency-Key: send the header once"
    value = values[0]
    if not 1 <= len(value) <= MAX_KEY_LENGTH or any(not 0x20 <= b <= 0x7E for b in value):
        return (
            f"Idempotency-Key: must be 1 to {MAX_KEY_LENGTH} printable ASCII characters "
            "(e.g. a UUID)"
        )
    return None


def fingerprint(method: str, path: str, query: bytes, body: bytes) -> str:
    """SHA-256 (hex) of what makes a request the same request."""
    digest = hashlib.sha256()
    for part in (method.encode(), path.encode(), query, body):
        digest.update(len(part).to_bytes(8, "big"))
        digest.update(part)
    return digest.hexdigest()


def _bearer_token(headers: list[tuple[bytes, bytes]]) -> str | None:
    for name, value in headers:
        if name.lower() == b"authorization":
            scheme, _, token = value.decode("latin-1").partition(" ")
            return token.strip() if scheme.lower() == "bearer" and token.strip() else None
    return None


async def _json(send: Send, status: int, message: str, **extra: object) -> None:
    headers = [(b"content-type", b"application/json")]
    retry_after = extra.pop("retry_after", None)
    if retry_after is not None:
        headers.append((b"retry-after", str(retry_after).encode()))
    detail = extra.pop("detail", message)
    body = json.dumps({"detail": detail, "message": message}).encode()
    headers.append((b"content-length", str(len(body)).encode()))
    await send({"type": "http.response.start", "status": status, "headers": headers})
    await send({"type": "http.response.body", "body": body})


def _header_problem(message: str) -> list[dict[str, object]]:
    return [{"loc": ["header", HEADER], "msg": message, "type": "value_error"}]


class IdempotencyMiddleware:
    """Replays the stored answer of a retried keyed write (see the module's docstring).

    The app's ``state.session_factory`` gives its sessions (read from the scope's app on
    each keyed request, so a test may swap it).
    """

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if (
            scope["type"] != "http"
            or scope["method"] not in WRITE_METHODS
            or not scope["path"].startswith(API_PREFIX)
        ):
            await self.app(scope, receive, send)
            return
        headers: list[tuple[bytes, bytes]] = scope.get("headers") or []
        values = [value for name, value in headers if name.lower() == _HEADER_BYTES]
        if not values:
            await self.app(scope, receive, send)
            return
        problem = key_problem(values)
        if problem is not None:
            await _json(send, 422, problem, detail=_header_problem(problem))
            return
        token = _bearer_token(headers)
        if token is None:  # the route answers 401
            await self.app(scope, receive, send)
            return
        body = await _read_body(receive)
        if body is None:  # the client went away before sending its whole body
            return
        replay = _replaying(body, receive)
        factory: sessionmaker[Session] = scope["app"].state.session_factory
        session = factory()
        try:
            bearer = await accounts.authenticate_token_async(session, token)
            if bearer is None or bearer.read_only:  # the route answers 401 / 403
                await self.app(scope, replay, send)
                return
            claimed = await anyio.to_thread.run_sync(
                lambda: store.claim(
                    session,
                    caller=f"token:{bearer.token_id}",
                    key=values[0].decode("ascii"),
                    fingerprint=fingerprint(
                        scope["method"], scope["path"], scope.get("query_string", b""), body
                    ),
                )
            )
            if isinstance(claimed, store.Existing):
                await _answer_existing(claimed, body, scope, send)
                return
            await self._handle(scope, replay, send, session, claimed.row_id)
        finally:
            session.close()

    async def _handle(
        self, scope: Scope, receive: Receive, send: Send, session: Session, row_id: int
    ) -> None:
        start: Message | None = None
        chunks: list[bytes] = []

        async def capture(message: Message) -> None:
            nonlocal start
            if message["type"] == "http.response.start":
                start = message
            elif message["type"] == "http.response.body":
                chunks.append(message.get("body", b""))

        try:
            await self.app(scope, receive, capture)
        except BaseException:
            # An unhandled fault (the server's 500): it may have come after the commit.
            with anyio.CancelScope(shield=True):
                await _quietly(lambda: store.mark_unknown(session, row_id))
            raise
        assert start is not None, "the app answered nothing"
        status = int(start["status"])
        body = b"".join(chunks)
        kept = {
            name.lower(): value
            for name, value in start.get("headers", [])
            if name.lower() in _KEPT_HEADERS
        }
        with anyio.CancelScope(shield=True):  # a client gone meanwhile: still stored
            if status < 500:
                content_type = kept.get(b"content-type", b"").decode("latin-1") or None
                await _quietly(
                    lambda: store.finish(
                        session, row_id, status_code=status, content_type=content_type, body=body
                    )
                )
            elif status == 503:
                await _quietly(lambda: store.release(session, row_id))
            else:
                await _quietly(lambda: store.mark_unknown(session, row_id))
        await send(start)
        await send({"type": "http.response.body", "body": body})


async def _answer_existing(found: store.Existing, body: bytes, scope: Scope, send: Send) -> None:
    if found.fingerprint != fingerprint(
        scope["method"], scope["path"], scope.get("query_string", b""), body
    ):
        await _json(send, 422, MISMATCH, detail=_header_problem(MISMATCH))
        return
    if found.state == "done":
        assert found.status_code is not None
        stored = found.body or b""
        headers = [(b"content-length", str(len(stored)).encode())]
        if found.content_type:
            headers.append((b"content-type", found.content_type.encode("latin-1")))
        headers.append((b"idempotent-replayed", b"true"))
        await send({"type": "http.response.start", "status": found.status_code, "headers": headers})
        await send({"type": "http.response.body", "body": stored})
        return
    stale = utcnow() - found.created_at > timedelta(seconds=PENDING_STALE_S)
    if found.state == "pending" and not stale:
        await _json(send, 409, IN_PROGRESS, retry_after=IN_PROGRESS_RETRY_AFTER_S)
        return
    await _json(send, 409, UNKNOWN)


async def _quietly(work: Callable[[], object]) -> None:
    """Run a storage step in a worker thread; a failure is logged, never the client's 500 (the
    write is done: the client gets its answer; a retry finds the key pending, then unknown)."""
    try:
        await anyio.to_thread.run_sync(work)
    except Exception as exc:
        log.warning("idempotency key not updated: %s", str(exc).splitlines()[0][:200])


async def _read_body(receive: Receive) -> bytes | None:
    """The whole request body (bounded by ``BodyLimitMiddleware`` around this one), or None
    when the client disconnects first."""
    chunks: list[bytes] = []
    while True:
        message = await receive()
        if message["type"] != "http.request":
            return None
        chunks.append(message.get("body", b""))
        if not message.get("more_body", False):
            return b"".join(chunks)


def _replaying(body: bytes, receive: Receive) -> Receive:
    """The request's body once, then the client's own messages (a disconnect)."""
    sent = False

    async def replay() -> Message:
        nonlocal sent
        if not sent:
            sent = True
            return {"type": "http.request", "body": body, "more_body": False}
        return await receive()

    return replay
