"""Finite angles: the nonlinear loops, and the thresholds beyond which the bench uses them.

The linear loops of thesis IV–V hold for small angles. Beyond :data:`NONLINEAR_AZIMUTH_RAD`
or :data:`NONLINEAR_TILT_RAD` (:func:`needs_nonlinear`) the bench propagates the loops with
finite angles and full Earth-rate projections (:func:`nonlinear_derivative`), integrated by
``scipy.integrate.solve_ivp`` (:func:`nonlinear_evolve`, :func:`nonlinear_trajectory`); the
stable element's attitude is carried as a direction-cosine matrix
(:func:`stable_element_dcm`, :func:`stable_element_angles`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy.integrate import solve_ivp

from app.physics.loops import LoopGains, LoopModel, check_latitude_deg
from app.physics.response import gyro_input_axes
from app.physics.units import DEG_RAD
from app.sim.dynamics.models import FloatArray, GyroErrors
from app.sim.geometry import rot_x, rot_y, rot_z

__all__ = [
    "NONLINEAR_AZIMUTH_RAD",
    "NONLINEAR_TILT_RAD",
    "needs_nonlinear",
    "nonlinear_derivative",
    "nonlinear_evolve",
    "nonlinear_trajectory",
    "stable_element_angles",
    "stable_element_dcm",
]

NONLINEAR_AZIMUTH_RAD: float = 1.5 * DEG_RAD
"""Azimuth error |ψ| beyond which the bench propagates the loops with the nonlinear model.

