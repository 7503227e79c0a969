"""login attempts: an index for the global failure budget (the newest failures of any user)

Revision ID: 0010_login_attempts_at
Revises: 0009_idempotency_keys
Create Date: 2026-12-15 13:40:00
"""

from __future__ import annotations

from collections.abc import Sequence

from alembic import op

revision: str = "0010_login_attempts_at"
down_revision: str | None = "0009_idempotency_keys"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    op.create_index(
        "ix_login_attempts_succeeded_at", "login_attempts", ["succeeded", "at"], unique=False
    )


def downgrade() -> None:
    op.drop_index("ix_login_attempts_succeeded_at", table_name="login_attempts")
