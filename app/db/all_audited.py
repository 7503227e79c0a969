"""Imports every storage module that registers audited records (``app.db.audit.register_audited``),
so verification knows every entity. A new record type registers in its own module and is
imported here."""

from app.db import benches, logbook, runs, sites, users  # noqa: F401
