"""Storage of keyed API writes (``Idempotency-Key``): claim a key, store its answer, prune.

Every function runs its own short :func:`~app.db.session.writing` transaction (on SQLite the
write lock is held for one or two statements), separate from the write it guards: see
``app/idempotency.py`` for why, and what a retry gets when a process dies between the two.

Expiry: a key lives :data:`KEY_LIFETIME_S` (24 h) from its claim. An older row is ignored — a
claim of the same key deletes it and starts afresh — and at most every :data:`PRUNE_EVERY_S`
per process a claim also deletes up to :data:`PRUNE_BATCH` expired rows of any caller. No
background thread: the writes prune as they go, and a quiet server keeps a day's rows.
"""

from __future__ import annotations

import threading
import time
import typing
from dataclasses import dataclass
from datetime import datetime, timedelta

from sqlalchemy import Table, delete, select, update
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from app.db.base import utcnow
from app.db.idempotency_models import IdempotencyKey
from app.db.session import writing

__all__ = [
    "KEY_LIFETIME_S",
    "PRUNE_BATCH",
    "PRUNE_EVERY_S",
    "Claimed",
    "Existing",
    "claim",
    "finish",
    "mark_unknown",
    "prune",
    "release",
]

#: How long a key is remembered after its claim.
KEY_LIFETIME_S = 24 * 3600
#: How often (per process, seconds) a claim also prunes expired rows.
PRUNE_EVERY_S = 600.0
#: At most this many expired rows are deleted by one prune (a short transaction).
PRUNE_BATCH = 1000

_T = typing.cast(Table, IdempotencyKey.__table__)
_prune_lock = threading.Lock()
_last_prune: float | None = None


@dataclass(frozen=True)
class Claimed:
    """The key was free: this request owns it (row ``row_id``, ``pending``)."""

    row_id: int


@dataclass(frozen=True)
class Existing:
    """The key was already claimed (within its lifetime) by an earlier request."""

    fingerprint: str
    state: str
    created_at: datetime
    status_code: int | None
    content_type: str | None
    body: bytes | None


def _prune_due() -> bool:
    global _last_prune
    now = time.monotonic()
    with _prune_lock:
        if _last_prune is not None and now - _last_prune < PRUNE_EVERY_S:
            return False
        _last_prune = now
        return True


def prune(session: Session, *, now: datetime | None = None) -> int:
    """Delete up to :data:`PRUNE_BATCH` rows older than :data:`KEY_LIFETIME_S`, in the caller's
    transaction; the number deleted."""
    cutoff = (now or utcnow()) - timedelta(seconds=KEY_LIFETIME_S)
    oldest = select(_T.c.id).where(_T.c.created_at < cutoff).order_by(_T.c.id).limit(PRUNE_BATCH)
    ids = list(session.connection().execute(oldest).scalars())
    if not ids:
        return 0
    session.connection().execute(delete(_T).where(_T.c.id.in_(ids)))
    return len(ids)


def claim(
    session: Session, *, caller: str, key: str, fingerprint: str, now: datetime | None = None
) -> Claimed | Existing:
    """Claim ``key`` for ``caller`` (a ``pending`` row, committed), or the live row that holds it.

    Two claims of one key at once: the unique ``(caller, key)`` lets one insert; the other
    (on PostgreSQL after waiting for the first's commit, on SQLite after its write lock) gets
    the first's row.
    """
    now = now or utcnow()
    cutoff = now - timedelta(seconds=KEY_LIFETIME_S)
    for _ in range(3):  # a claimed row may expire or be released between insert and read
        try:
            with writing(session):
                connection = session.connection()
                connection.execute(
                    delete(_T).where(
                        _T.c.caller == caller, _T.c.key == key, _T.c.created_at < cutoff
                    )
                )
                row_id = connection.execute(
                    _T.insert()
                    .values(
                        caller=caller,
                        key=key,
                        fingerprint=fingerprint,
                        state="pending",
                        created_at=now,
                    )
                    .returning(_T.c.id)
                ).scalar_one()
                if _prune_due():
                    prune(session, now=now)
            return Claimed(int(row_id))
        except IntegrityError:
            pass  # rolled back by writing(): the key is held; read who holds it
        row = (
            session.connection()
            .execute(
                select(_T).where(_T.c.caller == caller, _T.c.key == key, _T.c.created_at >= cutoff)
            )
            .one_or_none()
        )
        session.commit()  # end the read
        if row is not None:
            return Existing(
                fingerprint=row.fingerprint,
                state=row.state,
                created_at=row.created_at,
                status_code=row.status_code,
                content_type=row.content_type,
                body=row.body,
            )
    raise RuntimeError(f"could not claim idempotency key for {caller}")  # pragma: no cover


def finish(
    session: Session, row_id: int, *, status_code: int, content_type: str | None, body: bytes
) -> None:
    """Store the answer of the claimed row ``row_id`` (``done``)."""
    with writing(session):
        session.connection().execute(
            update(_T)
            .where(_T.c.id == row_id, _T.c.state == "pending")
            .values(state="done", status_code=status_code, content_type=content_type, body=body)
        )


def mark_unknown(session: Session, row_id: int) -> None:
    """The claimed write failed in a way that may have followed its commit: ``unknown``."""
    with writing(session):
        session.connection().execute(
            update(_T).where(_T.c.id == row_id, _T.c.state == "pending").values(state="unknown")
        )


def release(session: Session, row_id: int) -> None:
    """Free the key of the claimed row ``row_id``: the write did not happen (a retry may)."""
    with writing(session):
        session.connection().execute(delete(_T).where(_T.c.id == row_id, _T.c.state == "pending"))
