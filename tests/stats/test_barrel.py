"""The difference angle and the barrel correction (``app/stats/barrel.py``, thesis VI.B–D).

Against the simulator, an independent model of the table's senses (``app.sim.table``): the
difference angle read off an aligned platform's synchros agrees with the table's hidden
misalignment within the platform's own error (a wrong sign would be 6° off), and the
corrections, fed the hidden misalignment, bring the simulated 0° line within the tolerance by
the simulated barrel's hand turns and taps.
"""

from __future__ import annotations

import math

import pytest

from app.sim import BenchConfig
from app.stats.barrel import barrel_correction, difference_angle_arcmin
from tests.sim.helpers import Driver, in_spec_serial, validate_platform


def test_difference_angle_wraps_and_removes_the_platen_angle() -> None:
    assert difference_angle_arcmin(5400.0 + 12.0, 90.0) == pytest.approx(12.0)
    assert difference_angle_arcmin(21000.0) == pytest.approx(-600.0)
    assert difference_angle_arcmin(-10790.0, 180.0) == pytest.approx(10.0)
    with pytest.raises(ValueError):
        difference_angle_arcmin(math.nan)


def test_synchro_difference_angle_sees_the_table_misalignment_with_its_sign() -> None:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=41))
    validate_platform(d, in_spec_serial(d.bench))
    d("rotate_barrel", degrees=3.0)  # 0° line now about 3° east of north
    d("set_mode", mode="caged")
    d("align", duration_s=3 * 3600.0)
    d("navigate")
    delta = difference_angle_arcmin(d("read_synchros")["azimuth_arcmin"], 0.0)
    truth = d.bench.truth()["table_azimuth_misalignment_arcmin"]
    assert truth > 120.0
    assert delta == pytest.approx(truth, abs=45.0)  # about 4σ_x


@pytest.mark.parametrize("seed,start_deg", [(3, 4.0), (8, -2.5), (13, 0.1)])
def test_corrections_bring_the_simulated_barrel_onto_north(seed: int, start_deg: float) -> None:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=seed))
    heading = d("read_compass")["heading_deg"]
    d("rotate_barrel", degrees=-((heading + 180.0) % 360.0 - 180.0) + start_deg)
    methods = []
    for _ in range(40):
        delta = d.bench.truth()["table_azimuth_misalignment_arcmin"]
        c = barrel_correction(delta)
        methods.append(c.method)
        if c.method == "none":
            break
        if c.method == "rotate":
            d("rotate_barrel", degrees=c.rotate_deg)
        else:
            assert c.tap_direction == ("ccw" if delta > 0 else "cw")
            d("tap_barrel", direction=c.tap_direction)  # one at a time, reading between
    assert methods[-1] == "none"
    assert abs(d.bench.truth()["table_azimuth_misalignment_arcmin"]) <= 0.5
    if abs(start_deg) > 1.0:
        assert methods[0] == "rotate" and "tap" in methods


def test_the_choice_of_method_and_its_numbers() -> None:
    assert barrel_correction(0.4).method == "none"
    tap = barrel_correction(-2.1)
    assert (tap.method, tap.tap_direction, tap.taps) == ("tap", "cw", 2)
    assert tap.expected_error_arcmin == pytest.approx(0.45)
    hand = barrel_correction(120.0)
    assert hand.method == "rotate" and hand.rotate_deg == pytest.approx(-2.0)
    assert hand.expected_error_arcmin == pytest.approx(math.hypot(1.2, 3.0))
    with pytest.raises(ValueError, match="tap_max_arcmin"):
        barrel_correction(1.0, tap_min_arcmin=2.0, tap_max_arcmin=1.0)
