"""procedure runs: runs, their records, sign-offs and logbook links

Revision ID: 0008_procedure_runs
Revises: 0007_audit_trust
Create Date: 2026-12-15 12:04:04

The four tables are append-only (``app.db.append_only``): a run's state is rebuilt from its
records, a signed run is corrected by a new run that names it.
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

import app.db.base
from app.db import append_only

TABLES = ("procedure_runs", "run_records", "run_signoffs", "run_logbook_links")

revision: str = "0008_procedure_runs"
down_revision: str | None = "0007_audit_trust"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    op.create_table(
        "procedure_runs",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("procedure", sa.String(length=64), nullable=False),
        sa.Column("bench_id", sa.Integer(), nullable=False),
        sa.Column("platform_serial", sa.String(length=64), nullable=True),
        sa.Column("platform_model", sa.String(length=64), nullable=True),
        sa.Column("corrects_id", sa.Integer(), nullable=True),
        sa.Column("reason", sa.Text(), nullable=False),
        sa.Column("started_at", app.db.base.UTCDateTime(timezone=True), nullable=False),
        sa.Column("started_by", sa.String(length=64), nullable=False),
        sa.ForeignKeyConstraint(
            ["bench_id"], ["benches.id"], name=op.f("fk_procedure_runs_bench_id_benches")
        ),
        sa.ForeignKeyConstraint(
            ["corrects_id"],
            ["procedure_runs.id"],
            name=op.f("fk_procedure_runs_corrects_id_procedure_runs"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_procedure_runs")),
        sa.UniqueConstraint("corrects_id", name=op.f("uq_procedure_runs_corrects_id")),
    )
    op.create_index(
        "ix_procedure_runs_bench_id_id", "procedure_runs", ["bench_id", "id"], unique=False
    )
    op.create_index(
        "ix_procedure_runs_procedure_id", "procedure_runs", ["procedure", "id"], unique=False
    )
    op.create_index(
        "ix_procedure_runs_serial_id", "procedure_runs", ["platform_serial", "id"], unique=False
    )

    op.create_table(
        "run_logbook_links",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("run_id", sa.Integer(), nullable=False),
        sa.Column("sequence", sa.Integer(), nullable=False),
        sa.Column("kind", sa.String(length=32), nullable=False),
        sa.Column("record_id", sa.Integer(), nullable=False),
        sa.CheckConstraint(
            "kind IN ('gyrocompass_result', 'realignment', 'adjustment')",
            name=op.f("ck_run_logbook_links_kind"),
        ),
        sa.ForeignKeyConstraint(
            ["run_id"],
            ["procedure_runs.id"],
            name=op.f("fk_run_logbook_links_run_id_procedure_runs"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_run_logbook_links")),
    )
    op.create_index(
        "ix_run_logbook_links_record", "run_logbook_links", ["kind", "record_id"], unique=False
    )

    op.create_table(
        "run_records",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("run_id", sa.Integer(), nullable=False),
        sa.Column("sequence", sa.Integer(), nullable=False),
        sa.Column("kind", sa.String(length=16), nullable=False),
        sa.Column("step", sa.String(length=64), nullable=False),
        sa.Column("attempt", sa.Integer(), nullable=False),
        sa.Column("name", sa.String(length=64), nullable=False),
        sa.Column("value", sa.Float(), nullable=True),
        sa.Column("source", sa.String(length=16), nullable=False),
        sa.Column("bench_sequence", sa.Integer(), nullable=True),
        sa.Column("verdict", sa.String(length=16), nullable=True),
        sa.Column("outcome", sa.String(length=16), nullable=False),
        sa.Column("reason", sa.Text(), nullable=False),
        sa.Column("payload", sa.Text(), nullable=False),
        sa.Column("status_after", sa.String(length=16), nullable=False),
        sa.Column("verdict_after", sa.String(length=16), nullable=True),
        sa.Column("recorded_at", app.db.base.UTCDateTime(timezone=True), nullable=False),
        sa.Column("recorded_by", sa.String(length=64), nullable=False),
        sa.CheckConstraint(
            "kind IN ('measurement', 'decision', 'abort')", name=op.f("ck_run_records_kind")
        ),
        sa.CheckConstraint(
            "status_after IN ('in_progress', 'completed', 'aborted')",
            name=op.f("ck_run_records_status_after"),
        ),
        sa.ForeignKeyConstraint(
            ["run_id"], ["procedure_runs.id"], name=op.f("fk_run_records_run_id_procedure_runs")
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_run_records")),
        sa.UniqueConstraint("run_id", "sequence", name="uq_run_records_run_sequence"),
    )
    op.create_table(
        "run_signoffs",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("run_id", sa.Integer(), nullable=False),
        sa.Column("meaning", sa.String(length=16), nullable=False),
        sa.Column("signer", sa.String(length=64), nullable=False),
        sa.Column("signer_name", sa.String(length=200), nullable=False),
        sa.Column("signer_role", sa.String(length=16), nullable=False),
        sa.Column("content_sha256", sa.String(length=64), nullable=False),
        sa.Column("records", sa.Integer(), nullable=False),
        sa.Column("signed_at", app.db.base.UTCDateTime(timezone=True), nullable=False),
        sa.CheckConstraint(
            "meaning IN ('performed', 'reviewed')", name=op.f("ck_run_signoffs_meaning")
        ),
        sa.ForeignKeyConstraint(
            ["run_id"], ["procedure_runs.id"], name=op.f("fk_run_signoffs_run_id_procedure_runs")
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_run_signoffs")),
        sa.UniqueConstraint("run_id", "meaning", name="uq_run_signoffs_run_meaning"),
    )
    for table in TABLES:
        append_only.create(op, table)


def downgrade() -> None:
    for table in TABLES:
        append_only.drop(op, table)
    op.drop_table("run_signoffs")
    op.drop_table("run_records")
    op.drop_index("ix_run_logbook_links_record", table_name="run_logbook_links")

    op.drop_table("run_logbook_links")
    op.drop_index("ix_procedure_runs_serial_id", table_name="procedure_runs")
    op.drop_index("ix_procedure_runs_procedure_id", table_name="procedure_runs")
    op.drop_index("ix_procedure_runs_bench_id_id", table_name="procedure_runs")

    op.drop_table("procedure_runs")
