"""The demo shelf's faulty units fail the tests the thesis means to catch them (issue 8).

A bench configured as the demo's (:mod:`app.demo`: its shelf size, one unit of each fault kind,
its site's latitude and readout device; fixed seeds, since the demo draws its seed at random).
A technician installs the table (spirit-level reversal and the leveling screws, VII.A.2; rough
azimuth by compass, then the azimuth pickoff of four validated platforms averaged, VI.B, VI.D)
and then takes each unit through the thesis's procedure, deciding from readings alone:

* validation (VI.A): bias nulling by ±1 g reversal (VI.A.1), alignment, drift runs and trims,
  the east gyro slewed 90° (VI.A.2);
* shut down and re-aligned (VI.B), then the synchro null and linearity tests (VII.A.4–5);
* navigate: the gyro drift test of each gyro (VII.A.3) and Table II's footnote measurement,
  5 consecutive 12-minute drift readings;
* caged: the accelerometer scale factor test at 30° and 60° tilt, four rotations (VII.A.2).

The verdicts are those of :mod:`app.stats.platform_tests` (the functions the API serves). The
truth picks which serial has which fault (``bench.truth()["shelf"]``) and confirms which axis,
gyro or channel is at fault; it never decides a step.

What the tests can be asked, measured with this procedure over 60 other seeds (100–159: 305
in-spec units, 60 units of each fault kind). Of the faulty units: bias nulling ends at a stop
60/60 (half-sum left ≥ 1.6e-5 g); drift trimming 60/60, their drift test fails 60/60 (≥ 0.12
°/h left); the scale factor test fails 60/60; the synchro null test 58/60 (the two missed: an
azimuth null error of −22.9′ and −24.1′, 1.35–1.42 × the ±17′, read −12.0′ and −14.5′: the
platform's and the table's azimuth errors, ≈ 10′ 1σ, took the rest) and the linearity test
59/60; the short-term drift test 55/60 (the five missed: gyros at 3.0–3.65 × the spec's σ).
Of the in-spec units: bias nulling and drift trimming never stop (half-sum left ≤ 2.0e-6 g);
the scale factor test rejects 0/305, the synchro null test 16 % (its azimuth reading spreads
12.0′ 1σ where the ±17′ assumes σx = 8.5′), the synchro linearity test 39 % (the pickoff's 6′
at every angle, judged at nine angles), the short-term drift test 6.9 % (three gyros at the 2σ
tail each), Table II's footnote figure at face value 84 % (Table II's figure is the expected
reading of a gyro at spec), and the gyro drift test against Table II's short-term drift 91 % (a
trimmed gyro's drift in a 15-minute run spreads 0.035–0.052 °/h, beyond 0.02–0.03 °/h).
So every in-spec unit is asked to null and trim within the pots, and some in-spec unit of the
shelf to pass the scale factor, synchro null, synchro linearity and short-term drift tests
together (56 % of in-spec units do; 2 of the 60 seeds have none among their 2–7); the gyro
drift test is asked only of the drift-beyond-pot unit.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest

from app.db.models import ReadoutDevice
from app.demo import DEMO_SHELF_SIZE, DEMO_SITE_LATITUDE_DEG
from app.physics.earth import earth_model
from app.physics.units import ARCMIN_RAD, DEG_PER_H_RAD_S
from app.sim import BenchConfig
from app.sim.faults import (
    FAULT_KINDS,
    bias_pot_reach_m_s2,
    drift_pot_reach_rad_s,
    pickoff_null_error_rad,
)
from app.sim.instruments import DVM, SPIRIT_LEVEL
from app.sim.limits import ACCEPTANCE_TEST_LIMITS, TABLE_I
from app.sim.platform import ACCEL_AXES, GYRO_AXES, PICKOFF_CHANNELS, PLATFORM_MODELS, PlatformUnit
from app.sim.table import TABLE_MODELS, screw_tilt_rad
from app.stats.gauss_markov import FOOTNOTE_READINGS, FOOTNOTE_WINDOW_S
from app.stats.platform_tests import (
    AccelReading,
    AccelScaleFactorResult,
    GyroDriftTestResult,
    ShortTermDriftResult,
    SynchroLinearityResult,
    SynchroNullResult,
    SynchroPoint,
    accel_scale_factor_test,
    gyro_drift_test,
    short_term_drift_test,
    synchro_linearity_test,
    synchro_null_test,
)
from tests.sim.helpers import Driver

SEEDS = (1, 2, 3)
"""Fixed seeds (the demo's own is drawn at random): the first three, not chosen."""

SPEC = PLATFORM_MODELS["LN-12"]
TABLE = TABLE_MODELS["PI-2"]
LIMITS = ACCEPTANCE_TEST_LIMITS
SYNCHRO_LIMITS = (LIMITS["synchro_azimuth_arcmin"].value, LIMITS["synchro_level_arcmin"].value)
G = earth_model().gravity_m_s2
BIAS_POT_G_PER_TURN = SPEC.bias_pot_m_s2_per_turn / G
"""The bias pot's nominal sensitivity (data sheet), g per turn."""
DRIFT_POT_DEG_PER_H_PER_TURN = SPEC.drift_pot_rad_s_per_turn / DEG_PER_H_RAD_S
MAX_POT_TURN = 10.0
"""The largest turn one ``adjust_*_pot`` takes (the action's range)."""
INSTALL_UNITS = 4
"""Validated platforms whose azimuth pickoffs, averaged, align the table (VI.D)."""
SCALE_FACTOR_POSITIONS = [(t, a) for t in (30.0, 60.0) for a in (0.0, 90.0, 180.0, 270.0)]
LINEARITY_POINTS = [(0.0, a) for a in (0.0, 90.0, 180.0, 270.0)] + [
    (30.0, 0.0),
    (30.0, 90.0),
    (30.0, 180.0),
    (30.0, 270.0),
    (60.0, 45.0),
]


def demo_config(seed: int) -> BenchConfig:
    """The demo bench's configuration (app.demo.seed_demo's fields) with a fixed seed."""
    return BenchConfig(
        latitude_deg=DEMO_SITE_LATITUDE_DEG,
        seed=seed,
        readout_device=ReadoutDevice.synchro_bridge.value,
        earth_preset="wgs84",
        shelf_size=DEMO_SHELF_SIZE,
        shelf_one_of_each_fault=True,
    )


def nulling_bound_g() -> float:
    """What bias nulling by reversal leaves, from the data sheets: the reversal sum's DVM
    rounding (each reading to half a count), 6σ of the accelerometer and DVM noise of the
    sum, the threshold, and half the pot's backlash turned at its nominal sensitivity."""
    count_g = DVM.resolution_v / SPEC.accel_volts_per_g
    noise_g = math.hypot(
        SPEC.accel_noise_sigma_m_s2 / G, DVM.noise_sigma_v / SPEC.accel_volts_per_g
    )
    return (
        count_g
        + 6.0 * noise_g
        + SPEC.accel_threshold_m_s2 / G
        + 0.5 * SPEC.bias_pot_backlash_turns * BIAS_POT_G_PER_TURN
    )


# -- the technician's procedure, from readings ---------------------------------------------------


Do = Callable[..., dict[str, Any]]


def level_table(d: Do, passes: int = 3) -> None:
    """Spirit-level reversal at 0/180° and 90/270° (VII.A.2), then the screws (least turns)."""
    # d(θ_N, θ_E)/d(turn) of each screw, from the table's data sheet geometry
    per_turn = np.array([screw_tilt_rad([float(i == j) for j in range(3)]) for i in range(3)])
    for _ in range(passes):
        r = {az: d("read_spirit_level", azimuth_deg=az)["divisions"] for az in (0, 180, 90, 270)}
        rise_0 = (r[0] - r[180]) / 2.0 * SPIRIT_LEVEL.division_rad  # the 0° side up: +θ_E
        rise_90 = (r[90] - r[270]) / 2.0 * SPIRIT_LEVEL.division_rad  # the 90° side up: −θ_N
        turns = -np.linalg.pinv(per_turn.T) @ np.array([-rise_90, rise_0])
        for i, t in enumerate(turns):
            if abs(t) >= TABLE.screw_resolution_turns:
                d("turn_leveling_screw", screw=i + 1, turns=float(t))
    d("set_table", azimuth_deg=0.0)


def null_biases(d: Do, iterations: int = 2) -> tuple[dict[str, bool], dict[str, float]]:
    """Bias nulling by ±1 g reversal (VI.A.1); returns the pots' ``at_stop`` and the reversal
    half-sums read afterwards (the bias the pots left), g."""
    at_stop = dict.fromkeys(ACCEL_AXES, False)
    for _ in range(iterations):
        for axis in ACCEL_AXES:
            up = d("read_accelerometer", axis=axis, orientation="up")["accel_g"]
            down = d("read_accelerometer", axis=axis, orientation="down")["accel_g"]
            turns = -((up + down) / 2.0) / BIAS_POT_G_PER_TURN  # a positive turn raises it
            turns = max(-MAX_POT_TURN, min(MAX_POT_TURN, turns))
            at_stop[axis] = d("adjust_bias_pot", axis=axis, turns=turns)["at_stop"]
    residual = {}
    for axis in ACCEL_AXES:
        up = d("read_accelerometer", axis=axis, orientation="up")["accel_g"]
        down = d("read_accelerometer", axis=axis, orientation="down")["accel_g"]
        residual[axis] = (up + down) / 2.0
    return at_stop, residual


def trim_drifts(d: Do, iterations: int = 2, run_s: float = 600.0) -> dict[str, bool]:
    """Drift runs and trims (VI.A.2), the east gyro slewed 90°; returns the pots' ``at_stop``."""
    at_stop = {}
    for i, gyro in enumerate(GYRO_AXES):
        if gyro == "east":
            d("slew_azimuth", degrees=90)
        for _ in range(iterations):
            est = d("drift_run", gyro=gyro, duration_s=run_s)["drift_estimate_deg_per_h"]
            turns = -SPEC.drift_pot_sense[i] * est / DRIFT_POT_DEG_PER_H_PER_TURN
            turns = max(-MAX_POT_TURN, min(MAX_POT_TURN, turns))
            at_stop[gyro] = d("adjust_drift_pot", gyro=gyro, turns=turns)["at_stop"]
        if gyro == "east":
            d("slew_azimuth", degrees=-90)
    return at_stop


@dataclass
class Validation:
    bias_at_stop: dict[str, bool]
    bias_residual_g: dict[str, float]
    drift_at_stop: dict[str, bool]


def validate(d: Do, serial: str) -> Validation:
    """Mount and validate a unit (VI.A): nulling, 3 h alignment, navigate, trims."""
    d("mount_platform", model="LN-12", serial=serial)
    d("set_mode", mode="manual")
    bias_at_stop, residual = null_biases(d)
    d("align", duration_s=3 * 3600.0)
    d("navigate")
    return Validation(bias_at_stop, residual, trim_drifts(d))


def align_table_azimuth(d: Do, serials: list[str]) -> None:
    """The table's azimuth from the azimuth pickoffs of validated, re-aligned platforms,
    averaged (VI.B, VI.D): turn the barrel by the mean, then tap until the last platform reads
    what it read less the mean."""
    readings: list[float] = []
    for serial in serials:
        if readings:
            d("unmount_platform")
        validate(d, serial)
        d("set_mode", mode="caged")  # shut down and re-aligned (VI.B)
        d("align", duration_s=3 * 3600.0)
        readings.append(d("read_synchros")["azimuth_arcmin"])
    mean = float(np.mean(readings))
    d("rotate_barrel", degrees=-mean / 60.0)
    target = readings[-1] - mean
    for _ in range(60):
        now = d("read_synchros")["azimuth_arcmin"]
        if abs(now - target) <= TABLE.tap_max_rad / ARCMIN_RAD / 2.0:
            break
        d("tap_barrel", direction="ccw" if now > target else "cw")
    d("unmount_platform")


def drift_test(d: Do, gyro: str, run_s: float = 900.0) -> GyroDriftTestResult:
    r = d("gyro_drift_test", gyro=gyro, duration_s=run_s)
    key = "gyro_drift_azimuth_deg_per_h" if gyro == "azimuth" else "gyro_drift_level_deg_per_h"
    return gyro_drift_test(
        gyro,
        r["drift_estimate_deg_per_h"],
        r["drift_estimate_std_error_deg_per_h"],
        r["slewed_deg"],
        r["table_azimuth_deg"],
        r["azimuth_synchro_start_arcmin"],
        r["azimuth_synchro_end_arcmin"],
        DEMO_SITE_LATITUDE_DEG,
        LIMITS[key].value,
        LIMITS["drift_test_heading_sigma_arcmin"].value,
        earth_model().earth_rate_rad_s,
        wander_std_error_deg_per_h=r["drift_wander_std_error_deg_per_h"],
        table_tilt_deg=r["table_tilt_deg"],
    )


def footnote_reading_deg_per_h(r: dict[str, Any]) -> float:
    """A "1° of arc drift reading" off the chart: the angle drifted over the run over its
    length (the run's own slope-to-drift conversion turns volts into °/h)."""
    v = r["samples"]["volts"]
    per_v_per_s = r["drift_estimate_deg_per_h"] / r["slope_v_per_s"]
    return float((v[-1] - v[0]) / r["duration_s"] * per_v_per_s)


def stability_test(d: Do, gyro: str) -> ShortTermDriftResult:
    """Table II's footnote: 5 consecutive 12-minute drift readings (VII.A.3)."""
    readings = [
        footnote_reading_deg_per_h(d("drift_run", gyro=gyro, duration_s=FOOTNOTE_WINDOW_S))
        for _ in range(FOOTNOTE_READINGS)
    ]
    key = "gyro_drift_azimuth_deg_per_h" if gyro == "azimuth" else "gyro_drift_level_deg_per_h"
    return short_term_drift_test(readings, LIMITS[key].value, FOOTNOTE_WINDOW_S)


@dataclass
class UnitRun:
    """What the procedure read of one unit, and (to confirm only) the unit's truth."""

    serial: str
    validation: Validation
    null: SynchroNullResult
    linearity: SynchroLinearityResult
    drift: dict[str, GyroDriftTestResult] = field(default_factory=dict)
    stability: dict[str, ShortTermDriftResult] = field(default_factory=dict)
    scale_factor: AccelScaleFactorResult | None = None
    truth: PlatformUnit | None = None


def run_unit(d: Driver, serial: str) -> UnitRun:
    """Validation, then the VII.A tests, on one unit; unmounted at the end."""
    validation = validate(d, serial)
    d("set_mode", mode="caged")  # shut down and re-aligned (VI.B)
    d("align", duration_s=3 * 3600.0)
    n = d("synchro_null_test")
    null = synchro_null_test(
        n["azimuth_arcmin"],
        n["level_north_south_arcmin"],
        n["level_east_west_arcmin"],
        *SYNCHRO_LIMITS,
    )
    points = []
    for tilt, az in LINEARITY_POINTS:
        r = d("synchro_linearity_test", tilt_deg=tilt, azimuth_deg=az)
        points.append(
            SynchroPoint(
                tilt,
                az,
                r["azimuth_arcmin"],
                r["level_north_south_arcmin"],
                r["level_east_west_arcmin"],
            )
        )
    run = UnitRun(serial, validation, null, synchro_linearity_test(points, *SYNCHRO_LIMITS))
    d("set_table", tilt_deg=0.0, azimuth_deg=0.0)
    d("navigate")
    for gyro in GYRO_AXES:
        if gyro == "east":
            d("slew_azimuth", degrees=90)
        run.drift[gyro] = drift_test(d, gyro)
        run.stability[gyro] = stability_test(d, gyro)
        if gyro == "east":
            d("slew_azimuth", degrees=-90)
    d("set_mode", mode="caged")
    readings: list[AccelReading] = []
    for tilt, az in SCALE_FACTOR_POSITIONS:
        r = d("accel_scale_factor_test", tilt_deg=tilt, azimuth_deg=az)
        readings.extend(AccelReading(a, tilt, az, r[f"{a}_accel_g"]) for a in ACCEL_AXES)
    d("set_table", tilt_deg=0.0, azimuth_deg=0.0)
    run.scale_factor = accel_scale_factor_test(readings, LIMITS["accel_scale_factor_g"].value)
    run.truth = d.bench._rig.unit()  # to confirm only, after every decision
    d("unmount_platform")
    return run


@dataclass
class Shelf:
    seed: int
    faulty: dict[str, UnitRun]
    in_spec: list[UnitRun]


def build_shelf(seed: int) -> Shelf:
    """Install the table, then run every faulty unit and the in-spec units left."""
    d = Driver(demo_config(seed))
    shelf = d.bench.truth()["shelf"]  # the truth picks the serials, nothing else
    in_spec = [u["serial"] for u in shelf if not u["faults"]]
    single: dict[str, str] = {}
    for u in shelf:
        if len(u["faults"]) == 1:
            single.setdefault(u["faults"][0], u["serial"])
    level_table(d)
    heading = d("read_compass")["heading_deg"]
    d("rotate_barrel", degrees=-((heading + 180.0) % 360.0 - 180.0))
    level_table(d)  # again, the barrel turned
    align_table_azimuth(d, in_spec[:INSTALL_UNITS])
    return Shelf(
        seed=seed,
        faulty={kind: run_unit(d, serial) for kind, serial in single.items()},
        in_spec=[run_unit(d, serial) for serial in in_spec[INSTALL_UNITS:]],
    )


#: The module on one pytest-xdist worker, so its fixture (a simulation of every seed) is
#: computed once, not on each worker that runs one of its tests.
pytestmark = pytest.mark.xdist_group("demo_shelves")


@pytest.fixture(scope="module")
def shelves() -> dict[int, Shelf]:
    return {seed: build_shelf(seed) for seed in SEEDS}


def _truth(run: UnitRun) -> PlatformUnit:
    assert run.truth is not None
    return run.truth


# -- every fault kind is on the shelf, once, by construction -------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_the_demo_shelf_has_a_unit_of_each_fault_alone(seed: int, shelves: dict[int, Shelf]):
    s = shelves[seed]
    assert set(s.faulty) == set(FAULT_KINDS)
    assert {_truth(r).faults for r in s.faulty.values()} == {(k,) for k in FAULT_KINDS}
    assert len(s.in_spec) >= 1 and all(_truth(r).faults == () for r in s.in_spec)


# -- VI.A.1: bias beyond the pot ------------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_bias_beyond_pot_nulling_ends_at_the_stop(seed: int, shelves: dict[int, Shelf]) -> None:
    """The pot stops and the reversal half-sum keeps a bias beyond Table I's zero stability,
    far beyond what nulling leaves on the other axes (and on every in-spec unit)."""
    s = shelves[seed]
    run = s.faulty["bias_beyond_pot"]
    v = run.validation
    stopped = [a for a in ACCEL_AXES if v.bias_at_stop[a]]
    assert len(stopped) == 1
    axis = stopped[0]
    assert abs(v.bias_residual_g[axis]) > TABLE_I["zero_stability_g"].value
    assert all(abs(v.bias_residual_g[a]) <= nulling_bound_g() for a in ACCEL_AXES if a != axis)
    # confirmed: that axis's bias is the one beyond its pot's reach
    unit, i = _truth(run), ACCEL_AXES.index(axis)
    assert abs(unit.accel_bias_m_s2[i]) > bias_pot_reach_m_s2(SPEC, unit.bias_pot_gain[i])
    for good in s.in_spec:
        assert not any(good.validation.bias_at_stop.values())
        assert max(map(abs, good.validation.bias_residual_g.values())) <= nulling_bound_g()


# -- VI.A.2 and VII.A.3: drift beyond the pot ------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_drift_beyond_pot_trim_ends_at_the_stop_and_the_drift_test_fails(
    seed: int, shelves: dict[int, Shelf]
) -> None:
    s = shelves[seed]
    run = s.faulty["drift_beyond_pot"]
    stopped = [g for g in GYRO_AXES if run.validation.drift_at_stop[g]]
    assert len(stopped) == 1
    gyro = stopped[0]
    result = run.drift[gyro]
    assert result.verdict == "fail"
    # the drift left is what the stopped pot could not take out: far beyond the limit
    assert abs(result.drift_deg_per_h) > 3.0 * result.limit_deg_per_h
    unit, i = _truth(run), GYRO_AXES.index(gyro)
    assert abs(unit.gyro_fixed_drift_rad_s[i]) > drift_pot_reach_rad_s(SPEC, unit.drift_pot_gain[i])
    for good in s.in_spec:
        assert not any(good.validation.drift_at_stop.values())


