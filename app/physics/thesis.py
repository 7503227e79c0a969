"""Thesis versus computed: every number printed in V.D (5.66–5.91) and VI (6.1–6.4).

The ``printed`` column is transcribed from the thesis (the reference being compared); the
``computed`` column is evaluated here by the library with the ``bott1971`` Earth preset and the
thesis's inputs (φ = 40°, ψ₀ = 1°, A_B = 1e-5 g, ε = 0.02 °/h on all three gyros, δφ = 1′,
λ = 10″, τ = 10 s and 900 s). Computed values are signed in the conventions of
:mod:`app.physics.loops`; the thesis mostly prints magnitudes. ``reason`` explains each
difference; ``kind`` classifies it as ``"agrees"``, ``"rounding"``, ``"constant"``,
``"arithmetic slip"`` or ``"convention"``.

Nothing in the library is tuned to the printed column. A docs script renders
:func:`thesis_values`.

Examples
--------
>>> rows = chapter_v_values()
>>> next(r for r in rows if r["equation"] == "5.66")["printed"]
6900.0
"""

from __future__ import annotations

from typing import TypedDict

from app.physics import defaults
from app.physics.budget import ErrorBudget, error_budget
from app.physics.earth import EarthModel, earth_model
from app.physics.loops import ErrorSources, LoopGains, design_loop_gains, earth_rate_errors
from app.physics.readout import readout_error_budget, rss
from app.physics.units import DEG_PER_H_RAD_S

__all__ = [
    "THESIS_LATITUDE_DEG",
    "ThesisValue",
    "chapter_v_values",
    "chapter_vi_values",
    "thesis_inputs",
    "thesis_values",
]

THESIS_LATITUDE_DEG: float = 40.0
"""Latitude of the thesis's worked example (V.D)."""


class ThesisValue(TypedDict):
    """One row of the comparison (see the module docstring)."""

    equation: str
    quantity: str
    printed: float
    computed: float
    unit: str
    kind: str
    reason: str


def thesis_inputs() -> tuple[EarthModel, LoopGains, ErrorSources]:
    """The Earth model, gains and error sources of the thesis's worked example (V.D).

    Returns
    -------
    tuple
        (``bott1971`` Earth model, gains designed for τ = 10 s / 900 s, the V.D sources).

    Examples
    --------
    >>> em, gains, sources = thesis_inputs()
    >>> em.preset, round(gains.k_re, 3)
    ('bott1971', 2.555)
    """
    em = earth_model("bott1971")
    gains = design_loop_gains(
        em, defaults.LEVEL_TIME_CONSTANT_S, defaults.GYROCOMPASS_TIME_CONSTANT_S
    )
    sources = ErrorSources.from_api_units(
        accel_bias_north_g=defaults.ACCEL_BIAS_G,
        accel_bias_east_g=defaults.ACCEL_BIAS_G,
        gyro_drift_north_deg_per_h=defaults.GYRO_DRIFT_DEG_PER_H,
        gyro_drift_east_deg_per_h=defaults.GYRO_DRIFT_DEG_PER_H,
        gyro_drift_azimuth_deg_per_h=defaults.GYRO_DRIFT_DEG_PER_H,
        latitude_error_arcmin=defaults.LATITUDE_ERROR_ARCMIN,
        gyro_misalignment_arcsec=defaults.GYRO_MISALIGNMENT_ARCSEC,
        initial_azimuth_error_deg=defaults.INITIAL_AZIMUTH_ERROR_DEG,
        initial_tilt_arcmin=0.0,
    )
    return em, gains, sources


def _row(
    equation: str, quantity: str, printed: float, computed: float, unit: str, kind: str, reason: str
) -> ThesisValue:
    return ThesisValue(
        equation=equation,
        quantity=quantity,
        printed=float(printed),
        computed=float(computed),
        unit=unit,
        kind=kind,
        reason=reason,
    )


_X10 = "decimal slip: the digits agree with the computed value but the printed one is 10× too small"


