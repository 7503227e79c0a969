"""Application settings, read from the environment (prefix ``SURVEYLESS_``).

The secret key signs CSRF tokens. When none is given, one is generated on first run and kept in
``<var_dir>/secret_key`` so sessions survive a restart. In production mode a missing, short or
well-known placeholder key is refused at start-up.
"""

from __future__ import annotations

import ipaddress
import os
import secrets
from functools import lru_cache
from pathlib import Path
from typing import Literal

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

__all__ = ["PLACEHOLDER_SECRETS", "Settings", "get_settings", "resolve_secret_key"]

PLACEHOLDER_SECRETS = frozenset(
    {"", "changeme", "change-me", "changethis", "secret", "dev", "development", "test", "please"}
)
MIN_SECRET_LENGTH = 32


class Settings(BaseSettings):
    """All configuration of one Surveyless instance."""

    model_config = SettingsConfigDict(env_prefix="SURVEYLESS_", extra="ignore")

    environment: Literal["development", "production", "test"] = "development"
    database_url: str = "sqlite:///./var/surveyless.db"
    var_dir: Path = Path("./var")
    secret_key: str | None = None
    session_lifetime_s: int = Field(default=12 * 3600, gt=0)
    login_max_failures: int = Field(default=5, gt=0)
    login_window_s: int = Field(default=15 * 60, gt=0)
    #: The global failure budget: more failed logins than this, across every username and
    #: address within ``login_global_window_s``, hold back further logins for everyone except
    #: a user logging in from an address they logged in from within ``login_known_days``.
    login_global_max_failures: int = Field(default=50, gt=0)
    login_global_window_s: int = Field(default=10 * 60, gt=0)
    login_known_days: int = Field(default=30, gt=0)
    #: The reverse proxies whose ``X-Forwarded-For`` / ``X-Forwarded-Proto`` are believed
    #: (comma-separated addresses or networks, or ``*``). None (the default): no one's.
    forwarded_allow_ips: str | None = None
    max_body_bytes: int = Field(default=1_000_000, gt=0)
    sql_echo: bool = False

    @field_validator("forwarded_allow_ips")
    @classmethod
    def _check_forwarded_allow_ips(cls, value: str | None) -> str | None:
        if value is None or not value.strip():
            return None
        items = [item.strip() for item in value.split(",") if item.strip()]
        for item in items:
            if item == "*":
                continue
            try:
                ipaddress.ip_network(item, strict=False)
            except ValueError:
                raise ValueError(
                    f"SURVEYLESS_FORWARDED_ALLOW_IPS: {item!r} is not an IP address or network "
                    "(give the reverse proxy's addresses, comma-separated, or *)"
                ) from None
        return ",".join(items)

    @property
    def is_sqlite(self) -> bool:
        return self.database_url.startswith("sqlite")


def resolve_secret_key(settings: Settings) -> str:
    """Return the secret key: the configured one, or one generated once and kept on disk.

    Raises
    ------
    RuntimeError
        In production mode when the key is missing, shorter than 32 characters or a
        known placeholder.
    """
    key = settings.secret_key
    if settings.environment == "production":
        if (
            key is None
            or key.strip().lower() in PLACEHOLDER_SECRETS
            or len(key) < MIN_SECRET_LENGTH
        ):
            raise RuntimeError(
                "SURVEYLESS_SECRET_KEY must be set to a random value of at least "
                f"{MIN_SECRET_LENGTH} characters in production (not a placeholder)"
            )
        return key
    if key:
        return key
    path = settings.var_dir / "secret_key"
    if path.exists():
        return path.read_text().strip()
    settings.var_dir.mkdir(parents=True, exist_ok=True)
    key = secrets.token_urlsafe(48)
    # created owner-only (never readable by others, not even for a moment), and never
    # overwritten: of two processes starting at once, the second reads the first's key
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        return path.read_text().strip()
    with os.fdopen(fd, "w") as handle:
        handle.write(key)
    return key


@lru_cache
def get_settings() -> Settings:
    """The process-wide settings (cached; tests build their own ``Settings``)."""
    return Settings()
