"""CSV rendering of any listing (API.md: "Any listing as CSV with ?format=csv").

Shared by the API (``?format=csv``) and the pages' CSV links, so both give the same columns.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Iterable, Sequence
from datetime import datetime
from typing import Any

from fastapi.responses import Response
from pydantic import BaseModel

__all__ = ["csv_response"]


def _cell(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, datetime):
        return value.isoformat()
    if isinstance(value, dict | list):
        return json.dumps(value, sort_keys=True)
    return value


def csv_response(rows: Iterable[BaseModel], columns: Sequence[str], filename: str) -> Response:
    """A CSV download: one row per model, the given columns (nested values as JSON)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(columns)
    for row in rows:
        data = row.model_dump()
        writer.writerow([_cell(data.get(c)) for c in columns])
    return Response(
        buffer.getvalue(),
        media_type="text/csv; charset=utf-8",
        headers={"Content-Disposition": f'attachment; filename="{filename}"'},
    )
