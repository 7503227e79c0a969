"""The bench's loop adapter against the physics library it adapts."""

from __future__ import annotations

import numpy as np
import pytest

from app.physics.earth import earth_model
from app.physics.loops import ErrorSources, design_loop_gains, earth_rate_errors
from app.physics.response import alignment_response, constant_input_response
from app.physics.units import ARCMIN_RAD, ARCSEC_RAD, DEG_PER_H_RAD_S, DEG_RAD
from app.sim.dynamics import (
    GyroErrors,
    LoopMatrices,
    evolve,
    north_aligned_inputs,
    slewed_rate_errors,
    trajectory,
)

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
