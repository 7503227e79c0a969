"""bench simulation version; index for an instrument's last reading

Revision ID: 0003_bench_version_index
Revises: 0002_benches
Create Date: 2026-12-15 05:40:00
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0003_bench_version_index"
down_revision: str | None = "0002_benches"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    # Benches stored before this revision ran under earlier rules (version 0): the server says
    # it cannot replay them rather than replaying them into different readings.
    with op.batch_alter_table("benches", schema=None) as batch_op:
        batch_op.add_column(
            sa.Column("simulation_version", sa.Integer(), server_default="0", nullable=False)
        )
    op.create_index(
        "ix_bench_events_bench_action_sequence",
        "bench_events",
        ["bench_id", "action", "sequence"],
        unique=False,
    )


def downgrade() -> None:
    op.drop_index("ix_bench_events_bench_action_sequence", table_name="bench_events")
    with op.batch_alter_table("benches", schema=None) as batch_op:
        batch_op.drop_column("simulation_version")
