"""The acceptance tests of thesis VII.A on the bench, each against an independent computation.

The table's attitude is rebuilt here with :mod:`scipy.spatial.transform` from the convention
documented in :mod:`app.sim.table` (never with ``case_dcm``), gravity is rotated into it, and
the readings are compared with what the unit's true errors make of it. A unit whose scale
factor or pickoff synchro is out of tolerance (its :class:`~app.sim.platform.PlatformUnit`
fields) fails the test's analysis in :mod:`app.stats.platform_tests`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from app.physics.earth import earth_model
from app.physics.units import ARCMIN_RAD, DEG_PER_H_RAD_S, DEG_RAD, STANDARD_GRAVITY_M_S2
from app.sim import ActionNotAllowed, BenchConfig
from app.sim.actions import validate_params
from app.sim.bench.handlers import BOUND
from app.sim.bench.rig import Rig
from app.sim.dynamics import LoopMatrices
from app.sim.instruments import DVM, READOUT_DEVICES
from app.sim.limits import ACCEPTANCE_TEST_LIMITS
from app.sim.platform import PLATFORM_MODELS
from app.sim.rng import event_rng
from app.sim.table import TABLE_MODELS
from app.stats.platform_tests import (
    AccelReading,
    SynchroPoint,
    accel_scale_factor_test,
    gyro_drift_test,
    synchro_linearity_test,
    synchro_null_test,
)

SPEC = PLATFORM_MODELS["LN-12"]
TABLE = TABLE_MODELS["PI-2"]
LIMITS = ACCEPTANCE_TEST_LIMITS
AXES = ("north", "east", "vertical")
THESIS_POSITIONS = [(t, a) for t in (30.0, 60.0) for a in (0.0, 90.0, 180.0, 270.0)]


class RigDriver:
    """Apply actions to a :class:`Rig` directly (so a test can give it a chosen site/unit)."""

    def __init__(self, seed: int, latitude_deg: float = 40.0) -> None:
        self.rig = Rig(BenchConfig(latitude_deg=latitude_deg, seed=seed))
        self.seed = seed
        self.sequence = 0

    def __call__(self, action: str, **params: Any) -> dict[str, Any]:
        self.sequence += 1
        bound = BOUND[action]
        p = validate_params(action, params)
        return bound.handler(self.rig, bound.spec, p, event_rng(self.seed, self.sequence))

    def level_site(self, *, zero_readout: bool = False) -> None:
        """A table levelled and on north exactly (what spirit level and barrel achieve, ≈″)."""
        site = dataclasses.replace(
            self.rig.site,
            table_heading_rad=0.0,
            base_tilt_north_south_rad=0.0,
            base_tilt_east_west_rad=0.0,
            latitude_error_rad=0.0,
        )
        if zero_readout:
            zeros = {name: (0.0,) * 5 for name in site.readout_coefficients_rad}
            site = dataclasses.replace(site, readout_coefficients_rad=zeros)
        self.rig.site = site
        self.rig.true_latitude_deg = self.rig.config.latitude_deg
        self.rig.matrices = LoopMatrices.build(self.rig.true_latitude_deg, self.rig.gains)

    def mount(self, index: int = 0, **unit_changes: Any) -> None:
        """Mount the ``index``-th in-spec unit of the shelf; ``unit_changes`` replace fields of
        its drawn PlatformUnit."""
        rig = self.rig
        good = [u for u in rig.shelf() if not rig.unit_of(u.model, u.serial).faults]
        self("mount_platform", model="LN-12", serial=good[index].serial)
        if unit_changes:
            rig = self.rig
            rig._units[rig.key] = dataclasses.replace(rig.unit(), **unit_changes)


def _case_rotation(rig: Rig) -> Rotation:
    """Case → world from the truth, by the documented chain of app.sim.table (scipy)."""
    s = rig.state
    tn, te = rig.tilt_rad()
    m = rig.heading_rad()
    maz, mp, mr = s.mount_error_rad
    parts = [
        [tn, 0.0, 0.0],
        [0.0, te, 0.0],
        [0.0, 0.0, m],
        [0.0, -s.platen_tilt_rad, 0.0],  # the tilt lowers the base's 0° side
        [0.0, 0.0, s.platen_azimuth_rad],
        [0.0, 0.0, maz],
        [0.0, mp, 0.0],
        [mr, 0.0, 0.0],
    ]
    rot = Rotation.identity()
    for v in parts:
        rot = rot * Rotation.from_rotvec(v)
    return rot


def _gravity_components_g(rig: Rig) -> np.ndarray:
    """Each accelerometer's input axis (case north, case east, case up) · world up, in g."""
    c = _case_rotation(rig)
    up = np.array([0.0, 0.0, -1.0])  # NED
    axes = c.apply(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]))
    return np.asarray(axes @ up * rig.earth.gravity_m_s2 / STANDARD_GRAVITY_M_S2)