def chapter_v_values() -> list[ThesisValue]:
    """Printed versus computed values of thesis 4.2 (ω₀, Schuler period) and V.D (5.66–5.91).

    Returns
    -------
    list of ThesisValue
        Rows with keys equation, quantity, printed, computed, unit, kind, reason.

    Examples
    --------
    >>> rows = chapter_v_values()
    >>> round(next(r for r in rows if r["equation"] == "5.83")["computed"], 3)
    0.9
    """
    em, gains, sources = thesis_inputs()
    b: ErrorBudget = error_budget(THESIS_LATITUDE_DEG, sources, gains)
    ns = b.level_north_south.terms_arcsec
    ew = b.level_east_west.terms_arcsec
    az = b.azimuth.terms_arcmin
    w0 = em.schuler_frequency_rad_s
    wgs = earth_model("wgs84")
    rows = [
        _row(
            "4.2 text",
            "Schuler frequency ω₀ = √(g/R)",
            1.204e-3,
            w0,
            "rad/s",
            "constant",
            "bott1971 is built to reproduce the printed 1.204e-3 (the value 5.66–5.70 compute "
            f"with); the real value is {wgs.schuler_frequency_rad_s:.4e} (wgs84): the printed "
            "digits transpose 1.240",
        ),
        _row(
            "4.2 text",
            "Schuler period",
            84.4,
            em.schuler_period_min,
            "min",
            "constant",
            f"84.4 min is right for the real ω₀ (wgs84 gives {wgs.schuler_period_min:.2f} min) "
            "but inconsistent with the printed ω₀ = 1.204e-3, which gives 86.98 min",
        ),
        _row(
            "5.66",
            "K_RN = (1/τ)²/ω₀²",
            6900,
            gains.k_rn,
            "1",
            "rounding",
            "rounded to two significant figures",
        ),
        _row(
            "5.67",
            "K_bN = 2ω₀√K_RN",
            0.20,
            gains.k_bn,
            "1/s",
            "agrees",
            "exactly 2/τ for the critically damped design",
        ),
        _row("5.68", "K_bE = 3α", 0.00333, gains.k_be, "1/s", "rounding", "3/900 s truncated"),
        _row(
            "5.69",
            "K_RE = 3α²/ω₀²",
            2.56,
            gains.k_re,
            "1",
            "rounding",
            "2.55496 printed as 2.56 (rounded up, as from 3α²/ω₀² = 3.704e-6/1.4496e-6 = 2.5550)",
        ),
        _row(
            "5.70",
            "K_N = α³/(ω₀²K_RE Ω)",
            5.07,
            gains.k_n,
            "1",
            "rounding",
            "the thesis evaluated it with the rounded K_RE = 2.56 (giving 5.069); exactly "
            "K_N = α/(3Ω) = 5.079",
        ),
        _row(
            "5.71",
            "θ_N1ss accelerometer bias A_BE/g",
            2.06,
            ns["accel_bias"],
            "arcsec",
            "rounding",
            "1e-5 rad = 2.0626″",
        ),
        _row(
            "5.72",
            "θ_N2ss north gyro drift 2ε_N/(ω₀√K_RN)",
            0.4,
            ns["gyro_drift"],
            "arcsec",
            "agrees",
            "2ε_Nτ = 2 × 0.02″/s × 10 s",
        ),
        _row(
            "5.73",
            "θ_N3ss initial azimuth ψ₀²Ω cos φ/(ω₀√K_RN)",
            0.032,
            ns["initial_azimuth"],
            "arcsec",
            "arithmetic slip",
            "5.20 evaluates to 0.0351″ with any Ω between 15.00 and 15.04 °/h; 0.032 is not "
            "reproducible",
        ),
        _row(
            "5.74",
            "θ_N5ss latitude error",
            0.0562,
            ns["latitude_error"],
            "arcsec",
            "rounding",
            "0.05625″ truncated; negative in our sign convention (δφ = set − true latitude), "
            "as 5.22 itself gives",
        ),
        _row(
            "5.75",
            "θ_N6ss interaxis coupling λ_e (north gyro)",
            0.00935,
            ns["interaxis_coupling_north_gyro_lambda_e"],
            "arcsec",
            "rounding",
            "5.23 gives 0.009374″; the third digit is off by a rounding slip",
        ),
        _row(
            "5.76",
            "θ_N7ss interaxis coupling λ_a (north gyro)",
            2.7e-8,
            ns["interaxis_coupling_north_gyro_lambda_a"],
            "arcsec",
            "arithmetic slip",
            "5.24 gives −2.71e-7″: " + _X10,
        ),
        _row(
            "5.77",
            "θ_E1ss accelerometer bias A_BN/g",
            2.06,
            ew["accel_bias"],
            "arcsec",
            "convention",
            "magnitude agrees (2.0626″); the sign is − because the north accelerometer reading "
            "gθ_E + A_BN is nulled at θ_E = −A_BN/g (the thesis's 5.25/5.35 drop the sign)",
        ),
        _row(
            "5.78",
            "θ_E7ss azimuth gyro drift ε_AZ K_bE cos φ/(ω₀²K_RE K_N)",
            2.68,
            ew["azimuth_gyro_drift"],
            "arcsec",
            "arithmetic slip",
            "5.41 gives 2.715″ (2.712″ with the thesis's rounded gains); 2.68 is not reproducible",
        ),
        _row(
            "5.79",
            "θ_E8ss interaxis coupling λ_n (azimuth gyro)",
            3.62e-6,
            ew["interaxis_coupling_azimuth_gyro_lambda_n"],
            "arcsec",
            "arithmetic slip",
            "5.42 is printed with λ_e² cos²φ, inconsistent with its input 5.10 "
            "(λ_n²/2)Ω sin φ; the consistent form gives 1.54e-6″ and even the printed form "
            "gives only 1.84e-6″",
        ),
        _row(
            "5.80",
            "θ_E9ss latitude error",
            0.45,
            ew["latitude_error"],
            "arcsec",
            "rounding",
            "5.43 gives −0.4548″ (magnitude printed)",
        ),
        _row(
            "5.81",
            "θ_E10ss interaxis coupling λ_e (azimuth gyro)",
            0.0076,
            ew["interaxis_coupling_azimuth_gyro_lambda_e"],
            "arcsec",
            "arithmetic slip",
            "5.44 gives 0.0758″: " + _X10,
        ),
        _row(
            "5.82",
            "ψ_3ss east gyro drift −ε_E sec φ/Ω",
            6.0,
            az["east_gyro_drift"],
            "arcmin",
            "rounding",
            "5.57 gives −5.968′ (magnitude rounded)",
        ),
        _row(
            "5.83",
            "ψ_4ss azimuth gyro drift ε_AZ/(K_N Ω)",
            0.9,
            az["azimuth_gyro_drift"],
            "arcmin",
            "agrees",
            "exactly 3ε_AZ τ = 54″ for the design gains",
        ),
        _row(
            "5.84",
            "ψ_6ss interaxis coupling λ_n (azimuth gyro)",
            5.12e-9,
            az["interaxis_coupling_azimuth_gyro_lambda_n"],
            "arcmin",
            "arithmetic slip",
            "5.60 gives 5.11e-7′: the digits agree, the exponent is off by 10⁻²",
        ),
        _row(
            "5.85",
            "ψ_7ss latitude error",
            0.15,
            az["latitude_error"],
            "arcmin",
            "rounding",
            "5.61 gives −0.1508′ (magnitude printed)",
        ),
        _row(
            "5.86",
            "ψ_8ss interaxis coupling λ_n tan φ (east gyro)",
            0.0139,
            az["interaxis_coupling_east_gyro_lambda_n"],
            "arcmin",
            "arithmetic slip",
            "10″ × tan 40° = 0.1398′: " + _X10,
        ),
        _row(
            "5.87",
            "ψ_9ss interaxis coupling λ_a (east gyro)",
            0.0166,
            az["interaxis_coupling_east_gyro_lambda_a"],
            "arcmin",
            "arithmetic slip",
            "λ_a = 10″ = 0.1667′: " + _X10 + "; the sign is − (5.63 prints +λ_a; a "
            "λ_a-turned east gyro axis behaves like ψ = +λ_a, which the loop removes)",
        ),
        _row(
            "5.88",
            "ψ_10ss interaxis coupling λ_e (azimuth gyro)",
            0.0026,
            az["interaxis_coupling_azimuth_gyro_lambda_e"],
            "arcmin",
            "arithmetic slip",
            "5.64 gives 0.0251′: decimal slip, the printed value is about 10× too small "
            "(and its last digit is off)",
        ),
        _row(
            "5.89",
            "θ_Nss RSS (bias and drift, as the thesis selects)",
            2.09,
            b.level_north_south.rss_bias_and_drift_arcsec,
            "arcsec",
            "rounding",
            "√(2.0626² + 0.4²) = 2.101″; the printed terms give 2.098 (truncated to 2.09). "
            f"All terms: {b.level_north_south.rss_arcsec:.3f}″",
        ),
        _row(
            "5.90",
            "θ_Ess RSS (bias and azimuth drift, as the thesis selects)",
            3.32,
            b.level_east_west.rss_bias_and_drift_arcsec,
            "arcsec",
            "arithmetic slip",
            "√(2.0626² + 2.715²) = 3.409″; even the printed terms give 3.38″. "
            f"All terms: {b.level_east_west.rss_arcsec:.3f}″",
        ),
        _row(
            "5.91",
            "ψ_ss RSS (drifts, as the thesis selects)",
            6.07,
            b.azimuth.rss_bias_and_drift_arcmin,
            "arcmin",
            "rounding",
            "√(5.968² + 0.9²) = 6.036′; the printed 6.07 comes from the rounded 6.0′ of 5.82. "
            f"All terms: {b.azimuth.rss_arcmin:.3f}′",
        ),
    ]
    return rows


