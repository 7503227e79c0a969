"""Spec sheets and drawn units: determinism and the statistics of the draws."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.physics.units import ARCMIN_RAD
from app.sim.platform import PLATFORM_MODELS, backlash_update, pickoff_error_rad
from app.sim.rng import event_rng, run_rng, unit_rng

SPEC = PLATFORM_MODELS["LN-12"]


def test_same_seed_and_serial_is_the_same_unit() -> None:
    a = SPEC.draw(unit_rng(11, "LN-12", "12-3714"), "LN-12", "12-3714")
    b = SPEC.draw(unit_rng(11, "LN-12", "12-3714"), "LN-12", "12-3714")
    c = SPEC.draw(unit_rng(11, "LN-12", "12-3715"), "LN-12", "12-3715")
    d = SPEC.draw(unit_rng(12, "LN-12", "12-3714"), "LN-12", "12-3714")
    assert a == b
    assert a != c and a != d


def test_streams_are_independent_of_each_other() -> None:
    x = unit_rng(3, "LN-12", "S").standard_normal()
    y = run_rng(3, "LN-12", "S", 0).standard_normal()
    z = event_rng(3, 0).standard_normal()
    assert len({x, y, z}) == 3
    assert event_rng(-5, 7).standard_normal() == event_rng(-5, 7).standard_normal()


def test_draws_have_the_spec_statistics() -> None:
    rng = np.random.default_rng(20240601)
    # in-spec units (no fault: each quantity from its spec distribution, app.sim.faults)
    units = [SPEC.draw(rng, "LN-12", str(i), faults=()) for i in range(4000)]
    bias = np.array([u.accel_bias_m_s2 for u in units])
    drift = np.array([u.gyro_fixed_drift_rad_s for u in units])
    runs = [SPEC.draw_run(rng) for _ in range(4000)]
    short = np.array([r.gyro_drift_rad_s for r in runs])
    tol = 4.0 / math.sqrt(2 * 4000)  # relative standard error of a sample std, 4σ
    assert bias.std(axis=0) == pytest.approx([SPEC.accel_bias_sigma_m_s2] * 3, rel=tol)
    assert drift.std(axis=0) == pytest.approx(SPEC.gyro_fixed_drift_sigma_rad_s, rel=tol)
    assert short.std(axis=0) == pytest.approx(SPEC.gyro_short_term_sigma_rad_s, rel=tol)


@pytest.mark.parametrize("angle_deg", [0.0, 37.0, 90.0, 200.0])
def test_pickoff_error_is_six_arcmin_at_every_angle(angle_deg: float) -> None:
    rng = np.random.default_rng(5)
    errors = [
        pickoff_error_rad(
            SPEC.draw(rng, "LN-12", "x", faults=()).pickoff_coefficients_rad[0], angle_deg
        )
        for _ in range(3000)
    ]
    assert SPEC.pickoff_sigma_rad / ARCMIN_RAD == pytest.approx(6.0)
    assert np.std(errors) / ARCMIN_RAD == pytest.approx(6.0, rel=4.0 / math.sqrt(6000))


def test_backlash_takes_up_play_on_reversal() -> None:
    w = backlash_update(0.0, 1.0, 0.1)
    assert w == pytest.approx(0.95)
    assert backlash_update(w, 0.9, 0.1) == pytest.approx(0.95)  # within the play
    assert backlash_update(w, 0.5, 0.1) == pytest.approx(0.55)