def _reading_tolerance_g() -> float:
    """DVM rounding plus 6σ of the accelerometer and DVM noise plus the threshold, in g."""
    g = earth_model().gravity_m_s2
    noise = math.hypot(SPEC.accel_noise_sigma_m_s2 / g, DVM.noise_sigma_v / SPEC.accel_volts_per_g)
    return (
        0.5 * DVM.resolution_v / SPEC.accel_volts_per_g
        + 6.0 * noise
        + 0.5 * SPEC.accel_threshold_m_s2 / g
    )


# -- accelerometer scale factor test (VII.A.2) ---------------------------------------------------


def test_the_thesis_readings_at_30_and_60_degrees_on_a_perfect_unit() -> None:
    """VII.A.2: at 30° tilt the north accelerometer reads −g sin 30° = −0.5 g, and so on."""
    d = RigDriver(seed=11)
    d.level_site()
    d.mount(accel_bias_m_s2=(0.0, 0.0, 0.0), accel_scale_factor_error=(0.0, 0.0, 0.0))
    d.rig._runs[(d.rig.key, 0)] = dataclasses.replace(d.rig.run(), accel_bias_m_s2=(0.0,) * 3)
    d.rig.state.mount_error_rad = [0.0, 0.0, 0.0]
    # The thesis's words per position: which axis is pitched down (−g sin T), up (+g sin T).
    pitched = {0.0: ("north", -1), 90.0: ("east", +1), 180.0: ("north", +1), 270.0: ("east", -1)}
    tol = _reading_tolerance_g() + TABLE.tilt_setting_error_rad  # |d sin T / dT| ≤ 1
    for tilt, az in THESIS_POSITIONS:
        r = d("accel_scale_factor_test", tilt_deg=tilt, azimuth_deg=az)
        axis, sense = pitched[az]
        other = "east" if axis == "north" else "north"
        t = tilt * DEG_RAD
        assert r[f"{axis}_accel_g"] == pytest.approx(sense * math.sin(t), abs=tol), (tilt, az)
        assert r[f"{other}_accel_g"] == pytest.approx(0.0, abs=tol), (tilt, az)
        assert r["vertical_accel_g"] == pytest.approx(math.cos(t), abs=tol), (tilt, az)
    r = d("accel_scale_factor_test", tilt_deg=30.0, azimuth_deg=0.0)
    assert r["north_accel_g"] < -0.499  # the sign the issue found wrong (+0.5001 g)


@pytest.mark.parametrize("seed", [3, 4])
@pytest.mark.parametrize(("tilt", "az"), [(0.0, 0.0), *THESIS_POSITIONS, (60.0, 135.0)])
def test_caged_readings_are_gravity_rotated_into_the_case(
    seed: int, tilt: float, az: float
) -> None:
    """Each axis, any setting, a real site and unit: (1 + k)(g·axis + b) within the DVM."""
    d = RigDriver(seed=seed)
    d.mount()
    r = d("accel_scale_factor_test", tilt_deg=tilt, azimuth_deg=az)
    assert r["tilt_deg"] == tilt and r["azimuth_deg"] == az % 360.0
    f = _gravity_components_g(d.rig)
    k = d.rig.unit().accel_scale_factor_error
    b = np.array(d.rig.accel_bias_m_s2()) / earth_model().gravity_m_s2
    for i, axis in enumerate(AXES):
        expected = (1.0 + k[i]) * (f[i] + b[i])
        assert r[f"{axis}_accel_g"] == pytest.approx(expected, abs=_reading_tolerance_g()), axis
        assert r[f"{axis}_volts"] == pytest.approx(r[f"{axis}_accel_g"] * SPEC.accel_volts_per_g)


def _full_test(d: RigDriver) -> list[AccelReading]:
    out = []
    for tilt, az in THESIS_POSITIONS:
        r = d("accel_scale_factor_test", tilt_deg=tilt, azimuth_deg=az)
        out.extend(AccelReading(a, tilt, az, r[f"{a}_accel_g"]) for a in AXES)
    return out


