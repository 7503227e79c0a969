"""The analysis calculators: one computation behind each page, API endpoint and procedure.

Thin: converts the interface schemas to the physics/stats core's SI inputs and back.
"""

from __future__ import annotations

from app.physics.budget import ErrorBudget, error_budget
from app.physics.earth import EarthModel, earth_model
from app.physics.loops import ErrorSources, LoopGains, design_loop_gains
from app.physics.response import alignment_response
from app.schemas.analysis import (
    AcceptanceIn,
    AcceptanceOut,
    AcceptanceRisks,
    AlignmentResponseIn,
    AlignmentResponseOut,
    AzimuthBudgetOut,
    EarthIn,
    EarthOut,
    ErrorBudgetIn,
    ErrorBudgetOut,
    GuardbandOut,
    LevelBudgetOut,
    LoopGainsIn,
    LoopGainsOut,
    PlatformsRequiredIn,
    PlatformsRequiredOut,
)
from app.stats.acceptance import (
    AcceptanceResult,
    acceptance_given_table_offset,
    acceptance_probabilities,
    guardband_for_false_accept,
    table_sigma_from_platforms,
)
from app.stats.averaging import platforms_required

__all__ = [
    "DEFAULT_PLATFORMS_AVERAGED",
    "budget_out",
    "compute_acceptance",
    "compute_alignment_response",
    "compute_error_budget",
    "compute_loop_gains",
    "compute_platforms_required",
    "earth_from",
    "error_budget_for",
    "gains_for",
    "sources_for",
]

DEFAULT_PLATFORMS_AVERAGED = 4


def earth_from(spec: EarthIn) -> EarthModel:
    return earth_model(
        spec.preset,
        earth_rate_rad_s=spec.earth_rate_rad_s,
        gravity_m_s2=spec.gravity_m_s2,
        earth_radius_m=spec.earth_radius_m,
    )


def gains_for(params: LoopGainsIn | ErrorBudgetIn) -> LoopGains:
    """Loop gains from a request's time constants and Earth model (5.65–5.70)."""
    return design_loop_gains(
        earth_from(params.earth), params.level_time_constant_s, params.gyrocompass_time_constant_s
    )


def compute_loop_gains(params: LoopGainsIn) -> LoopGainsOut:
    """Loop gains from the time constants (thesis 5.65–5.70)."""
    gains = gains_for(params)
    earth = gains.earth
    return LoopGainsOut(
        k_rn=gains.k_rn,
        k_bn=gains.k_bn,
        k_re=gains.k_re,
        k_be=gains.k_be,
        k_n=gains.k_n,
        schuler_frequency_rad_s=earth.schuler_frequency_rad_s,
        schuler_period_min=earth.schuler_period_min,
        level_time_constant_s=params.level_time_constant_s,
        gyrocompass_time_constant_s=params.gyrocompass_time_constant_s,
        earth=EarthOut(
            preset=earth.preset,
            earth_rate_rad_s=earth.earth_rate_rad_s,
            gravity_m_s2=earth.gravity_m_s2,
            earth_radius_m=earth.earth_radius_m,
        ),
    )


def sources_for(params: ErrorBudgetIn, initial_tilt_arcmin: float = 30.0) -> ErrorSources:
    """The error sources of a request, in the core's SI units."""
    return ErrorSources.from_api_units(
        accel_bias_north_g=params.accel_bias_north_g,
        accel_bias_east_g=params.accel_bias_east_g,
        gyro_drift_north_deg_per_h=params.gyro_drift_north_deg_per_h,
        gyro_drift_east_deg_per_h=params.gyro_drift_east_deg_per_h,
        gyro_drift_azimuth_deg_per_h=params.gyro_drift_azimuth_deg_per_h,
        latitude_error_arcmin=params.latitude_error_arcmin,
        gyro_misalignment_arcsec=params.gyro_misalignment_arcsec,
        initial_azimuth_error_deg=params.initial_azimuth_error_deg,
        initial_tilt_arcmin=initial_tilt_arcmin,
    )


def budget_out(budget: ErrorBudget) -> ErrorBudgetOut:
    """The API shape of an error budget."""
    return ErrorBudgetOut(
        level_north_south=LevelBudgetOut(
            terms_arcsec=budget.level_north_south.terms_arcsec,
            rss_arcsec=budget.level_north_south.rss_arcsec,
        ),
        level_east_west=LevelBudgetOut(
            terms_arcsec=budget.level_east_west.terms_arcsec,
            rss_arcsec=budget.level_east_west.rss_arcsec,
        ),
        azimuth=AzimuthBudgetOut(
            terms_arcmin=budget.azimuth.terms_arcmin, rss_arcmin=budget.azimuth.rss_arcmin
        ),
    )


