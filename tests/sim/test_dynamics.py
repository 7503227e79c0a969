"""The bench's loop adapter against the physics library it adapts."""

from __future__ import annotations

import numpy as np
import pytest

from app.physics.earth import earth_model
from app.physics.loops import ErrorSources, design_loop_gains, earth_rate_errors
from app.physics.response import alignment_response, constant_input_response
from app.physics.response import nonlinear_derivative as physics_nonlinear_derivative
from app.physics.units import ARCMIN_RAD, ARCSEC_RAD, DEG_PER_H_RAD_S, DEG_RAD
from app.sim.dynamics import (
    NONLINEAR_AZIMUTH_RAD,
    NONLINEAR_TILT_RAD,
    GyroErrors,
    LoopMatrices,
    evolve,
    needs_nonlinear,
    nonlinear_derivative,
    nonlinear_evolve,
    nonlinear_trajectory,
    north_aligned_inputs,
    slewed_rate_errors,
    stable_element_angles,
    stable_element_dcm,
    trajectory,
    world_inputs,
)
from app.sim.instruments import READOUT_DEVICES

GAINS = design_loop_gains(earth_model())


def _errors(rng: np.random.Generator) -> GyroErrors:
    return GyroErrors(
        accel_bias_m_s2=tuple(rng.normal(0, 1e-4, 3)),
        gyro_drift_rad_s=tuple(rng.normal(0, 0.05 * DEG_PER_H_RAD_S, 3)),
        gyro_misalignment_rad=tuple(
            (float(a), float(b)) for a, b in rng.normal(0, 10 * ARCSEC_RAD, (3, 2))
        ),
        latitude_error_rad=float(rng.normal(0, ARCMIN_RAD)),
    )


@pytest.mark.parametrize("latitude_deg", [-60.0, 0.0, 40.0, 80.0])
def test_exact_geometry_at_north_heading_matches_thesis_5_1_to_5_10(latitude_deg: float) -> None:
    rng = np.random.default_rng(42)
    for _ in range(20):
        errors = _errors(rng)
        psi = float(rng.normal(0, 2 * DEG_RAD))
        exact = slewed_rate_errors(latitude_deg, errors, 0.0, psi, GAINS)
        src_n, src_e, src_az = errors.per_gyro_sources(psi)
        em = GAINS.earth
        printed = [
            earth_rate_errors(latitude_deg, src_n, em).north_rad_s,
            earth_rate_errors(latitude_deg, src_e, em).east_rad_s,
            earth_rate_errors(latitude_deg, src_az, em).azimuth_rad_s,
        ]
        # 5.1–5.10 are second-order expansions: they agree to third order in ψ. The λ²
        # terms of 5.7–5.10 carry the printed signs, which the exact geometry reverses (the
        # same reversal app.physics applies to 5.2); at λ ≈ 10″ they are ~1e-13 rad/s.
        lam = max(abs(x) for pair in errors.gyro_misalignment_rad for x in pair)
        tol = 3 * (abs(psi) ** 3 + 2 * lam**2)
        assert exact == pytest.approx(printed, abs=tol * em.earth_rate_rad_s + 1e-18)


def test_align_evolution_equals_physics_alignment_response() -> None:
    lat = 40.0
    m = LoopMatrices.build(lat, GAINS)
    sources = ErrorSources.from_api_units(gyro_misalignment_arcsec=0.0)
    errors = GyroErrors(
        accel_bias_m_s2=(sources.accel_bias_north_m_s2, sources.accel_bias_east_m_s2, 0.0),
        gyro_drift_rad_s=(
            sources.gyro_drift_north_rad_s,
            sources.gyro_drift_east_rad_s,
            sources.gyro_drift_azimuth_rad_s,
        ),
        gyro_misalignment_rad=((0.0, 0.0), (0.0, 0.0), (0.0, 0.0)),
        latitude_error_rad=sources.latitude_error_rad,
    )
    psi0 = sources.initial_azimuth_rad
    u_ns, u_ew = north_aligned_inputs(lat, errors, psi0, GAINS)  # 5.2 held at ψ₀, as physics
    x_ns = evolve(m.align_ns, np.array([0.0, sources.initial_tilt_north_south_rad]), u_ns, 5400.0)
    x_ew = evolve(
        m.align_ew,
        np.array([0.0, sources.initial_tilt_east_west_rad, psi0]),
        u_ew,
        5400.0,
    )
    r = alignment_response(lat, sources, GAINS, 5400.0, 5400.0)
    assert x_ns[1] / ARCSEC_RAD == pytest.approx(r.level_north_south_arcsec[-1], rel=1e-9)
    assert x_ew[1] / ARCSEC_RAD == pytest.approx(r.level_east_west_arcsec[-1], rel=1e-9)
    assert x_ew[2] / ARCMIN_RAD == pytest.approx(r.azimuth_arcmin[-1], rel=1e-9)