@pytest.mark.parametrize("seed", [5, 6, 7])
def test_true_scale_factor_error_is_recovered_by_the_thesis_method(seed: int) -> None:
    d = RigDriver(seed=seed)
    d.level_site()
    d.mount()
    result = accel_scale_factor_test(_full_test(d), LIMITS["accel_scale_factor_g"].value)
    truth = d.rig.unit().accel_scale_factor_error
    # Bound: every reading is off by at most the tilt setting error (|d sin/dT|, |d cos/dT| ≤ 1)
    # plus the reading tolerance (the mounting error reverses with the case: second order,
    # ≤ (20″)² < 1e-8). A least-squares slope moves by Σ (f − f̄) δr / Σ (f − f̄)², so at most
    # max|δr| · Σ|f − f̄| / Σ (f − f̄)² over the test's inputs f.
    per_reading = TABLE.tilt_setting_error_rad + _reading_tolerance_g()
    for axis_result, k in zip(result.axes, truth, strict=True):
        f = np.array([r.expected_g for r in result.readings if r.axis == axis_result.axis])
        dev = f - f.mean()
        bound = per_reading * float(np.abs(dev).sum() / (dev @ dev))
        assert axis_result.scale_factor_error is not None
        assert axis_result.scale_factor_error == pytest.approx(k, abs=bound)


@pytest.mark.parametrize(("k", "verdict"), [(1.0e-4, "pass"), (-1.0e-4, "pass"), (6.0e-4, "fail")])
def test_a_unit_out_of_the_scale_factor_tolerance_fails(k: float, verdict: str) -> None:
    d = RigDriver(seed=8)
    d.level_site()
    d.mount(accel_scale_factor_error=(k, 0.0, 0.0))
    result = accel_scale_factor_test(_full_test(d), LIMITS["accel_scale_factor_g"].value)
    north = result.axes[0]
    assert north.axis == "north" and north.verdict == verdict
    assert result.verdict == verdict  # east and vertical are perfect here


def test_scale_factor_test_needs_the_platform_caged() -> None:
    d = RigDriver(seed=9)
    with pytest.raises(ActionNotAllowed, match="mount_platform first"):
        d("accel_scale_factor_test", tilt_deg=30.0, azimuth_deg=0.0)
    d.mount()
    d("set_mode", mode="manual")
    with pytest.raises(ActionNotAllowed, match="set_mode caged first"):
        d("accel_scale_factor_test", tilt_deg=30.0, azimuth_deg=0.0)


# -- synchro null and linearity tests (VII.A.4–5), drift test (VII.A.3) -------------------------


def _aligned(d: RigDriver, **unit_changes: Any) -> None:
    """Mount a unit whose gyros are trimmed (no fixed drift) and align it for 3 h."""
    d.mount(**{"gyro_fixed_drift_rad_s": (0.0, 0.0, 0.0), **unit_changes})
    d("align", duration_s=3 * 3600.0)


def _zero_pickoffs() -> tuple[tuple[float, ...], ...]:
    return ((0.0,) * 5,) * 3


def _true_gimbal_arcmin(rig: Rig) -> np.ndarray:
    """Z-Y-X angles of the case against the stable element, from the truth (scipy)."""
    s = rig.state
    se = (
        Rotation.from_rotvec([s.x_ns[1], 0.0, 0.0])
        * Rotation.from_rotvec([0.0, s.x_ew[1], 0.0])
        * Rotation.from_rotvec([0.0, 0.0, s.slew_deg * DEG_RAD + s.x_ew[2]])
    )
    yaw, pitch, roll = (se.inv() * _case_rotation(rig)).as_euler("ZYX")
    return np.array([yaw, roll, pitch]) / ARCMIN_RAD


def _readout_tolerance_arcmin(rig: Rig) -> float:
    dev = READOUT_DEVICES[rig.config.readout_device]
    return float((0.5 * dev.resolution_rad + 6.0 * dev.noise_sigma_rad) / ARCMIN_RAD)


