"""State-space models of the level and gyrocompass loops and what follows from them.

Steady states (final-value theorem by a direct solve, 5.18–5.64), characteristic polynomials
and their roots (4.4, 4.5), and transfer functions (5.11–5.17, 5.25–5.34, 5.45–5.54). The
realisation and its sign conventions are documented in :mod:`app.physics.loops`.

Transfer functions come from ``scipy.signal.ss2tf`` (exact zeros restored from its rounding
residue). An earlier hand-written Faddeev–LeVerrier recursion was dropped: no test needs it as
an independent check, since ``tests/physics/test_loops.py`` compares every transfer function
with the thesis's closed forms and with a direct solve of (sI − A) x = b at complex points.

Examples
--------
>>> from app.physics.earth import earth_model
>>> from app.physics.loops.gains import design_loop_gains
>>> m = north_south_level_model(design_loop_gains(earth_model()))
>>> m.state_names
('velocity_m_s', 'tilt_north_south_rad')
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
from scipy import signal

from app.physics.earth import EarthModel
from app.physics.loops.gains import LoopGains
from app.physics.loops.sources import ErrorSources, check_latitude_deg, earth_rate_errors

__all__ = [
    "EAST_WEST_INPUTS",
    "EAST_WEST_STATES",
    "NORTH_SOUTH_INPUTS",
    "NORTH_SOUTH_STATES",
    "LoopInputs",
    "LoopModel",
    "LoopRoots",
    "TransferFunction",
    "characteristic_polynomial",
    "east_west_gyrocompass_model",
    "initial_condition_transfer_function",
    "initial_states",
    "loop_inputs",
    "loop_roots",
    "north_south_level_model",
    "steady_state",
    "transfer_function",
]

FloatArray = npt.NDArray[np.float64]

NORTH_SOUTH_STATES: tuple[str, ...] = ("velocity_m_s", "tilt_north_south_rad")
NORTH_SOUTH_INPUTS: tuple[str, ...] = ("accel_bias_east_m_s2", "rate_error_north_rad_s")
EAST_WEST_STATES: tuple[str, ...] = ("velocity_m_s", "tilt_east_west_rad", "azimuth_rad")
EAST_WEST_INPUTS: tuple[str, ...] = (
    "accel_bias_north_m_s2",
    "rate_error_east_rad_s",
    "rate_error_azimuth_rad_s",
)


@dataclass(frozen=True, eq=False)
class LoopModel:
    """A linear time-invariant loop model ẋ = A x + B u.

    Parameters
    ----------
    name : str
        ``"north_south"`` or ``"east_west"``.
    state_names : tuple of str
        Names (with units) of the states, in order.
    input_names : tuple of str
        Names (with units) of the inputs, in order.
    a : numpy.ndarray
        State matrix A, shape (n, n).
    b : numpy.ndarray
        Input matrix B, shape (n, m).

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops.gains import design_loop_gains
    >>> m = north_south_level_model(design_loop_gains(earth_model()))
    >>> m.a.shape, m.state_names[1]
    ((2, 2), 'tilt_north_south_rad')
    """

    name: str
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    a: FloatArray = field(repr=False)
    b: FloatArray = field(repr=False)

    def state_index(self, state_name: str) -> int:
        """Index of a state by name (raises ValueError listing the names)."""
        try:
            return self.state_names.index(state_name)
        except ValueError:
            raise ValueError(
                f"unknown state {state_name!r} of the {self.name} model; "
                f"states: {', '.join(self.state_names)}"
            ) from None

    def input_index(self, input_name: str) -> int:
        """Index of an input by name (raises ValueError listing the names)."""
        try:
            return self.input_names.index(input_name)
        except ValueError:
            raise ValueError(
                f"unknown input {input_name!r} of the {self.name} model; "
                f"inputs: {', '.join(self.input_names)}"
            ) from None


def north_south_level_model(gains: LoopGains) -> LoopModel:
    """State-space model of the N/S level loop (thesis Fig 12, eqs 5.11–5.17).

    Parameters
    ----------
    gains : LoopGains
        Loop gains and Earth model (K_RN, K_bN, g, R are used).

    Returns
    -------
    LoopModel
        States (v, θ_N), inputs (A_BE, w_N); see the module docstring.

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops.gains import design_loop_gains
    >>> m = north_south_level_model(design_loop_gains(earth_model()))
    >>> np.round(np.linalg.eigvals(m.a).real, 6).tolist()
    [-0.1, -0.1]
    """
    g = gains.earth.gravity_m_s2
    r = gains.earth.earth_radius_m
    a = np.array([[-gains.k_bn, -g], [gains.k_rn / r, 0.0]], dtype=np.float64)
    return LoopModel("north_south", NORTH_SOUTH_STATES, NORTH_SOUTH_INPUTS, a, np.eye(2))


def east_west_gyrocompass_model(latitude_deg: float, gains: LoopGains) -> LoopModel:
    """State-space model of the coupled E/W level and gyrocompass loop (Fig 13, 5.25–5.54).

    Parameters
    ----------
    latitude_deg : float
        True site latitude, degrees (|φ| ≤ 85).
    gains : LoopGains
        Loop gains and Earth model (K_RE, K_bE, K_N, g, R, Ω are used).

    Returns
    -------
    LoopModel
        States (v, θ_E, ψ), inputs (A_BN, w_E, w_AZ); see the module docstring.

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops.gains import design_loop_gains
    >>> m = east_west_gyrocompass_model(40.0, design_loop_gains(earth_model()))
    >>> np.round(characteristic_polynomial(m) * 900.0 ** np.arange(4), 6).tolist()
    [1.0, 3.0, 3.0, 1.0]
    """
    phi = check_latitude_deg(latitude_deg)
    g = gains.earth.gravity_m_s2
    r = gains.earth.earth_radius_m
    om = gains.earth.earth_rate_rad_s
    c = math.cos(phi)
    a = np.array(
        [
            [-gains.k_be, g, 0.0],
            [-gains.k_re / r, 0.0, om * c],
            [-gains.k_re * gains.k_n / (r * c), 0.0, 0.0],
        ],
        dtype=np.float64,
    )
    return LoopModel("east_west", EAST_WEST_STATES, EAST_WEST_INPUTS, a, np.eye(3))


@dataclass(frozen=True, eq=False)
class LoopInputs:
    """Constant input vectors u of the two loop models.

    Parameters
    ----------
    north_south : numpy.ndarray
        (A_BE [m/s²], w_N [rad/s]).
    east_west : numpy.ndarray
        (A_BN [m/s²], w_E [rad/s], w_AZ [rad/s]).

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops.gains import design_loop_gains
    >>> u = loop_inputs(40.0, ErrorSources(gyro_drift_east_rad_s=1e-7), earth_model())
    >>> u.east_west.tolist()
    [0.0, 1e-07, 0.0]
    """

    north_south: FloatArray
    east_west: FloatArray


def loop_inputs(latitude_deg: float, sources: ErrorSources, earth: EarthModel) -> LoopInputs:
    """Constant inputs of both loops: biases, drifts plus Earth-rate errors (5.1–5.10).

    Parameters
    ----------
    latitude_deg : float
        True site latitude, degrees (|φ| ≤ 85).
    sources : ErrorSources
        The error sources.
    earth : EarthModel
        Supplies Ω.

    Returns
    -------
    LoopInputs
        u for :func:`north_south_level_model` and :func:`east_west_gyrocompass_model`.

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops.gains import design_loop_gains
    >>> u = loop_inputs(0.0, ErrorSources(accel_bias_east_m_s2=1e-4), earth_model())
    >>> u.north_south.tolist()
    [0.0001, 0.0]
    """
    d = earth_rate_errors(latitude_deg, sources, earth)
    ns = np.array(
        [sources.accel_bias_east_m_s2, sources.gyro_drift_north_rad_s + d.north_rad_s],
        dtype=np.float64,
    )
    ew = np.array(
        [
            sources.accel_bias_north_m_s2,
            sources.gyro_drift_east_rad_s + d.east_rad_s,
            sources.gyro_drift_azimuth_rad_s + d.azimuth_rad_s,
        ],
        dtype=np.float64,
    )
    return LoopInputs(ns, ew)


def initial_states(sources: ErrorSources) -> tuple[FloatArray, FloatArray]:
    """Initial state vectors of the two loops (v(0) = 0, tilts and azimuth from ``sources``).

    Parameters
    ----------
    sources : ErrorSources
        Supplies θ_0N, θ_0E and ψ₀.

    Returns
    -------
    tuple of numpy.ndarray
        (x0 of the N/S model, x0 of the E/W model).

    Examples
    --------
    >>> initial_states(ErrorSources(initial_azimuth_rad=0.01))[1].tolist()
    [0.0, 0.0, 0.01]
    """
    x0_ns = np.array([0.0, sources.initial_tilt_north_south_rad], dtype=np.float64)
    x0_ew = np.array(
        [0.0, sources.initial_tilt_east_west_rad, sources.initial_azimuth_rad], dtype=np.float64
    )
    return x0_ns, x0_ew


def steady_state(model: LoopModel, u: Sequence[float] | FloatArray) -> FloatArray:
    """Steady state of a loop under constant inputs: the solution of A x + B u = 0.

    This is the final-value theorem applied to the transfer functions (thesis 5.18–5.24,
    5.35–5.44, 5.55–5.64), obtained by a direct linear solve.

    Parameters
    ----------
    model : LoopModel
        The loop.
    u : array_like
        Constant input vector, shape (m,).

    Returns
    -------
    numpy.ndarray
        Steady-state x, shape (n,).

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops.gains import design_loop_gains
    >>> m = north_south_level_model(design_loop_gains(earth_model()))
    >>> round(float(steady_state(m, [9.80665e-5, 0.0])[1]), 15)  # A_BE/g
    1e-05
    """
    u_arr = np.asarray(u, dtype=np.float64)
    if u_arr.shape != (model.b.shape[1],):
        raise ValueError(f"u must have shape ({model.b.shape[1]},), got {u_arr.shape}")
    return np.asarray(np.linalg.solve(model.a, -(model.b @ u_arr)), dtype=np.float64)


@dataclass(frozen=True, eq=False)
class TransferFunction:
    """A rational transfer function num(s)/den(s), coefficients highest power first.

    Parameters
    ----------
    num : numpy.ndarray
        Numerator coefficients.
    den : numpy.ndarray
        Denominator (characteristic polynomial) coefficients, monic.

    Examples
    --------
    >>> tf = TransferFunction(np.array([1.0]), np.array([1.0, 2.0]))
    >>> tf(0.0)
    (0.5+0j)
    """

    num: FloatArray
    den: FloatArray

    def __call__(self, s: complex) -> complex:
        """Evaluate at a complex frequency s."""
        return complex(np.polyval(self.num, s) / np.polyval(self.den, s))

    def dc_gain(self) -> float:
        """Value at s = 0 (final value of the step response)."""
        return float(self.num[-1] / self.den[-1])


def _ss2tf_row(a: FloatArray, b: FloatArray, i: int, j: int) -> FloatArray:
    """Numerator of e_iᵀ (sI − A)⁻¹ b_j by ``scipy.signal.ss2tf``, rounding residue set to 0.

    ss2tf forms each numerator as det(sI − A + b_j e_iᵀ) − det(sI − A), so a coefficient that
    is exactly 0 comes back as a residue of the order of eps times the characteristic
    polynomial's coefficient of the same power; those are set to exact zeros.
    """
    n = a.shape[0]
    num, den = signal.ss2tf(a, b, np.eye(n), np.zeros((n, b.shape[1])), input=j)
    row = np.array(num[i], dtype=np.float64)
    scale = np.abs(np.asarray(den, dtype=np.float64))
    scale = np.maximum(scale, np.max(scale) * 1e-300)
    row[np.abs(row) <= 1e-12 * scale] = 0.0
    return row


def characteristic_polynomial(model: LoopModel) -> FloatArray:
    """Characteristic polynomial det(sI − A), highest power first.

    Parameters
    ----------
    model : LoopModel
        The loop.

    Returns
    -------
    numpy.ndarray
        Monic coefficients: [1, K_bN, ω₀²K_RN] for the N/S loop and ρ's
        [1, K_bE, ω₀²K_RE, ω₀²K_RE K_N Ω] for the E/W loop (thesis 4.4, 4.5).

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops.gains import design_loop_gains
    >>> m = north_south_level_model(design_loop_gains(earth_model()))
    >>> np.round(characteristic_polynomial(m), 6).tolist()
    [1.0, 0.2, 0.01]
    """
    return np.asarray(np.real(np.poly(model.a)), dtype=np.float64)


@dataclass(frozen=True)
class LoopRoots:
    """Closed-loop roots (poles) of the level and gyrocompass loops, 1/s.

    Parameters
    ----------
    level : tuple of complex
        Roots of s² + K_bN s + ω₀²K_RN (thesis 4.4), in ascending order of (real, imag).
    gyrocompass : tuple of complex
        Roots of ρ = s³ + K_bE s² + ω₀²K_RE s + ω₀²K_RE K_N Ω (thesis 4.5, 5.68–5.70).
    level_design_root_per_s : float
        The designed double root −1/τ of the level loops (NaN when the gains do not record
        their time constant).
    gyrocompass_design_root_per_s : float
        The designed triple root −α = −1/τ of the gyrocompass loop (NaN likewise).

    Examples
    --------
    >>> LoopRoots((-0.1, -0.1), (-1e-3,) * 3, -0.1, -1e-3).gyrocompass_design_root_per_s
    -0.001
    """

    level: tuple[complex, ...]
    gyrocompass: tuple[complex, ...]
    level_design_root_per_s: float
    gyrocompass_design_root_per_s: float


def _sorted_roots(coefficients: FloatArray) -> tuple[complex, ...]:
    roots = [complex(r) for r in np.roots(coefficients)]
    return tuple(sorted(roots, key=lambda r: (r.real, r.imag)))


def loop_roots(gains: LoopGains) -> LoopRoots:
    """Roots of the loops' characteristic polynomials (thesis 4.4, 4.5; design 5.65–5.70).

    The polynomials come from the state matrices (:func:`characteristic_polynomial`); ρ does
    not depend on the latitude (the cos φ of Ω cos φ·ψ cancels the sec φ of the azimuth
    gain), so the E/W model is built at the equator. A repeated root is found only to about
    eps^(1/k) relative accuracy (k its multiplicity): the designed triple root −α comes back
    as three roots within ~1e-5 α of it, two of them a complex pair.

    Parameters
    ----------
    gains : LoopGains
        Loop gains and Earth model.

    Returns
    -------
    LoopRoots
        The roots, 1/s, and the designed roots −1/τ they should equal.

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops.gains import design_loop_gains
    >>> r = loop_roots(design_loop_gains(earth_model()))
    >>> [round(z.real * 900, 4) for z in r.gyrocompass]
    [-1.0, -1.0, -1.0]
    >>> [round(z.real, 6) for z in r.level]
    [-0.1, -0.1]
    """
    ns = characteristic_polynomial(north_south_level_model(gains))
    ew = characteristic_polynomial(east_west_gyrocompass_model(0.0, gains))
    return LoopRoots(
        level=_sorted_roots(ns),
        gyrocompass=_sorted_roots(ew),
        level_design_root_per_s=-1.0 / gains.level_time_constant_s,
        gyrocompass_design_root_per_s=-1.0 / gains.gyrocompass_time_constant_s,
    )


def _strip_leading_zeros(p: FloatArray) -> FloatArray:
    nz = np.flatnonzero(p)
    return p[nz[0] :] if nz.size else np.zeros(1)


def transfer_function(model: LoopModel, input_name: str, output_name: str) -> TransferFunction:
    """Transfer function from one constant-input channel to one state.

    Parameters
    ----------
    model : LoopModel
        The loop.
    input_name : str
        One of ``model.input_names``.
    output_name : str
        One of ``model.state_names``.

    Returns
    -------
    TransferFunction
        e_outᵀ (sI − A)⁻¹ B e_in; e.g. θ_N/A_BE = (K_RN ω₀²/g)/(s + ω₀√K_RN)² (5.11).

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops.gains import design_loop_gains
    >>> m = north_south_level_model(design_loop_gains(earth_model()))
    >>> tf = transfer_function(m, "rate_error_north_rad_s", "tilt_north_south_rad")
    >>> round(tf.dc_gain(), 9)  # 2τ (5.19)
    20.0
    """
    j = model.input_index(input_name)
    i = model.state_index(output_name)
    num = _ss2tf_row(model.a, model.b, i, j)
    return TransferFunction(_strip_leading_zeros(num), characteristic_polynomial(model))


def initial_condition_transfer_function(
    model: LoopModel, state_name: str, output_name: str
) -> TransferFunction:
    """Transfer function from an initial state to a state, in the thesis's convention.

    The thesis treats an initial tilt or azimuth x₀ as a step input δ = x₀/s (4.3, 4.6), so
    its transfer function is s times the Laplace transform of the free response to
    x(0) = e_j: s·e_outᵀ (sI − A)⁻¹ e_j (e.g. 5.14, 5.27, 5.45, 5.46).

    Parameters
    ----------
    model : LoopModel
        The loop.
    state_name : str
        The state given the initial value (one of ``model.state_names``).
    output_name : str
        The output state.

    Returns
    -------
    TransferFunction
        The transfer function; its DC gain is 0 (initial errors are removed).

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops.gains import design_loop_gains
    >>> m = east_west_gyrocompass_model(40.0, design_loop_gains(earth_model()))
    >>> tf = initial_condition_transfer_function(m, "azimuth_rad", "azimuth_rad")
    >>> tf.dc_gain()
    0.0
    """
    j = model.state_index(state_name)
    i = model.state_index(output_name)
    n = model.a.shape[0]
    num = np.append(_ss2tf_row(model.a, np.eye(n), i, j), 0.0)
    return TransferFunction(_strip_leading_zeros(num), characteristic_polynomial(model))
