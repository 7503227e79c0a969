"""Imports every model module so the metadata knows all tables (for Alembic and tests)."""

from app.db import models  # noqa: F401
