"""Listing cursors: opaque, tamper-evident, and bound to the query that issued them.

A cursor is ``base64url(version ‖ position ‖ query digest ‖ tag)``: the position (the last id
of the page, 8 bytes), the first 8 bytes of the SHA-256 of the listing's name and filters, and
a 12-byte HMAC-SHA256 tag over the rest. The tag's key is derived from the audit chain's key
(:func:`app.db.audit.audit_key`, itself derived from the app's secret key), under its own
label, so no new secret is kept and a cursor cannot be forged or altered. A cursor whose tag
is good but whose digest is not the query's was issued for other filters (or another listing).
It is 39 characters long.
"""

from __future__ import annotations

import base64
import binascii
import hashlib
import hmac
import struct
from typing import Any

from app.db.audit import audit_key, canonical_json
from app.services.errors import Invalid

__all__ = ["ANOTHER_QUERY", "NOT_A_CURSOR", "decode", "encode"]

_VERSION = 1
_LABEL = b"surveyless listing cursor v1"
_DIGEST = 8
_TAG = 12
_LAYOUT = struct.Struct(">BQ")  # version, position

NOT_A_CURSOR = "cursor: not a valid cursor (pass the next_cursor of the previous page unchanged)"
ANOTHER_QUERY = (
    "cursor: this cursor belongs to another query (its filters or listing differ); "
    "repeat the query with the filters of the page that gave it, or start without a cursor"
)


def _key() -> bytes:
    return hmac.new(audit_key().key, _LABEL, hashlib.sha256).digest()


def _digest(listing: str, filters: Any) -> bytes:
    return hashlib.sha256(canonical_json([listing, filters]).encode("utf-8")).digest()[:_DIGEST]


def _tag(body: bytes) -> bytes:
    return hmac.new(_key(), body, hashlib.sha256).digest()[:_TAG]


def encode(listing: str, filters: Any, position: int) -> str:
    """The cursor after ``position`` in ``listing`` under ``filters`` (JSON-able values)."""
    body = _LAYOUT.pack(_VERSION, position) + _digest(listing, filters)
    return base64.urlsafe_b64encode(body + _tag(body)).decode("ascii").rstrip("=")


def decode(cursor: str, listing: str, filters: Any) -> int:
    """The position a cursor of this listing and these filters names.

    Raises
    ------
    Invalid
        (field ``cursor``) not a cursor this server issued, or altered; or one issued for
        another listing or other filters.
    """
    try:
        raw = base64.urlsafe_b64decode((cursor + "=" * (-len(cursor) % 4)).encode("ascii"))
    except (ValueError, UnicodeError, binascii.Error):
        raise Invalid(NOT_A_CURSOR, field="cursor") from None
    size = _LAYOUT.size + _DIGEST
    if len(raw) != size + _TAG:
        raise Invalid(NOT_A_CURSOR, field="cursor")
    body, tag = raw[:size], raw[size:]
    if not hmac.compare_digest(tag, _tag(body)):
        raise Invalid(NOT_A_CURSOR, field="cursor")
    version, position = _LAYOUT.unpack(body[: _LAYOUT.size])
    if version != _VERSION:
        raise Invalid(NOT_A_CURSOR, field="cursor")
    if not hmac.compare_digest(body[_LAYOUT.size :], _digest(listing, filters)):
        raise Invalid(ANOTHER_QUERY, field="cursor")
    return int(position)
