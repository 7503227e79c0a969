"""Unknown query parameters are refused (422 naming the first), on every ``/api/v1`` route.

FastAPI ignores a query parameter a route does not declare, so a misspelt filter
(``?bench=3`` for ``?bench_id=3``) silently lists everything: a tool reading the logbook would
trust a listing that was never filtered. The route's declared parameters (its own and its
dependencies') are the allowed ones.
"""

from __future__ import annotations

from typing import Any

from fastapi import Request
from pydantic import BaseModel

from app.services.errors import Invalid

__all__ = ["no_unknown_query"]


def _query_names(dependant: Any) -> set[str]:
    names: set[str] = set()
    for p in dependant.query_params:
        annotation = getattr(getattr(p, "field_info", None), "annotation", None)
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            # a query parameter model: its fields are the parameters
            names |= {f.alias or n for n, f in annotation.model_fields.items()}
        else:
            names.add(str(getattr(p, "alias", None) or p.name))
    for sub in dependant.dependencies:
        names |= _query_names(sub)
    return names


def no_unknown_query(request: Request) -> None:
    """Raise :class:`Invalid` for a query parameter the matched route does not take."""
    if not request.query_params:
        return
    dependant = getattr(request.scope.get("route"), "dependant", None)
    if dependant is None:
        return
    known = _query_names(dependant)
    unknown = sorted(set(request.query_params.keys()) - known)
    if unknown:
        takes = ", ".join(sorted(known)) or "none"
        raise Invalid(
            f"{unknown[0][:64]}: not a query parameter of this endpoint (it takes {takes})",
            field=unknown[0][:64],
        )
