"""bench seeds are 64-bit (drawn from 0 to 2**63 - 1)

Revision ID: 0004_bench_seed_bigint
Revises: 0003_bench_version_index
Create Date: 2026-12-15 08:00:00
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0004_bench_seed_bigint"
down_revision: str | None = "0003_bench_version_index"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    # A seed is drawn from 2**63 values so that it cannot be searched for by replaying a log
    # offline; PostgreSQL's INTEGER holds only 2**31 (SQLite's INTEGER is 64-bit already).
    with op.batch_alter_table("benches", schema=None) as batch_op:
        batch_op.alter_column(
            "seed", existing_type=sa.Integer(), type_=sa.BigInteger(), existing_nullable=False
        )


def downgrade() -> None:
    # Seeds beyond 2**31 - 1 do not fit the old column: such benches cannot be downgraded.
    with op.batch_alter_table("benches", schema=None) as batch_op:
        batch_op.alter_column(
            "seed", existing_type=sa.BigInteger(), type_=sa.Integer(), existing_nullable=False
        )