# -- VII.A.4–5: synchro null ----------------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_synchro_null_unit_fails_the_null_test_and_so_the_linearity_test(
    seed: int, shelves: dict[int, Shelf]
) -> None:
    """The null test fails on the faulty channel. The linearity test fails on it too: its
    points include the table's zero, where the pickoff reads its null error again."""
    run = shelves[seed].faulty["synchro_null"]
    failed = [c.channel for c in run.null.channels if c.verdict == "fail"]
    unit = _truth(run)
    beyond = [
        ch
        for ch, c, tol in zip(
            PICKOFF_CHANNELS,
            unit.pickoff_coefficients_rad,
            SPEC.synchro_null_tolerance_rad,
            strict=True,
        )
        if abs(pickoff_null_error_rad(c)) > tol
    ]
    assert len(beyond) == 1 and beyond[0] in failed
    assert run.null.verdict == "fail"
    lin = {c.channel: c for c in run.linearity.channels}
    assert lin[beyond[0]].verdict == "fail" and run.linearity.verdict == "fail"


# -- VII.A.2: scale factor ------------------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_scale_factor_unit_fails_the_scale_factor_test(
    seed: int, shelves: dict[int, Shelf]
) -> None:
    run = shelves[seed].faulty["scale_factor"]
    assert run.scale_factor is not None and run.scale_factor.verdict == "fail"
    unit = _truth(run)
    i = int(np.argmax(np.abs(unit.accel_scale_factor_error)))
    assert abs(unit.accel_scale_factor_error[i]) > SPEC.scale_factor_limit
    bad = run.scale_factor.axes[i]
    assert bad.axis == ACCEL_AXES[i] and bad.verdict == "fail"
    assert bad.scale_factor_error_g is not None
    assert abs(bad.scale_factor_error_g) > run.scale_factor.limit_g


