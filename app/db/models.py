"""ORM models of the foundation: users, API tokens, web sessions, login attempts, sites and the
tamper-evident audit log (DESIGN.md section 5).

Later features add their tables in their own modules and migrations.
"""

from __future__ import annotations

import enum
from datetime import datetime

from sqlalchemy import (
    Boolean,
    CheckConstraint,
    Enum,
    Float,
    ForeignKey,
    Index,
    Integer,
    String,
    Text,
    false,
)
from sqlalchemy.orm import Mapped, mapped_column, relationship

from app.db.base import Base, UTCDateTime, utcnow

__all__ = [
    "ApiToken",
    "AuditEntry",
    "AuditHead",
    "LoginAttempt",
    "ReadoutDevice",
    "Role",
    "Site",
    "User",
    "WebSession",
]


class Role(enum.StrEnum):
    """User roles, ordered: technician < supervisor < admin."""

    technician = "technician"
    supervisor = "supervisor"
    admin = "admin"

    @property
    def rank(self) -> int:
        return _ROLE_RANK[self]

    def at_least(self, other: Role) -> bool:
        return self.rank >= other.rank


_ROLE_RANK = {Role.technician: 1, Role.supervisor: 2, Role.admin: 3}


class ReadoutDevice(enum.StrEnum):
    """Readout equipment used at a site (thesis VI.C): 6′ angle indicator or 10″ synchro bridge."""

    angle_indicator = "angle_indicator"
    synchro_bridge = "synchro_bridge"


class User(Base):
    __tablename__ = "users"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    username: Mapped[str] = mapped_column(String(64), unique=True)
    full_name: Mapped[str] = mapped_column(String(200), default="")
    password_hash: Mapped[str] = mapped_column(String(255))
    role: Mapped[Role] = mapped_column(Enum(Role, name="role", native_enum=False, length=20))
    is_active: Mapped[bool] = mapped_column(default=True)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)

    tokens: Mapped[list[ApiToken]] = relationship(back_populates="user")


class ApiToken(Base):
    """A bearer token for other tools. Only the SHA-256 of the token is stored."""

    __tablename__ = "api_tokens"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    user_id: Mapped[int] = mapped_column(ForeignKey("users.id", ondelete="CASCADE"), index=True)
    label: Mapped[str] = mapped_column(String(200), default="")
    token_hash: Mapped[str] = mapped_column(String(64), unique=True)
    prefix: Mapped[str] = mapped_column(String(16))
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    expires_at: Mapped[datetime | None] = mapped_column(UTCDateTime(), nullable=True)
    revoked_at: Mapped[datetime | None] = mapped_column(UTCDateTime(), nullable=True)
    last_used_at: Mapped[datetime | None] = mapped_column(UTCDateTime(), nullable=True)
    #: A read-only token may only GET and HEAD (``app.deps.api_user`` refuses the rest).
    read_only: Mapped[bool] = mapped_column(Boolean, server_default=false())

    user: Mapped[User] = relationship(back_populates="tokens")


class WebSession(Base):
    """A browser login. The cookie carries a random token; only its SHA-256 is stored."""

    __tablename__ = "web_sessions"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    token_hash: Mapped[str] = mapped_column(String(64), unique=True)
    user_id: Mapped[int] = mapped_column(ForeignKey("users.id", ondelete="CASCADE"), index=True)
    csrf_token: Mapped[str] = mapped_column(String(64))
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    expires_at: Mapped[datetime] = mapped_column(UTCDateTime())
    revoked_at: Mapped[datetime | None] = mapped_column(UTCDateTime(), nullable=True)

    user: Mapped[User] = relationship()


class LoginAttempt(Base):
    """Every login attempt, for throttling failed logins per user and address."""

    __tablename__ = "login_attempts"
    __table_args__ = (
        Index("ix_login_attempts_username_address_at", "username", "address", "at"),
        # the global failure budget: the newest failures of any user and address
        Index("ix_login_attempts_succeeded_at", "succeeded", "at"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    username: Mapped[str] = mapped_column(String(64))
    address: Mapped[str] = mapped_column(String(64))
    at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    succeeded: Mapped[bool] = mapped_column(default=False)


class Site(Base):
    """A test facility location (DESIGN.md 1.1)."""

    __tablename__ = "sites"
    __table_args__ = (
        CheckConstraint("latitude_deg >= -90 AND latitude_deg <= 90", name="latitude_range"),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(200), unique=True)
    latitude_deg: Mapped[float] = mapped_column(Float)
    latitude_uncertainty_arcmin: Mapped[float] = mapped_column(Float, default=1.0)
    readout_device: Mapped[ReadoutDevice] = mapped_column(
        Enum(ReadoutDevice, name="readout_device", native_enum=False, length=32)
    )
    table_model: Mapped[str] = mapped_column(String(200), default="Société Genevoise PI-2")
    platform_model: Mapped[str] = mapped_column(String(200), default="")
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    created_by_id: Mapped[int | None] = mapped_column(
        ForeignKey("users.id", ondelete="SET NULL"), nullable=True
    )


class AuditEntry(Base):
    """One link of the keyed, tamper-evident audit chain (``app/db/audit.py``).

    ``entry_hash`` is the entry's MAC: HMAC-SHA256, keyed by a key derived from the app's secret
    key, over ``prev_hash``, ``id``, ``at``, ``actor``, ``action``, ``entity``, ``entity_id``
    and ``content_hash`` (the SHA-256 of ``content``, the canonical JSON of the record
    covered). Rows are only ever inserted (triggers refuse UPDATE and DELETE, migration 0007).
    """

    __tablename__ = "audit_log"
    __table_args__ = (Index("ix_audit_log_entity_entity_id", "entity", "entity_id"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    at: Mapped[datetime] = mapped_column(UTCDateTime())
    actor: Mapped[str | None] = mapped_column(String(64), nullable=True)
    action: Mapped[str] = mapped_column(String(64))
    entity: Mapped[str] = mapped_column(String(64))
    entity_id: Mapped[str] = mapped_column(String(64))
    content: Mapped[str] = mapped_column(Text)
    content_hash: Mapped[str] = mapped_column(String(64))
    prev_hash: Mapped[str] = mapped_column(String(64))
    entry_hash: Mapped[str] = mapped_column(String(64), unique=True)


class AuditHead(Base):
    """The single row naming the last audit entry; locked while appending so the chain is linear.

    ``key_id`` names the key the chain is written with (None: a chain from before keying, to
    re-key); ``signature`` is a MAC of ``last_id`` and ``last_hash``, so moving the head back
    over removed entries needs the key.
    """

    __tablename__ = "audit_head"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    last_id: Mapped[int] = mapped_column(Integer, default=0)
    last_hash: Mapped[str] = mapped_column(String(64))
    key_id: Mapped[str | None] = mapped_column(String(16), nullable=True)
    signature: Mapped[str | None] = mapped_column(String(64), nullable=True)