@pytest.mark.parametrize(
    ("tilt", "az"),
    [(0.0, 0.0), (0.0, 90.0), (0.0, 225.0), (20.0, 0.0), (20.0, 90.0), (45.0, 300.0)],
)
def test_linearity_readings_are_the_case_against_the_stable_element(tilt: float, az: float) -> None:
    d = RigDriver(seed=21)
    d.level_site(zero_readout=True)
    _aligned(d, pickoff_coefficients_rad=_zero_pickoffs())
    r = d("synchro_linearity_test", tilt_deg=tilt, azimuth_deg=az)
    shown = np.array(
        [r["azimuth_arcmin"], r["level_north_south_arcmin"], r["level_east_west_arcmin"]]
    )
    assert shown == pytest.approx(_true_gimbal_arcmin(d.rig), abs=_readout_tolerance_arcmin(d.rig))
    # and the analysis sees only the platform's small alignment errors
    res = synchro_linearity_test(
        [SynchroPoint(tilt, az, *shown)],
        LIMITS["synchro_azimuth_arcmin"].value,
        LIMITS["synchro_level_arcmin"].value,
    )
    psi_arcmin = d.rig.state.x_ew[2] / ARCMIN_RAD
    # azimuth: case yaw − platform yaw (−ψ); mount ≤ 20″ and the tilt's cross terms besides
    assert res.channels[0].errors_arcmin[0] == pytest.approx(-psi_arcmin, abs=0.5)
    assert res.verdict == "pass"


def test_null_test_reads_each_pickoff_null_error() -> None:
    """With table, platform and readout perfect but for the pickoffs, they read their nulls."""
    d = RigDriver(seed=22)
    d.level_site(zero_readout=True)
    offsets = (1.5 * ARCMIN_RAD, -4.0 * ARCMIN_RAD, 2.5 * ARCMIN_RAD)
    coeffs = tuple((c0, 0.0, 0.0, 0.0, 0.0) for c0 in offsets)
    _aligned(d, pickoff_coefficients_rad=coeffs)
    d("set_table", tilt_deg=10.0, azimuth_deg=33.0)  # the test sets the table back to zero
    r = d("synchro_null_test")
    assert (r["tilt_deg"], r["azimuth_deg"]) == (0.0, 0.0)
    shown = np.array(
        [r["azimuth_arcmin"], r["level_north_south_arcmin"], r["level_east_west_arcmin"]]
    )
    expected = _true_gimbal_arcmin(d.rig) + np.array(offsets) / ARCMIN_RAD
    assert shown == pytest.approx(expected, abs=_readout_tolerance_arcmin(d.rig) + 1e-3)


@pytest.mark.parametrize("bad_channel", [0, 1, 2])
def test_a_pickoff_out_of_its_null_tolerance_fails_the_null_test(bad_channel: int) -> None:
    d = RigDriver(seed=23)
    d.level_site()
    limit = (
        LIMITS["synchro_azimuth_arcmin"].value
        if bad_channel == 0
        else LIMITS["synchro_level_arcmin"].value
    )
    coeffs = [(0.0,) * 5] * 3
    coeffs[bad_channel] = (2.0 * limit * ARCMIN_RAD, 0.0, 0.0, 0.0, 0.0)
    _aligned(d, pickoff_coefficients_rad=tuple(coeffs))
    r = d("synchro_null_test")
    res = synchro_null_test(
        r["azimuth_arcmin"],
        r["level_north_south_arcmin"],
        r["level_east_west_arcmin"],
        LIMITS["synchro_azimuth_arcmin"].value,
        LIMITS["synchro_level_arcmin"].value,
    )
    assert [c.verdict == "fail" for c in res.channels] == [i == bad_channel for i in range(3)]
    assert res.verdict == "fail"


def test_a_pickoff_harmonic_fails_linearity_but_not_the_null() -> None:
    """A first-harmonic azimuth error s1 sin θ: zero at the null, s1 at 90°."""
    d = RigDriver(seed=24)
    d.level_site()
    s1 = 2.0 * LIMITS["synchro_azimuth_arcmin"].value * ARCMIN_RAD
    coeffs = ((0.0, s1, 0.0, 0.0, 0.0), (0.0,) * 5, (0.0,) * 5)
    _aligned(d, pickoff_coefficients_rad=coeffs)
    lim = (LIMITS["synchro_azimuth_arcmin"].value, LIMITS["synchro_level_arcmin"].value)
    n = d("synchro_null_test")
    null = synchro_null_test(
        n["azimuth_arcmin"], n["level_north_south_arcmin"], n["level_east_west_arcmin"], *lim
    )
    assert null.channels[0].verdict == "pass"
    points = []
    for az in (0.0, 90.0, 180.0, 270.0):
        r = d("synchro_linearity_test", tilt_deg=0.0, azimuth_deg=az)
        points.append(
            SynchroPoint(
                0.0,
                az,
                r["azimuth_arcmin"],
                r["level_north_south_arcmin"],
                r["level_east_west_arcmin"],
            )
        )
    res = synchro_linearity_test(points, *lim)
    az_errors = res.channels[0].errors_arcmin
    assert res.channels[0].verdict == "fail"
    # the harmonic's shape: +s1 at 90°, −s1 at 270° about the common offset
    assert (az_errors[1] - az_errors[3]) / 2 == pytest.approx(s1 / ARCMIN_RAD, abs=1.0)


