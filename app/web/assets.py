"""The vendored front-end versions (keep in step with static/vendor/README)."""

from __future__ import annotations

from app.paths import PROJECT_ROOT, STATIC_DIR, TEMPLATES_DIR

__all__ = [
    "HTMX_VERSION",
    "PROJECT_ROOT",
    "STATIC_DIR",
    "SWAGGER_UI_VERSION",
    "TEMPLATES_DIR",
    "UPLOT_VERSION",
]

HTMX_VERSION = "2.0.11"
UPLOT_VERSION = "1.6.32"
SWAGGER_UI_VERSION = "5.36.0"
