"""Drift trimming (``app/stats/drift_trim.py``, thesis VI.A.2).

The run length it asks for gives the wander that leaves a trimmed gyro room to pass (checked
against the Gauss–Markov closed form it inverts); the east gyro at north cannot be judged
(6.2) and slewed it can; and end to end on the simulated bench, trimming by its turns with
30-minute runs ends within the limit by the estimate, the hidden long-run drift within the
limit plus three of the run's wander σ (the short-term wander of such a run is about the
limit itself: a pass beyond doubt takes hours, which the run length says).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.physics.units import DEG_PER_H_RAD_S
from app.sim import BenchConfig
from app.sim.limits import SPEC_LIMITS
from app.sim.platform import GYRO_AXES, PLATFORM_MODELS
from app.stats.drift_trim import PASS_PROBABILITY, drift_trim
from app.stats.gauss_markov import slope_average_variance
from tests.sim.helpers import Driver, in_spec_serial

SPEC = PLATFORM_MODELS["LN-12"]
PER_TURN = SPEC.drift_pot_rad_s_per_turn / DEG_PER_H_RAD_S
SIGMA = SPEC.gyro_short_term_sigma_rad_s[0] / DEG_PER_H_RAD_S
T = SPEC.short_term_drift_correlation_time_s
KW = dict(
    latitude_deg=40.0, limit_deg_per_h=0.02, heading_sigma_arcmin=10.0, per_turn_deg_per_h=PER_TURN
)


def test_run_length_gives_a_trimmed_gyro_its_pass_probability() -> None:
    t = drift_trim(
        "north",
        0.004,
        0.001,
        0.02,
        sense=-1,
        short_term_sigma_deg_per_h=SIGMA,
        correlation_time_s=T,
        **KW,
    )
    assert t.verdict == "marginal"  # within the limit, not beyond 2u with a 30-minute wander
    assert t.run_length_for_spec_s is not None and t.run_length_for_spec_s > 3600.0
    wander = math.sqrt(slope_average_variance(SIGMA, T, t.run_length_for_spec_s))
    u = math.sqrt(0.001**2 + t.earth_rate_uncertainty_deg_per_h**2 + wander**2)
    # Monte Carlo: a gyro trimmed to zero, estimated with that u, passes 90 % of the time
    rng = np.random.default_rng(3)
    passes = [
        drift_trim("north", float(e), 0.001, wander, sense=-1, **KW).verdict == "pass"
        for e in rng.normal(0.0, u, 4000)
    ]
    assert np.mean(passes) == pytest.approx(PASS_PROBABILITY, abs=0.015)


def test_east_gyro_is_judged_only_on_the_meridian() -> None:
    at_north = drift_trim("east", 0.003, 0.001, 0.002, sense=1, **KW)
    assert at_north.verdict == "inconclusive" and "slew the platform 90°" in at_north.note
    # 10′ across the meridian at 40°: Ω cos φ σ, thesis 6.2
    expected = 15.041 * math.cos(math.radians(40.0)) * math.radians(10.0 / 60.0)
    assert at_north.earth_rate_uncertainty_deg_per_h == pytest.approx(expected, rel=1e-3)
    slewed = drift_trim("east", 0.003, 0.001, 0.002, sense=1, slewed_deg=90.0, **KW)
    assert slewed.verdict == "pass"
    with pytest.raises(ValueError, match="only the east one slews"):
        drift_trim("north", 0.0, 0.0, 0.0, sense=1, slewed_deg=90.0, **KW)


def test_fail_gives_the_turn_in_the_pots_sense() -> None:
    t = drift_trim("north", 0.06, 0.001, 0.004, sense=-1, **KW)
    assert t.verdict == "fail"
    assert t.pot.turns == pytest.approx(0.06 / PER_TURN)  # sense −1: a positive turn lowers it
    assert "+0.60 turns" in t.note


@pytest.mark.parametrize("seed", [4, 21])
def test_trimming_the_simulated_platform_brings_each_gyro_within_table_ii(seed: int) -> None:
    d = Driver(BenchConfig(latitude_deg=40.0, seed=seed))
    heading = d("read_compass")["heading_deg"]
    d("rotate_barrel", degrees=-((heading + 180.0) % 360.0 - 180.0))
    d("mount_platform", model="LN-12", serial=in_spec_serial(d.bench))
    d("set_mode", mode="align")
    d("align", duration_s=3 * 3600.0)
    d("navigate")
    start = dict(d.bench.truth()["gyro_drift_trimmed_deg_per_h"])
    for gyro in ("north", "east", "azimuth"):
        i = GYRO_AXES.index(gyro)
        limit = SPEC_LIMITS[
            "gyro_drift_azimuth_deg_per_h" if gyro == "azimuth" else "gyro_drift_level_deg_per_h"
        ].value
        slew = 90.0 if gyro == "east" else 0.0
        if slew:
            d("slew_azimuth", degrees=90)
        last = 0
        verdicts = []
        for _ in range(6):
            r = d("drift_run", gyro=gyro, duration_s=1800.0)
            t = drift_trim(
                gyro,
                r["drift_estimate_deg_per_h"],
                r["drift_estimate_std_error_deg_per_h"],
                r["drift_wander_std_error_deg_per_h"],
                latitude_deg=40.0,
                limit_deg_per_h=limit,
                heading_sigma_arcmin=10.0,
                per_turn_deg_per_h=PER_TURN,
                sense=SPEC.drift_pot_sense[i],
                slewed_deg=slew,
                backlash_turns=SPEC.drift_pot_backlash_turns,
                last_turn_sign=last,
                short_term_sigma_deg_per_h=SPEC.gyro_short_term_sigma_rad_s[i] / DEG_PER_H_RAD_S,
                correlation_time_s=T,
            )
            assert t.earth_rate_uncertainty_deg_per_h <= 0.1 * limit  # judged where it can be
            verdicts.append(t.verdict)
            if t.verdict in ("pass", "marginal"):
                break
            d("adjust_drift_pot", gyro=gyro, turns=t.pot.turns)
            last = 1 if t.pot.turns > 0 else -1
        if slew:
            d("slew_azimuth", degrees=-90)
        final = d.bench.truth()["gyro_drift_trimmed_deg_per_h"][gyro]
        assert verdicts[-1] in ("pass", "marginal"), (gyro, verdicts)
        # within the limit by the estimate: the truth within it plus 3 wander σ of a 30-min run
        wander = r["drift_wander_std_error_deg_per_h"]
        assert abs(final) < limit + 3.0 * wander, (gyro, start[gyro], final, verdicts)
    assert any(abs(start[g]) > 0.05 for g in GYRO_AXES)  # there was something to trim