def test_synchro_tests_need_an_aligned_platform_at_north() -> None:
    d = RigDriver(seed=25)
    d.mount()
    for action, params in (
        ("synchro_null_test", {}),
        ("synchro_linearity_test", {"tilt_deg": 0, "azimuth_deg": 90}),
    ):
        with pytest.raises(ActionNotAllowed, match="run align first"):
            d(action, **params)
    d("align", duration_s=600.0)
    d("navigate")
    d("slew_azimuth", degrees=90)
    with pytest.raises(ActionNotAllowed, match="slew_azimuth -90 first"):
        d("synchro_null_test")


def _drift_test(d: RigDriver, gyro: str, slewed: float, duration: float = 900.0) -> Any:
    r = d("gyro_drift_test", gyro=gyro, duration_s=duration)
    assert r["slewed_deg"] == slewed and len(r["samples"]["time_s"]) >= 2
    key = "gyro_drift_level_deg_per_h" if gyro != "azimuth" else "gyro_drift_azimuth_deg_per_h"
    return r, gyro_drift_test(
        gyro,
        r["drift_estimate_deg_per_h"],
        r["drift_estimate_std_error_deg_per_h"],
        r["slewed_deg"],
        r["table_azimuth_deg"],
        r["azimuth_synchro_start_arcmin"],
        r["azimuth_synchro_end_arcmin"],
        d.rig.config.latitude_deg,
        LIMITS[key].value,
        LIMITS["drift_test_heading_sigma_arcmin"].value,
        earth_model().earth_rate_rad_s,
        wander_std_error_deg_per_h=r["drift_wander_std_error_deg_per_h"],
        table_tilt_deg=r["table_tilt_deg"],
    )


def test_drift_test_removes_the_earth_rate_the_heading_lets_in() -> None:
    """East gyro unslewed with a 30′ heading error: ψ Ω cos φ (≈ 0.1 °/h) is taken out."""
    d = RigDriver(seed=31)
    d.level_site(zero_readout=True)
    _aligned(
        d,
        pickoff_coefficients_rad=_zero_pickoffs(),
        gyro_misalignment_rad=((0.0, 0.0),) * 3,
        # no short-term wander: the run's slope is then the drift acting at its end
        short_term_drift_sigma_rad_s=(0.0, 0.0, 0.0),
    )
    d("navigate")
    d.rig.state.x_ew[2] = 30.0 * ARCMIN_RAD  # the platform 30′ east of north
    r, res = _drift_test(d, "east", 0.0)
    om_c = earth_model().earth_rate_rad_s * math.cos(d.rig.true_latitude_deg * DEG_RAD)
    # the heading compared with the table: 30′ (less what the azimuth gyro drifts meanwhile)
    assert res.heading_error_arcmin == pytest.approx(30.0, abs=1.0)
    assert res.earth_rate_deg_per_h == pytest.approx(
        res.heading_error_arcmin * ARCMIN_RAD * om_c / DEG_PER_H_RAD_S, rel=1e-12
    )
    true_drift = d.rig.gyro_drift_rad_s()[1] / DEG_PER_H_RAD_S
    # What the comparison cannot know, times Ω cos φ: the readout's rounding and noise and the
    # mounting repeatability (≤ 20″ in azimuth, VI.E); plus 6 standard errors of the slope.
    heading_bound = _readout_tolerance_arcmin(d.rig) * ARCMIN_RAD + TABLE.mounting_repeatability_rad
    tol = om_c * heading_bound / DEG_PER_H_RAD_S + 6.0 * r["drift_estimate_std_error_deg_per_h"]
    assert abs(r["drift_estimate_deg_per_h"] - true_drift) > 0.05  # uncorrected: Earth rate
    assert res.drift_deg_per_h == pytest.approx(true_drift, abs=tol)
    # the test cannot judge: slew the east gyro first
    assert not res.earth_rate_negligible and res.verdict != "pass" and "slew" in res.note


