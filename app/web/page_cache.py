"""The bench and run pages' renders, kept per process and keyed on everything the HTML depends on.

A run's page (and its step fragment) is keyed the same way on the run's stamp
(:func:`app.services.runs.run_stamp_async`: the audit chain's head, which every audited write
advances, and the run's bench's stamp) with the route's name and the run's id.

A bench page is a function of the bench's stored history (its stamp,
:func:`app.services.benches.bench_stamp`: ``last_sequence`` and the bench row's fields), the
viewer (id, name, full name and role: the navigation names them, and a supervisor's page has
the truth panel a technician's never gets), the query (``run``: which drift run's chart), the
form of the answer (whole page or the htmx ``content`` block) and the session's CSRF token.
The token alone differs between two sessions of one user, so the render is made with a
placeholder in its place and each answer puts its own token in (one ``str.replace``).

Every request reads the bench's stamp from the database first, so a page is never older than
the stored bench, whichever process stored the newest event: a new event is a new key. A page
that comes to show anything else must add it to :func:`page_key`.
"""

from __future__ import annotations

import secrets
from collections.abc import Hashable
from typing import Any

from fastapi import Request

from app.db.models import User
from app.services.caching import StampedLRU
from app.web.templating import wants_block

__all__ = ["CSRF_PLACEHOLDER", "PAGE_CACHE_SIZE", "page_key", "pages", "with_csrf"]

#: Renders kept (each some tens of kB): a few per bench and per run for the users looking at
#: them now.
PAGE_CACHE_SIZE = 256

#: Stands for the session's CSRF token in a cached render; random per process, URL-safe (so
#: Jinja's escaping leaves it as it is), so no content can spell it.
CSRF_PLACEHOLDER = "csrf-" + secrets.token_urlsafe(24)

#: page key → (the stamp it was rendered at, the HTML with :data:`CSRF_PLACEHOLDER` for the
#: token): one render per page and viewer, the newest stamp's.
pages: StampedLRU[Hashable, str] = StampedLRU(PAGE_CACHE_SIZE)


def page_key(user: User, request: Request, *extra: Any) -> tuple[Hashable, ...]:
    """The key of one page (its render is kept with the stamp it was made at): the viewer, the
    form of the answer and ``extra`` (the route's name, the bench's or run's id and the query
    values)."""
    return (
        user.id,
        user.username,
        user.full_name,
        user.role,
        wants_block(request),
        *extra,
    )


def with_csrf(html: str, request: Request) -> str:
    """The cached render with this session's CSRF token in place of the placeholder."""
    token = getattr(request.state, "csrf_token", None) or ""
    return html.replace(CSRF_PLACEHOLDER, token)
