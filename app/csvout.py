"""CSV (and streamed JSON) rendering of any listing (API.md: "Any listing as CSV with
?format=csv").

Shared by the API (``?format=csv``) and the pages' CSV links, so both give the same columns.

Spreadsheet formula injection is neutralised: a text cell that a spreadsheet would read as a
formula (starting with ``=``, ``+``, ``-``, ``@``, a tab or a carriage return) is written with a
leading apostrophe, so a serial ``=HYPERLINK(…)`` arrives as text. Numbers are written as
numbers (a negative angle stays a number).

:func:`csv_stream` and :func:`json_stream` send rows as they come from an iterator, so an
export's memory does not grow with its length.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Iterable, Iterator, Sequence
from datetime import datetime
from typing import Any

from fastapi.responses import Response, StreamingResponse
from pydantic import BaseModel

__all__ = ["csv_response", "csv_stream", "json_stream", "neutralise"]

_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def neutralise(text: str) -> str:
    """``text`` with a leading apostrophe when a spreadsheet would take it for a formula."""
    return "'" + text if text.startswith(_FORMULA_START) else text


def _cell(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, bool | int | float):
        return value
    if isinstance(value, datetime):
        return value.isoformat()
    if isinstance(value, dict | list):
        return neutralise(json.dumps(value, sort_keys=True))
    return neutralise(str(value))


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


def _csv_chunks(rows: Iterable[BaseModel], columns: Sequence[str]) -> Iterator[str]:
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(columns)
    for count, row in enumerate(rows, start=1):
        data = row.model_dump()
        writer.writerow([_cell(data.get(c)) for c in columns])
        if count % 500 == 0:
            yield buffer.getvalue()
            buffer.seek(0)
            buffer.truncate()
    yield buffer.getvalue()


def csv_stream(rows: Iterable[BaseModel], columns: Sequence[str], filename: str) -> Response:
    """A streamed CSV download: rows are written as the iterator yields them."""
    return StreamingResponse(
        _csv_chunks(rows, columns),
        media_type="text/csv; charset=utf-8",
        headers={"Content-Disposition": f'attachment; filename="{filename}"'},
    )


def _json_chunks(rows: Iterable[BaseModel]) -> Iterator[str]:
    yield '{"data":['
    count = 0
    parts: list[str] = []
    for row in rows:
        parts.append(("," if count else "") + row.model_dump_json())
        count += 1
        if len(parts) >= 500:
            yield "".join(parts)
            parts.clear()
    yield "".join(parts)
    yield f'],"count":{count},"next_cursor":null}}'


def json_stream(rows: Iterable[BaseModel], filename: str | None = None) -> Response:
    """A streamed JSON listing ``{"data": [...], "count": n, "next_cursor": null}``."""
    headers = {"Content-Disposition": f'attachment; filename="{filename}"'} if filename else None
    return StreamingResponse(_json_chunks(rows), media_type="application/json", headers=headers)
