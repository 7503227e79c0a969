"""The vendored front-end versions (keep in step with static/vendor/README)."""

from __future__ import annotations

__all__ = ["HTMX_VERSION", "SWAGGER_UI_VERSION", "UPLOT_VERSION"]

HTMX_VERSION = "2.0.11"
UPLOT_VERSION = "1.6.32"
SWAGGER_UI_VERSION = "5.36.0"
