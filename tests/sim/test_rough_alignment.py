"""A platform started far off north aligns along the nonlinear dynamics (issue 8, DESIGN §3).

A real platform does not know its rough-alignment error and does not refuse to align: from 25°
off it gyrocompasses along the finite-angle dynamics and, after an hour, is still degrees off;
the synchro readings show it. The bench's propagation is checked against the physics library's
nonlinear model (:func:`app.physics.response.alignment_response`, an independent integration),
which it must follow, not the linear one.
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from app.physics.loops import ErrorSources
from app.physics.response import alignment_response
from app.physics.units import ARCMIN_RAD, ARCSEC_RAD, DEG_RAD
from app.sim import READOUT_DEVICES, Bench, BenchConfig
from app.sim.dynamics import stable_element_dcm
from app.sim.geometry import zyx_angles
from app.sim.platform import PLATFORM_MODELS
from tests.sim.helpers import Driver, in_spec_serial

LATITUDE = 40.0
DURATION_S = 3600.0


def _started_off(seed: int, off_deg: float) -> Driver:
    d = Driver(BenchConfig(latitude_deg=LATITUDE, seed=seed))
    heading = d("read_compass")["heading_deg"]
    d("rotate_barrel", degrees=-((heading + 180.0) % 360.0 - 180.0) + off_deg)
    d("mount_platform", model="LN-12", serial=in_spec_serial(d.bench))
    d("set_mode", mode="align")  # not refused: the loops start from the case
    return d


def _physics(bench: Bench, model: str) -> float:
    """ψ after DURATION_S from the bench's start state and error sources (physics model)."""
    rig = bench._rig
    s = rig.state
    e = rig.errors()
    # the same start attitude in the physics' Z-Y-X angles (the bench's tilts are about the
    # world axes, the physics' about the yawed ones: at 25° the two differ to first order)
    yaw, pitch, roll = zyx_angles(stable_element_dcm(s.x_ns[1], s.x_ew[1], 0.0, s.x_ew[2]))
    sources = ErrorSources(
        accel_bias_north_m_s2=e.accel_bias_m_s2[0],
        accel_bias_east_m_s2=e.accel_bias_m_s2[1],
        gyro_drift_north_rad_s=e.gyro_drift_rad_s[0],
        gyro_drift_east_rad_s=e.gyro_drift_rad_s[1],
        gyro_drift_azimuth_rad_s=e.gyro_drift_rad_s[2],
        latitude_error_rad=e.latitude_error_rad,
        initial_tilt_north_south_rad=roll,
        initial_tilt_east_west_rad=pitch,
        initial_azimuth_rad=yaw,
    )
    r = alignment_response(
        rig.true_latitude_deg, sources, rig.gains, DURATION_S, DURATION_S, model=model
    )
    return float(r.azimuth_arcmin[-1]) * ARCMIN_RAD


@pytest.fixture
def quiet_gyros(monkeypatch: pytest.MonkeyPatch) -> None:
    """Units without short-term drift: the physics run it is compared with has constant sources."""
    spec = PLATFORM_MODELS["LN-12"]
    quiet = dataclasses.replace(spec, gyro_short_term_sigma_rad_s=(0.0, 0.0, 0.0))
    monkeypatch.setitem(PLATFORM_MODELS, "LN-12", quiet)


@pytest.mark.usefixtures("quiet_gyros")
@pytest.mark.parametrize("seed", [31, 32])
def test_from_25_degrees_off_the_bench_follows_the_nonlinear_model(seed: int) -> None:
    d = _started_off(seed, 25.0)
    psi0 = d.bench._rig.state.x_ew[2]
    assert abs(psi0) > 20.0 * DEG_RAD
    nonlinear, linear = _physics(d.bench, "nonlinear"), _physics(d.bench, "linear")
    d("align", duration_s=DURATION_S)
    ours = d.bench._rig.state.x_ew[2]
    # The models part by many arc minutes here; the bench ends where the nonlinear one does
    # (the rest: its unit's gyro misalignments, which the physics run leaves out).
    assert abs(linear - nonlinear) > 5.0 * ARCMIN_RAD
    assert abs(ours - nonlinear) < 0.05 * abs(linear - nonlinear)
    assert abs(ours) > 2.0 * DEG_RAD  # still degrees off after an hour: it ends wrong


def test_the_synchro_readings_show_the_platform_ending_wrong() -> None:
    spec = PLATFORM_MODELS["LN-12"]
    bridge = READOUT_DEVICES["synchro_bridge"]
    d = _started_off(33, 25.0)
    d("align", duration_s=DURATION_S)
    psi = d.bench._rig.state.x_ew[2]
    truth = d.bench.truth()
    reading = d("read_synchros")["azimuth_arcmin"] * ARCMIN_RAD
    # The azimuth gimbal reads the table's heading less the platform's own azimuth error: the
    # technician sees the table degrees off, whatever the truth is.
    expected = truth["table_azimuth_misalignment_arcmin"] * ARCMIN_RAD - psi
    tol = 5.0 * math.hypot(spec.pickoff_sigma_rad, bridge.sigma_rad) + 30 * ARCSEC_RAD
    assert reading == pytest.approx(expected, abs=tol)
    assert abs(reading - truth["table_azimuth_misalignment_arcmin"] * ARCMIN_RAD) > 2 * DEG_RAD
    # aligning on, the platform keeps converging: the readings move toward the truth
    d("align", duration_s=3 * DURATION_S)
    later = d("read_synchros")["azimuth_arcmin"] * ARCMIN_RAD
    assert abs(later - truth["table_azimuth_misalignment_arcmin"] * ARCMIN_RAD) < abs(
        reading - truth["table_azimuth_misalignment_arcmin"] * ARCMIN_RAD
    )


def test_a_large_start_replays_exactly_and_survives_a_snapshot() -> None:
    d = _started_off(34, 25.0)
    d("align", duration_s=1200.0)
    snap, k = d.bench.to_snapshot(), d.sequence
    a = d("read_synchros")
    d("align", duration_s=600.0)
    b = d("read_synchros")
    replayed = Bench.new(d.config)
    for action, params, seq in d.log:
        out = replayed.apply(action, params, seq).readings
    assert out == b
    restored = Bench.from_snapshot(d.config, snap)
    assert restored.apply("read_synchros", {}, k + 1).readings == a
    restored.apply("align", {"duration_s": 600.0}, k + 2)
    assert restored.apply("read_synchros", {}, k + 3).readings == b
