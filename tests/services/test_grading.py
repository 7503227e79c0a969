"""The supervisor's grade (app.services.grading): limits from the thesis tables, verdicts that
flip where the truth crosses a limit."""

from __future__ import annotations

from typing import Any

import pytest

from app.services.grading import GradeRow, grade, spec_limits


def _truth(**over: Any) -> dict[str, Any]:
    truth: dict[str, Any] = {
        "accel_bias_g": {"north": 0.0, "east": 0.0, "vertical": 0.0},
        "gyro_drift_deg_per_h": {"north": 0.0, "east": 0.0, "azimuth": 0.0},
        "table_azimuth_misalignment_arcmin": 0.0,
        "table_level_error_arcsec": {"north_south": 0.0, "east_west": 0.0},
        "platform": {"model": "LN-12", "serial": "SN-1"},
    }
    truth.update(over)
    return truth


def _row(rows: list[GradeRow], quantity: str, limit: float | None = None) -> GradeRow:
    found = [r for r in rows if r.quantity == quantity and (limit is None or r.limit == limit)]
    assert len(found) == 1, (quantity, [r.quantity for r in rows])
    return found[0]


def test_limits_are_the_thesis_tables() -> None:
    # Table I zero stability 0.00001 g; Table II short-term drift 0.02 °/h level, 0.03 °/h azimuth
    limits = spec_limits()
    assert limits.accel_bias_g == pytest.approx(1e-5, rel=1e-9)
    assert limits.gyro_drift_level_deg_per_h == pytest.approx(0.02, rel=1e-9)
    assert limits.gyro_drift_azimuth_deg_per_h == pytest.approx(0.03, rel=1e-9)


@pytest.mark.parametrize(
    ("field", "key", "quantity", "limit"),
    [
        ("accel_bias_g", "east", "East accelerometer bias", 1e-5),
        ("accel_bias_g", "vertical", "Vertical accelerometer bias", 1e-5),
        ("gyro_drift_deg_per_h", "north", "North gyro drift", 0.02),
        ("gyro_drift_deg_per_h", "azimuth", "Azimuth gyro drift", 0.03),
        ("table_level_error_arcsec", "east_west", "Table level E/W", 30.0),
        ("table_level_error_arcsec", "north_south", "Table level N/S", 30.0),
    ],
)
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_verdict_flips_at_the_limit(
    field: str, key: str, quantity: str, limit: float, sign: float
) -> None:
    for factor, verdict in ((0.99, "pass"), (1.01, "fail")):
        value = sign * factor * limit
        rows = grade(_truth(**{field: {**_truth()[field], key: value}}))
        row = _row(rows, quantity)
        assert (row.value, row.verdict) == (value, verdict), factor
        # every other row still passes: the value lands on its own row only
        assert [r.verdict for r in rows if r is not row] == ["pass"] * (len(rows) - 1)


def test_table_azimuth_spec_and_floor() -> None:
    for value, spec, floor in (
        (0.49, "pass", "pass"),
        (0.51, "fail", "pass"),
        (-1.01, "fail", "fail"),
    ):
        rows = grade(_truth(table_azimuth_misalignment_arcmin=value))
        assert _row(rows, "Table azimuth misalignment", 0.5).verdict == spec
        assert _row(rows, "Table azimuth misalignment", 1.0).verdict == floor


def test_a_failed_row_says_what_to_do() -> None:
    rows = grade(_truth(gyro_drift_deg_per_h={"north": 0.0, "east": 0.0, "azimuth": 0.05}))
    failed = _row(rows, "Azimuth gyro drift")
    assert failed.verdict == "fail" and "control transformer" in failed.meaning
    assert _row(rows, "North gyro drift").meaning != failed.meaning


def test_no_platform_is_not_measurable() -> None:
    rows = grade(
        _truth(
            accel_bias_g=dict.fromkeys(("north", "east", "vertical")),
            gyro_drift_deg_per_h=dict.fromkeys(("north", "east", "azimuth")),
            platform=None,
        )
    )
    unit_rows = [r for r in rows if "accelerometer" in r.quantity or "gyro" in r.quantity]
    assert len(unit_rows) == 6
    assert {(r.value, r.verdict) for r in unit_rows} == {(None, "not_measurable")}
    assert {r.verdict for r in rows if r not in unit_rows} == {"pass"}  # the table still grades
    assert grade(_truth(table_azimuth_misalignment_arcmin=float("nan")))[6].verdict == (
        "not_measurable"
    )
