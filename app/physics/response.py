"""Time responses of the self-alignment: exact linear solution and a nonlinear model.

Linear model (``model="linear"``)
    The state-space loops of :mod:`app.physics.loops` under their constant inputs, solved
    exactly on the sample grid, with no step-by-step integration: with the constant input
    appended as a state, z = (x, 1), ż = M z, the samples are z_k = Φ^k z_0 with
    Φ = expm(M·Δt). All Φ^k z_0 are built by log₂N vectorised doublings
    (Z[m:2m] = Φ^m Z[:m], Φ^(2m) = Φ^m Φ^m; :func:`power_orbit`, which the simulated bench
    uses too). This needs no eigendecomposition, which matters:
    the thesis design puts a double root in the level loops and a triple root in the
    gyrocompass loop (5.65–5.70), so A is defective. For the design gains the azimuth
    response to ψ₀ is ψ₀ e^(−αt)(1 + αt + α²t²/2), the inverse transform of thesis 4.6.

Nonlinear model (``model="nonlinear"``)
    Finite angles and the full Earth-rate projections: the platform attitude is a direction
    cosine matrix C (platform → local level NED) integrated with ``scipy.integrate.solve_ivp``:
    Ċ = C [ω_LP ×], ω_LP = U⁻¹(c + ε) − Cᵀ Ω_L, where U holds the (misaligned, λ) gyro input
    axes, c the gyro torquing commands (Earth rate for the *set* latitude φ + δφ plus the loop
    signals) and ε the drifts. Accelerometers read Cᵀ(0, 0, −g) + bias. The loop filters are
    those of the linear model. Reported angles are the Z-Y-X (ψ, θ_E, θ_N) Euler angles of C,
    which equal the linear model's small rotation angles to first order. Differences from the
    linear model come from sin/cos of finite angles, the cross-coupling terms Ω × φ the thesis
    drops, and the ψ₀² Earth-rate term of 5.2, which the thesis (and the linear model) keeps
    constant although it vanishes as gyrocompassing removes ψ.

Examples
--------
>>> from app.physics.earth import earth_model
>>> from app.physics.loops import ErrorSources, design_loop_gains
>>> gains = design_loop_gains(earth_model())
>>> r = alignment_response(40.0, ErrorSources.from_api_units(), gains, 3600.0, 60.0)
>>> float(r.time_s[0]), float(r.time_s[-1]), r.azimuth_arcmin.shape
(0.0, 3600.0, (61,))
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
import numpy.typing as npt
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from app.physics.earth import EarthModel
from app.physics.loops import (
    ErrorSources,
    LoopGains,
    check_latitude_deg,
    east_west_gyrocompass_model,
    initial_states,
    loop_inputs,
    north_south_level_model,
)
from app.physics.units import ARCMIN_RAD, ARCSEC_RAD, DEG_RAD

__all__ = [
    "MAX_RESPONSE_SAMPLES",
    "AlignmentResponse",
    "EndState",
    "RoughAlignmentComparison",
    "alignment_response",
    "compare_rough_alignment",
    "constant_input_response",
    "gyro_input_axes",
    "nonlinear_derivative",
    "power_orbit",
    "sample_count",
    "time_grid",
]

FloatArray = npt.NDArray[np.float64]

MAX_RESPONSE_SAMPLES: int = 200_000
"""Most samples one response may have (API.md: 422 beyond)."""

ResponseModel = Literal["linear", "nonlinear"]


@dataclass(frozen=True, eq=False)
class AlignmentResponse:
    """Platform alignment errors against time during self-alignment.

    Parameters
    ----------
    time_s : numpy.ndarray
        Sample times, s; first 0, last ``duration_s``.
    level_north_south_arcsec : numpy.ndarray
        Tilt about the north/south axis θ_N, arc seconds.
    level_east_west_arcsec : numpy.ndarray
        Tilt about the east/west axis θ_E, arc seconds.
    azimuth_arcmin : numpy.ndarray
        Azimuth error ψ, arc minutes.
    model : str
        ``"linear"`` or ``"nonlinear"``.

    Examples
    --------
    >>> r = AlignmentResponse(np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), "linear")
    >>> r.model
    'linear'
    """

    time_s: FloatArray = field(repr=False)
    level_north_south_arcsec: FloatArray = field(repr=False)
    level_east_west_arcsec: FloatArray = field(repr=False)
    azimuth_arcmin: FloatArray = field(repr=False)
    model: str = "linear"


def _check_positive(value: float, name: str) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite positive number, got {value!r}")


def _grid_shape(duration_s: float, sample_interval_s: float) -> tuple[int, bool]:
    """Number of uniform samples (0..k·Δt) and whether ``duration_s`` must be appended."""
    _check_positive(duration_s, "duration_s")
    _check_positive(sample_interval_s, "sample_interval_s")
    if sample_interval_s > duration_s:
        raise ValueError(
            f"sample_interval_s ({sample_interval_s:g}) must not exceed duration_s ({duration_s:g})"
        )
    ratio = duration_s / sample_interval_s
    k = math.floor(ratio + 1e-9)
    extra = ratio - k > 1e-9  # remainder as a fraction of one interval
    n = k + 1 + int(extra)
    if n > MAX_RESPONSE_SAMPLES:
        raise ValueError(
            f"duration_s / sample_interval_s gives {n} samples; at most "
            f"{MAX_RESPONSE_SAMPLES} are allowed (increase sample_interval_s)"
        )
    return k + 1, extra


def sample_count(duration_s: float, sample_interval_s: float) -> int:
    """Number of samples :func:`time_grid` makes (without its sample limit).

    Parameters
    ----------
    duration_s : float
        Length of the run, s (> 0).
    sample_interval_s : float
        Sample spacing, s (> 0).

    Returns
    -------
    int
        Samples from t = 0 to ``duration_s`` inclusive.

    Examples
    --------
    >>> sample_count(10.0, 3.0)
    5
    """
    ratio = duration_s / sample_interval_s
    if not math.isfinite(ratio):
        return MAX_RESPONSE_SAMPLES + 1
    k = math.floor(ratio + 1e-9)
    return k + 1 + int(ratio - k > 1e-9)


def time_grid(duration_s: float, sample_interval_s: float) -> FloatArray:
    """Sample times 0, Δt, 2Δt, … and ``duration_s`` as the last sample.

    Parameters
    ----------
    duration_s : float
        Length of the run, s (> 0).
    sample_interval_s : float
        Δt, s (0 < Δt ≤ ``duration_s``); when ``duration_s`` is not a multiple of Δt the last
        interval is shorter.

    Returns
    -------
    numpy.ndarray
        The times, at most :data:`MAX_RESPONSE_SAMPLES` of them.

    Raises
    ------
    ValueError
        For non-positive values or too many samples.

    Examples
    --------
    >>> time_grid(10.0, 4.0).tolist()
    [0.0, 4.0, 8.0, 10.0]
    """
    n_uniform, extra = _grid_shape(duration_s, sample_interval_s)
    t = np.arange(n_uniform, dtype=np.float64) * sample_interval_s
    if extra:
        t = np.append(t, float(duration_s))
    else:
        t[-1] = float(duration_s)
    return t


def power_orbit(phi: FloatArray, z0: FloatArray, n_samples: int) -> FloatArray:
    """The orbit z_k = Φ^k z_0, k = 0 … n − 1, by vectorised doubling (log₂ n products).

    Z[m:2m] = Φ^m Z[:m], then Φ^(2m) = Φ^m Φ^m: the exact samples of a linear system whose
    one-step transition is Φ (with a constant input appended as a state, z = (x, 1), the
    samples of ẋ = A x + b, thesis IV–V). This is the one propagation behind the physics time
    responses and the simulated bench's strip charts (:func:`app.sim.dynamics.trajectory`).

    Parameters
    ----------
    phi : numpy.ndarray
        One-step transition matrix Φ, shape (d, d).
    z0 : numpy.ndarray
        Initial vector, shape (d,).
    n_samples : int
        Number of samples (≥ 1).

    Returns
    -------
    numpy.ndarray
        Shape (n_samples, d); row k is Φ^k z_0 (a transposed view of a state-major array, so
        each doubling is one (d × d)·(d × k) product written straight into the output).

    Examples
    --------
    >>> power_orbit(np.array([[2.0]]), np.array([1.0]), 4)[:, 0].tolist()
    [1.0, 2.0, 4.0, 8.0]
    """
    if n_samples < 1:
        raise ValueError(f"n_samples must be at least 1, got {n_samples!r}")
    out = np.empty((z0.shape[0], n_samples), dtype=np.float64)
    out[:, 0] = z0
    m = 1
    p = np.ascontiguousarray(phi, dtype=np.float64)
    while m < n_samples:
        k = min(m, n_samples - m)
        np.matmul(p, out[:, :k], out=out[:, m : m + k])
        m += k
        if m < n_samples:
            p = p @ p
    return out.T


def constant_input_response(
    a: FloatArray,
    bu: FloatArray,
    x0: FloatArray,
    sample_interval_s: float,
    n_samples: int,
) -> FloatArray:
    """Exact samples of ẋ = A x + b (b constant) on a uniform grid.

    Parameters
    ----------
    a : numpy.ndarray
        State matrix, shape (n, n); may be defective (repeated roots).
    bu : numpy.ndarray
        Constant forcing B u, shape (n,).
    x0 : numpy.ndarray
        Initial state, shape (n,).
    sample_interval_s : float
        Δt, s.
    n_samples : int
        Number of samples (t = 0 … (n_samples − 1)Δt).

    Returns
    -------
    numpy.ndarray
        States, shape (n_samples, n); row k is x(kΔt).

    Examples
    --------
    >>> x = constant_input_response(np.array([[-1.0]]), np.array([1.0]), np.array([0.0]), 1.0, 3)
    >>> np.round(x[:, 0], 6).tolist()  # 1 − e^(−t)
    [0.0, 0.632121, 0.864665]
    """
    n = a.shape[0]
    m = np.zeros((n + 1, n + 1), dtype=np.float64)
    m[:n, :n] = a
    m[:n, n] = bu
    phi = np.asarray(expm(m * sample_interval_s), dtype=np.float64)
    z0 = np.append(np.asarray(x0, dtype=np.float64), 1.0)
    return power_orbit(phi, z0, n_samples)[:, :n]


def _linear_states(
    a: FloatArray, bu: FloatArray, x0: FloatArray, duration_s: float, dt: float
) -> FloatArray:
    n_uniform, extra = _grid_shape(duration_s, dt)
    x = constant_input_response(a, bu, x0, dt, n_uniform)
    if extra:
        rest = duration_s - (n_uniform - 1) * dt
        n = a.shape[0]
        m = np.zeros((n + 1, n + 1), dtype=np.float64)
        m[:n, :n] = a
        m[:n, n] = bu
        last = expm(m * rest) @ np.append(x[-1], 1.0)
        x = np.vstack([x, last[:n]])
    return x


# --------------------------------------------------------------------------------------------
# Nonlinear model
# --------------------------------------------------------------------------------------------


def _rot_x(a: float) -> FloatArray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(a: float) -> FloatArray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(a: float) -> FloatArray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def gyro_input_axes(sources: ErrorSources) -> FloatArray:
    """Gyro input axes in platform coordinates, as the rows of U (thesis 5.5–5.10).

    The north gyro axis is turned by λ_a about down and −λ_e about east, the east gyro axis by
    λ_a about down and −λ_n about north, the azimuth gyro axis by −λ_e about east and −λ_n
    about north (senses chosen so the first-order Earth-rate errors are those printed in
    5.5, 5.6, 5.8, 5.9; see :mod:`app.physics.loops`).

    Parameters
    ----------
    sources : ErrorSources
        Supplies λ_a, λ_n, λ_e.

    Returns
    -------
    numpy.ndarray
        U, shape (3, 3), rows (north, east, azimuth) unit input axes.

    Examples
    --------
    >>> gyro_input_axes(ErrorSources()).tolist()
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    """
    la, ln, le = sources.lambda_a_rad, sources.lambda_n_rad, sources.lambda_e_rad
    u_n = _rot_z(la) @ _rot_y(-le) @ np.array([1.0, 0.0, 0.0])
    u_e = _rot_z(la) @ _rot_x(-ln) @ np.array([0.0, 1.0, 0.0])
    u_d = _rot_y(-le) @ _rot_x(-ln) @ np.array([0.0, 0.0, 1.0])
    return np.vstack([u_n, u_e, u_d])


def _initial_dcm(sources: ErrorSources) -> FloatArray:
    return (
        _rot_z(sources.initial_azimuth_rad)
        @ _rot_y(sources.initial_tilt_east_west_rad)
        @ _rot_x(sources.initial_tilt_north_south_rad)
    )


def nonlinear_derivative(
    latitude_deg: float, sources: ErrorSources, gains: LoopGains
) -> Callable[[float, FloatArray], FloatArray]:
    """Right-hand side of the nonlinear alignment model, for ``solve_ivp``.

    State y = (C row-major [9], v_ns [m/s], v_ew [m/s]) with C the platform → NED direction
    cosine matrix; see the module docstring for the equations.

    Parameters
    ----------
    latitude_deg : float
        True site latitude, degrees (|φ| ≤ 85); Earth rate is compensated for
        ``latitude_deg`` + δφ.
    sources : ErrorSources
        Biases, drifts, latitude error and gyro misalignments (initial values are not used).
    gains : LoopGains
        Loop gains and Earth model.

    Returns
    -------
    callable
        f(t, y) → ẏ.

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops import design_loop_gains
    >>> f = nonlinear_derivative(40.0, ErrorSources(), design_loop_gains(earth_model()))
    >>> y0 = np.concatenate([np.eye(3).ravel(), [0.0, 0.0]])
    >>> float(np.max(np.abs(f(0.0, y0)))) < 1e-18
    True
    """
    phi = check_latitude_deg(latitude_deg)
    earth: EarthModel = gains.earth
    g = earth.gravity_m_s2
    r = earth.earth_radius_m
    om = earth.earth_rate_rad_s
    phi_set = phi + sources.latitude_error_rad
    omega_l = om * np.array([math.cos(phi), 0.0, -math.sin(phi)])
    comp = om * np.array([math.cos(phi_set), 0.0, -math.sin(phi_set)]) + np.array(
        [
            sources.gyro_drift_north_rad_s,
            sources.gyro_drift_east_rad_s,
            sources.gyro_drift_azimuth_rad_s,
        ]
    )
    u_inv = np.linalg.inv(gyro_input_axes(sources))
    k_n_gain = gains.k_rn / r
    k_e_gain = gains.k_re / r
    k_az_gain = gains.k_re * gains.k_n / (r * math.cos(phi_set))
    k_bn, k_be = gains.k_bn, gains.k_be
    bias_n, bias_e = sources.accel_bias_north_m_s2, sources.accel_bias_east_m_s2
    ox, oy, oz = (float(v) for v in omega_l)

    def rhs(t: float, y: FloatArray) -> FloatArray:
        c = y[:9].reshape(3, 3)
        v_ns = y[9]
        v_ew = y[10]
        cmd = comp + np.array([k_n_gain * v_ns, -k_e_gain * v_ew, -k_az_gain * v_ew])
        w_ip = u_inv @ cmd
        # Earth rate in platform axes: Cᵀ Ω_L.
        w_ie = c[0] * ox + c[1] * oy + c[2] * oz
        wx, wy, wz = w_ip - w_ie
        dc = np.empty((3, 3))
        dc[:, 0] = c[:, 1] * wz - c[:, 2] * wy
        dc[:, 1] = c[:, 2] * wx - c[:, 0] * wz
        dc[:, 2] = c[:, 0] * wy - c[:, 1] * wx
        a_north = -g * c[2, 0] + bias_n
        a_east = -g * c[2, 1] + bias_e
        out = np.empty(11)
        out[:9] = dc.ravel()
        out[9] = a_east - k_bn * v_ns
        out[10] = a_north - k_be * v_ew
        return out

    return rhs


def _nonlinear_states(
    latitude_deg: float,
    sources: ErrorSources,
    gains: LoopGains,
    time_s: FloatArray,
    rtol: float,
    atol: float,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    rhs = nonlinear_derivative(latitude_deg, sources, gains)
    y0 = np.concatenate([_initial_dcm(sources).ravel(), [0.0, 0.0]])
    sol = solve_ivp(
        rhs,
        (0.0, float(time_s[-1])),
        y0,
        method="DOP853",
        t_eval=time_s,
        rtol=rtol,
        atol=atol,
    )
    if not sol.success:  # pragma: no cover - defensive
        raise RuntimeError(f"nonlinear alignment integration failed: {sol.message}")
    c = sol.y[:9]
    # C rows: c[0..2] = C[0,:], c[3..5] = C[1,:], c[6..8] = C[2,:].
    theta_e = np.arcsin(np.clip(-c[6], -1.0, 1.0))
    theta_n = np.arctan2(c[7], c[8])
    psi = np.arctan2(c[3], c[0])
    return theta_n, theta_e, psi


def alignment_response(
    latitude_deg: float,
    sources: ErrorSources,
    gains: LoopGains,
    duration_s: float = 7200.0,
    sample_interval_s: float = 1.0,
    model: ResponseModel = "linear",
    *,
    rtol: float = 1e-10,
    atol: float = 1e-13,
) -> AlignmentResponse:
    """Time response of the level and azimuth errors during self-alignment.

    Parameters
    ----------
    latitude_deg : float
        True site latitude, degrees; |latitude_deg| ≤ 85.
    sources : ErrorSources
        Error sources, including the initial tilts and azimuth (thesis V.A).
    gains : LoopGains
        Loop gains and Earth model (5.65–5.70).
    duration_s : float, optional
        Length of the run, s (default 7200).
    sample_interval_s : float, optional
        Sample spacing, s (default 1); at most :data:`MAX_RESPONSE_SAMPLES` samples.
    model : {"linear", "nonlinear"}, optional
        ``"linear"``: exact solution of the thesis's small-angle loops. ``"nonlinear"``: finite
        angles and full Earth-rate projections integrated with ``solve_ivp``.
    rtol : float, optional
        Relative tolerance of the nonlinear integration.
    atol : float, optional
        Absolute tolerance of the nonlinear integration (states are direction cosines and
        m/s).

    Returns
    -------
    AlignmentResponse
        Arrays of equal length; first sample t = 0, last t = ``duration_s``.

    Raises
    ------
    ValueError
        For a latitude beyond ±85°, non-positive times, too many samples or an unknown model.

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops import ErrorSources, design_loop_gains
    >>> gains = design_loop_gains(earth_model())
    >>> r = alignment_response(40.0, ErrorSources(initial_azimuth_rad=1e-3), gains, 900.0, 900.0)
    >>> round(float(r.azimuth_arcmin[-1] / r.azimuth_arcmin[0]), 6)  # e^(−1)(1 + 1 + 1/2)
    0.919699
    """
    check_latitude_deg(latitude_deg)
    time_s = time_grid(duration_s, sample_interval_s)
    if model == "linear":
        ns_model = north_south_level_model(gains)
        ew_model = east_west_gyrocompass_model(latitude_deg, gains)
        u = loop_inputs(latitude_deg, sources, gains.earth)
        x0_ns, x0_ew = initial_states(sources)
        x_ns = _linear_states(
            ns_model.a, ns_model.b @ u.north_south, x0_ns, duration_s, sample_interval_s
        )
        x_ew = _linear_states(
            ew_model.a, ew_model.b @ u.east_west, x0_ew, duration_s, sample_interval_s
        )
        theta_n, theta_e, psi = x_ns[:, 1], x_ew[:, 1], x_ew[:, 2]
    elif model == "nonlinear":
        theta_n, theta_e, psi = _nonlinear_states(latitude_deg, sources, gains, time_s, rtol, atol)
    else:
        raise ValueError(f"model must be 'linear' or 'nonlinear', got {model!r}")
    return AlignmentResponse(
        time_s=time_s,
        level_north_south_arcsec=np.ascontiguousarray(theta_n) / ARCSEC_RAD,
        level_east_west_arcsec=np.ascontiguousarray(theta_e) / ARCSEC_RAD,
        azimuth_arcmin=np.ascontiguousarray(psi) / ARCMIN_RAD,
        model=model,
    )


@dataclass(frozen=True)
class EndState:
    """Alignment errors at the end of a run.

    Parameters
    ----------
    level_north_south_arcsec : float
        θ_N, arc seconds.
    level_east_west_arcsec : float
        θ_E, arc seconds.
    azimuth_arcmin : float
        ψ, arc minutes.

    Examples
    --------
    >>> EndState(2.0, 3.0, 6.0).azimuth_arcmin
    6.0
    """

    level_north_south_arcsec: float
    level_east_west_arcsec: float
    azimuth_arcmin: float

    @classmethod
    def of(cls, response: AlignmentResponse) -> EndState:
        """The last sample of a response."""
        return cls(
            float(response.level_north_south_arcsec[-1]),
            float(response.level_east_west_arcsec[-1]),
            float(response.azimuth_arcmin[-1]),
        )


@dataclass(frozen=True)
class RoughAlignmentComparison:
    """How far the nonlinear model departs from the linear one for one rough alignment.

    Parameters
    ----------
    initial_azimuth_deg : float
        Initial azimuth error ψ₀, degrees.
    linear_final : EndState
        End state of the linear model.
    nonlinear_final : EndState
        End state of the nonlinear model.
    final_difference : EndState
        Nonlinear − linear end state.
    max_azimuth_difference_arcmin : float
        Largest |nonlinear − linear| ψ over the run, arc minutes.
    max_level_north_south_difference_arcsec : float
        Largest |nonlinear − linear| θ_N over the run, arc seconds.
    max_level_east_west_difference_arcsec : float
        Largest |nonlinear − linear| θ_E over the run, arc seconds.
    settling_time_linear_s : float or None
        First time after which the linear ψ stays within the tolerance of its end value
        (None: not settled before the last sample).
    settling_time_nonlinear_s : float or None
        The same for the nonlinear ψ.
    settle_tolerance_arcmin : float, optional
        The tolerance of the settling times, arc minutes; also the largest ψ difference for
        which the small-angle model is said to hold (default 1′).

    Examples
    --------
    >>> z = EndState(0.0, 0.0, 0.0)
    >>> RoughAlignmentComparison(1.0, z, z, z, 0.0, 0.0, 0.0, 1.0, 1.0).initial_azimuth_deg
    1.0
    """

    initial_azimuth_deg: float
    linear_final: EndState
    nonlinear_final: EndState
    final_difference: EndState
    max_azimuth_difference_arcmin: float
    max_level_north_south_difference_arcsec: float
    max_level_east_west_difference_arcsec: float
    settling_time_linear_s: float | None
    settling_time_nonlinear_s: float | None
    settle_tolerance_arcmin: float = 1.0

    @property
    def small_angle_holds(self) -> bool:
        """Whether the linear model stays within the tolerance of the nonlinear one in ψ."""
        return self.max_azimuth_difference_arcmin <= self.settle_tolerance_arcmin


def _settling_time(time_s: FloatArray, y: FloatArray, tolerance: float) -> float | None:
    outside = np.flatnonzero(np.abs(y - y[-1]) > tolerance)
    if outside.size == 0:
        return 0.0
    k = int(outside[-1]) + 1
    if k >= time_s.size - 1:
        return None
    return float(time_s[k])


def compare_rough_alignment(
    latitude_deg: float,
    sources: ErrorSources,
    gains: LoopGains,
    initial_azimuth_deg_list: Sequence[float] = (1.0, 5.0, 10.0),
    duration_s: float = 14400.0,
    sample_interval_s: float = 10.0,
    settle_tolerance_arcmin: float = 1.0,
) -> tuple[RoughAlignmentComparison, ...]:
    """Compare linear and nonlinear gyrocompassing from several rough alignments.

    Shows where the small-angle analysis of thesis IV–V stops holding (the thesis assumes
    "within a few degrees", IV): for each ψ₀ both models run with ``sources`` (its
    ``initial_azimuth_rad`` replaced) on the same grid.

    Parameters
    ----------
    latitude_deg : float
        True site latitude, degrees (|φ| ≤ 85).
    sources : ErrorSources
        Error sources; ``initial_azimuth_rad`` is replaced by each ψ₀.
    gains : LoopGains
        Loop gains and Earth model.
    initial_azimuth_deg_list : sequence of float, optional
        Initial azimuth errors ψ₀, degrees (default 1°, 5°, 10°).
    duration_s : float, optional
        Length of each run, s (default 4 h).
    sample_interval_s : float, optional
        Sample spacing, s (default 10).
    settle_tolerance_arcmin : float, optional
        Band around the end value that defines the settling time, arc minutes.

    Returns
    -------
    tuple of RoughAlignmentComparison
        One entry per ψ₀, in order.

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops import design_loop_gains
    >>> gains = design_loop_gains(earth_model())
    >>> (c,) = compare_rough_alignment(40.0, ErrorSources(), gains, (2.0,), 14400.0, 60.0)
    >>> abs(c.final_difference.azimuth_arcmin) < 0.1
    True
    """
    _check_positive(settle_tolerance_arcmin, "settle_tolerance_arcmin")
    results = []
    for psi0_deg in initial_azimuth_deg_list:
        if not math.isfinite(psi0_deg) or abs(psi0_deg) >= 90.0:
            raise ValueError(
                f"initial azimuth errors must be finite and within ±90°, got {psi0_deg!r}"
            )
        s = replace(sources, initial_azimuth_rad=float(psi0_deg) * DEG_RAD)
        lin = alignment_response(latitude_deg, s, gains, duration_s, sample_interval_s)
        non = alignment_response(
            latitude_deg, s, gains, duration_s, sample_interval_s, model="nonlinear"
        )
        fl, fn = EndState.of(lin), EndState.of(non)
        results.append(
            RoughAlignmentComparison(
                initial_azimuth_deg=float(psi0_deg),
                linear_final=fl,
                nonlinear_final=fn,
                final_difference=EndState(
                    fn.level_north_south_arcsec - fl.level_north_south_arcsec,
                    fn.level_east_west_arcsec - fl.level_east_west_arcsec,
                    fn.azimuth_arcmin - fl.azimuth_arcmin,
                ),
                max_azimuth_difference_arcmin=float(
                    np.max(np.abs(non.azimuth_arcmin - lin.azimuth_arcmin))
                ),
                max_level_north_south_difference_arcsec=float(
                    np.max(np.abs(non.level_north_south_arcsec - lin.level_north_south_arcsec))
                ),
                max_level_east_west_difference_arcsec=float(
                    np.max(np.abs(non.level_east_west_arcsec - lin.level_east_west_arcsec))
                ),
                settling_time_linear_s=_settling_time(
                    lin.time_s, lin.azimuth_arcmin, settle_tolerance_arcmin
                ),
                settling_time_nonlinear_s=_settling_time(
                    non.time_s, non.azimuth_arcmin, settle_tolerance_arcmin
                ),
                settle_tolerance_arcmin=float(settle_tolerance_arcmin),
            )
        )
    return tuple(results)