# -- VII.A.3 with Table II's footnote: unstable gyro -----------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_unstable_gyro_unit_fails_the_short_term_drift_test(
    seed: int, shelves: dict[int, Shelf]
) -> None:
    run = shelves[seed].faulty["unstable_gyro"]
    unit = _truth(run)
    ratio = np.array(unit.short_term_drift_sigma_rad_s) / np.array(SPEC.gyro_short_term_sigma_rad_s)
    gyro = GYRO_AXES[int(np.argmax(ratio))]
    assert ratio.max() > 1.0
    result = run.stability[gyro]
    assert result.verdict == "fail" and result.exceeds_table_ii
    assert result.std_deg_per_h > result.critical_std_deg_per_h > result.limit_deg_per_h


# -- the tests discriminate: an in-spec unit of the same shelf passes them -------------------------


def _passes_all(run: UnitRun) -> bool:
    assert run.scale_factor is not None
    return (
        run.scale_factor.verdict == "pass"
        and run.null.verdict == "pass"
        and run.linearity.verdict == "pass"
        and all(r.verdict == "pass" for r in run.stability.values())
    )


@pytest.mark.parametrize("seed", SEEDS)
def test_an_in_spec_unit_of_the_shelf_passes_the_tests(seed: int, shelves: dict[int, Shelf]):
    """Some in-spec unit passes the scale factor, synchro null, synchro linearity and
    short-term drift tests together (each rejects some in-spec units, module docstring), and
    no faulty unit passes the test meant to catch it (the tests above)."""
    s = shelves[seed]
    assert any(_passes_all(r) for r in s.in_spec)
