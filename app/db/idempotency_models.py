"""ORM model of the stored answers of keyed API writes (``Idempotency-Key``, ``app/idempotency.py``).

One row per (caller, key): the caller is the bearer token (``"token:<id>"``), the key the
client's header. A row is ``pending`` from the moment the write is claimed until its answer is
stored (``done``: status, content type and body), or ``unknown`` when the handler failed in a
way that may have come after its commit (a 500). Rows older than
:data:`app.db.idempotency.KEY_LIFETIME_S` are ignored and pruned by the writes themselves.

These rows are operational, not part of the record: they are not audited (no entry in the
audit chain), they are updated and deleted (not append-only), and losing them loses nothing
but the de-duplication of retries within a day.
"""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import CheckConstraint, Index, Integer, LargeBinary, String, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column

from app.db.base import Base, UTCDateTime, utcnow

__all__ = ["IdempotencyKey"]


class IdempotencyKey(Base):
    """A keyed write's claim and, once it is answered, its answer."""

    __tablename__ = "idempotency_keys"
    __table_args__ = (
        UniqueConstraint("caller", "key", name="uq_idempotency_keys_caller_key"),
        CheckConstraint("state IN ('pending', 'done', 'unknown')", name="state"),
        Index("ix_idempotency_keys_created_at", "created_at"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    caller: Mapped[str] = mapped_column(String(32))
    key: Mapped[str] = mapped_column(String(128))
    #: SHA-256 (hex) of the method, path, query and body the key was first used with.
    fingerprint: Mapped[str] = mapped_column(String(64))
    state: Mapped[str] = mapped_column(String(8), default="pending")
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    status_code: Mapped[int | None] = mapped_column(Integer, nullable=True)
    content_type: Mapped[str | None] = mapped_column(String(255), nullable=True)
    body: Mapped[bytes | None] = mapped_column(LargeBinary, nullable=True)
