"""Spirit-level reversal and the leveling-screw turns (``app/stats/leveling.py``).

Checked against independent computations: the reversal's algebra on readings built from a
known plane; its scatter by Monte Carlo; the screw turns against the simulator's own forward
model of the PI-2's leveling plate (``app.sim.table.screw_tilt_rad``, a separate 3 × 3 solve);
and end to end on the simulated bench, whose hidden tilt must fall to the thesis's "ten times
better than 1.2′" (VIII) within three passes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.sim import BenchConfig
from app.sim.limits import FACILITY_SPEC as _FACILITY
from app.sim.table import PI2_GEOMETRY, TABLE_MODELS, screw_tilt_rad
from app.stats.leveling import leveling_screw_turns, tilt_from_reversal
from tests.sim.helpers import Driver

ARCSEC = math.pi / (180.0 * 3600.0)
DIVISION_ARCSEC = 5.0
TARGET = _FACILITY["table_leveling_target_arcsec"].value  # VIII: a tenth of 1.19′


def _reading(t0: float, t90: float, zero: float, az_deg: float) -> float:
    a = math.radians(az_deg)
    return (t0 * math.cos(a) + t90 * math.sin(a)) / DIVISION_ARCSEC + zero


@pytest.mark.parametrize("t0,t90,zero", [(12.0, -7.5, 1.3), (-40.0, 3.0, -2.2), (0.0, 0.0, 0.4)])
def test_reversal_recovers_a_known_plane(t0: float, t90: float, zero: float) -> None:
    r = {az: _reading(t0, t90, zero, az) for az in (0, 90, 180, 270)}
    tilt = tilt_from_reversal(r0=r[0], r90=r[90], r180=r[180], r270=r[270], division_arcsec=5.0)
    assert tilt.rise_0_arcsec == pytest.approx(t0, abs=1e-9)
    assert tilt.rise_90_arcsec == pytest.approx(t90, abs=1e-9)
    assert tilt.vial_zero_div == pytest.approx(zero, abs=1e-12)
    assert tilt.zero_disagreement_div == pytest.approx(0.0, abs=1e-12)
    assert tilt.tilt_arcsec == pytest.approx(math.hypot(t0, t90), abs=1e-9)
    if tilt.tilt_arcsec > 0:
        # the reading is largest toward the high side
        high = tilt.high_azimuth_deg
        assert _reading(t0, t90, 0.0, high) == pytest.approx(tilt.tilt_arcsec / 5.0, rel=1e-9)


def test_reversal_scatter_by_monte_carlo() -> None:
    """With 0.1 division of scatter per reading, each rise is known to 5″ · 0.1 / √2."""
    rng = np.random.default_rng(7)
    est = []
    for _ in range(4000):
        r = {
            az: _reading(20.0, -10.0, 1.0, az) + 0.1 * rng.standard_normal()
            for az in (0, 90, 180, 270)
        }
        est.append(
            tilt_from_reversal(
                r0=r[0], r90=r[90], r180=r[180], r270=r[270], division_arcsec=5.0
            ).rise_0_arcsec
        )
    assert np.mean(est) == pytest.approx(20.0, abs=0.03)
    assert np.std(est) == pytest.approx(5.0 * 0.1 / math.sqrt(2.0), rel=0.05)


@pytest.mark.parametrize(
    "theta_n_arcsec,theta_e_arcsec", [(30.0, -45.0), (-200.0, 5.0), (0.0, 60.0)]
)
def test_screw_turns_cancel_the_tilt_in_the_simulators_plate_model(
    theta_n_arcsec: float, theta_e_arcsec: float
) -> None:
    # The simulator's convention: rise toward north g_x = θ_E, toward east g_y = −θ_N; the
    # PI-2's screw 1 stands under the base's 0° line, toward north.
    turns = leveling_screw_turns(
        rise_0_arcsec=theta_e_arcsec,
        rise_90_arcsec=-theta_n_arcsec,
        screw_positions_m=PI2_GEOMETRY.screw_positions_m(),
        pitch_m_per_turn=PI2_GEOMETRY.screw_pitch_m_per_turn,
    )
    d_n, d_e = screw_tilt_rad(turns.turns, TABLE_MODELS["PI-2"])
    assert d_n / ARCSEC == pytest.approx(-theta_n_arcsec, abs=1e-6)
    assert d_e / ARCSEC == pytest.approx(-theta_e_arcsec, abs=1e-6)
    assert sum(turns.turns) == pytest.approx(0.0, abs=1e-12)  # the centre height is kept


def test_a_rotated_level_frame_is_turned_into_the_screws_frame() -> None:
    psi = 25.0
    g0, g90 = 30.0, -12.0  # the plate's rises in the screws' frame
    # what the level reads along the table's 0° and 90° lines when they point ψ east of north
    t0 = g0 * math.cos(math.radians(psi)) + g90 * math.sin(math.radians(psi))
    t90 = -g0 * math.sin(math.radians(psi)) + g90 * math.cos(math.radians(psi))
    common = dict(screw_positions_m=PI2_GEOMETRY.screw_positions_m(), pitch_m_per_turn=5e-4)
    rotated = leveling_screw_turns(
        rise_0_arcsec=t0, rise_90_arcsec=t90, level_frame_deg=psi, **common
    )
    direct = leveling_screw_turns(rise_0_arcsec=g0, rise_90_arcsec=g90, **common)
    assert rotated.turns == pytest.approx(direct.turns, abs=1e-12)


def test_backlash_is_added_only_where_a_turn_reverses() -> None:
    turns = leveling_screw_turns(
        rise_0_arcsec=60.0,
        rise_90_arcsec=0.0,
        screw_positions_m=PI2_GEOMETRY.screw_positions_m(),
        pitch_m_per_turn=5e-4,
        backlash_turns=0.02,
        last_turn_signs=(1, 1, 1),
        resolution_turns=0.005,
    )
    # high toward the 0° line: screw 1 goes down (a reversal: play added), 2 and 3 go up
    assert turns.nominal_turns[0] < 0 < turns.nominal_turns[1]
    assert turns.backlash_turns == (0.02, 0.0, 0.0)
    assert turns.turns[0] == pytest.approx(turns.nominal_turns[0] - 0.02)
    assert turns.turns[1:] == turns.nominal_turns[1:]
    tiny = leveling_screw_turns(
        rise_0_arcsec=0.5,
        rise_90_arcsec=0.0,
        screw_positions_m=PI2_GEOMETRY.screw_positions_m(),
        pitch_m_per_turn=5e-4,
        resolution_turns=0.005,
    )
    assert all(tiny.below_resolution)


@pytest.mark.parametrize(
    "kwargs,message",
    [
        (dict(screw_positions_m=[(0.1, 0.0), (0.2, 0.0), (0.3, 0.0)]), "one line"),
        (dict(screw_positions_m=[(0.1, 0.0), (0.2, 0.0)]), "three"),
        (dict(pitch_m_per_turn=0.0), "pitch"),
        (dict(last_turn_signs=(1, 2, 1)), "last_turn_signs"),
        (dict(rise_0_arcsec=math.nan), "rise_0_arcsec"),
    ],
)
def test_bad_inputs_name_what_is_wrong(kwargs: dict[str, object], message: str) -> None:
    args: dict[str, object] = dict(
        rise_0_arcsec=1.0,
        rise_90_arcsec=1.0,
        screw_positions_m=PI2_GEOMETRY.screw_positions_m(),
        pitch_m_per_turn=5e-4,
    )
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        leveling_screw_turns(**args)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="division_arcsec"):
        tilt_from_reversal(r0=0, r90=0, r180=0, r270=0, division_arcsec=-5)


@pytest.mark.parametrize("seed", [3, 11, 29])
def test_the_simulated_table_levels_to_a_tenth_of_1_2_arcmin(seed: int) -> None:
    """End to end: read at 0/90/180/270, turn the screws, repeat; the hidden tilt falls
    below the 7.1″ target (VIII: ten times better than 1.2′) within three passes."""
    d = Driver(BenchConfig(latitude_deg=40.0, seed=seed))
    heading = d("read_compass")["heading_deg"]
    d("rotate_barrel", degrees=-((heading + 180.0) % 360.0 - 180.0))  # rough placement
    last = [1, 1, 1]  # the plate is installed with every screw last raised (app.sim.table)
    spec = TABLE_MODELS["PI-2"]
    for _ in range(3):
        r = {
            az: d("read_spirit_level", azimuth_deg=float(az))["divisions"]
            for az in (0, 90, 180, 270)
        }
        tilt = tilt_from_reversal(r0=r[0], r90=r[90], r180=r[180], r270=r[270], division_arcsec=5.0)
        turns = leveling_screw_turns(
            rise_0_arcsec=tilt.rise_0_arcsec,
            rise_90_arcsec=tilt.rise_90_arcsec,
            screw_positions_m=spec.geometry.screw_positions_m(),
            pitch_m_per_turn=spec.geometry.screw_pitch_m_per_turn,
            backlash_turns=spec.screw_backlash_turns,
            last_turn_signs=last,
            resolution_turns=spec.screw_resolution_turns,
        )
        for i, (t, tiny) in enumerate(zip(turns.turns, turns.below_resolution, strict=True)):
            if not tiny:
                d("turn_leveling_screw", screw=i + 1, turns=round(t, 3))
                last[i] = 1 if t > 0 else -1
    level = d.bench.truth()["table_level_error_arcsec"]
    assert math.hypot(level["north_south"], level["east_west"]) < TARGET