def test_trajectory_equals_physics_constant_input_response() -> None:
    m = LoopMatrices.build(40.0, GAINS)
    rng = np.random.default_rng(3)
    x0 = rng.normal(0, 1e-4, 3)
    u = rng.normal(0, 1e-7, 3)
    for model in (m.open_ew, m.navigate_ew, m.align_ew):
        ours = trajectory(model, x0, u, 1.0, 777)
        ref = constant_input_response(model.a, model.b @ u, x0, 1.0, 777)
        np.testing.assert_allclose(ours, ref, rtol=1e-9, atol=1e-15)


# --- finite angles: the nonlinear loops --------------------------------------------------------

NO_ERRORS = GyroErrors(
    accel_bias_m_s2=(0.0, 0.0, 0.0),
    gyro_drift_rad_s=(0.0, 0.0, 0.0),
    gyro_misalignment_rad=((0.0, 0.0), (0.0, 0.0), (0.0, 0.0)),
    latitude_error_rad=0.0,
)


def test_nonlinear_loops_are_the_physics_nonlinear_model() -> None:
    """At heading 0 with the design gains and shared λ, the bench's right-hand side is
    app.physics.response.nonlinear_derivative (an independent implementation)."""
    lat = 40.0
    m = LoopMatrices.build(lat, GAINS)
    rng = np.random.default_rng(8)
    la, ln, le = rng.normal(0, 10 * ARCSEC_RAD, 3)
    errors = GyroErrors(
        accel_bias_m_s2=(1e-4, -2e-4, 3e-4),
        gyro_drift_rad_s=tuple(rng.normal(0, 0.05 * DEG_PER_H_RAD_S, 3)),
        gyro_misalignment_rad=((la, le), (la, ln), (le, ln)),
        latitude_error_rad=float(rng.normal(0, ARCMIN_RAD)),
    )
    sources = ErrorSources(
        accel_bias_north_m_s2=1e-4,
        accel_bias_east_m_s2=-2e-4,
        gyro_drift_north_rad_s=errors.gyro_drift_rad_s[0],
        gyro_drift_east_rad_s=errors.gyro_drift_rad_s[1],
        gyro_drift_azimuth_rad_s=errors.gyro_drift_rad_s[2],
        lambda_a_rad=la,
        lambda_n_rad=ln,
        lambda_e_rad=le,
        latitude_error_rad=errors.latitude_error_rad,
    )
    ours = nonlinear_derivative(m.align_ns, m.align_ew, lat, errors, 0.0, GAINS)
    ref = physics_nonlinear_derivative(lat, sources, GAINS)
    for _ in range(20):
        theta_n, theta_e, psi = rng.normal(0, [0.02, 0.02, 0.5])
        c = stable_element_dcm(theta_n, theta_e, 0.0, psi)
        y = np.concatenate([c.ravel(), rng.normal(0, 0.05, 2)])
        np.testing.assert_allclose(ours(0.0, y), ref(0.0, y), rtol=1e-12, atol=1e-20)


def test_stable_element_angles_invert_the_rotation() -> None:
    rng = np.random.default_rng(5)
    for heading in (0.0, np.pi / 2):
        for _ in range(20):
            theta_n, theta_e, psi = rng.normal(0, [0.1, 0.1, 1.0])
            c = stable_element_dcm(theta_n, theta_e, heading, psi)
            assert stable_element_angles(c, heading) == pytest.approx(
                (theta_n, theta_e, psi), abs=1e-12
            )


