"""Domain errors: what went wrong in a use case, in the user's terms, with no HTTP in it.

The interfaces map each kind to a status in one place (``app/errors.py``): the API as JSON, the
pages as an error page or an inline message, the CLI as a one-line error. A page decides what
to show by the error's type, never by its text.
"""

from __future__ import annotations

__all__ = [
    "Conflict",
    "DomainError",
    "Forbidden",
    "Invalid",
    "NotAllowedNow",
    "NotFound",
    "Stale",
    "Throttled",
    "Unauthenticated",
]


class DomainError(Exception):
    """Base of every error a service raises on purpose; ``message`` is shown to the user."""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


class NotFound(DomainError):
    """The thing asked for does not exist (→ 404)."""


class Invalid(DomainError):
    """The input cannot be accepted; the message names the field and what is allowed (→ 422).

    ``field`` names the input at fault, when one is, so that a form can show the message beside
    it without reading the message's text.
    """

    def __init__(self, message: str, *, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


class Forbidden(DomainError):
    """The user's role may not do this (→ 403)."""


class Conflict(DomainError):
    """The request contradicts what is stored, e.g. a name already taken (→ 409)."""


class NotAllowedNow(Conflict):
    """Not allowed in the current state; the message says what must come first (→ 409)."""


class Stale(Conflict):
    """The client acted on a version that has since changed; reload and retry (→ 409)."""

    def __init__(self, message: str, *, current: int | None = None) -> None:
        super().__init__(message)
        self.current = current


class Unauthenticated(DomainError):
    """Who is asking could not be established: wrong password, bad token (→ 401)."""


class Throttled(DomainError):
    """Too many tries; the same request may succeed after ``wait_s`` seconds (→ 429)."""

    def __init__(self, message: str, *, wait_s: int) -> None:
        super().__init__(message)
        self.wait_s = wait_s
