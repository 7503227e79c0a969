"""audit trust: keyed chain head, read-only tokens, append-only audit_log and bench_events

Revision ID: 0007_audit_trust
Revises: 0006_logbook
Create Date: 2026-12-15 10:10:00

The existing entries are left as they were written (plain SHA-256): the key is not the
migration's to know. ``audit_head.key_id`` stays NULL for such a chain, which verifies as "not
keyed yet" until ``surveyless audit rekey`` (run by ``surveyless migrate`` and ``serve`` after
upgrading) has checked it and chained it under the key.

On SQLite, a later batch migration that recreates ``audit_log`` or ``bench_events`` drops
their triggers with the old table: it must call ``append_only.create`` again.
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

from app.db import append_only

revision: str = "0007_audit_trust"
down_revision: str | None = "0006_logbook"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("audit_head", schema=None) as batch_op:
        batch_op.add_column(sa.Column("key_id", sa.String(length=16), nullable=True))
        batch_op.add_column(sa.Column("signature", sa.String(length=64), nullable=True))
    with op.batch_alter_table("api_tokens", schema=None) as batch_op:
        batch_op.add_column(
            sa.Column("read_only", sa.Boolean(), server_default=sa.false(), nullable=False)
        )
    op.create_index(
        "ix_audit_log_entity_entity_id", "audit_log", ["entity", "entity_id"], unique=False
    )
    for table in ("audit_log", "bench_events"):  # the logbook's tables: 0006
        append_only.create(op, table)


def downgrade() -> None:
    for table in ("audit_log", "bench_events"):
        append_only.drop(op, table)
    op.drop_index("ix_audit_log_entity_entity_id", table_name="audit_log")
    with op.batch_alter_table("api_tokens", schema=None) as batch_op:
        batch_op.drop_column("read_only")
    with op.batch_alter_table("audit_head", schema=None) as batch_op:
        batch_op.drop_column("signature")
        batch_op.drop_column("key_id")
