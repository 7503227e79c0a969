"""Paths of the project's templates and static files, and the vendored front-end versions."""

from __future__ import annotations

from pathlib import Path

__all__ = [
    "HTMX_VERSION",
    "PROJECT_ROOT",
    "STATIC_DIR",
    "SWAGGER_UI_VERSION",
    "TEMPLATES_DIR",
    "UPLOT_VERSION",
]

PROJECT_ROOT = Path(__file__).resolve().parents[2]
TEMPLATES_DIR = PROJECT_ROOT / "templates"
STATIC_DIR = PROJECT_ROOT / "static"

# Keep in step with static/vendor/README.
HTMX_VERSION = "2.0.11"
UPLOT_VERSION = "1.6.32"
SWAGGER_UI_VERSION = "5.36.0"
