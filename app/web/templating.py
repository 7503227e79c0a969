"""Jinja2 rendering. One template renders the full page and, by block name, the fragment htmx
asks for; responses that differ by ``HX-Request`` say so with ``Vary: HX-Request``.
"""

from __future__ import annotations

from collections.abc import Mapping
from datetime import timedelta
from typing import Any

from fastapi import Request
from fastapi.responses import HTMLResponse
from fastapi.templating import Jinja2Templates
from jinja2 import Template, Undefined

from app.db.models import Role
from app.db.users import TOKEN_DEFAULT_DAYS
from app.paths import TEMPLATES_DIR
from app.web.assets import HTMX_VERSION, UPLOT_VERSION

__all__ = ["NAV", "render", "render_error", "templates", "wants_block"]


class PrintStrictUndefined(Undefined):
    """A missing value may be tested (``{% if fb.stale %}``, ``x is defined``) but never printed:
    a misspelt or renamed field fails loudly instead of rendering as nothing."""

    __slots__ = ()

    def __str__(self) -> str:
        self._fail_with_undefined_error()
        return ""  # pragma: no cover


templates = Jinja2Templates(directory=str(TEMPLATES_DIR))
templates.env.undefined = PrintStrictUndefined
templates.env.globals.update(
    htmx_version=HTMX_VERSION,
    uplot_version=UPLOT_VERSION,
    # a token stored without an expiry expires this long after it was made (app/db/users.py)
    token_default_lifetime=timedelta(days=TOKEN_DEFAULT_DAYS),
)

#: The main navigation: (path, label). Every area exists as a page.
NAV = [
    ("/", "Dashboard"),
    ("/sites", "Sites"),
    ("/benches", "Benches"),
    ("/procedures", "Procedures"),
    ("/logbook", "Logbook"),
    ("/analysis", "Analysis"),
]
#: The navigation of an administrator: the users page besides.
ADMIN_NAV = [*NAV, ("/users", "Users")]


def _base_context(request: Request) -> dict[str, Any]:
    user = getattr(request.state, "user", None)
    return {
        "request": request,
        "user": user,
        "can_supervise": bool(user and user.role.at_least(Role.supervisor)),
        "csrf_token": getattr(request.state, "csrf_token", None),
        "nav": ADMIN_NAV if user and user.role.at_least(Role.admin) else NAV,
        "current_path": request.url.path,
    }


def _render_block(template: Template, block: str, context: dict[str, Any]) -> str:
    ctx = template.new_context(context)
    return "".join(template.blocks[block](ctx))


def wants_block(request: Request) -> bool:
    """Whether :func:`render` answers this request with its ``hx_block``: an htmx request that
    is not a boosted navigation."""
    return bool(request.headers.get("hx-request")) and not request.headers.get("hx-boosted")


def render(
    request: Request,
    name: str,
    context: Mapping[str, Any] | None = None,
    *,
    block: str | None = None,
    status_code: int = 200,
    headers: Mapping[str, str] | None = None,
    hx_block: str | None = None,
) -> HTMLResponse:
    """Render ``name`` in full, or only ``block``; for an htmx request, only ``hx_block``.

    Parameters
    ----------
    block
        Always render just this block (a fragment endpoint).
    hx_block
        Render just this block when the request comes from htmx (and is not boosted).
    """
    full = {**_base_context(request), **(context or {})}
    template = templates.env.get_template(name)
    chosen = block
    if chosen is None and hx_block and wants_block(request):
        chosen = hx_block
    html = _render_block(template, chosen, full) if chosen else template.render(full)
    response = HTMLResponse(html, status_code=status_code, headers=dict(headers or {}))
    response.headers["Vary"] = "HX-Request"
    return response


def render_error(
    request: Request,
    status_code: int,
    title: str,
    message: str,
    headers: Mapping[str, str] | None = None,
) -> HTMLResponse:
    return render(
        request,
        "error.html",
        {"status_code": status_code, "title": title, "message": message},
        status_code=status_code,
        headers=headers,
        hx_block="content",
    )
