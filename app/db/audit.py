"""The tamper-evident audit trail (DESIGN.md section 5).

Each entry hashes the previous entry's hash together with its own fields and the SHA-256 of
the canonical JSON of the record it covers, so changing, deleting or reordering any stored
entry breaks the chain at that entry. Appends lock the single ``audit_head`` row so that two
writers can never fork the chain.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.base import utcnow
from app.db.models import AuditEntry, AuditHead

__all__ = ["GENESIS_HASH", "AuditVerification", "append_audit", "canonical_json", "verify_audit"]

GENESIS_HASH = "0" * 64


def canonical_json(content: Any) -> str:
    """JSON with sorted keys and no whitespace; datetimes as UTC ISO strings."""
    return json.dumps(content, sort_keys=True, separators=(",", ":"), default=_json_default)


def _json_default(value: Any) -> Any:
    if isinstance(value, datetime):
        return _iso(value)
    if hasattr(value, "value"):  # enums
        return value.value
    raise TypeError(f"cannot serialise {type(value).__name__} for the audit log")


def _iso(value: datetime) -> str:
    if value.tzinfo is None:
        value = value.replace(tzinfo=UTC)
    return value.astimezone(UTC).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def _sha256(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _entry_hash(prev_hash: str, entry: AuditEntry) -> str:
    parts = [
        prev_hash,
        str(entry.id),
        _iso(entry.at),
        entry.actor or "",
        entry.action,
        entry.entity,
        entry.entity_id,
        entry.content_hash,
    ]
    return _sha256("|".join(parts))


def append_audit(
    session: Session,
    *,
    actor: str | None,
    action: str,
    entity: str,
    entity_id: str | int,
    content: Any,
) -> AuditEntry:
    """Append one entry to the chain in the caller's transaction (committed with it)."""
    head = session.execute(
        select(AuditHead).where(AuditHead.id == 1).with_for_update()
    ).scalar_one_or_none()
    if head is None:
        head = AuditHead(id=1, last_id=0, last_hash=GENESIS_HASH)
        session.add(head)
        session.flush()
    text = canonical_json(content)
    at = utcnow()
    entry = AuditEntry(
        id=head.last_id + 1,
        at=at,
        actor=actor,
        action=action,
        entity=entity,
        entity_id=str(entity_id),
        content=text,
        content_hash=_sha256(text),
        prev_hash=head.last_hash,
    )
    entry.entry_hash = _entry_hash(head.last_hash, entry)
    session.add(entry)
    head.last_id = entry.id
    head.last_hash = entry.entry_hash
    session.flush()
    return entry


@dataclass(frozen=True)
class AuditVerification:
    ok: bool
    entries: int
    first_bad_entry: int | None


def verify_audit(session: Session, *, batch: int = 2000) -> AuditVerification:
    """Recompute the whole chain; report the first entry whose hashes do not hold."""
    prev_hash = GENESIS_HASH
    expected_id = 1
    count = 0
    last_id = 0
    while True:
        rows = (
            session.execute(
                select(AuditEntry)
                .where(AuditEntry.id > last_id)
                .order_by(AuditEntry.id)
                .limit(batch)
            )
            .scalars()
            .all()
        )
        if not rows:
            break
        for entry in rows:
            count += 1
            if (
                entry.id != expected_id
                or entry.prev_hash != prev_hash
                or entry.content_hash != _sha256(entry.content)
                or entry.entry_hash != _entry_hash(prev_hash, entry)
            ):
                return AuditVerification(ok=False, entries=count, first_bad_entry=entry.id)
            prev_hash = entry.entry_hash
            expected_id += 1
            last_id = entry.id
    head = session.get(AuditHead, 1)
    if head is not None and (head.last_id != last_id or head.last_hash != prev_hash):
        # Entries were removed from the end of the chain.
        return AuditVerification(ok=False, entries=count, first_bad_entry=last_id + 1)
    return AuditVerification(ok=True, entries=count, first_bad_entry=None)
