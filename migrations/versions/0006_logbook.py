"""maintenance logbook: gyrocompass results, realignment epochs, exclusions, adjustments

Revision ID: 0006_logbook
Revises: 0005_bench_shelf
Create Date: 2026-12-15 10:15:00

The four tables are append-only (``app.db.append_only``): a correction is a new result, an
exclusion a new record, nothing is updated or deleted.
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

from app.db import append_only

revision: str = "0006_logbook"
down_revision: str | None = "0005_bench_shelf"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    op.create_table(
        "gyrocompass_results",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("bench_id", sa.Integer(), nullable=False),
        sa.Column("epoch", sa.Integer(), nullable=False),
        sa.Column("platform_model", sa.String(length=64), nullable=False),
        sa.Column("platform_serial", sa.String(length=64), nullable=False),
        sa.Column("azimuth_difference_arcmin", sa.Float(), nullable=False),
        sa.Column("level_north_south_arcmin", sa.Float(), nullable=False),
        sa.Column("level_east_west_arcmin", sa.Float(), nullable=False),
        sa.Column("azimuth_limit_arcmin", sa.Float(), nullable=False),
        sa.Column("level_limit_arcmin", sa.Float(), nullable=False),
        sa.Column("accepted", sa.Boolean(), nullable=False),
        sa.Column("source", sa.String(length=16), nullable=False),
        sa.Column("note", sa.Text(), nullable=False),
        sa.Column("corrects_id", sa.Integer(), nullable=True),
        sa.Column("position", sa.Integer(), nullable=True),
        sa.Column("reason", sa.Text(), nullable=False),
        sa.Column("epoch_count", sa.Integer(), nullable=False),
        sa.Column("epoch_sum_arcmin", sa.Float(), nullable=False),
        sa.Column("epoch_sum_sq_arcmin2", sa.Float(), nullable=False),
        sa.Column("recorded_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("recorded_by", sa.String(length=64), nullable=False),
        sa.CheckConstraint(
            "source IN ('simulated', 'entered')", name=op.f("ck_gyrocompass_results_source")
        ),
        sa.CheckConstraint("epoch >= 0", name=op.f("ck_gyrocompass_results_epoch")),
        sa.ForeignKeyConstraint(
            ["bench_id"], ["benches.id"], name=op.f("fk_gyrocompass_results_bench_id_benches")
        ),
        sa.ForeignKeyConstraint(
            ["corrects_id"],
            ["gyrocompass_results.id"],
            name=op.f("fk_gyrocompass_results_corrects_id_gyrocompass_results"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_gyrocompass_results")),
        sa.UniqueConstraint("corrects_id", name=op.f("uq_gyrocompass_results_corrects_id")),
    )
    op.create_index(
        "ix_gyrocompass_results_bench_epoch_id_azimuth",
        "gyrocompass_results",
        ["bench_id", "epoch", "id", "azimuth_difference_arcmin"],
    )
    op.create_index("ix_gyrocompass_results_bench_id_id", "gyrocompass_results", ["bench_id", "id"])
    op.create_index(
        "ix_gyrocompass_results_serial_id", "gyrocompass_results", ["platform_serial", "id"]
    )
    op.create_index(
        "ix_gyrocompass_results_bench_epoch_corrects",
        "gyrocompass_results",
        ["bench_id", "epoch", "id"],
        sqlite_where=sa.text("corrects_id IS NOT NULL"),
        postgresql_where=sa.text("corrects_id IS NOT NULL"),
    )
    op.create_table(
        "realignments",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("bench_id", sa.Integer(), nullable=False),
        sa.Column("epoch", sa.Integer(), nullable=False),
        sa.Column("azimuth_correction_arcmin", sa.Float(), nullable=False),
        sa.Column("platforms_averaged", sa.Integer(), nullable=False),
        sa.Column("note", sa.Text(), nullable=False),
        sa.Column("recorded_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("recorded_by", sa.String(length=64), nullable=False),
        sa.ForeignKeyConstraint(
            ["bench_id"], ["benches.id"], name=op.f("fk_realignments_bench_id_benches")
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_realignments")),
        sa.UniqueConstraint("bench_id", "epoch", name="uq_realignments_bench_epoch"),
    )
    op.create_table(
        "logbook_exclusions",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("bench_id", sa.Integer(), nullable=False),
        sa.Column("epoch", sa.Integer(), nullable=False),
        sa.Column("result_id", sa.Integer(), nullable=False),
        sa.Column("reason", sa.Text(), nullable=False),
        sa.Column("recorded_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("recorded_by", sa.String(length=64), nullable=False),
        sa.ForeignKeyConstraint(
            ["bench_id"], ["benches.id"], name=op.f("fk_logbook_exclusions_bench_id_benches")
        ),
        sa.ForeignKeyConstraint(
            ["result_id"],
            ["gyrocompass_results.id"],
            name=op.f("fk_logbook_exclusions_result_id_gyrocompass_results"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_logbook_exclusions")),
        sa.UniqueConstraint("result_id", name=op.f("uq_logbook_exclusions_result_id")),
    )
    op.create_index(
        "ix_logbook_exclusions_bench_epoch", "logbook_exclusions", ["bench_id", "epoch"]
    )

    op.create_table(
        "logbook_adjustments",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("bench_id", sa.Integer(), nullable=False),
        sa.Column("kind", sa.String(length=16), nullable=False),
        sa.Column("screw", sa.Integer(), nullable=True),
        sa.Column("amount", sa.Float(), nullable=False),
        sa.Column("unit", sa.String(length=8), nullable=False),
        sa.Column("note", sa.Text(), nullable=False),
        sa.Column("recorded_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("recorded_by", sa.String(length=64), nullable=False),
        sa.CheckConstraint(
            "kind IN ('leveling', 'barrel')", name=op.f("ck_logbook_adjustments_kind")
        ),
        sa.ForeignKeyConstraint(
            ["bench_id"], ["benches.id"], name=op.f("fk_logbook_adjustments_bench_id_benches")
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_logbook_adjustments")),
    )
    op.create_index("ix_logbook_adjustments_bench_id_id", "logbook_adjustments", ["bench_id", "id"])
    for table in _APPEND_ONLY:
        append_only.create(op, table)


#: Made append-only here (the audit chain's own tables in 0007).
_APPEND_ONLY = ("gyrocompass_results", "realignments", "logbook_exclusions", "logbook_adjustments")


def downgrade() -> None:
    for table in _APPEND_ONLY:
        append_only.drop(op, table)
    op.drop_index("ix_logbook_adjustments_bench_id_id", table_name="logbook_adjustments")
    op.drop_table("logbook_adjustments")
    op.drop_index("ix_logbook_exclusions_bench_epoch", table_name="logbook_exclusions")
    op.drop_table("logbook_exclusions")
    op.drop_table("realignments")
    op.drop_index("ix_gyrocompass_results_bench_epoch_corrects", table_name="gyrocompass_results")
    op.drop_index("ix_gyrocompass_results_serial_id", table_name="gyrocompass_results")
    op.drop_index("ix_gyrocompass_results_bench_id_id", table_name="gyrocompass_results")
    op.drop_index("ix_gyrocompass_results_bench_epoch_id_azimuth", table_name="gyrocompass_results")
    op.drop_table("gyrocompass_results")
