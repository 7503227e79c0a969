"""Platform error dynamics on the bench: a thin adapter over :mod:`app.physics`.

The bench keeps the stable element's small errors in the local-level frame (conventions of
:mod:`app.physics.loops`): N/S loop states x_ns = (v, θ_N), E/W + gyrocompass states
x_ew = (v, θ_E, ψ), with ψ measured from the *nominal* heading (0°, or 90° after the slew of
the east-gyro test). States evolve exactly under constant inputs (matrix exponential of the physics state-space
models, no fixed-step integration; :func:`discretize` caches the transition per model and
step, and ``tests/sim/test_dynamics.py`` checks it against
:func:`app.physics.response.alignment_response`). Which state matrix applies depends on the mode:

``align``
    the physics models themselves, :func:`app.physics.loops.north_south_level_model` and
    :func:`app.physics.loops.east_west_gyrocompass_model` (thesis Figs 10–13, 4.4–4.6);
``navigate``
    *adapter*: the same loops with the alignment gains removed — the undamped Schuler loops
    of thesis Fig 8 / eq 4.1 (K_R = 1, K_b = 0) and no gyrocompass input (K_N = 0). The
    physics :class:`~app.physics.loops.LoopGains` rejects zero gains, so these matrices are
    built here as :class:`~app.physics.loops.LoopModel` values;
gyro bias (switch S1, thesis Fig 16)
    *adapter*: the loop under test opened: the accelerometer signal no longer torques the gyro.

Time-varying gyro drift (the short-term drift process of :mod:`app.sim.platform`) enters as
piecewise-constant inputs: :func:`evolve_piecewise` is the exact solution for inputs held
constant over equal sub-steps (each the process's exact average over its sub-step), with
the sum Σ Φ^{k−1−i} Γ u_i taken from a cached stack of Φ^j Γ; :func:`drift_input_maps` says
how each gyro's drift enters each loop's inputs at the nominal heading.

Constant inputs are the accelerometer biases and the gyro drifts plus the Earth-rate errors
of thesis 5.1–5.10, evaluated by :func:`app.physics.loops.earth_rate_errors` once per gyro
(each gyro has its own input-axis misalignments; the physics sources share λ_a, λ_n, λ_e
between gyro pairs). After the 90° slew the physics expressions, written for a platform
pointing north, do not apply; :func:`slewed_rate_errors` then evaluates the same Earth-rate
geometry exactly (ω_LP = U⁻¹c − Cᵀ Ω_L, as in :mod:`app.physics.response`'s nonlinear model)
and removes the first-order ψ term already in the state matrix. For a platform pointing north
it reproduces :func:`~app.physics.loops.earth_rate_errors` (``tests/sim/test_dynamics.py``).

Examples
--------
>>> from app.physics.earth import earth_model
>>> from app.physics.loops import design_loop_gains
>>> m = LoopMatrices.build(40.0, design_loop_gains(earth_model()))
>>> m.navigate_ns.a.tolist()[0]
[0.0, -9.80665]
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from app.physics.loops import (
    EAST_WEST_INPUTS,
    EAST_WEST_STATES,
    NORTH_SOUTH_INPUTS,
    NORTH_SOUTH_STATES,
    ErrorSources,
    LoopGains,
    LoopModel,
    check_latitude_deg,
    earth_rate_errors,
    east_west_gyrocompass_model,
    north_south_level_model,
)
from app.physics.response import gyro_input_axes, power_orbit
from app.physics.units import DEG_RAD
from app.sim.geometry import rot_x, rot_y, rot_z

__all__ = [
    "NONLINEAR_AZIMUTH_RAD",
    "NONLINEAR_TILT_RAD",
    "GyroErrors",
    "LoopMatrices",
    "discretize",
    "drift_input_maps",
    "evolve",
    "evolve_piecewise",
    "needs_nonlinear",
    "nonlinear_derivative",
    "nonlinear_evolve",
    "nonlinear_trajectory",
    "north_aligned_inputs",
    "slewed_rate_errors",
    "stable_element_angles",
    "stable_element_dcm",
    "trajectory",
    "trajectory_piecewise",
    "world_inputs",
]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class GyroErrors:
    """The error sources acting on the platform now, in platform axes (SI).

    Parameters
    ----------
    accel_bias_m_s2 : tuple of float
        Biases of the (north, east, vertical) accelerometers, m/s².
    gyro_drift_rad_s : tuple of float
        Drifts of the (north, east, azimuth) gyros, rad/s.
    gyro_misalignment_rad : tuple of tuple of float
        Per gyro input-axis misalignments, see :class:`app.sim.platform.PlatformUnit`.
    latitude_error_rad : float
        Set minus true latitude, rad.
    """

    accel_bias_m_s2: tuple[float, ...]
    gyro_drift_rad_s: tuple[float, ...]
    gyro_misalignment_rad: tuple[tuple[float, float], ...]
    latitude_error_rad: float

    def per_gyro_sources(
        self, azimuth_rad: float
    ) -> tuple[ErrorSources, ErrorSources, ErrorSources]:
        """Physics error sources carrying each gyro's own misalignments (north, east, azimuth).

        ``azimuth_rad`` (the current ψ) enters the north gyro's sources as ψ₀ of thesis 5.2.
        """
        (na, ne), (ea, en), (ae, an) = self.gyro_misalignment_rad
        dphi = self.latitude_error_rad
        return (
            ErrorSources(
                latitude_error_rad=dphi,
                lambda_a_rad=na,
                lambda_e_rad=ne,
                initial_azimuth_rad=azimuth_rad,
            ),
            ErrorSources(lambda_a_rad=ea, lambda_n_rad=en),
            ErrorSources(latitude_error_rad=dphi, lambda_e_rad=ae, lambda_n_rad=an),
        )


@dataclass(frozen=True, eq=False)
class LoopMatrices:
    """State-space models of every mode at one site (see the module docstring).

    Parameters
    ----------
    latitude_deg : float
        True site latitude, degrees.
    gains : LoopGains
        Alignment gains and Earth model.
    align_ns, align_ew : LoopModel
        Physics alignment models.
    navigate_ns, navigate_ew : LoopModel
        Schuler (navigate) loops.
    open_ns, open_ew : LoopModel
        Navigate with the N/S or E/W loop opened by switch S1 (gyro bias).
    """

    latitude_deg: float
    gains: LoopGains
    align_ns: LoopModel
    align_ew: LoopModel
    navigate_ns: LoopModel
    navigate_ew: LoopModel
    open_ns: LoopModel
    open_ew: LoopModel

    @classmethod
    def build(cls, latitude_deg: float, gains: LoopGains) -> LoopMatrices:
        """Build the models for a true latitude and the alignment gains."""
        phi = check_latitude_deg(latitude_deg)
        g = gains.earth.gravity_m_s2
        r = gains.earth.earth_radius_m
        om_c = gains.earth.earth_rate_rad_s * math.cos(phi)

        def ns(a: list[list[float]], name: str) -> LoopModel:
            return LoopModel(name, NORTH_SOUTH_STATES, NORTH_SOUTH_INPUTS, np.array(a), np.eye(2))

        def ew(a: list[list[float]], name: str) -> LoopModel:
            return LoopModel(name, EAST_WEST_STATES, EAST_WEST_INPUTS, np.array(a), np.eye(3))

        return cls(
            latitude_deg=latitude_deg,
            gains=gains,
            align_ns=north_south_level_model(gains),
            align_ew=east_west_gyrocompass_model(latitude_deg, gains),
            navigate_ns=ns([[0.0, -g], [1.0 / r, 0.0]], "north_south_navigate"),
            navigate_ew=ew(
                [[0.0, g, 0.0], [-1.0 / r, 0.0, om_c], [0.0, 0.0, 0.0]], "east_west_navigate"
            ),
            open_ns=ns([[0.0, -g], [0.0, 0.0]], "north_south_gyro_bias"),
            open_ew=ew([[0.0, g, 0.0], [0.0, 0.0, om_c], [0.0, 0.0, 0.0]], "east_west_gyro_bias"),
        )


def north_aligned_inputs(
    latitude_deg: float, errors: GyroErrors, azimuth_rad: float, gains: LoopGains
) -> tuple[FloatArray, FloatArray]:
    """Constant loop inputs for a platform pointing north (thesis Figs 12–13, 5.1–5.10).

    Parameters
    ----------
    latitude_deg : float
        True latitude, degrees.
    errors : GyroErrors
        Error sources now.
    azimuth_rad : float
        Current azimuth error ψ (enters 5.2).
    gains : LoopGains
        Supplies the Earth model.

    Returns
    -------
    tuple of numpy.ndarray
        u_ns = (A_BE, ε_N + δω_N), u_ew = (A_BN, ε_E + δω_E, ε_AZ + δω_AZ).
    """
    src_n, src_e, src_az = errors.per_gyro_sources(azimuth_rad)
    earth = gains.earth
    d_n = earth_rate_errors(latitude_deg, src_n, earth).north_rad_s
    d_e = earth_rate_errors(latitude_deg, src_e, earth).east_rad_s
    d_az = earth_rate_errors(latitude_deg, src_az, earth).azimuth_rad_s
    b_n, b_e, _ = errors.accel_bias_m_s2
    e_n, e_e, e_az = errors.gyro_drift_rad_s
    return (
        np.array([b_e, e_n + d_n]),
        np.array([b_n, e_e + d_e, e_az + d_az]),
    )


def slewed_rate_errors(
    latitude_deg: float,
    errors: GyroErrors,
    heading_rad: float,
    azimuth_rad: float,
    gains: LoopGains,
) -> FloatArray:
    """Earth-rate errors of a level platform at a nominal heading, along the nominal axes.

    The computer torques each gyro with the Earth rate expected along its nominal input axis
    at the *set* latitude; the platform, turned by ψ from its nominal heading and with
    misaligned gyro input axes U (:func:`app.physics.response.gyro_input_axes`), then turns
    relative to the local-level frame at ω_LP = U⁻¹ c − Cᵀ Ω_L (thesis 5.1–5.10 without the
    small-angle expansion). The components are taken along the platform's own axes (what its
    accelerometers sense, the + sign of 5.2 adopted by :mod:`app.physics.loops`) and laid out
    along the nominal world axes. The first-order ψ Ω cos φ term about east (5.1), which the
    loop state matrices carry, is removed.

    Parameters
    ----------
    latitude_deg : float
        True latitude, degrees.
    errors : GyroErrors
        Supplies the misalignments and the latitude error.
    heading_rad : float
        Nominal heading of the platform's north axis, rad (0 or π/2).
    azimuth_rad : float
        Azimuth error ψ, rad.
    gains : LoopGains
        Supplies Ω.

    Returns
    -------
    numpy.ndarray
        (δω_N, δω_E, δω_AZ) along the nominal world axes, rad/s.
    """
    phi = check_latitude_deg(latitude_deg)
    om = gains.earth.earth_rate_rad_s
    phi_set = phi + errors.latitude_error_rad
    omega_true = om * np.array([math.cos(phi), 0.0, -math.sin(phi)])
    omega_set = om * np.array([math.cos(phi_set), 0.0, -math.sin(phi_set)])
    src = errors.per_gyro_sources(0.0)
    u = np.vstack([gyro_input_axes(s)[i] for i, s in enumerate(src)])
    nominal = rot_z(heading_rad)
    c = rot_z(heading_rad + azimuth_rad)
    command = nominal.T @ omega_set
    w_lp = np.linalg.solve(u, command) - c.T @ omega_true
    # Platform-axis rates, laid out along the nominal axes: what each accelerometer senses.
    w_world = nominal @ w_lp
    w_world[1] -= om * math.cos(phi) * azimuth_rad
    return np.asarray(w_world, dtype=np.float64)


def world_inputs(
    latitude_deg: float,
    errors: GyroErrors,
    heading_rad: float,
    azimuth_rad: float,
    gains: LoopGains,
) -> tuple[FloatArray, FloatArray]:
    """Constant inputs of the world-frame loops for a nominal heading of 0 or 90°.

    Heading 0: :func:`north_aligned_inputs` (the physics). Heading 90° (after the slew of the
    east-gyro test, thesis VI.A.2.b): the platform's north axis points east and its east axis
    south, so the world N/S loop is driven by −ε_E and sensed by the north accelerometer, the
    world E/W loop by +ε_N and sensed by the (south-pointing) east accelerometer.

    Parameters
    ----------
    latitude_deg : float
        True latitude, degrees.
    errors : GyroErrors
        Error sources now.
    heading_rad : float
        Nominal heading, rad (0 or π/2).
    azimuth_rad : float
        Azimuth error ψ, rad.
    gains : LoopGains
        Supplies the Earth model.

    Returns
    -------
    tuple of numpy.ndarray
        u_ns, u_ew in the order of the physics models' inputs.
    """
    if abs(heading_rad) < 1e-12:
        return north_aligned_inputs(latitude_deg, errors, azimuth_rad, gains)
    d = slewed_rate_errors(latitude_deg, errors, heading_rad, azimuth_rad, gains)
    b_n, b_e, _ = errors.accel_bias_m_s2
    e_n, e_e, e_az = errors.gyro_drift_rad_s
    h = rot_z(heading_rad)
    drift_world = h @ np.array([e_n, e_e, e_az])
    # Accelerometer outputs in the sense of the physics loops: the N/S loop's sensor reads
    # −g θ_N + A along world east, the E/W loop's reads +g θ_E + A along world north.
    bias_world = h @ np.array([b_n, b_e, 0.0])
    return (
        np.array([bias_world[1], drift_world[0] + d[0]]),
        np.array([bias_world[0], drift_world[1] + d[1], drift_world[2] + d[2]]),
    )


_DISCRETE_CACHE: dict[tuple[bytes, bytes, float], tuple[FloatArray, FloatArray]] = {}
_CACHE_LIMIT = 4096


def discretize(model: LoopModel, duration_s: float) -> tuple[FloatArray, FloatArray]:
    """Exact discretisation of ẋ = A x + B u over ``duration_s``: x⁺ = Φ x + Γ u.

    Φ and Γ come from one matrix exponential of [[A, B], [0, 0]]·t (the same exact solution
    as :func:`app.physics.response.constant_input_response`, with the input kept symbolic
    so the pair can be cached per model and step: the bench's manual actions reuse a few
    fixed steps, and every LAPACK call saved matters when a 1000-event replay must take well
    under a second).

    Parameters
    ----------
    model : LoopModel
        The loop (its A and B).
    duration_s : float
        Step, s (> 0).

    Returns
    -------
    tuple of numpy.ndarray
        (Φ, Γ), shapes (n, n) and (n, m).
    """
    key = (model.a.tobytes(), model.b.tobytes(), float(duration_s))
    hit = _DISCRETE_CACHE.get(key)
    if hit is not None:
        return hit
    n, m = model.b.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n] = model.a
    big[:n, n:] = model.b
    e = np.asarray(expm(big * duration_s), dtype=np.float64)
    pair = (np.ascontiguousarray(e[:n, :n]), np.ascontiguousarray(e[:n, n:]))
    if len(_DISCRETE_CACHE) >= _CACHE_LIMIT:
        _DISCRETE_CACHE.clear()
    _DISCRETE_CACHE[key] = pair
    return pair


def evolve(model: LoopModel, x0: FloatArray, u: FloatArray, duration_s: float) -> FloatArray:
    """State after ``duration_s`` under constant inputs (exact: x = Φ x0 + Γ u).

    Parameters
    ----------
    model : LoopModel
        The loop.
    x0 : numpy.ndarray
        Initial state.
    u : numpy.ndarray
        Constant inputs.
    duration_s : float
        Time, s (≥ 0).

    Returns
    -------
    numpy.ndarray
        x(duration_s).
    """
    x0 = np.asarray(x0, dtype=np.float64)
    if duration_s <= 0.0:
        return x0.copy()
    phi, gamma = discretize(model, duration_s)
    return np.asarray(phi @ x0 + gamma @ np.asarray(u, dtype=np.float64), dtype=np.float64)


def trajectory(
    model: LoopModel, x0: FloatArray, u: FloatArray, sample_interval_s: float, n_samples: int
) -> FloatArray:
    """States at t = 0, Δt, …, (n − 1)Δt under constant inputs (exact).

    The cached one-step pair (Φ, Γ) of :func:`discretize`, with Γu appended as a column,
    propagated by the physics library's :func:`app.physics.response.power_orbit` (the one
    repeated-doubling propagation).

    Parameters
    ----------
    model : LoopModel
        The loop.
    x0 : numpy.ndarray
        Initial state.
    u : numpy.ndarray
        Constant inputs.
    sample_interval_s : float
        Δt, s (> 0).
    n_samples : int
        Number of samples (≥ 1).

    Returns
    -------
    numpy.ndarray
        Shape (n_samples, n); row k is x(kΔt).
    """
    phi, gamma = discretize(model, sample_interval_s)
    n = phi.shape[0]
    step = np.eye(n + 1)
    step[:n, :n] = phi
    step[:n, n] = gamma @ np.asarray(u, dtype=np.float64)
    z0 = np.append(np.asarray(x0, dtype=np.float64), 1.0)
    return power_orbit(step, z0, n_samples)[:, :n]


def drift_input_maps(heading_rad: float) -> tuple[FloatArray, FloatArray]:
    """How the gyros' drifts enter the loops' inputs at a nominal heading (0 or 90°).

    :func:`world_inputs` is affine in the drifts (ε_N, ε_E, ε_AZ): u_ns = u_ns(0) + L_ns ε,
    u_ew = u_ew(0) + L_ew ε. Heading 0: ε_N drives the N/S loop, ε_E and ε_AZ the E/W loop;
    heading 90°: the drifts laid out along the world axes by the heading rotation.

    Parameters
    ----------
    heading_rad : float
        Nominal heading, rad (0 or π/2).

    Returns
    -------
    tuple of numpy.ndarray
        (L_ns, shape (2, 3); L_ew, shape (3, 3)).

    Examples
    --------
    >>> l_ns, l_ew = drift_input_maps(0.0)
    >>> l_ns.tolist(), l_ew[1:].tolist()
    ([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    """
    h = np.eye(3) if abs(heading_rad) < 1e-12 else rot_z(heading_rad)
    l_ns = np.zeros((2, 3))
    l_ew = np.zeros((3, 3))
    l_ns[1] = h[0]
    l_ew[1] = h[1]
    l_ew[2] = h[2]
    return l_ns, l_ew


_STACK_CACHE: dict[tuple[bytes, bytes, float, int], tuple[FloatArray, FloatArray]] = {}


def _stack(model: LoopModel, step_s: float, k: int) -> tuple[FloatArray, FloatArray]:
    """(Φ^k, [Φ^{k−1}Γ, …, ΦΓ, Γ]) for k equal steps, cached per model, step and k."""
    key = (model.a.tobytes(), model.b.tobytes(), float(step_s), int(k))
    hit = _STACK_CACHE.get(key)
    if hit is not None:
        return hit
    phi, gamma = discretize(model, step_s)
    n, m = gamma.shape
    stack = np.empty((k, n, m))
    acc = gamma.copy()
    for j in range(k - 1, -1, -1):
        stack[j] = acc
        acc = phi @ acc
    power = np.linalg.matrix_power(phi, k)
    pair = (np.ascontiguousarray(power), stack)
    if len(_STACK_CACHE) >= _CACHE_LIMIT:
        _STACK_CACHE.clear()
    _STACK_CACHE[key] = pair
    return pair


def evolve_piecewise(
    model: LoopModel, x0: FloatArray, inputs: FloatArray, step_s: float
) -> FloatArray:
    """State after k equal sub-steps with the input held constant over each (exact).

    x_k = Φ^k x_0 + Σ_{i<k} Φ^{k−1−i} Γ u_i, Φ and Γ from :func:`discretize`.

    Parameters
    ----------
    model : LoopModel
        The loop.
    x0 : numpy.ndarray
        Initial state.
    inputs : numpy.ndarray
        Inputs u_i of the sub-steps, shape (k, m).
    step_s : float
        Sub-step, s (> 0).

    Returns
    -------
    numpy.ndarray
        x after k sub-steps.

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops import design_loop_gains
    >>> m = LoopMatrices.build(40.0, design_loop_gains(earth_model())).align_ns
    >>> u = np.array([[0.0, 1e-7]] * 4)
    >>> a = evolve_piecewise(m, np.zeros(2), u, 15.0)
    >>> bool(np.allclose(a, evolve(m, np.zeros(2), u[0], 60.0), rtol=1e-12, atol=0.0))
    True
    """
    u = np.asarray(inputs, dtype=np.float64)
    k = u.shape[0]
    power, stack = _stack(model, step_s, k)
    total = np.einsum("inm,im->n", stack, u)  # Σ_i (Φ^{k−1−i} Γ) u_i
    return np.asarray(power @ np.asarray(x0, dtype=np.float64) + total, dtype=np.float64)


_STEP_RESPONSE_CACHE: dict[tuple[bytes, bytes, float, int], FloatArray] = {}


def _step_response(model: LoopModel, sample_interval_s: float, n: int) -> FloatArray:
    """R(m) = Σ_{i<m} Φ^i Γ for m = 0 … n − 1 (unit-step responses), cached."""
    key = (model.a.tobytes(), model.b.tobytes(), float(sample_interval_s), int(n))
    hit = _STEP_RESPONSE_CACHE.get(key)
    if hit is not None:
        return hit
    phi, gamma = discretize(model, sample_interval_s)
    out = np.empty((n, *gamma.shape))
    out[0] = 0.0
    for m in range(1, n):
        out[m] = phi @ out[m - 1] + gamma
    if len(_STEP_RESPONSE_CACHE) >= _CACHE_LIMIT:
        _STEP_RESPONSE_CACHE.clear()
    _STEP_RESPONSE_CACHE[key] = out
    return out


def trajectory_piecewise(
    model: LoopModel,
    x0: FloatArray,
    u: FloatArray,
    block_inputs: FloatArray,
    block_starts: list[int],
    sample_interval_s: float,
    n_samples: int,
) -> FloatArray:
    """Samples under a base input plus extra inputs held constant over blocks of samples.

    Between samples j and j + 1 the input is u + d_b, b the block containing j (block b
    starts at sample ``block_starts[b]``, the first at 0). By superposition the samples are
    :func:`trajectory` under u plus Σ_b R(k − s_b)(d_b − d_{b−1}), R(m) = Σ_{i<m} Φ^i Γ the
    cached step response (exact for such inputs).

    Parameters
    ----------
    model : LoopModel
        The loop.
    x0 : numpy.ndarray
        Initial state.
    u : numpy.ndarray
        Base input.
    block_inputs : numpy.ndarray
        Extra input d_b of each block, shape (blocks, m).
    block_starts : list of int
        First sample of each block (increasing, the first 0).
    sample_interval_s : float
        Δt, s.
    n_samples : int
        Number of samples.

    Returns
    -------
    numpy.ndarray
        Shape (n_samples, n).

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops import design_loop_gains
    >>> m = LoopMatrices.build(40.0, design_loop_gains(earth_model())).open_ns
    >>> x = trajectory_piecewise(m, np.zeros(2), np.zeros(2), np.array([[0.0, 1.0], [0.0, 3.0]]),
    ...                          [0, 2], 1.0, 5)
    >>> [round(float(v), 9) for v in x[:, 1]]  # θ integrates the drift: 1 per step, then 3
    [0.0, 1.0, 2.0, 5.0, 8.0]
    """
    xs = trajectory(model, x0, u, sample_interval_s, n_samples).copy()
    resp = _step_response(model, sample_interval_s, n_samples)
    d = np.asarray(block_inputs, dtype=np.float64)
    prev = np.zeros(d.shape[1])
    for start, extra in zip(block_starts, d, strict=True):
        delta = extra - prev
        prev = extra
        if start < n_samples and np.any(delta):
            xs[start:] += resp[: n_samples - start] @ delta
    return xs


# -- finite angles: the nonlinear loops ---------------------------------------------------------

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
    rhs = nonlinear_derivative(ns_model, ew_model, latitude_deg, errors, heading_rad, gains)
    sol = solve_ivp(
        rhs,
        (0.0, float(duration_s)),
        _to_y(x_ns0, x_ew0, heading_rad),
        method=_METHOD,
        rtol=_RTOL,
        atol=_ATOL,
    )
    if not sol.success:  # pragma: no cover - defensive
        raise RuntimeError(f"nonlinear loop integration failed: {sol.message}")
    return _from_y(sol.y[:, -1], heading_rad)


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
        rhs = nonlinear_derivative(ns_model, ew_model, latitude_deg, errors, heading_rad, gains)
        sol = solve_ivp(
            rhs, (0.0, float(t[-1])), y0, method=_METHOD, t_eval=t, rtol=_RTOL, atol=_ATOL
        )
        if not sol.success:  # pragma: no cover - defensive
            raise RuntimeError(f"nonlinear loop integration failed: {sol.message}")
        ys = sol.y
    xs_ns = np.empty((n_samples, 2))
    xs_ew = np.empty((n_samples, 3))
    for k in range(n_samples):
        xs_ns[k], xs_ew[k] = _from_y(ys[:, k], heading_rad)
    return xs_ns, xs_ew
