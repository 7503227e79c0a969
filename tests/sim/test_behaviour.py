"""Behaviour a bench has (issue 8): screw backlash and resolution, the spirit level's reading,
the platen moved by the level, the platform's ready indication, CT over-range, ``wait``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from app.physics.earth import earth_model
from app.physics.loops import design_loop_gains, east_west_gyrocompass_model
from app.physics.readiness import (
    READY_FRACTION,
    alignment_ready_after_s,
    gyrocompass_envelope,
    level_envelope,
    settling_time_s,
)
from app.physics.units import ARCSEC_RAD, DEG_RAD
from app.sim import Bench, BenchConfig
from app.sim.bench.state import state_to_snapshot
from app.sim.instruments import DVM, SPIRIT_LEVEL
from app.sim.table import TABLE_MODELS, screw_tilt_rad
from tests.sim.helpers import Driver, in_spec_serial

PI2 = TABLE_MODELS["PI-2"]
B = PI2.screw_backlash_turns
RES = PI2.screw_resolution_turns


def _bench(seed: int = 5) -> Driver:
    return Driver(BenchConfig(latitude_deg=40.0, seed=seed))


def _level_error_arcsec(d: Driver) -> tuple[float, float]:
    lev = d.bench.truth()["table_level_error_arcsec"]
    return lev["north_south"], lev["east_west"]


# -- leveling screws ------------------------------------------------------------------------------


def test_screw_spec_is_stated_and_sane() -> None:
    assert 0.0 < RES < B < 1.0  # the play is bigger than the finest turn
    assert PI2.screw_range_turns > 1.0


def test_screw_sequence_with_reversals_and_a_turn_below_resolution() -> None:
    """Hand-computed: the rise follows the knob within [knob, knob + b] (installed last up)."""
    d = _bench()
    base = _level_error_arcsec(d)
    # (turn, expected knob count, expected rise) of screw 1, worked by hand with b = 0.02:
    sequence = [
        (-0.1, -0.1, -0.1 + B),  # first move down: the play is crossed first
        (+0.3, 0.2, 0.2),  # up past the bearing flank: moves with the knob
        (-0.1, 0.1, 0.1 + B),  # reversal: 0.02 lost
        (+0.01, 0.11, 0.1 + B),  # reversal within the play: no move
        (+0.05, 0.16, 0.16),  # through the play and on
        (RES / 2, 0.16, 0.16),  # below resolution: nothing at all
        (-RES / 2, 0.16, 0.16),
    ]
    for turn, knob, rise in sequence:
        r = d("turn_leveling_screw", screw=1, turns=turn)
        assert r["screw_turns"] == pytest.approx(knob, abs=1e-12)
        assert r["below_resolution"] is (abs(turn) < RES)
        sn, se = screw_tilt_rad((rise, 0.0, 0.0))
        now = _level_error_arcsec(d)
        assert now[0] - base[0] == pytest.approx(sn / ARCSEC_RAD, abs=1e-9)
        assert now[1] - base[1] == pytest.approx(se / ARCSEC_RAD, abs=1e-9)
    assert d.bench.public_state()["table"]["leveling_screw_turns"]["1"] == pytest.approx(0.16)


def test_up_and_back_down_leaves_the_backlash_in_the_tilt() -> None:
    """Screw 2 up then down by the same amount: the plate keeps b turns of screw 2."""
    d = _bench(6)
    base = _level_error_arcsec(d)
    d("turn_leveling_screw", screw=2, turns=0.5)
    d("turn_leveling_screw", screw=2, turns=-0.5)
    assert d.bench.public_state()["table"]["leveling_screw_turns"]["2"] == pytest.approx(0.0)
    sn, se = screw_tilt_rad((0.0, B, 0.0))
    now = _level_error_arcsec(d)
    assert now[0] - base[0] == pytest.approx(sn / ARCSEC_RAD, abs=1e-9)
    assert now[1] - base[1] == pytest.approx(se / ARCSEC_RAD, abs=1e-9)
    assert abs(sn / ARCSEC_RAD) > 5.0  # the effect is visible on the 5″ vial


def test_public_state_states_the_screw_spec_and_hides_the_rise() -> None:
    d = _bench()
    d("turn_leveling_screw", screw=1, turns=-0.3)
    table = d.bench.public_state()["table"]
    assert table["leveling_screw_backlash_turns"] == B
    assert table["leveling_screw_resolution_turns"] == RES
    assert "leveling_screw_rise_turns" not in table
    assert d.bench.truth()["leveling_screw_rise_turns"]["1"] == pytest.approx(-0.3 + B)


# -- spirit level ---------------------------------------------------------------------------------


def test_spirit_level_reads_to_its_resolution_with_its_noise() -> None:
    """Seeded: mean and scatter of repeated readings against the spec (tolerance from the SE)."""
    rng = np.random.default_rng(2026)
    n = 4000
    rise = 3.3 * SPIRIT_LEVEL.division_rad
    vial = 0.37
    reads = np.array([SPIRIT_LEVEL.read(rise, vial, rng)[0] for _ in range(n)])
    steps = reads / SPIRIT_LEVEL.resolution_div
    assert np.allclose(steps, np.round(steps), atol=1e-9)
    # Quantisation to the resolution adds res²/12 to the noise variance (σ ≥ res here).
    sigma = math.hypot(SPIRIT_LEVEL.noise_sigma_div, SPIRIT_LEVEL.resolution_div / math.sqrt(12))
    assert reads.mean() == pytest.approx(3.3 + vial, abs=4 * sigma / math.sqrt(n))
    assert reads.std(ddof=1) == pytest.approx(sigma, abs=4 * sigma / math.sqrt(2 * (n - 1)))


def test_spirit_level_off_scale_is_flagged() -> None:
    rng = np.random.default_rng(1)
    big = (SPIRIT_LEVEL.range_div + 5) * SPIRIT_LEVEL.division_rad
    assert SPIRIT_LEVEL.read(big, 0.0, rng) == (SPIRIT_LEVEL.range_div, "high")
    assert SPIRIT_LEVEL.read(-big, 0.0, rng) == (-SPIRIT_LEVEL.range_div, "low")


def test_read_spirit_level_reports_the_platen_it_moved() -> None:
    d = _bench()
    d("set_table", azimuth_deg=45.0)
    r = d("read_spirit_level", azimuth_deg=-90.0)
    assert r["platen_azimuth_before_deg"] == 45.0
    assert r["platen_azimuth_deg"] == 270.0 == r["azimuth_deg"]
    assert r["platen_moved"] is True
    assert d.bench.public_state()["table"]["azimuth_deg"] == 270.0
    r = d("read_spirit_level", azimuth_deg=270.0)
    assert r["platen_azimuth_before_deg"] == 270.0 and r["platen_moved"] is False


# -- the ready indication ---------------------------------------------------------------------------


@pytest.mark.parametrize("latitude_deg", [0.0, 40.0, 70.0])
def test_gyrocompass_envelope_is_the_designed_loops_response(latitude_deg: float) -> None:
    """ψ(t)/ψ₀ from the matrix exponential of the E/W model equals e^(−x)(1 + x + x²/2)."""
    gains = design_loop_gains(earth_model())
    model = east_west_gyrocompass_model(latitude_deg, gains)
    tau = gains.gyrocompass_time_constant_s
    x0 = np.array([0.0, 0.0, 1.0 * DEG_RAD])
    for t in (300.0, 900.0, 3000.0, settling_time_s(tau, READY_FRACTION, "gyrocompass")):
        psi = (expm(np.asarray(model.a) * t) @ x0)[2] / x0[2]
        assert psi == pytest.approx(gyrocompass_envelope(t / tau), rel=1e-6, abs=1e-9)


def test_level_envelope_is_the_designed_loops_response() -> None:
    gains = design_loop_gains(earth_model())
    tau = gains.level_time_constant_s
    a = np.array(
        [[-gains.k_bn, -gains.earth.gravity_m_s2], [gains.k_rn / gains.earth.earth_radius_m, 0.0]]
    )
    for t in (5.0, 10.0, 40.0):
        theta = (expm(a * t) @ np.array([0.0, 1.0]))[1]
        assert theta == pytest.approx(level_envelope(t / tau), rel=1e-6)


def test_ready_after_is_where_the_transient_reaches_the_fraction() -> None:
    t = alignment_ready_after_s()
    tau = 900.0
    assert gyrocompass_envelope(t / tau) == pytest.approx(READY_FRACTION, rel=1e-9)
    assert settling_time_s(10.0, READY_FRACTION, "level") < t
    with pytest.raises(ValueError, match="fraction"):
        settling_time_s(900.0, 1.5, "gyrocompass")


def _aligning(seed: int, barrel_deg: float = 0.0) -> Driver:
    d = _bench(seed)
    if barrel_deg:
        d("rotate_barrel", degrees=barrel_deg)
    d("mount_platform", model="LN-12", serial=in_spec_serial(d.bench))
    return d


def test_navigate_early_is_allowed_with_a_warning() -> None:
    d = _aligning(11)
    r = d("align", duration_s=11.0)
    assert r["ready"] is False and r["time_in_align_s"] == 11.0
    after = r["ready_after_s"]
    assert after == math.ceil(alignment_ready_after_s())
    platform = d.bench.public_state()["platform"]
    assert platform["ready"] is False and platform["ready_after_s"] == after
    nav = d("navigate")
    assert nav["mode"] == "navigate" and nav["ready"] is False
    assert "before the platform's ready indication" in nav["warning"]
    # durations as the page's clocks show them (h:mm:ss), not raw seconds
    h, rest = divmod(int(after), 3600)
    assert f"aligned 0:00:11 of the {h}:{rest // 60:02d}:{rest % 60:02d}" in nav["warning"]


def test_ready_exactly_at_the_design_time_and_wait_keeps_aligning() -> None:
    d = _aligning(12)
    after = d("align", duration_s=60.0)["ready_after_s"]
    w = d("wait", duration_s=after - 70.0)
    assert w["mode"] == "align" and w["ready"] is False
    assert w["time_in_align_s"] == pytest.approx(after - 10.0)
    assert d("wait", duration_s=10.0)["ready"] is True
    nav = d("set_mode", mode="navigate")
    assert nav["ready"] is True and "warning" not in nav
    assert d.bench.public_state()["platform"]["ready"] is True
    d("set_mode", mode="caged")  # the run ends: the indication goes out
    p = d.bench.public_state()["platform"]
    assert p["ready"] is False and p["time_in_align_s"] == 0.0


def test_ready_indication_does_not_depend_on_the_truth() -> None:
    """Benches with other seeds and azimuth starts show the same indication at the same times."""
    seen = []
    for seed, barrel in ((31, 0.0), (32, 6.0), (33, -4.0)):
        d = _aligning(seed, barrel)
        out = []
        for dur in (11.0, 3000.0, 4000.0):
            r = d("align", duration_s=dur)
            out.append((r["ready"], r["time_in_align_s"], r["ready_after_s"]))
        nav = d("navigate")
        out.append((nav["ready"], nav["time_in_align_s"], nav.get("warning")))
        seen.append(out)
    assert seen[0] == seen[1] == seen[2]


# -- control transformer ----------------------------------------------------------------------------


def test_dvm_flag_is_the_same_reading() -> None:
    for v in (-13.0, -11.999, 0.5, 12.5):
        a = DVM.read(v, np.random.default_rng(3))
        b, over = DVM.read_flagged(v, np.random.default_rng(3))
        assert a == b and over is (abs(v) > DVM.range_v)


def test_control_transformer_reports_over_range() -> None:
    d = _aligning(13)
    d("align", duration_s=600.0)
    r = d("read_control_transformer")
    assert r["over_range"] is False and abs(r["volts"]) < r["range_v"]
    # Turning the case under the stabilised element turns the azimuth gimbal by as much.
    d("rotate_barrel", degrees=20.0)
    r = d("read_control_transformer")
    expected = -20.0 * r["v_per_deg"]  # ~ −20 V at 1 V/°, beyond the DVM's 12 V
    assert abs(expected) > DVM.range_v
    assert r["over_range"] is True
    assert r["volts"] == math.copysign(DVM.range_v, expected)


# -- wait -------------------------------------------------------------------------------------------


def test_wait_only_advances_the_clock_when_nothing_runs() -> None:
    d = _bench(14)
    before = state_to_snapshot(d.bench._rig.state)["state"]
    r = d("wait", duration_s=3600.0)
    after = state_to_snapshot(d.bench._rig.state)["state"]
    assert r == {"duration_s": 3600.0, "mode": "unmounted"}
    changed = {k for k in after if after[k] != before[k]}
    assert changed == {"sim_time_s", "last_action", "last_sequence", "last_readings"}
    assert after["sim_time_s"] - before["sim_time_s"] == 3600.0


def test_wait_while_aligning_is_aligning() -> None:
    """The loops evolve through a wait exactly as through as much align."""
    a, b = _aligning(15), _aligning(15)
    a("align", duration_s=100.0)
    b("align", duration_s=100.0)
    a("wait", duration_s=1800.0)
    b("align", duration_s=1800.0)
    sa, sb = a.bench._rig.state, b.bench._rig.state
    assert sa.x_ew == sb.x_ew and sa.x_ns == sb.x_ns
    assert sa.sim_time_s == sb.sim_time_s and sa.aligned_time_s == sb.aligned_time_s


def test_wait_while_navigating_lets_the_errors_grow() -> None:
    d = _aligning(16)
    d("align", duration_s=7200.0)
    d("navigate")
    psi0 = d.bench.truth()["platform"]["attitude_error"]["azimuth_arcmin"]
    w = d("wait", duration_s=3600.0)
    assert w["mode"] == "navigate" and w["time_in_align_s"] == pytest.approx(7200.0)
    psi1 = d.bench.truth()["platform"]["attitude_error"]["azimuth_arcmin"]
    assert psi1 != psi0


def test_bench_wait_validates_its_duration() -> None:
    from app.sim import InvalidAction

    b = Bench.new(BenchConfig(latitude_deg=40.0, seed=1))
    with pytest.raises(InvalidAction, match=r"duration_s must be a number in \[1, 172800\] s"):
        b.apply("wait", {"duration_s": 0}, 1)