def _linear_vs_nonlinear(
    lat: float, x_ns0: np.ndarray, x_ew0: np.ndarray, duration_s: float, dt: float
) -> tuple[float, float, np.ndarray, np.ndarray]:
    """Largest level and azimuth difference of the two propagations, and both end states.

    The linear one as the bench runs it: exact steps, the 5.2 ψ² input refreshed each step.
    """
    m = LoopMatrices.build(lat, GAINS)
    n = round(duration_s / dt) + 1
    nl_ns, nl_ew = nonlinear_trajectory(
        m.align_ns, m.align_ew, lat, NO_ERRORS, 0.0, GAINS, x_ns0, x_ew0, dt, n
    )
    x_ns, x_ew = np.array(x_ns0, dtype=float), np.array(x_ew0, dtype=float)
    level = azimuth = 0.0
    for k in range(1, n):
        u_ns, u_ew = world_inputs(lat, NO_ERRORS, 0.0, float(x_ew[2]), GAINS)
        x_ns = evolve(m.align_ns, x_ns, u_ns, dt)
        x_ew = evolve(m.align_ew, x_ew, u_ew, dt)
        level = max(level, abs(x_ns[1] - nl_ns[k, 1]), abs(x_ew[1] - nl_ew[k, 1]))
        azimuth = max(azimuth, abs(x_ew[2] - nl_ew[k, 2]))
    return level, azimuth, x_ew, nl_ew[-1]


@pytest.mark.parametrize("lat", [-60.0, 0.0, 40.0, 80.0])
def test_small_angle_model_holds_up_to_the_azimuth_threshold(lat: float) -> None:
    """dynamics.NONLINEAR_AZIMUTH_RAD: from ψ₀ at the threshold, the linear loops stay within
    the synchro bridge's 1σ in level, and finite angles add nothing to the azimuth difference
    beyond the cross-coupling floor the thesis's model has at any ψ₀ (seen from a tiny ψ₀)."""
    bridge = READOUT_DEVICES["synchro_bridge"].sigma_rad
    tiny = NONLINEAR_AZIMUTH_RAD / 20.0
    level, azimuth, _, _ = _linear_vs_nonlinear(
        lat, np.zeros(2), np.array([0.0, 0.0, NONLINEAR_AZIMUTH_RAD]), 5400.0, 60.0
    )
    _, floor, _, _ = _linear_vs_nonlinear(
        lat, np.zeros(2), np.array([0.0, 0.0, tiny]), 5400.0, 60.0
    )
    assert level <= bridge
    assert azimuth / NONLINEAR_AZIMUTH_RAD <= floor / tiny


def test_small_angle_model_holds_up_to_the_tilt_threshold() -> None:
    bridge = READOUT_DEVICES["synchro_bridge"].sigma_rad
    t = NONLINEAR_TILT_RAD
    level, _, _, _ = _linear_vs_nonlinear(
        40.0, np.array([0.0, t]), np.array([0.0, -t, 0.0]), 600.0, 2.0
    )
    assert level <= bridge


def test_from_25_degrees_the_models_part() -> None:
    """Where the small-angle analysis stops holding (DESIGN §3): an hour from 25° off."""
    bridge = READOUT_DEVICES["synchro_bridge"].sigma_rad
    level, azimuth, lin, non = _linear_vs_nonlinear(
        40.0, np.zeros(2), np.array([0.0, 0.0, 25.0 * DEG_RAD]), 3600.0, 60.0
    )
    assert level > 20 * bridge
    assert azimuth > 20 * bridge
    assert abs(lin[2] - non[2]) > 10 * bridge  # it ends elsewhere, not only on the way
    assert needs_nonlinear(np.zeros(2), np.array([0.0, 0.0, 25.0 * DEG_RAD]))
    assert not needs_nonlinear(np.zeros(2), np.array([0.0, 0.0, NONLINEAR_AZIMUTH_RAD * 0.99]))


def test_nonlinear_evolve_is_the_trajectory_end() -> None:
    m = LoopMatrices.build(40.0, GAINS)
    x_ew0 = np.array([0.0, 1e-4, 3 * NONLINEAR_AZIMUTH_RAD])
    args = (m.align_ns, m.align_ew, 40.0, NO_ERRORS, 0.0, GAINS, np.zeros(2), x_ew0)
    x_ns, x_ew = nonlinear_evolve(*args, 600.0)
    traj_ns, traj_ew = nonlinear_trajectory(*args, 600.0, 2)
    np.testing.assert_allclose(x_ns, traj_ns[-1], rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(x_ew, traj_ew[-1], rtol=1e-9, atol=1e-15)
    assert abs(x_ew[2]) < abs(x_ew0[2])  # gyrocompassing
