"""A drift run's chart as the run service stores a bench reading (``{"series": {...},
"platform_serial": ...}``) is read by the analysis as the bare samples are."""

from __future__ import annotations

from app.services.run_analyses.platform import chart_samples


def test_stored_series_shape_is_read() -> None:
    bare = {"time_s": [0.0, 1.0, 2.0], "volts": [0.1, 0.2, 0.4]}
    stored = {"series": {**bare, "values": bare["volts"]}, "platform_serial": "12-1120"}
    assert chart_samples(stored, "north_chart") == chart_samples(bare, "north_chart")
    assert chart_samples(stored, "north_chart") == ([0.0, 1.0, 2.0], [0.1, 0.2, 0.4])
