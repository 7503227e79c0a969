"""bench shelf stock: size and one unit of each fault kind

Revision ID: 0005_bench_shelf
Revises: 0004_bench_seed_bigint
Create Date: 2026-12-15 08:30:00
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0005_bench_shelf"
down_revision: str | None = "0004_bench_seed_bigint"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("benches", schema=None) as batch_op:
        batch_op.add_column(
            sa.Column("shelf_size", sa.Integer(), server_default="12", nullable=False)
        )
        batch_op.add_column(
            sa.Column(
                "shelf_one_of_each_fault", sa.Boolean(), server_default=sa.false(), nullable=False
            )
        )


def downgrade() -> None:
    with op.batch_alter_table("benches", schema=None) as batch_op:
        batch_op.drop_column("shelf_one_of_each_fault")
        batch_op.drop_column("shelf_size")