def chapter_vi_values() -> list[ThesisValue]:
    """Printed versus computed values of thesis 6.1–6.4.

    Returns
    -------
    list of ThesisValue
        Rows with keys equation, quantity, printed, computed, unit, kind, reason.

    Examples
    --------
    >>> rows = chapter_vi_values()
    >>> round(next(r for r in rows if r["equation"] == "6.4")["computed"], 1)
    8.5
    """
    em, gains, sources = thesis_inputs()
    d = earth_rate_errors(THESIS_LATITUDE_DEG, sources, em)
    b = error_budget(THESIS_LATITUDE_DEG, sources, gains)
    bridge = readout_error_budget(b, "synchro_bridge", mounting_repeatability_arcsec=0.0)
    indicator = readout_error_budget(b, "angle_indicator", mounting_repeatability_arcsec=0.0)
    omega_deg_h = em.earth_rate_rad_s / DEG_PER_H_RAD_S
    psi0 = sources.initial_azimuth_rad
    no_cos_n = 0.5 * psi0**2 * omega_deg_h
    no_cos_e = psi0 * omega_deg_h
    return [
        _row(
            "6.1",
            "δω_N = (ψ₀²/2) Ω cos φ, ψ₀ = 1°",
            0.00225,
            d.north_from_initial_azimuth_rad_s / DEG_PER_H_RAD_S,
            "deg/h",
            "arithmetic slip",
            f"5.2 at 40° gives 0.00175 °/h; dropping cos φ gives {no_cos_n:.5f}, still not "
            "0.00225. The conclusion (well below the 0.02 °/h drift) holds",
        ),
        _row(
            "6.2",
            "δω_E = ψ₀ Ω cos φ, ψ₀ = 1°",
            0.261,
            d.east_from_initial_azimuth_rad_s / DEG_PER_H_RAD_S,
            "deg/h",
            "arithmetic slip",
            f"5.1 at 40° gives 0.201 °/h; the printed value is ψ₀Ω without cos φ "
            f"({no_cos_e:.4f} with 15.04 °/h, 0.2618 with 15 °/h, truncated). The conclusion "
            "(two orders above the north gyro's error) holds",
        ),
        _row(
            "6.3",
            "tilt table level σ after one platform (synchro bridge)",
            6.0,
            bridge.level_arcmin,
            "arcmin",
            "rounding",
            "√(pickoff 6′² + platform level² + bridge 10″²); the 6′ pickoff dominates. With "
            f"the 6′ angle indicator instead: {indicator.level_arcmin:.2f}′",
        ),
        _row(
            "6.4",
            "tilt table azimuth σ after one platform (synchro bridge)",
            8.5,
            bridge.azimuth.total_arcmin,
            "arcmin",
            "rounding",
            "√(platform 6.04′² + pickoff 6′² + bridge 10″²); the printed √(6² + 6²) = 8.49 "
            "rounds the platform's 6.07′ to 6′ and has no readout-device term, i.e. assumes "
            f"the synchro bridge. With the 6′ angle indicator: {indicator.azimuth.total_arcmin:.2f}′"
            f" (≈ √(6² + 6² + 6²) = {rss(6.0, 6.0, 6.0):.2f}′)",
        ),
    ]


def thesis_values() -> list[ThesisValue]:
    """All rows: :func:`chapter_v_values` followed by :func:`chapter_vi_values`.

    Returns
    -------
    list of ThesisValue
        The comparison table.

    Examples
    --------
    >>> len(thesis_values()) == len(chapter_v_values()) + len(chapter_vi_values())
    True
    """
    return chapter_v_values() + chapter_vi_values()
