"""htmx event names, defined once and used by both the server (HX-Trigger) and templates."""

from __future__ import annotations

__all__ = ["EVENTS"]

EVENTS = {
    "analysis_changed": "surveyless:analysis-changed",
    "plot_data": "surveyless:plot-data",
}