def error_budget_for(params: ErrorBudgetIn) -> ErrorBudget:
    """The core's error budget for a request (the page also combines it with the readout)."""
    return error_budget(params.latitude_deg, sources_for(params), gains_for(params))


def compute_error_budget(params: ErrorBudgetIn) -> ErrorBudgetOut:
    """Steady-state error budget (thesis 5.18–5.24, 5.35–5.44, 5.55–5.64, 5.89–5.91)."""
    return budget_out(error_budget_for(params))


def compute_alignment_response(params: AlignmentResponseIn) -> AlignmentResponseOut:
    """Time response of level and azimuth during alignment, with its steady state."""
    gains = gains_for(params)
    sources = sources_for(params, params.initial_tilt_arcmin)
    response = alignment_response(
        params.latitude_deg,
        sources,
        gains,
        params.duration_s,
        params.sample_interval_s,
        params.model,
    )
    return AlignmentResponseOut(
        model=response.model,
        time_s=response.time_s.tolist(),
        level_north_south_arcsec=response.level_north_south_arcsec.tolist(),
        level_east_west_arcsec=response.level_east_west_arcsec.tolist(),
        azimuth_arcmin=response.azimuth_arcmin.tolist(),
        steady_state=budget_out(error_budget(params.latitude_deg, sources, gains)),
    )


def _risks(result: AcceptanceResult) -> AcceptanceRisks:
    return AcceptanceRisks(
        p_good=result.p_good,
        p_accept=result.p_accept,
        p_accept_and_good=result.p_accept_and_good,
        p_accept_given_good=result.p_accept_given_good,
        p_accept_given_bad=result.p_accept_given_bad,
        false_accept=result.false_accept,
        false_reject=result.false_reject,
    )


def compute_acceptance(params: AcceptanceIn) -> AcceptanceOut:
    """Acceptance-test decision risks (thesis 7.1–7.12, Tables III–V), exact."""
    n: int | None
    if params.table_sigma_arcmin is not None:
        n = None
        table_sigma = params.table_sigma_arcmin
    else:
        n = params.platforms_averaged or DEFAULT_PLATFORMS_AVERAGED
        table_sigma = table_sigma_from_platforms(params.platform_sigma_arcmin, n)
    result = acceptance_probabilities(
        params.platform_sigma_arcmin,
        params.acceptance_limit_arcmin,
        table_sigma,
        params.guardband_arcmin,
    )
    recommended = None
    if params.target_false_accept is not None:
        solution = guardband_for_false_accept(
            params.platform_sigma_arcmin,
            params.acceptance_limit_arcmin,
            table_sigma,
            params.target_false_accept,
        )
        recommended = GuardbandOut(
            guardband_arcmin=solution.guardband_arcmin,
            status=solution.status,
            target=solution.target,
            achieved=solution.achieved,
            message=solution.message,
        )
    given = None
    if params.table_offset_arcmin is not None:
        offset_sigma = (
            params.table_offset_sigma_arcmin
            if params.table_offset_sigma_arcmin is not None
            else table_sigma
        )
        given = _risks(
            acceptance_given_table_offset(
                params.platform_sigma_arcmin,
                params.acceptance_limit_arcmin,
                params.table_offset_arcmin,
                offset_sigma,
                params.guardband_arcmin,
            )
        )
    return AcceptanceOut(
        **_risks(result).model_dump(),
        table_sigma_arcmin=result.table_sigma_arcmin,
        total_sigma_arcmin=result.total_sigma_arcmin,
        platforms_averaged=n,
        guardband_arcmin=result.guardband_arcmin,
        test_limit_arcmin=result.test_limit_arcmin,
        recommended_guardband=recommended,
        given_table_offset=given,
        note=(
            "These probabilities are averages over tables aligned the same way; "
            "for one table whose offset has been estimated from its logbook, "
            "give table_offset_arcmin."
        ),
    )


def compute_platforms_required(params: PlatformsRequiredIn) -> PlatformsRequiredOut:
    """Platforms to average, n = (cσ/k)² (thesis 6.5–6.6)."""
    result = platforms_required(
        params.platform_sigma_arcmin, params.half_interval_arcmin, params.confidence
    )
    return PlatformsRequiredOut(
        platforms=result.platforms, platforms_exact=result.platforms_exact, c=result.c
    )
