"""Where the project's non-Python files live (templates, static files, migrations)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["PROJECT_ROOT", "STATIC_DIR", "TEMPLATES_DIR"]

PROJECT_ROOT = Path(__file__).resolve().parents[1]
TEMPLATES_DIR = PROJECT_ROOT / "templates"
STATIC_DIR = PROJECT_ROOT / "static"
