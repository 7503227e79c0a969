"""Closed-form steady-state self-alignment error budget (thesis V.B–V.D).

Each term is the final value of one error source's response, written in closed form as in the
thesis: N/S level 5.18–5.24, E/W level 5.35–5.44, azimuth 5.55–5.64, combined by
root-sum-square as in 5.89–5.91. Signs follow the conventions of :mod:`app.physics.loops`;
``tests/physics/test_budget.py`` proves every term equals the steady state of the state-space
models for random sources, gains and latitudes in both hemispheres.

The closed forms are written for general gains. For the thesis design (critically damped
level loop, 5.65) the N/S factor K_bN/(ω₀²K_RN) equals 2/(ω₀√K_RN) = 2τ, the form printed in
5.19–5.24.

Differences from the printed closed forms (documented, not bugs here):

* 5.35 prints θ_E1ss = +A_BN/g; with the north accelerometer reading g θ_E + A_BN the loop
  nulls it at θ_E = −A_BN/g (the thesis quotes magnitudes).
* 5.42 (λ term of the E/W level) is printed with λ_e² cos²φ, inconsistent with its own input
  5.10 (δω_AZ2 = (λ_n²/2) Ω sin φ) and with 5.60; here θ_E8ss = (λ_n²/2) Ω sin φ ·
  K_bE cos φ/(ω₀² K_RE K_N), the consistent form.
* 5.63 prints ψ_9ss = +λ_a; an east gyro whose input axis is turned by λ_a in the sense of ψ
  (5.5: δω_E1 = +λ_a Ω cos φ, entering like ε_E, 5.57) settles at ψ = −λ_a.

Examples
--------
>>> from app.physics.earth import earth_model
>>> from app.physics.loops import ErrorSources, design_loop_gains
>>> gains = design_loop_gains(earth_model("bott1971"))
>>> b = error_budget(40.0, ErrorSources.from_api_units(), gains)
>>> round(b.level_north_south.terms_arcsec["accel_bias"], 2)
2.06
>>> round(b.azimuth.terms_arcmin["azimuth_gyro_drift"], 3)
0.9
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from app.physics.loops import ErrorSources, LoopGains, check_latitude_deg
from app.physics.units import ARCMIN_RAD, ARCSEC_RAD

__all__ = [
    "BIAS_AND_DRIFT_TERMS",
    "TERM_EQUATIONS",
    "AzimuthBudget",
    "ErrorBudget",
    "LevelBudget",
    "error_budget",
]

TERM_EQUATIONS: dict[str, dict[str, str]] = {
    "level_north_south": {
        "accel_bias": "5.18",
        "gyro_drift": "5.19",
        "initial_azimuth": "5.20",
        "initial_tilt": "5.21",
        "latitude_error": "5.22",
        "interaxis_coupling_north_gyro_lambda_e": "5.23",
        "interaxis_coupling_north_gyro_lambda_a": "5.24",
    },
    "level_east_west": {
        "accel_bias": "5.35",
        "east_gyro_drift": "5.36",
        "initial_tilt": "5.37",
        "interaxis_coupling_east_gyro_lambda_a": "5.38",
        "interaxis_coupling_east_gyro_lambda_n": "5.39",
        "initial_azimuth": "5.40",
        "azimuth_gyro_drift": "5.41",
        "interaxis_coupling_azimuth_gyro_lambda_n": "5.42",
        "latitude_error": "5.43",
        "interaxis_coupling_azimuth_gyro_lambda_e": "5.44",
    },
    "azimuth": {
        "initial_azimuth": "5.55",
        "initial_tilt": "5.56",
        "east_gyro_drift": "5.57",
        "azimuth_gyro_drift": "5.58",
        "accel_bias": "5.59",
        "interaxis_coupling_azimuth_gyro_lambda_n": "5.60",
        "latitude_error": "5.61",
        "interaxis_coupling_east_gyro_lambda_n": "5.62",
        "interaxis_coupling_east_gyro_lambda_a": "5.63",
        "interaxis_coupling_azimuth_gyro_lambda_e": "5.64",
    },
}
"""Thesis equation of every budget term, per axis (keys are the term keys)."""

BIAS_AND_DRIFT_TERMS: dict[str, tuple[str, ...]] = {
    "level_north_south": ("accel_bias", "gyro_drift"),
    "level_east_west": ("accel_bias", "azimuth_gyro_drift"),
    "azimuth": ("east_gyro_drift", "azimuth_gyro_drift"),
}
"""The terms the thesis keeps in its RSS 5.89–5.91 ("gyro drift and accelerometer bias are the
major sources of error"; latitude, initial azimuth and interaxis coupling neglected)."""


def _variance_percent(terms: dict[str, float]) -> dict[str, float]:
    total = math.fsum(v * v for v in terms.values())
    return {k: (100.0 * v * v / total if total > 0 else 0.0) for k, v in terms.items()}


@dataclass(frozen=True)
class LevelBudget:
    """Steady-state level error of one axis.

    Parameters
    ----------
    terms_arcsec : dict of str to float
        Signed steady-state error from each source, arc seconds (keys: see
        :data:`TERM_EQUATIONS`). Treat as read-only.
    rss_arcsec : float
        Root-sum-square of all terms, arc seconds (5.89/5.90 style).
    rss_bias_and_drift_arcsec : float
        RSS of only the terms the thesis keeps (:data:`BIAS_AND_DRIFT_TERMS`).

    Examples
    --------
    >>> LevelBudget({"accel_bias": 3.0, "gyro_drift": 4.0}, 5.0, 5.0).rss_arcsec
    5.0
    """

    terms_arcsec: dict[str, float]
    rss_arcsec: float
    rss_bias_and_drift_arcsec: float

    @property
    def steady_state_arcsec(self) -> float:
        """The steady-state error itself: the signed sum of the terms (superposition), ″."""
        return math.fsum(self.terms_arcsec.values())

    @property
    def variance_percent(self) -> dict[str, float]:
        """Each term's share of the variance Σ term², percent (0 for an error-free budget)."""
        return _variance_percent(self.terms_arcsec)


@dataclass(frozen=True)
class AzimuthBudget:
    """Steady-state azimuth (gyrocompass) error.

    Parameters
    ----------
    terms_arcmin : dict of str to float
        Signed steady-state error from each source, arc minutes. Treat as read-only.
    rss_arcmin : float
        Root-sum-square of all terms, arc minutes (5.91 style).
    rss_bias_and_drift_arcmin : float
        RSS of only the drift terms the thesis keeps in 5.91.

    Examples
    --------
    >>> AzimuthBudget({"east_gyro_drift": -6.0}, 6.0, 6.0).terms_arcmin["east_gyro_drift"]
    -6.0
    """

    terms_arcmin: dict[str, float]
    rss_arcmin: float
    rss_bias_and_drift_arcmin: float

    @property
    def steady_state_arcmin(self) -> float:
        """The steady-state error itself: the signed sum of the terms (superposition), ′."""
        return math.fsum(self.terms_arcmin.values())

    @property
    def variance_percent(self) -> dict[str, float]:
        """Each term's share of the variance Σ term², percent (0 for an error-free budget)."""
        return _variance_percent(self.terms_arcmin)


@dataclass(frozen=True)
class ErrorBudget:
    """Steady-state self-alignment error budget of the three axes.

    Parameters
    ----------
    latitude_deg : float
        Site latitude the budget is for, degrees.
    level_north_south : LevelBudget
        Tilt about the north/south axis θ_N (5.18–5.24).
    level_east_west : LevelBudget
        Tilt about the east/west axis θ_E (5.35–5.44).
    azimuth : AzimuthBudget
        Azimuth error ψ (5.55–5.64).

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops import ErrorSources, design_loop_gains
    >>> b = error_budget(40.0, ErrorSources(), design_loop_gains(earth_model()))
    >>> b.azimuth.rss_arcmin
    0.0
    """

    latitude_deg: float
    level_north_south: LevelBudget
    level_east_west: LevelBudget
    azimuth: AzimuthBudget


def _rss(values: dict[str, float], keys: tuple[str, ...] | None = None) -> float:
    chosen = values.values() if keys is None else (values[k] for k in keys)
    return math.sqrt(math.fsum(v * v for v in chosen))


def error_budget(latitude_deg: float, sources: ErrorSources, gains: LoopGains) -> ErrorBudget:
    """Closed-form steady-state error budget (thesis 5.18–5.24, 5.35–5.44, 5.55–5.64).

    Parameters
    ----------
    latitude_deg : float
        True site latitude, degrees; |latitude_deg| ≤ 85 (sec φ diverges at the pole).
    sources : ErrorSources
        The constant error sources (SI).
    gains : LoopGains
        Loop gains and the Earth model.

    Returns
    -------
    ErrorBudget
        Signed terms per axis (level in arcsec, azimuth in arcmin) and their RSS (5.89–5.91).

    Raises
    ------
    ValueError
        When ``latitude_deg`` is not finite or beyond ±85°.

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops import ErrorSources, design_loop_gains
    >>> gains = design_loop_gains(earth_model("bott1971"))
    >>> b = error_budget(40.0, ErrorSources.from_api_units(), gains)
    >>> round(b.azimuth.terms_arcmin["east_gyro_drift"], 2)  # 5.57, printed "6.0"
    -5.97
    """
    phi = check_latitude_deg(latitude_deg)
    earth = gains.earth
    g = earth.gravity_m_s2
    om = earth.earth_rate_rad_s
    w0_sq = g / earth.earth_radius_m
    c, s = math.cos(phi), math.sin(phi)
    psi0 = sources.initial_azimuth_rad
    dphi = sources.latitude_error_rad
    la, ln, le = sources.lambda_a_rad, sources.lambda_n_rad, sources.lambda_e_rad

    # N/S: θ_N = A_BE/g + G_N·w_N with G_N = K_bN/(ω₀²K_RN) (= 2/(ω₀√K_RN) = 2τ, 5.19).
    gn = gains.k_bn / (w0_sq * gains.k_rn)
    ns = {
        "accel_bias": sources.accel_bias_east_m_s2 / g,
        "gyro_drift": gn * sources.gyro_drift_north_rad_s,
        "initial_azimuth": gn * 0.5 * psi0**2 * om * c,
        "initial_tilt": 0.0,
        "latitude_error": gn * om * (-0.5 * dphi**2 * c - dphi * s),
        "interaxis_coupling_north_gyro_lambda_e": gn * om * (-0.5 * le**2 * c + le * s),
        "interaxis_coupling_north_gyro_lambda_a": gn * om * (-0.5 * la**2 * c),
    }

    # E/W: θ_E = −A_BN/g + G_E·w_AZ with G_E = K_bE cos φ/(ω₀²K_RE K_N) (5.41).
    ge = gains.k_be * c / (w0_sq * gains.k_re * gains.k_n)
    ew = {
        "accel_bias": -sources.accel_bias_north_m_s2 / g,
        "east_gyro_drift": 0.0,
        "initial_tilt": 0.0,
        "interaxis_coupling_east_gyro_lambda_a": 0.0,
        "interaxis_coupling_east_gyro_lambda_n": 0.0,
        "initial_azimuth": 0.0,
        "azimuth_gyro_drift": ge * sources.gyro_drift_azimuth_rad_s,
        "interaxis_coupling_azimuth_gyro_lambda_n": ge * 0.5 * ln**2 * om * s,
        "latitude_error": ge * om * (0.5 * dphi**2 * s - dphi * c),
        "interaxis_coupling_azimuth_gyro_lambda_e": ge * om * (0.5 * le**2 * s + le * c),
    }

    # Azimuth: ψ = −w_E sec φ/Ω + w_AZ/(K_N Ω) (5.57, 5.58).
    kn = gains.k_n
    az = {
        "initial_azimuth": 0.0,
        "initial_tilt": 0.0,
        "east_gyro_drift": -sources.gyro_drift_east_rad_s / (c * om),
        "azimuth_gyro_drift": sources.gyro_drift_azimuth_rad_s / (kn * om),
        "accel_bias": 0.0,
        "interaxis_coupling_azimuth_gyro_lambda_n": 0.5 * ln**2 * s / kn,
        "latitude_error": (0.5 * dphi**2 * s - dphi * c) / kn,
        "interaxis_coupling_east_gyro_lambda_n": ln * s / c,
        "interaxis_coupling_east_gyro_lambda_a": -la,
        "interaxis_coupling_azimuth_gyro_lambda_e": (0.5 * le**2 * s + le * c) / kn,
    }

    ns_arcsec = {k: v / ARCSEC_RAD for k, v in ns.items()}
    ew_arcsec = {k: v / ARCSEC_RAD for k, v in ew.items()}
    az_arcmin = {k: v / ARCMIN_RAD for k, v in az.items()}
    return ErrorBudget(
        latitude_deg=float(latitude_deg),
        level_north_south=LevelBudget(
            ns_arcsec, _rss(ns_arcsec), _rss(ns_arcsec, BIAS_AND_DRIFT_TERMS["level_north_south"])
        ),
        level_east_west=LevelBudget(
            ew_arcsec, _rss(ew_arcsec), _rss(ew_arcsec, BIAS_AND_DRIFT_TERMS["level_east_west"])
        ),
        azimuth=AzimuthBudget(
            az_arcmin, _rss(az_arcmin), _rss(az_arcmin, BIAS_AND_DRIFT_TERMS["azimuth"])
        ),
    )
