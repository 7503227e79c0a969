"""Level and gyrocompass loops: gain design, error sources and linear state-space models.

This module defines the sign and frame conventions used by the whole physics layer.

Conventions
-----------
Frames
    L is the local-level frame at the site, axes north, east, down (NED, right-handed). The
    Earth rate in L is Ω_L = Ω (cos φ, 0, −sin φ) (thesis Fig 7: the azimuth gyro senses
    −Ω sin φ). P is the platform (stable element) frame defined by the accelerometer axes.
Platform error angles
    The small rotation of P relative to L, as a rotation vector (θ_N, θ_E, ψ) about the north,
    east and down axes (right-handed):

    * θ_N, tilt about the north/south axis: the east accelerometer senses −g sin θ_N
      (thesis IV.A); its level loop is the *north/south* loop;
    * θ_E, tilt about the east/west axis: the north accelerometer senses +g sin θ_E;
    * ψ, azimuth error: the platform is turned clockwise seen from above (east of north) by ψ,
      and the east gyro senses −Ω cos φ sin ψ (thesis IV.B).
Error sources (all constant, thesis Figs 12–13)
    Accelerometer biases add to the accelerometer outputs (A_BE to the east one, which feeds the
    N/S loop; A_BN to the north one, E/W loop). Gyro drifts ε add to the rate at which the
    platform turns about that gyro's axis. The latitude error δφ is *set latitude − true
    latitude*: Earth rate is compensated for φ + δφ. The interaxis coupling angles λ_a, λ_n,
    λ_e (thesis 5.5–5.10) turn a gyro input axis about the down, north and east axes; λ_a has
    the sense of ψ (it "behaves like an azimuth error", 5.5), λ_n and λ_e the senses that make
    the first-order terms 5.6, 5.8, 5.9 come out as printed.
Earth-rate errors δω (thesis 5.1–5.10)
    The rate of P relative to L, about each axis, caused by a source while the platform is
    otherwise aligned. They enter the loops as constant inputs (:func:`earth_rate_errors`). The
    printed expressions are used as they stand, except 5.2: the thesis prints
    δω_N = −(ψ₀²/2) Ω cos φ but its own 5.13 and 5.20 use +; the geometry (a platform turned by
    ψ₀ whose north gyro is torqued with Ω cos φ turns at Ω cos φ (1 − cos ψ₀) relative to L)
    gives +, which is used here. 5.1 (δω_E = ψ₀ Ω cos φ) is not a separate input: it is the
    Ω cos φ·ψ term of the state equations, with ψ(0) = ψ₀.

State-space realisation (DESIGN.md §3; v is the integrated accelerometer output)
    N/S level loop, x = (v, θ_N), u = (A_BE, w_N)::

        v̇  = −g θ_N − K_bN v + A_BE
        θ̇_N = (K_RN/R) v + w_N,                 w_N = ε_N + δω_N

    E/W level + gyrocompass loop, x = (v, θ_E, ψ), u = (A_BN, w_E, w_AZ)::

        v̇  = g θ_E − K_bE v + A_BN
        θ̇_E = −(K_RE/R) v + Ω cos φ ψ + w_E,     w_E = ε_E + δω_E
        ψ̇  = −(K_RE K_N/(R cos φ)) v + w_AZ,     w_AZ = ε_AZ + δω_AZ

    with characteristic polynomials s² + K_bN s + ω₀² K_RN and
    ρ = s³ + K_bE s² + ω₀² K_RE s + ω₀² K_RE K_N Ω (thesis 4.4, 4.5). Initial tilts and azimuth
    are initial states (v(0) = 0). Every transfer function of thesis 5.11–5.17, 5.25–5.34 and
    5.45–5.54 follows from this realisation (tests/physics/test_loops.py), with one sign
    difference: the thesis's accelerometer-bias transfer functions of the E/W loop (5.25,
    5.49) have the opposite sign, i.e. the thesis quotes θ_E1ss = +A_BN/g (5.35) where a north
    accelerometer reading g θ_E + A_BN is nulled by θ_E = −A_BN/g.

Examples
--------
>>> from app.physics.earth import earth_model
>>> gains = design_loop_gains(earth_model("bott1971"))
>>> round(gains.k_rn), round(gains.k_bn, 2), round(gains.k_re, 3)
(6898, 0.2, 2.555)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from app.physics.earth import EarthModel
from app.physics.units import (
    ARCMIN_RAD,
    ARCSEC_RAD,
    DEG_PER_H_RAD_S,
    DEG_RAD,
    STANDARD_GRAVITY_M_S2,
)

__all__ = [
    "EAST_WEST_INPUTS",
    "EAST_WEST_STATES",
    "MAX_LATITUDE_DEG",
    "NORTH_SOUTH_INPUTS",
    "NORTH_SOUTH_STATES",
    "EarthRateErrors",
    "ErrorSources",
    "LoopGains",
    "LoopInputs",
    "LoopModel",
    "TransferFunction",
    "characteristic_polynomial",
    "check_latitude_deg",
    "design_loop_gains",
    "earth_rate_errors",
    "east_west_gyrocompass_model",
    "initial_condition_transfer_function",
    "initial_states",
    "loop_inputs",
    "north_south_level_model",
    "steady_state",
    "transfer_function",
]

FloatArray = npt.NDArray[np.float64]

MAX_LATITUDE_DEG: float = 85.0
"""Largest |latitude| accepted: the gyrocompass loop gain has sec φ, which diverges at the pole."""

NORTH_SOUTH_STATES: tuple[str, ...] = ("velocity_m_s", "tilt_north_south_rad")
NORTH_SOUTH_INPUTS: tuple[str, ...] = ("accel_bias_east_m_s2", "rate_error_north_rad_s")
EAST_WEST_STATES: tuple[str, ...] = ("velocity_m_s", "tilt_east_west_rad", "azimuth_rad")
EAST_WEST_INPUTS: tuple[str, ...] = (
    "accel_bias_north_m_s2",
    "rate_error_east_rad_s",
    "rate_error_azimuth_rad_s",
)


def check_latitude_deg(latitude_deg: float) -> float:
    """Validate a site latitude and return it in radians.

    Parameters
    ----------
    latitude_deg : float
        Site latitude in degrees, north positive; |latitude_deg| ≤ 85.

    Returns
    -------
    float
        The latitude in radians.

    Raises
    ------
    ValueError
        When the latitude is not finite or beyond ±85° (sec φ in the gyrocompass loop,
        thesis 5.46–5.57, diverges towards the pole).

    Examples
    --------
    >>> round(check_latitude_deg(40.0), 6)
    0.698132
    """
    if not (isinstance(latitude_deg, int | float) and math.isfinite(latitude_deg)):
        raise ValueError(f"latitude_deg must be a finite number, got {latitude_deg!r}")
    if abs(latitude_deg) > MAX_LATITUDE_DEG:
        raise ValueError(
            f"latitude_deg must be within [-{MAX_LATITUDE_DEG:g}, {MAX_LATITUDE_DEG:g}] degrees, "
            f"got {latitude_deg:g}: a platform cannot gyrocompass near the pole "
            "(sec φ diverges)"
        )
    return latitude_deg * DEG_RAD


def _check_positive(value: float, name: str) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite positive number, got {value!r}")


def _check_finite(value: float, name: str) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value)):
        raise ValueError(f"{name} must be a finite number, got {value!r}")


# --------------------------------------------------------------------------------------------
# Gains
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LoopGains:
    """Gains of the level and gyrocompass loops (thesis Figs 10–11, eqs 4.4–4.5).

    Parameters
    ----------
    k_rn : float
        N/S level loop forward gain K_RN (dimensionless).
    k_bn : float
        N/S level loop damping gain K_bN, 1/s.
    k_re : float
        E/W level / gyrocompass forward gain K_RE (dimensionless).
    k_be : float
        E/W loop damping gain K_bE, 1/s.
    k_n : float
        Gyrocompass (azimuth) gain K_N (dimensionless).
    earth : EarthModel
        Earth constants the gains were designed for and the loops run with.
    level_time_constant_s : float
        Level loop time constant τ the gains were designed for (informational), s.
    gyrocompass_time_constant_s : float
        Gyrocompass time constant τ the gains were designed for (informational), s.

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> g = design_loop_gains(earth_model())
    >>> round(g.k_be, 5)
    0.00333
    """

    k_rn: float
    k_bn: float
    k_re: float
    k_be: float
    k_n: float
    earth: EarthModel
    level_time_constant_s: float = math.nan
    gyrocompass_time_constant_s: float = math.nan

    def __post_init__(self) -> None:
        for name in ("k_rn", "k_bn", "k_re", "k_be", "k_n"):
            _check_positive(getattr(self, name), name)

    @property
    def schuler_frequency_rad_s(self) -> float:
        """ω₀ = √(g/R) of the Earth model, rad/s."""
        return self.earth.schuler_frequency_rad_s

    @property
    def level_natural_frequency_rad_s(self) -> float:
        """Level loop natural frequency ω₀√K_RN, rad/s (= 1/τ when critically damped)."""
        return self.earth.schuler_frequency_rad_s * math.sqrt(self.k_rn)


def design_loop_gains(
    earth: EarthModel,
    level_time_constant_s: float = 10.0,
    gyrocompass_time_constant_s: float = 900.0,
) -> LoopGains:
    """Design the loop gains as the thesis does (eqs 5.65–5.70).

    Level loops critically damped with a double root at −1/τ: (1/τ)² = ω₀² K_R and
    K_b = 2ω₀√K_R (5.65–5.67; the same for the N/S and E/W level loops). Gyrocompass loop
    with three equal roots at −α, α = 1/τ: K_bE = 3α, ω₀² K_RE = 3α²,
    K_N = α³/(ω₀² K_RE Ω) (5.68–5.70).

    Parameters
    ----------
    earth : EarthModel
        Earth constants (ω₀ and Ω enter the gains).
    level_time_constant_s : float, optional
        Level loop time constant τ, s (thesis: 10 s).
    gyrocompass_time_constant_s : float, optional
        Gyrocompass time constant τ, s (thesis: 15 min = 900 s).

    Returns
    -------
    LoopGains
        The designed gains.

    Raises
    ------
    ValueError
        When a time constant is not a finite positive number.

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> g = design_loop_gains(earth_model("bott1971"))
    >>> round(g.k_rn, 1), round(g.k_n, 3)
    (6898.4, 5.079)
    """
    _check_positive(level_time_constant_s, "level_time_constant_s")
    _check_positive(gyrocompass_time_constant_s, "gyrocompass_time_constant_s")
    w0_sq = earth.gravity_m_s2 / earth.earth_radius_m
    k_rn = (1.0 / level_time_constant_s) ** 2 / w0_sq
    k_bn = 2.0 * math.sqrt(w0_sq * k_rn)
    alpha = 1.0 / gyrocompass_time_constant_s
    k_be = 3.0 * alpha
    k_re = 3.0 * alpha**2 / w0_sq
    k_n = alpha**3 / (w0_sq * k_re * earth.earth_rate_rad_s)
    return LoopGains(
        k_rn=k_rn,
        k_bn=k_bn,
        k_re=k_re,
        k_be=k_be,
        k_n=k_n,
        earth=earth,
        level_time_constant_s=float(level_time_constant_s),
        gyrocompass_time_constant_s=float(gyrocompass_time_constant_s),
    )


# --------------------------------------------------------------------------------------------
# Error sources
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ErrorSources:
    """Constant error sources of a self-alignment (thesis V.A, Figs 12–13), SI units.

    All fields default to zero (an error-free platform); see the module docstring for signs.

    Parameters
    ----------
    accel_bias_north_m_s2 : float
        Bias A_BN of the north accelerometer (E/W level loop), m/s².
    accel_bias_east_m_s2 : float
        Bias A_BE of the east accelerometer (N/S level loop), m/s².
    gyro_drift_north_rad_s : float
        Drift ε_N of the north gyro, rad/s.
    gyro_drift_east_rad_s : float
        Drift ε_E of the east gyro, rad/s.
    gyro_drift_azimuth_rad_s : float
        Drift ε_AZ of the azimuth gyro, rad/s.
    latitude_error_rad : float
        δφ = set latitude − true latitude, rad.
    lambda_a_rad : float
        Interaxis coupling λ_a: north and east gyro input axes turned about down, rad.
    lambda_n_rad : float
        Interaxis coupling λ_n: east and azimuth gyro input axes turned about north, rad.
    lambda_e_rad : float
        Interaxis coupling λ_e: north and azimuth gyro input axes turned about east, rad.
    initial_tilt_north_south_rad : float
        Initial tilt θ_0N about the north/south axis, rad.
    initial_tilt_east_west_rad : float
        Initial tilt θ_0E about the east/west axis, rad.
    initial_azimuth_rad : float
        Initial azimuth error ψ₀ left by rough alignment, rad.

    Examples
    --------
    >>> s = ErrorSources.from_api_units()
    >>> round(s.initial_azimuth_rad, 6)
    0.017453
    """

    accel_bias_north_m_s2: float = 0.0
    accel_bias_east_m_s2: float = 0.0
    gyro_drift_north_rad_s: float = 0.0
    gyro_drift_east_rad_s: float = 0.0
    gyro_drift_azimuth_rad_s: float = 0.0
    latitude_error_rad: float = 0.0
    lambda_a_rad: float = 0.0
    lambda_n_rad: float = 0.0
    lambda_e_rad: float = 0.0
    initial_tilt_north_south_rad: float = 0.0
    initial_tilt_east_west_rad: float = 0.0
    initial_azimuth_rad: float = 0.0

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            _check_finite(getattr(self, name), name)

    @classmethod
    def from_api_units(
        cls,
        *,
        accel_bias_north_g: float = 1e-5,
        accel_bias_east_g: float = 1e-5,
        gyro_drift_north_deg_per_h: float = 0.02,
        gyro_drift_east_deg_per_h: float = 0.02,
        gyro_drift_azimuth_deg_per_h: float = 0.02,
        latitude_error_arcmin: float = 1.0,
        gyro_misalignment_arcsec: float = 10.0,
        initial_azimuth_error_deg: float = 1.0,
        initial_tilt_arcmin: float = 30.0,
    ) -> ErrorSources:
        """Build error sources from the API's units and defaults (API.md, error-budget).

        The defaults are the thesis's V.D values (Table I bias 1e-5 g, Table II drift
        0.02 °/h — the thesis uses 0.02 °/h for the azimuth gyro too, see 5.83 — latitude known
        to 1 mile ≈ 1′, gyro input axes within 10″, rough alignment within 1°) plus an initial
        tilt of 30′ about both level axes for time responses. As in the thesis,
        ``gyro_misalignment_arcsec`` sets λ_a = λ_n = λ_e.

        Parameters
        ----------
        accel_bias_north_g : float, optional
            North accelerometer bias, g (g_n = 9.80665 m/s²).
        accel_bias_east_g : float, optional
            East accelerometer bias, g.
        gyro_drift_north_deg_per_h : float, optional
            North gyro drift, °/h.
        gyro_drift_east_deg_per_h : float, optional
            East gyro drift, °/h.
        gyro_drift_azimuth_deg_per_h : float, optional
            Azimuth gyro drift, °/h.
        latitude_error_arcmin : float, optional
            Latitude setting error, arc minutes.
        gyro_misalignment_arcsec : float, optional
            Gyro input-axis deviation applied to λ_a, λ_n and λ_e, arc seconds.
        initial_azimuth_error_deg : float, optional
            Rough alignment azimuth error ψ₀, degrees.
        initial_tilt_arcmin : float, optional
            Initial tilt about both level axes, arc minutes.

        Returns
        -------
        ErrorSources
            The sources in SI units.

        Examples
        --------
        >>> s = ErrorSources.from_api_units(gyro_misalignment_arcsec=0.0)
        >>> s.lambda_n_rad
        0.0
        """
        lam = gyro_misalignment_arcsec * ARCSEC_RAD
        tilt = initial_tilt_arcmin * ARCMIN_RAD
        return cls(
            accel_bias_north_m_s2=accel_bias_north_g * STANDARD_GRAVITY_M_S2,
            accel_bias_east_m_s2=accel_bias_east_g * STANDARD_GRAVITY_M_S2,
            gyro_drift_north_rad_s=gyro_drift_north_deg_per_h * DEG_PER_H_RAD_S,
            gyro_drift_east_rad_s=gyro_drift_east_deg_per_h * DEG_PER_H_RAD_S,
            gyro_drift_azimuth_rad_s=gyro_drift_azimuth_deg_per_h * DEG_PER_H_RAD_S,
            latitude_error_rad=latitude_error_arcmin * ARCMIN_RAD,
            lambda_a_rad=lam,
            lambda_n_rad=lam,
            lambda_e_rad=lam,
            initial_tilt_north_south_rad=tilt,
            initial_tilt_east_west_rad=tilt,
            initial_azimuth_rad=initial_azimuth_error_deg * DEG_RAD,
        )


@dataclass(frozen=True)
class EarthRateErrors:
    """Earth-rate errors δω of thesis 5.1–5.10 for one site and set of sources, rad/s.

    Parameters
    ----------
    east_from_initial_azimuth_rad_s : float
        5.1, ψ₀ Ω cos φ (informational: in the models it is the Ω cos φ·ψ state term).
    north_from_initial_azimuth_rad_s : float
        5.2 with the sign of 5.13/5.20, +(ψ₀²/2) Ω cos φ.
    north_from_latitude_error_rad_s : float
        5.3, −(δφ²/2) Ω cos φ − δφ Ω sin φ.
    azimuth_from_latitude_error_rad_s : float
        5.4, (δφ²/2) Ω sin φ − δφ Ω cos φ.
    east_from_lambda_a_rad_s : float
        5.5, λ_a Ω cos φ.
    east_from_lambda_n_rad_s : float
        5.6, −λ_n Ω sin φ.
    north_from_lambda_a_rad_s : float
        5.7, −(λ_a²/2) Ω cos φ.
    north_from_lambda_e_rad_s : float
        5.8, −(λ_e²/2) Ω cos φ + λ_e Ω sin φ.
    azimuth_from_lambda_e_rad_s : float
        5.9, (λ_e²/2) Ω sin φ + λ_e Ω cos φ.
    azimuth_from_lambda_n_rad_s : float
        5.10, (λ_n²/2) Ω sin φ.

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> e = earth_rate_errors(0.0, ErrorSources(lambda_a_rad=1e-5), earth_model())
    >>> round(e.east_from_lambda_a_rad_s / 7.292115e-5, 12)
    1e-05
    """

    east_from_initial_azimuth_rad_s: float
    north_from_initial_azimuth_rad_s: float
    north_from_latitude_error_rad_s: float
    azimuth_from_latitude_error_rad_s: float
    east_from_lambda_a_rad_s: float
    east_from_lambda_n_rad_s: float
    north_from_lambda_a_rad_s: float
    north_from_lambda_e_rad_s: float
    azimuth_from_lambda_e_rad_s: float
    azimuth_from_lambda_n_rad_s: float

    @property
    def north_rad_s(self) -> float:
        """Total constant δω_N input of the N/S loop (5.2, 5.3, 5.7, 5.8)."""
        return (
            self.north_from_initial_azimuth_rad_s
            + self.north_from_latitude_error_rad_s
            + self.north_from_lambda_a_rad_s
            + self.north_from_lambda_e_rad_s
        )

    @property
    def east_rad_s(self) -> float:
        """Total constant δω_E input of the E/W loop (5.5, 5.6; 5.1 is the ψ state)."""
        return self.east_from_lambda_a_rad_s + self.east_from_lambda_n_rad_s

    @property
    def azimuth_rad_s(self) -> float:
        """Total constant δω_AZ input of the gyrocompass loop (5.4, 5.9, 5.10)."""
        return (
            self.azimuth_from_latitude_error_rad_s
            + self.azimuth_from_lambda_e_rad_s
            + self.azimuth_from_lambda_n_rad_s
        )


def earth_rate_errors(
    latitude_deg: float, sources: ErrorSources, earth: EarthModel
) -> EarthRateErrors:
    """Evaluate the Earth-rate errors δω of thesis 5.1–5.10.

    Parameters
    ----------
    latitude_deg : float
        True site latitude, degrees (|φ| ≤ 85).
    sources : ErrorSources
        The error sources (ψ₀, δφ, λ_a, λ_n, λ_e are used).
    earth : EarthModel
        Supplies Ω.

    Returns
    -------
    EarthRateErrors
        Each δω term, rad/s, second-order expansions as printed (5.2 with the sign of 5.20).

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> s = ErrorSources(latitude_error_rad=1e-4)
    >>> e = earth_rate_errors(0.0, s, earth_model())
    >>> round(e.azimuth_from_latitude_error_rad_s / 7.292115e-5, 12)
    -0.0001
    """
    phi = check_latitude_deg(latitude_deg)
    om = earth.earth_rate_rad_s
    c, s = math.cos(phi), math.sin(phi)
    psi0 = sources.initial_azimuth_rad
    dphi = sources.latitude_error_rad
    la, ln, le = sources.lambda_a_rad, sources.lambda_n_rad, sources.lambda_e_rad
    return EarthRateErrors(
        east_from_initial_azimuth_rad_s=psi0 * om * c,
        north_from_initial_azimuth_rad_s=0.5 * psi0**2 * om * c,
        north_from_latitude_error_rad_s=-0.5 * dphi**2 * om * c - dphi * om * s,
        azimuth_from_latitude_error_rad_s=0.5 * dphi**2 * om * s - dphi * om * c,
        east_from_lambda_a_rad_s=la * om * c,
        east_from_lambda_n_rad_s=-ln * om * s,
        north_from_lambda_a_rad_s=-0.5 * la**2 * om * c,
        north_from_lambda_e_rad_s=-0.5 * le**2 * om * c + le * om * s,
        azimuth_from_lambda_e_rad_s=0.5 * le**2 * om * s + le * om * c,
        azimuth_from_lambda_n_rad_s=0.5 * ln**2 * om * s,
    )


# --------------------------------------------------------------------------------------------
# State-space models
# --------------------------------------------------------------------------------------------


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


def _faddeev_leverrier(a: FloatArray) -> tuple[FloatArray, list[FloatArray], list[FloatArray]]:
    """Characteristic polynomial and adjugate coefficients of (sI − A).

    Returns c (monic, highest first), M_0..M_{n−1} with adj(sI − A) = Σ_k M_k s^(n−1−k),
    and element-wise bounds of the terms summed into each M_k (for telling an exact zero
    from rounding residue). Needs no eigenvalues, so it is well behaved for the repeated
    roots of the thesis design.
    """
    n = a.shape[0]
    coeffs = [1.0]
    mats: list[FloatArray] = []
    bounds: list[FloatArray] = []
    m = np.eye(n)
    m_abs = np.eye(n)
    a_abs = np.abs(a)
    for k in range(1, n + 1):
        mats.append(m)
        bounds.append(m_abs)
        am = a @ m
        ck = -float(np.trace(am)) / k
        coeffs.append(ck)
        m = am + ck * np.eye(n)
        m_abs = a_abs @ m_abs + abs(ck) * np.eye(n)
    return np.array(coeffs), mats, bounds


def _numerator(mats: list[FloatArray], bounds: list[FloatArray], i: int, j: int) -> FloatArray:
    """Coefficients (row i, column j) of the adjugate, rounding residue set to exact 0."""
    num = np.array([mk[i, j] for mk in mats])
    bound = np.array([bk[i, j] for bk in bounds])
    num[np.abs(num) <= 1e-12 * bound] = 0.0
    return num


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
    >>> m = north_south_level_model(design_loop_gains(earth_model()))
    >>> np.round(characteristic_polynomial(m), 6).tolist()
    [1.0, 0.2, 0.01]
    """
    return _faddeev_leverrier(model.a)[0]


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
    >>> m = north_south_level_model(design_loop_gains(earth_model()))
    >>> tf = transfer_function(m, "rate_error_north_rad_s", "tilt_north_south_rad")
    >>> round(tf.dc_gain(), 9)  # 2τ (5.19)
    20.0
    """
    j = model.input_index(input_name)
    i = model.state_index(output_name)
    den, mats, bounds = _faddeev_leverrier(model.a)
    b_abs = np.abs(model.b)
    num = _numerator([mk @ model.b for mk in mats], [bk @ b_abs for bk in bounds], i, j)
    return TransferFunction(_strip_leading_zeros(num), den)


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
    >>> m = east_west_gyrocompass_model(40.0, design_loop_gains(earth_model()))
    >>> tf = initial_condition_transfer_function(m, "azimuth_rad", "azimuth_rad")
    >>> tf.dc_gain()
    0.0
    """
    j = model.state_index(state_name)
    i = model.state_index(output_name)
    den, mats, bounds = _faddeev_leverrier(model.a)
    num = np.append(_numerator(mats, bounds, i, j), 0.0)
    return TransferFunction(_strip_leading_zeros(num), den)
