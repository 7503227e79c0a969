"""Benches and their append-only event log (DESIGN.md section 2: the bench is event-sourced).

A bench's state is a pure function of its configuration, its seed and the ordered events; the
snapshots only make a rebuild faster and can be dropped at any time.
"""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import (
    BigInteger,
    Boolean,
    Float,
    ForeignKey,
    Index,
    Integer,
    String,
    Text,
    UniqueConstraint,
    false,
)
from sqlalchemy.orm import Mapped, mapped_column

from app.db.base import Base, UTCDateTime, utcnow

__all__ = ["BenchEvent", "BenchRecord", "BenchSnapshot", "PlatformRecord"]


class BenchRecord(Base):
    """A test station: a rotary tilt table with its instruments (simulated for now)."""

    __tablename__ = "benches"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(200))
    site_id: Mapped[int | None] = mapped_column(
        ForeignKey("sites.id", ondelete="SET NULL"), nullable=True, index=True
    )
    latitude_deg: Mapped[float] = mapped_column(Float)
    #: Seed of every hidden draw, 0 to 2⁶³−1 (signed 64-bit on SQLite and PostgreSQL); never
    #: shown to a technician (``app.services.benches.may_see_seed``).
    seed: Mapped[int] = mapped_column(BigInteger)
    readout_device: Mapped[str] = mapped_column(String(32))
    earth_preset: Mapped[str] = mapped_column(String(32), default="wgs84")
    #: The shelf's stock (``app.sim.BenchConfig.shelf_size``, ``shelf_one_of_each_fault``).
    shelf_size: Mapped[int] = mapped_column(Integer, server_default="12")
    shelf_one_of_each_fault: Mapped[bool] = mapped_column(Boolean, server_default=false())
    #: Sequence number of the newest event (0 before any); the optimistic-concurrency version.
    last_sequence: Mapped[int] = mapped_column(Integer, default=0)
    #: The simulation version whose rules created this bench's history
    #: (``app.sim.SIMULATION_VERSION``); a bench is replayed only by a server that runs the same
    #: rules. Benches stored before versions were recorded are version 0.
    simulation_version: Mapped[int] = mapped_column(Integer, server_default="0")
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    created_by: Mapped[str | None] = mapped_column(String(64), nullable=True)


class BenchEvent(Base):
    """One technician action on a bench, in order. Rows are only ever inserted."""

    __tablename__ = "bench_events"
    __table_args__ = (
        UniqueConstraint("bench_id", "sequence", name="uq_bench_events_sequence"),
        # The newest event of an action (an instrument's last reading) without a scan.
        Index("ix_bench_events_bench_action_sequence", "bench_id", "action", "sequence"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    bench_id: Mapped[int] = mapped_column(ForeignKey("benches.id", ondelete="CASCADE"))
    sequence: Mapped[int] = mapped_column(Integer)
    action: Mapped[str] = mapped_column(String(64))
    params: Mapped[str] = mapped_column(Text)
    readings: Mapped[str] = mapped_column(Text)
    sim_time_s: Mapped[float] = mapped_column(Float)
    #: sha256(previous chain hash | action | params): identifies the whole history up to here,
    #: so a cached state is used only for exactly the history it was built from.
    chain_hash: Mapped[str] = mapped_column(String(64))
    user: Mapped[str | None] = mapped_column(String(64), nullable=True)
    at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)


class BenchSnapshot(Base):
    """The serialised bench state after event ``sequence``: a cache of the replay."""

    __tablename__ = "bench_snapshots"
    __table_args__ = (UniqueConstraint("bench_id", "sequence", name="uq_bench_snapshots_sequence"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    bench_id: Mapped[int] = mapped_column(ForeignKey("benches.id", ondelete="CASCADE"))
    sequence: Mapped[int] = mapped_column(Integer)
    state: Mapped[str] = mapped_column(Text)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)


class PlatformRecord(Base):
    """An inertial platform mounted on a bench at least once (model + serial): the logbook's
    record of the units tested there. The units on hand are the simulated bench's shelf
    (``app.sim.shelf``, replayed from the events); a unit is registered here when mounted.
    """

    __tablename__ = "platforms"
    __table_args__ = (
        UniqueConstraint("bench_id", "model", "serial", name="uq_platforms_bench_model_serial"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    bench_id: Mapped[int] = mapped_column(ForeignKey("benches.id", ondelete="CASCADE"), index=True)
    model: Mapped[str] = mapped_column(String(64))
    serial: Mapped[str] = mapped_column(String(64))
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
