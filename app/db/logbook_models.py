"""ORM models of the maintenance logbook (thesis VIII, DESIGN.md §4, §5, §9).

Every row here is only ever inserted: a correction is a new result that references the one it
corrects (``corrects_id``), an exclusion is a row that references a result, a realignment is a
row that starts a new epoch. Nothing is updated or deleted.

The running sums of an epoch are stored with each row (``epoch_count``, ``epoch_sum_arcmin``,
``epoch_sum_sq_arcmin2``), computed when the row is inserted under the bench's lock.

A result's ``epoch`` is the number of realignments recorded on its bench before it (0 before
the first); a correction keeps the epoch of the result it corrects, so it takes that result's
place in the running average (``position``: the id of the original result it replaces).
"""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import (
    Boolean,
    CheckConstraint,
    Float,
    ForeignKey,
    Index,
    Integer,
    String,
    Text,
    UniqueConstraint,
    text,
)
from sqlalchemy.orm import Mapped, mapped_column

from app.db.base import Base, UTCDateTime, utcnow

__all__ = ["Adjustment", "Exclusion", "GyrocompassResult", "Realignment"]


class GyrocompassResult(Base):
    """One gyrocompass test of a platform on a bench's tilt table (thesis VII.A.1, VII.B)."""

    __tablename__ = "gyrocompass_results"
    __table_args__ = (
        # The running average: COUNT/SUM/SUM of squares of one bench's epoch, index-only.
        Index(
            "ix_gyrocompass_results_bench_epoch_id_azimuth",
            "bench_id",
            "epoch",
            "id",
            "azimuth_difference_arcmin",
        ),
        # A bench's listing in id order across epochs.
        Index("ix_gyrocompass_results_bench_id_id", "bench_id", "id"),
        # A platform's history across benches.
        Index("ix_gyrocompass_results_serial_id", "platform_serial", "id"),
        # The corrections of an epoch (few): what leaves the average besides exclusions.
        Index(
            "ix_gyrocompass_results_bench_epoch_corrects",
            "bench_id",
            "epoch",
            "id",
            sqlite_where=text("corrects_id IS NOT NULL"),
            postgresql_where=text("corrects_id IS NOT NULL"),
        ),
        CheckConstraint("source IN ('simulated', 'entered')", name="source"),
        CheckConstraint("epoch >= 0", name="epoch"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    bench_id: Mapped[int] = mapped_column(ForeignKey("benches.id"))
    epoch: Mapped[int] = mapped_column(Integer)
    platform_model: Mapped[str] = mapped_column(String(64))
    platform_serial: Mapped[str] = mapped_column(String(64))
    azimuth_difference_arcmin: Mapped[float] = mapped_column(Float)
    level_north_south_arcmin: Mapped[float] = mapped_column(Float)
    level_east_west_arcmin: Mapped[float] = mapped_column(Float)
    azimuth_limit_arcmin: Mapped[float] = mapped_column(Float)
    level_limit_arcmin: Mapped[float] = mapped_column(Float)
    accepted: Mapped[bool] = mapped_column(Boolean)
    source: Mapped[str] = mapped_column(String(16))
    note: Mapped[str] = mapped_column(Text, default="")
    #: The result this one corrects (None for an original); at most one correction each.
    corrects_id: Mapped[int | None] = mapped_column(
        ForeignKey("gyrocompass_results.id"), nullable=True, unique=True
    )
    #: The original result of a correction chain: the place this value takes in the series.
    position: Mapped[int | None] = mapped_column(Integer, nullable=True)
    #: Why it was corrected (empty for an original).
    reason: Mapped[str] = mapped_column(Text, default="")
    #: The epoch's running sums up to and including this row, over every row of the epoch in
    #: id order (corrections included; what has left the average is subtracted when read):
    #: COUNT, Σ azimuth, Σ azimuth². The running average is then one indexed row read plus
    #: the sums of the few removed rows, whatever the epoch's length.
    epoch_count: Mapped[int] = mapped_column(Integer)
    epoch_sum_arcmin: Mapped[float] = mapped_column(Float)
    epoch_sum_sq_arcmin2: Mapped[float] = mapped_column(Float)
    recorded_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    recorded_by: Mapped[str] = mapped_column(String(64))


class Realignment(Base):
    """A readjustment of a bench's table azimuth: starts epoch ``epoch`` (thesis VIII)."""

    __tablename__ = "realignments"
    __table_args__ = (UniqueConstraint("bench_id", "epoch", name="uq_realignments_bench_epoch"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    bench_id: Mapped[int] = mapped_column(ForeignKey("benches.id"))
    epoch: Mapped[int] = mapped_column(Integer)
    azimuth_correction_arcmin: Mapped[float] = mapped_column(Float)
    #: How many platforms' results the correction is the mean of: the table's σy afterwards is
    #: σx/√(platforms_averaged) (thesis VI.D, VII.B).
    platforms_averaged: Mapped[int] = mapped_column(Integer)
    note: Mapped[str] = mapped_column(Text, default="")
    recorded_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    recorded_by: Mapped[str] = mapped_column(String(64))


class Exclusion(Base):
    """A supervisor's exclusion of one result from the running average, with the reason."""

    __tablename__ = "logbook_exclusions"
    __table_args__ = (Index("ix_logbook_exclusions_bench_epoch", "bench_id", "epoch"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    bench_id: Mapped[int] = mapped_column(ForeignKey("benches.id"))
    #: The excluded result's epoch (copied, so an epoch's exclusions are found by index).
    epoch: Mapped[int] = mapped_column(Integer)
    result_id: Mapped[int] = mapped_column(ForeignKey("gyrocompass_results.id"), unique=True)
    reason: Mapped[str] = mapped_column(Text)
    recorded_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    recorded_by: Mapped[str] = mapped_column(String(64))


class Adjustment(Base):
    """A mechanical adjustment of a bench's table: a leveling screw turned (VI.B, VII.A) or the
    barrel rotated (VI.B), recorded with what was done and why."""

    __tablename__ = "logbook_adjustments"
    __table_args__ = (
        Index("ix_logbook_adjustments_bench_id_id", "bench_id", "id"),
        CheckConstraint("kind IN ('leveling', 'barrel')", name="kind"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    bench_id: Mapped[int] = mapped_column(ForeignKey("benches.id"))
    kind: Mapped[str] = mapped_column(String(16))
    #: The leveling screw (1 at north, 2 at 120°, 3 at 240°); None for the barrel.
    screw: Mapped[int | None] = mapped_column(Integer, nullable=True)
    #: Turns of the screw (+ raises it) or degrees of barrel rotation (+ clockwise from above).
    amount: Mapped[float] = mapped_column(Float)
    unit: Mapped[str] = mapped_column(String(8))
    note: Mapped[str] = mapped_column(Text, default="")
    recorded_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    recorded_by: Mapped[str] = mapped_column(String(64))
