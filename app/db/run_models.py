"""ORM models of procedure runs (DESIGN.md §8, §9): a run, its records, its sign-offs.

Every row here is only ever inserted (the tables are append-only, like the logbook's):

- ``procedure_runs``: who started which procedure on which bench (and platform), when; a run
  that corrects a signed one names it (``corrects_id``).
- ``run_records``: the run's records in order (``sequence`` from 1, unique per run): a
  measurement, a step's decision, an abort. The run's state is rebuilt from them
  (:func:`app.procedures.run.replay`); two writers of one run race on the unique
  ``(run_id, sequence)`` and the second gets a conflict, nothing is lost. Each record stores
  the run's ``status`` and ``verdict`` after it, so a listing filters by status from the last
  record alone.
- ``run_signoffs``: a signature binding the signer, its meaning (``performed``,
  ``reviewed``), the time and the SHA-256 of the signed content (the run's canonical records).
- ``run_logbook_links``: the logbook records a run's decisions wrote (a result, a
  realignment, an adjustment), so the logbook links back to the run's report.
"""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import (
    CheckConstraint,
    Float,
    ForeignKey,
    Index,
    Integer,
    String,
    Text,
    UniqueConstraint,
)
from sqlalchemy.orm import Mapped, mapped_column

from app.db.base import Base, UTCDateTime, utcnow

__all__ = ["ProcedureRun", "RunLogbookLink", "RunRecordRow", "RunSignoff"]


class ProcedureRun(Base):
    """One run of a procedure on a bench."""

    __tablename__ = "procedure_runs"
    __table_args__ = (
        Index("ix_procedure_runs_bench_id_id", "bench_id", "id"),
        Index("ix_procedure_runs_serial_id", "platform_serial", "id"),
        Index("ix_procedure_runs_procedure_id", "procedure", "id"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    procedure: Mapped[str] = mapped_column(String(64))
    bench_id: Mapped[int] = mapped_column(ForeignKey("benches.id"))
    platform_serial: Mapped[str | None] = mapped_column(String(64), nullable=True)
    platform_model: Mapped[str | None] = mapped_column(String(64), nullable=True)
    corrects_id: Mapped[int | None] = mapped_column(
        ForeignKey("procedure_runs.id"), nullable=True, unique=True
    )
    reason: Mapped[str] = mapped_column(Text, default="")
    started_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    started_by: Mapped[str] = mapped_column(String(64))


class RunRecordRow(Base):
    """One record of a run (a measurement, a decision or the abort)."""

    __tablename__ = "run_records"
    __table_args__ = (
        UniqueConstraint("run_id", "sequence", name="uq_run_records_run_sequence"),
        CheckConstraint("kind IN ('measurement', 'decision', 'abort')", name="kind"),
        CheckConstraint(
            "status_after IN ('in_progress', 'completed', 'aborted')", name="status_after"
        ),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("procedure_runs.id"))
    sequence: Mapped[int] = mapped_column(Integer)
    kind: Mapped[str] = mapped_column(String(16))
    step: Mapped[str] = mapped_column(String(64), default="")
    attempt: Mapped[int] = mapped_column(Integer, default=0)
    #: A measurement's name and value, its source and the bench event it came from.
    name: Mapped[str] = mapped_column(String(64), default="")
    value: Mapped[float | None] = mapped_column(Float, nullable=True)
    source: Mapped[str] = mapped_column(String(16), default="")
    bench_sequence: Mapped[int | None] = mapped_column(Integer, nullable=True)
    #: A decision's verdict and outcome; an abort's reason is in ``reason``.
    verdict: Mapped[str | None] = mapped_column(String(16), nullable=True)
    outcome: Mapped[str] = mapped_column(String(16), default="")
    reason: Mapped[str] = mapped_column(Text, default="")
    #: JSON text: a measurement's data (series samples, serials), a decision's analysis.
    payload: Mapped[str] = mapped_column(Text, default="{}")
    status_after: Mapped[str] = mapped_column(String(16))
    verdict_after: Mapped[str | None] = mapped_column(String(16), nullable=True)
    recorded_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    recorded_by: Mapped[str] = mapped_column(String(64))


class RunSignoff(Base):
    """A signature of a run: who, meaning what, when, over which content."""

    __tablename__ = "run_signoffs"
    __table_args__ = (
        UniqueConstraint("run_id", "meaning", name="uq_run_signoffs_run_meaning"),
        CheckConstraint("meaning IN ('performed', 'reviewed')", name="meaning"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("procedure_runs.id"))
    meaning: Mapped[str] = mapped_column(String(16))
    signer: Mapped[str] = mapped_column(String(64))
    signer_name: Mapped[str] = mapped_column(String(200), default="")
    signer_role: Mapped[str] = mapped_column(String(16))
    content_sha256: Mapped[str] = mapped_column(String(64))
    records: Mapped[int] = mapped_column(Integer)
    signed_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)


class RunLogbookLink(Base):
    """A logbook record written by a run's decision."""

    __tablename__ = "run_logbook_links"
    __table_args__ = (
        Index("ix_run_logbook_links_record", "kind", "record_id"),
        CheckConstraint("kind IN ('gyrocompass_result', 'realignment', 'adjustment')", name="kind"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("procedure_runs.id"))
    sequence: Mapped[int] = mapped_column(Integer)
    kind: Mapped[str] = mapped_column(String(32))
    record_id: Mapped[int] = mapped_column(Integer)
