"""The models and the migrations agree, and migrations go down and up cleanly."""

from __future__ import annotations

from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import Engine, inspect

import app.db.all_models  # noqa: F401
from app.db.base import Base
from app.db.migrate import downgrade, upgrade


def test_autogenerate_finds_no_difference(engine: Engine) -> None:
    with engine.connect() as conn:
        context = MigrationContext.configure(conn, opts={"compare_type": True})
        diff = compare_metadata(context, Base.metadata)
    assert diff == []


def test_upgrade_downgrade_upgrade(database_url: str, engine: Engine) -> None:
    expected = set(Base.metadata.tables)
    downgrade(database_url, "base")
    engine.dispose()
    remaining = set(inspect(engine).get_table_names()) - {"alembic_version"}
    assert remaining.isdisjoint(expected)
    upgrade(database_url, "head")
    engine.dispose()
    assert expected <= set(inspect(engine).get_table_names())
