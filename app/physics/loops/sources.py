"""Error sources of a self-alignment and their Earth-rate errors (thesis V.A, 5.1–5.10).

Signs and frames: see :mod:`app.physics.loops`.

Examples
--------
>>> s = ErrorSources.from_api_units()
>>> round(s.gyro_drift_east_rad_s * 3600 * 180 / 3.141592653589793, 6)  # 0.02 °/h
0.02
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from app.physics import defaults
from app.physics.defaults import MAX_LATITUDE_DEG
from app.physics.earth import EarthModel
from app.physics.units import (
    ARCMIN_RAD,
    ARCSEC_RAD,
    DEG_PER_H_RAD_S,
    DEG_RAD,
    STANDARD_GRAVITY_M_S2,
)

__all__ = [
    "MAX_LATITUDE_DEG",
    "EarthRateErrors",
    "ErrorSources",
    "check_latitude_deg",
    "earth_rate_errors",
]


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


def _check_finite(value: float, name: str) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value)):
        raise ValueError(f"{name} must be a finite number, got {value!r}")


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
        accel_bias_north_g: float = defaults.ACCEL_BIAS_G,
        accel_bias_east_g: float = defaults.ACCEL_BIAS_G,
        gyro_drift_north_deg_per_h: float = defaults.GYRO_DRIFT_DEG_PER_H,
        gyro_drift_east_deg_per_h: float = defaults.GYRO_DRIFT_DEG_PER_H,
        gyro_drift_azimuth_deg_per_h: float = defaults.GYRO_DRIFT_DEG_PER_H,
        latitude_error_arcmin: float = defaults.LATITUDE_ERROR_ARCMIN,
        gyro_misalignment_arcsec: float = defaults.GYRO_MISALIGNMENT_ARCSEC,
        initial_azimuth_error_deg: float = defaults.INITIAL_AZIMUTH_ERROR_DEG,
        initial_tilt_arcmin: float = defaults.INITIAL_TILT_ARCMIN,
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