def test_drift_test_of_the_slewed_east_gyro_makes_earth_rate_negligible() -> None:
    d = RigDriver(seed=32)
    d.level_site(zero_readout=True)
    _aligned(
        d,
        pickoff_coefficients_rad=_zero_pickoffs(),
        gyro_misalignment_rad=((0.0, 0.0),) * 3,
        # no short-term wander: the run's slope is then the drift acting at its end
        short_term_drift_sigma_rad_s=(0.0, 0.0, 0.0),
    )
    d("navigate")
    d("slew_azimuth", degrees=90)
    r, res = _drift_test(d, "east", 90.0)
    true_drift = d.rig.gyro_drift_rad_s()[1] / DEG_PER_H_RAD_S
    psi = res.heading_error_arcmin * ARCMIN_RAD
    om_c = earth_model().earth_rate_rad_s * math.cos(d.rig.true_latitude_deg * DEG_RAD)
    assert res.earth_rate_deg_per_h == pytest.approx(-0.5 * psi**2 * om_c / DEG_PER_H_RAD_S)
    assert res.earth_rate_negligible
    assert res.drift_deg_per_h == pytest.approx(
        true_drift, abs=6.0 * r["drift_estimate_std_error_deg_per_h"] + 1e-5
    )
    # the run's wander (the data sheet's process) is part of the verdict's uncertainty
    u = res.drift_std_error_deg_per_h
    assert u >= r["drift_wander_std_error_deg_per_h"] > 0.0
    k, lim = res.coverage_factor, res.limit_deg_per_h
    if abs(res.drift_deg_per_h) + k * u <= lim:
        assert res.verdict == "pass"
    elif abs(res.drift_deg_per_h) - k * u > lim:
        assert res.verdict == "fail"
    else:
        assert res.verdict == "inconclusive" and "record a longer run" in res.note


def test_drift_test_needs_a_level_table() -> None:
    """Finding 1b: after the linearity test left the table at 45° and 30° tilt, the drift test
    ran and worked out the heading from a tilted table; it is refused now (the technician's
    own tilt setting, never a hidden value)."""
    d = RigDriver(seed=34)
    _aligned(d)
    d("synchro_linearity_test", tilt_deg=30.0, azimuth_deg=45.0)
    d("navigate")
    before = (d.rig.state.sim_time_s, list(d.rig.state.x_ew))
    with pytest.raises(ActionNotAllowed, match="set_table tilt_deg=0 first"):
        d("gyro_drift_test", gyro="north", duration_s=300.0)
    assert (d.rig.state.sim_time_s, list(d.rig.state.x_ew)) == before  # nothing happened
    d("set_table", tilt_deg=0.0, azimuth_deg=45.0)
    assert d("gyro_drift_test", gyro="north", duration_s=300.0)["table_tilt_deg"] == 0.0


@pytest.mark.parametrize("azimuth_deg", [0.0, 45.0, 300.0])
def test_drift_test_heading_is_the_platforms_east_of_the_tables_zero_line(
    azimuth_deg: float,
) -> None:
    """On a level table turned by A, the heading the test works out is the platform's heading
    east of the table's 0° line (VII.A.3), whatever A: from the truth, the stable element's
    heading east of north less the 0° line's (the table's azimuth misalignment)."""
    d = RigDriver(seed=35)
    site = d.rig.site
    zeros = {name: (0.0,) * 5 for name in site.readout_coefficients_rad}
    d.rig.site = dataclasses.replace(site, readout_coefficients_rad=zeros)
    _aligned(d, pickoff_coefficients_rad=_zero_pickoffs())
    d("navigate")
    d("set_table", tilt_deg=0.0, azimuth_deg=azimuth_deg)
    psi_start = d.rig.state.x_ew[2]
    _, res = _drift_test(d, "north", 0.0, duration=300.0)
    psi_mid = 0.5 * (psi_start + d.rig.state.x_ew[2])
    expected = (psi_mid - d.rig.heading_rad() - d.rig.state.mount_error_rad[0]) / ARCMIN_RAD
    assert abs(d.rig.heading_rad()) > 10 * ARCMIN_RAD  # the table is not on north here
    assert res.heading_error_arcmin == pytest.approx(
        expected, abs=_readout_tolerance_arcmin(d.rig) + 0.05
    )


def test_drift_test_needs_navigate() -> None:
    d = RigDriver(seed=33)
    d.mount()
    d("align", duration_s=600.0)
    with pytest.raises(ActionNotAllowed, match="navigate"):
        d("gyro_drift_test", gyro="north", duration_s=300.0)