Below it the exact closed-form linear propagation (:func:`evolve`) is used: there the
small-angle model of thesis IV–V holds (the thesis assumes a rough alignment "within a few
degrees"), in this sense: started from ψ₀ at this threshold, the linear loops stay within the
synchro bridge's 1σ error (10″, VI.C) of the nonlinear ones in level at every instant and at
every latitude, and their azimuth differs from the nonlinear one by no larger a fraction of ψ₀
than from a tiny ψ₀ (the Earth-rate cross-couplings Ω × angle that the thesis drops, ~0.1–0.7 %
of ψ₀, are the floor of either model's difference; finite angles add nothing beyond it). The
level difference grows as ψ₀² (the platform's accelerometers and torquers act along axes turned
by ψ from north and east): about 2.4″ from 1°, 9″ from 2°, 56″ from 5° at 40° latitude, and
from 25° the two models part by 12′ in azimuth and 22′ in level during an hour's alignment.
``tests/sim/test_dynamics.py`` checks these statements. A compass rough alignment (σ ≈ 1°,
:data:`app.sim.instruments.COMPASS`) mostly starts below the threshold, so the σ_x Monte Carlo
runs on the closed form; a larger start runs nonlinearly, stretch by stretch
(:data:`app.sim.bench.rig.SEGMENT_S`), until the angles are back below the thresholds."""
NONLINEAR_TILT_RAD: float = 0.25 * DEG_RAD
"""Level error |θ_N|, |θ_E| beyond which the bench propagates the loops nonlinearly.

Products of two tilts (finite rotations about north and east do not commute) move the level by
about θ_N θ_E: 6″ from 0.25° on both axes, 92″ from 1°, under the same 10″ criterion as
:data:`NONLINEAR_AZIMUTH_RAD`. A table leveled to arc minutes never comes near it."""
_METHOD = "DOP853"
_RTOL = 1e-9
_ATOL = 1e-12
"""Integration tolerances: direction cosines and m/s; the angles come out to ~1e-9″."""


def stable_element_dcm(
    theta_n_rad: float, theta_e_rad: float, heading_rad: float, psi_rad: float
) -> FloatArray:
    """Stable element → world rotation of the bench's loop states (``Rig.se_dcm``).

    C = R_x(θ_N) R_y(θ_E) R_z(heading + ψ): the level errors are rotations about the world
    north and east axes, the azimuth error a rotation about down after the nominal heading.

    Examples
    --------
    >>> c = stable_element_dcm(1e-4, -2e-4, 0.0, 0.3)
    >>> [round(v, 12) for v in stable_element_angles(c, 0.0)]
    [0.0001, -0.0002, 0.3]
    """
    return rot_x(theta_n_rad) @ rot_y(theta_e_rad) @ rot_z(heading_rad + psi_rad)


def stable_element_angles(dcm: FloatArray, heading_rad: float) -> tuple[float, float, float]:
    """(θ_N, θ_E, ψ) of a stable-element rotation (inverse of :func:`stable_element_dcm`).

    For C = R_x(a) R_y(b) R_z(c): C₀₂ = sin b, C₁₂ = −sin a cos b, C₂₂ = cos a cos b,
    C₀₁ = −cos b sin c, C₀₀ = cos b cos c.
    """
    theta_e = math.asin(max(-1.0, min(1.0, float(dcm[0, 2]))))
    theta_n = math.atan2(-float(dcm[1, 2]), float(dcm[2, 2]))
    yaw = math.atan2(-float(dcm[0, 1]), float(dcm[0, 0]))
    psi = (yaw - heading_rad + math.pi) % (2.0 * math.pi) - math.pi
    return theta_n, theta_e, psi


def needs_nonlinear(x_ns: FloatArray, x_ew: FloatArray, fraction: float = 1.0) -> bool:
    """Whether the loop states are beyond the small-angle model (see the thresholds).

    The linear loops of thesis IV–V replace sin ψ by ψ, cos ψ by 1 (but for the ψ² term of
    5.2) and drop the products of angles with Earth rate. From a rough alignment several
    degrees off these terms move the whole transient, and at 25° the platform ends an hour's
    alignment far from where the linear model would put it (DESIGN §3).

    Parameters
    ----------
    x_ns, x_ew : numpy.ndarray
        Loop states (v, θ_N) and (v, θ_E, ψ).
    fraction : float, optional
        Fraction of the thresholds to compare with (default 1).
    """
    return (
        abs(float(x_ew[2])) > fraction * NONLINEAR_AZIMUTH_RAD
        or abs(float(x_ns[1])) > fraction * NONLINEAR_TILT_RAD
        or abs(float(x_ew[1])) > fraction * NONLINEAR_TILT_RAD
    )


def nonlinear_derivative(
    ns_model: LoopModel,
    ew_model: LoopModel,
    latitude_deg: float,
    errors: GyroErrors,
    heading_rad: float,
    gains: LoopGains,
) -> Callable[[float, FloatArray], FloatArray]:
    """Right-hand side of the bench loops with finite angles and full Earth-rate projections.

    The nonlinear model of :mod:`app.physics.response` (:func:`app.physics.response.
    nonlinear_derivative`), generalised to what the bench needs: each gyro with its own
    input-axis misalignments (the rows of U, :func:`app.physics.response.gyro_input_axes`),
    any mode's loop gains (read from the linear models' state matrices: align, navigate or a
    loop opened by S1) and the nominal heading of the east-gyro slew. State
    y = (C row-major [9], v_ns, v_ew) with C = :func:`stable_element_dcm`:

    * the computer commands Earth rate for the *set* latitude φ + δφ along the nominal axes,
      plus the loop signals (K_R v / R about north and east, K_R K_N v / (R cos(φ + δφ))
      about down, signs of the linear models), resolved into the platform's nominal axes;
    * the gyros precess the platform at ω_IP = U⁻¹(c + ε); relative to the local-level frame
      it turns at ω_LP = ω_IP − Cᵀ Ω_L and Ċ = C [ω_LP ×];
    * the accelerometers read Cᵀ(0, 0, −g) + bias along the platform's axes; each loop
      integrates the component along its nominal world axis (east for N/S, north for E/W)
      with its damping −K_b v.

    With the design gains at heading 0 and shared misalignments this is exactly the physics
    model (``tests/sim/test_dynamics.py``); linearised it is the loops of thesis 4.1–4.6 plus
    the Ω × angle cross-couplings the thesis drops.

    Parameters
    ----------
    ns_model, ew_model : LoopModel
        The linear models of the mode (their gains are used; the gravity and Ω cos φ entries
        are replaced by the exact geometry).
    latitude_deg : float
        True latitude, degrees.
    errors : GyroErrors
        Error sources now.
    heading_rad : float
        Nominal heading of the platform's north axis, rad.
    gains : LoopGains
        Supplies the Earth model.

    Returns
    -------
    callable
        f(t, y) → ẏ.
    """
    phi = check_latitude_deg(latitude_deg)
    earth = gains.earth
    g = earth.gravity_m_s2
    om = earth.earth_rate_rad_s
    phi_set = phi + errors.latitude_error_rad
    omega_l = om * np.array([math.cos(phi), 0.0, -math.sin(phi)])
    omega_set = om * np.array([math.cos(phi_set), 0.0, -math.sin(phi_set)])
    src = errors.per_gyro_sources(0.0)
    u_inv = np.linalg.inv(np.vstack([gyro_input_axes(s)[i] for i, s in enumerate(src)]))
    nominal = rot_z(heading_rad)
    # Loop signals about the nominal world axes per unit v: (north ← v_ns, east/down ← v_ew).
    k_n = float(ns_model.a[1, 0])
    k_e = float(ew_model.a[1, 0])
    # The computer divides by cos φ of the latitude it was set to (the linear models, written
    # for the true latitude, carry cos φ).
    k_az = float(ew_model.a[2, 0]) * math.cos(phi) / math.cos(phi_set)
    damp_ns = float(ns_model.a[0, 0])
    damp_ew = float(ew_model.a[0, 0])
    # Constant parts: U⁻¹ (nominalᵀ Ω_set + ε), and the loop signals' columns.
    w_const = u_inv @ (nominal.T @ omega_set + np.asarray(errors.gyro_drift_rad_s))
    w_vns = u_inv @ (nominal.T @ np.array([k_n, 0.0, 0.0]))
    w_vew = u_inv @ (nominal.T @ np.array([0.0, k_e, k_az]))
    # Plain floats: the right-hand side is called some ten thousand times per simulated hour,
    # and numpy's per-call overhead on 3-vectors would dominate.
    kx, ky, kz = (float(v) for v in w_const)
    nx, ny, nz = (float(v) for v in w_vns)
    ex, ey, ez = (float(v) for v in w_vew)
    bx, by, bz = (float(v) for v in errors.accel_bias_m_s2)
    e0, e1, e2 = (float(v) for v in nominal[1])  # world east component of a platform vector
    n0, n1, n2 = (float(v) for v in nominal[0])  # world north component
    ox, oy, oz = (float(v) for v in omega_l)

    def rhs(t: float, y: FloatArray) -> FloatArray:
        c00, c01, c02, c10, c11, c12, c20, c21, c22, v_ns, v_ew = y.tolist()
        # ω_LP = U⁻¹(c + ε) − Cᵀ Ω_L, in platform axes
        wx = kx + nx * v_ns + ex * v_ew - (c00 * ox + c10 * oy + c20 * oz)
        wy = ky + ny * v_ns + ey * v_ew - (c01 * ox + c11 * oy + c21 * oz)
        wz = kz + nz * v_ns + ez * v_ew - (c02 * ox + c12 * oy + c22 * oz)
        # specific force along the platform axes, Cᵀ(0, 0, −g) + bias
        fx = -g * c20 + bx
        fy = -g * c21 + by
        fz = -g * c22 + bz
        return np.array(
            [
                c01 * wz - c02 * wy,
                c02 * wx - c00 * wz,
                c00 * wy - c01 * wx,
                c11 * wz - c12 * wy,
                c12 * wx - c10 * wz,
                c10 * wy - c11 * wx,
                c21 * wz - c22 * wy,
                c22 * wx - c20 * wz,
                c20 * wy - c21 * wx,
                e0 * fx + e1 * fy + e2 * fz + damp_ns * v_ns,
                n0 * fx + n1 * fy + n2 * fz + damp_ew * v_ew,
            ]
        )

    return rhs


def _to_y(x_ns: FloatArray, x_ew: FloatArray, heading_rad: float) -> FloatArray:
    c = stable_element_dcm(float(x_ns[1]), float(x_ew[1]), heading_rad, float(x_ew[2]))
    return np.concatenate([c.ravel(), [float(x_ns[0]), float(x_ew[0])]])


def _from_y(y: FloatArray, heading_rad: float) -> tuple[FloatArray, FloatArray]:
    theta_n, theta_e, psi = stable_element_angles(y[:9].reshape(3, 3), heading_rad)
    return np.array([float(y[9]), theta_n]), np.array([float(y[10]), theta_e, psi])


def _integrate(
    ns_model: LoopModel,
    ew_model: LoopModel,
    latitude_deg: float,
    errors: GyroErrors,
    heading_rad: float,
    gains: LoopGains,
    y0: FloatArray,
    end_s: float,
    t_eval: FloatArray | None = None,
) -> FloatArray:
    """``solve_ivp`` of :func:`nonlinear_derivative` from y0 over [0, end_s]: the solution's y.

    The one integrator set-up (DOP853, rtol 1e-9, atol 1e-12) of :func:`nonlinear_evolve`
    (the end point only, ``t_eval`` None) and :func:`nonlinear_trajectory` (at ``t_eval``).
    """
    rhs = nonlinear_derivative(ns_model, ew_model, latitude_deg, errors, heading_rad, gains)
    sol = solve_ivp(rhs, (0.0, end_s), y0, method=_METHOD, t_eval=t_eval, rtol=_RTOL, atol=_ATOL)
    if not sol.success:  # pragma: no cover - defensive
        raise RuntimeError(f"nonlinear loop integration failed: {sol.message}")
    return np.asarray(sol.y, dtype=np.float64)


def nonlinear_evolve(
    ns_model: LoopModel,
    ew_model: LoopModel,
    latitude_deg: float,
    errors: GyroErrors,
    heading_rad: float,
    gains: LoopGains,
    x_ns0: FloatArray,
    x_ew0: FloatArray,
    duration_s: float,
) -> tuple[FloatArray, FloatArray]:
    """Loop states after ``duration_s`` of the nonlinear loops (:func:`nonlinear_derivative`).

    ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-9): deterministic for the same inputs, so
    a replay reproduces it exactly. The bench decides per stretch of constant inputs which
    model applies (:func:`needs_nonlinear` at the stretch's start), so the linear stretches
    keep the step lengths whose transitions :func:`discretize` has cached.

    Returns
    -------
    tuple of numpy.ndarray
        (x_ns, x_ew) after ``duration_s``.
    """
    x_ns0 = np.asarray(x_ns0, dtype=np.float64)
    x_ew0 = np.asarray(x_ew0, dtype=np.float64)
    if duration_s <= 0.0:
        return x_ns0.copy(), x_ew0.copy()
    y0 = _to_y(x_ns0, x_ew0, heading_rad)
    ys = _integrate(
        ns_model, ew_model, latitude_deg, errors, heading_rad, gains, y0, float(duration_s)
    )
    return _from_y(ys[:, -1], heading_rad)


def nonlinear_trajectory(
    ns_model: LoopModel,
    ew_model: LoopModel,
    latitude_deg: float,
    errors: GyroErrors,
    heading_rad: float,
    gains: LoopGains,
    x_ns0: FloatArray,
    x_ew0: FloatArray,
    sample_interval_s: float,
    n_samples: int,
) -> tuple[FloatArray, FloatArray]:
    """States at t = 0, Δt, …, (n − 1)Δt of the nonlinear loops (cf. :func:`trajectory`).

    Returns
    -------
    tuple of numpy.ndarray
        Shapes (n_samples, 2) and (n_samples, 3).
    """
    t = np.arange(n_samples, dtype=np.float64) * float(sample_interval_s)
    y0 = _to_y(x_ns0, x_ew0, heading_rad)
    if n_samples == 1:
        ys = y0[:, None]
    else:
        ys = _integrate(
            ns_model, ew_model, latitude_deg, errors, heading_rad, gains, y0, float(t[-1]), t
        )
    xs_ns = np.empty((n_samples, 2))
    xs_ew = np.empty((n_samples, 3))
    for k in range(n_samples):
        xs_ns[k], xs_ew[k] = _from_y(ys[:, k], heading_rad)
    return xs_ns, xs_ew
