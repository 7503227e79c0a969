"""Imports every model module so the metadata knows all tables (for Alembic and tests)."""

from app.db import bench_models, idempotency_models, logbook_models, models, run_models  # noqa: F401
