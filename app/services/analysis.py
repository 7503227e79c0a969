"""The analysis calculators: one computation behind each page, API endpoint and procedure.

Thin: converts the interface schemas to the physics/stats core's SI inputs and back.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from app.physics import defaults
from app.physics.budget import ErrorBudget, error_budget
from app.physics.earth import EarthModel, earth_model
from app.physics.loops import ErrorSources, LoopGains, design_loop_gains, loop_roots
from app.physics.readout import readout_error_budget
from app.physics.response import EndState, alignment_response, compare_rough_alignment
from app.physics.units import DEG_PER_H_RAD_S
from app.schemas.analysis import (
    AcceptanceCurveIn,
    AcceptanceCurveOut,
    AcceptanceIn,
    AcceptanceOut,
    AcceptanceRisks,
    AlignmentResponseIn,
    AlignmentResponseOut,
    AxisReadoutOut,
    AzimuthBudgetOut,
    ConfidenceCurveOut,
    EarthIn,
    EarthOut,
    ErrorBudgetIn,
    ErrorBudgetOut,
    GuardbandOut,
    LevelBudgetOut,
    LoopGainsIn,
    LoopGainsOut,
    PlatformsRequiredCurveIn,
    PlatformsRequiredCurveOut,
    PlatformsRequiredIn,
    PlatformsRequiredOut,
    ReadoutCombinationIn,
    ReadoutCombinationOut,
    ReadoutDeviceOut,
    RootOut,
    SitePlatformIn,
    SmallAngleIn,
    SmallAngleOut,
    SmallAngleRowOut,
)
from app.schemas.platform_tests import (
    AccelAxisOut,
    AccelReadingOut,
    AccelScaleFactorIn,
    AccelScaleFactorOut,
    GyroDriftTestIn,
    GyroDriftTestOut,
    ShortTermDriftTestIn,
    ShortTermDriftTestOut,
    SynchroAnglesOut,
    SynchroChannelOut,
    SynchroLinearityIn,
    SynchroLinearityOut,
    SynchroNullIn,
    SynchroNullOut,
)
from app.sim.actions import ACTIONS
from app.sim.limits import ACCEPTANCE_TEST_LIMITS
from app.sim.platform import PLATFORM_MODELS
from app.stats.acceptance import (
    acceptance_curve,
    acceptance_given_table_offset,
    acceptance_probabilities,
    guardband_for_false_accept,
    table_sigma_from_platforms,
)
from app.stats.averaging import confidence_curves, platforms_required
from app.stats.platform_tests import (
    AccelReading,
    SynchroPoint,
    accel_scale_factor_test,
    gyro_drift_test,
    short_term_drift_test,
    synchro_linearity_test,
    synchro_null_test,
)

__all__ = [
    "ACCEPTANCE_TEST_ACTIONS",
    "DEFAULT_PLATFORMS_AVERAGED",
    "acceptance_results_of_readings",
    "budget_out",
    "compute_accel_scale_factor_test",
    "compute_acceptance",
    "compute_acceptance_curve",
    "compute_alignment_response",
    "compute_error_budget",
    "compute_gyro_drift_test",
    "compute_loop_gains",
    "compute_platforms_required",
    "compute_platforms_required_curve",
    "compute_readout_combination",
    "compute_short_term_drift_test",
    "compute_small_angle",
    "compute_synchro_linearity_test",
    "compute_synchro_null_test",
    "earth_from",
    "error_budget_for",
    "gains_for",
    "sources_for",
]

DEFAULT_PLATFORMS_AVERAGED = defaults.PLATFORMS_AVERAGED


def earth_from(spec: EarthIn) -> EarthModel:
    return earth_model(
        spec.preset,
        earth_rate_rad_s=spec.earth_rate_rad_s,
        gravity_m_s2=spec.gravity_m_s2,
        earth_radius_m=spec.earth_radius_m,
    )


def gains_for(params: LoopGainsIn | ErrorBudgetIn | SmallAngleIn) -> LoopGains:
    """Loop gains from a request's time constants and Earth model (5.65–5.70)."""
    return design_loop_gains(
        earth_from(params.earth), params.level_time_constant_s, params.gyrocompass_time_constant_s
    )


def compute_loop_gains(params: LoopGainsIn) -> LoopGainsOut:
    """Loop gains from the time constants (thesis 5.65–5.70)."""
    gains = gains_for(params)
    earth = gains.earth
    roots = loop_roots(gains)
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
        level_roots_per_s=[RootOut(real_per_s=z.real, imag_per_s=z.imag) for z in roots.level],
        gyrocompass_roots_per_s=[
            RootOut(real_per_s=z.real, imag_per_s=z.imag) for z in roots.gyrocompass
        ],
        level_design_root_per_s=roots.level_design_root_per_s,
        gyrocompass_design_root_per_s=roots.gyrocompass_design_root_per_s,
    )


def sources_for(
    params: SitePlatformIn,
    initial_tilt_arcmin: float = defaults.INITIAL_TILT_ARCMIN,
    initial_azimuth_error_deg: float | None = None,
) -> ErrorSources:
    """The error sources of a request, in the core's SI units.

    ψ₀ is ``initial_azimuth_error_deg`` if given, else the request's own (error budget and
    alignment response), else 0.
    """
    if initial_azimuth_error_deg is None:
        initial_azimuth_error_deg = getattr(params, "initial_azimuth_error_deg", 0.0)
    return ErrorSources.from_api_units(
        accel_bias_north_g=params.accel_bias_north_g,
        accel_bias_east_g=params.accel_bias_east_g,
        gyro_drift_north_deg_per_h=params.gyro_drift_north_deg_per_h,
        gyro_drift_east_deg_per_h=params.gyro_drift_east_deg_per_h,
        gyro_drift_azimuth_deg_per_h=params.gyro_drift_azimuth_deg_per_h,
        latitude_error_arcmin=params.latitude_error_arcmin,
        gyro_misalignment_arcsec=params.gyro_misalignment_arcsec,
        initial_azimuth_error_deg=initial_azimuth_error_deg,
        initial_tilt_arcmin=initial_tilt_arcmin,
    )


def budget_out(budget: ErrorBudget) -> ErrorBudgetOut:
    """The API shape of an error budget."""
    # The response models read the budget's fields and properties by name (from_attributes).
    return ErrorBudgetOut(
        level_north_south=LevelBudgetOut.model_validate(budget.level_north_south),
        level_east_west=LevelBudgetOut.model_validate(budget.level_east_west),
        azimuth=AzimuthBudgetOut.model_validate(budget.azimuth),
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
        samples=int(response.time_s.size),
        steady_state=budget_out(error_budget(params.latitude_deg, sources, gains)),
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
        given = AcceptanceRisks.model_validate(
            acceptance_given_table_offset(
                params.platform_sigma_arcmin,
                params.acceptance_limit_arcmin,
                params.table_offset_arcmin,
                offset_sigma,
                params.guardband_arcmin,
            )
        )
    return AcceptanceOut(
        **AcceptanceRisks.model_validate(result).model_dump(),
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


def compute_readout_combination(params: ReadoutCombinationIn) -> ReadoutCombinationOut:
    """What a table aligned to one platform inherits, per readout device (thesis 6.3–6.4)."""
    budget = error_budget_for(params)
    devices = []
    for device in params.readout_devices:
        r = readout_error_budget(
            budget,
            device,
            pickoff_synchro_arcmin=params.pickoff_synchro_arcmin,
            mounting_repeatability_arcsec=params.mounting_repeatability_arcsec,
        )
        devices.append(
            ReadoutDeviceOut(
                readout_device=r.readout_device,
                readout_device_arcmin=r.azimuth.readout_device_arcmin,
                level_arcmin=r.level_arcmin,
                level_north_south=AxisReadoutOut.model_validate(r.level_north_south),
                level_east_west=AxisReadoutOut.model_validate(r.level_east_west),
                azimuth=AxisReadoutOut.model_validate(r.azimuth),
            )
        )
    return ReadoutCombinationOut(devices=devices)


def _end_out(end: EndState) -> dict[str, float]:
    return {
        "level_north_south_arcsec": end.level_north_south_arcsec,
        "level_east_west_arcsec": end.level_east_west_arcsec,
        "azimuth_arcmin": end.azimuth_arcmin,
    }


def _minutes(seconds: float | None) -> float | None:
    return None if seconds is None else seconds / 60.0


def compute_small_angle(params: SmallAngleIn) -> SmallAngleOut:
    """Linear against nonlinear gyrocompassing from several rough alignments (thesis IV)."""
    gains = gains_for(params)
    sources = sources_for(params, params.initial_tilt_arcmin, 0.0)  # ψ₀ set per row
    rows = compare_rough_alignment(
        params.latitude_deg,
        sources,
        gains,
        tuple(params.initial_azimuth_errors_deg),
        params.duration_s,
        params.sample_interval_s,
        params.settle_tolerance_arcmin,
    )
    return SmallAngleOut(
        duration_s=params.duration_s,
        duration_min=params.duration_s / 60.0,
        settle_tolerance_arcmin=params.settle_tolerance_arcmin,
        rows=[
            SmallAngleRowOut.model_validate(
                {
                    "initial_azimuth_deg": r.initial_azimuth_deg,
                    "linear_final": _end_out(r.linear_final),
                    "nonlinear_final": _end_out(r.nonlinear_final),
                    "final_difference": _end_out(r.final_difference),
                    "max_azimuth_difference_arcmin": r.max_azimuth_difference_arcmin,
                    "max_level_north_south_difference_arcsec": (
                        r.max_level_north_south_difference_arcsec
                    ),
                    "max_level_east_west_difference_arcsec": (
                        r.max_level_east_west_difference_arcsec
                    ),
                    "settling_time_linear_s": r.settling_time_linear_s,
                    "settling_time_nonlinear_s": r.settling_time_nonlinear_s,
                    "settling_time_linear_min": _minutes(r.settling_time_linear_s),
                    "settling_time_nonlinear_min": _minutes(r.settling_time_nonlinear_s),
                    "small_angle_holds": r.small_angle_holds,
                }
            )
            for r in rows
        ],
    )


def compute_acceptance_curve(params: AcceptanceCurveIn) -> AcceptanceCurveOut:
    """Acceptance risks against the number of platforms averaged (thesis VII.B)."""
    curve = acceptance_curve(
        params.platform_sigma_arcmin,
        params.acceptance_limit_arcmin,
        params.platforms_averaged,
        params.guardband_arcmin,
    )
    rs = curve.results
    return AcceptanceCurveOut(
        platforms_averaged=list(curve.platforms_averaged),
        table_sigma_arcmin=[r.table_sigma_arcmin for r in rs],
        total_sigma_arcmin=[r.total_sigma_arcmin for r in rs],
        p_good=rs[0].p_good,
        p_accept=[r.p_accept for r in rs],
        p_accept_and_good=[r.p_accept_and_good for r in rs],
        p_accept_given_good=[r.p_accept_given_good for r in rs],
        p_accept_given_bad=[r.p_accept_given_bad for r in rs],
        false_accept=[r.false_accept for r in rs],
        false_reject=[r.false_reject for r in rs],
    )


def compute_platforms_required_curve(params: PlatformsRequiredCurveIn) -> PlatformsRequiredCurveOut:
    """Half-interval of the mean against n per confidence level (Figures 19–20, eq 6.6)."""
    curves = confidence_curves(
        params.platform_sigma_arcmin,
        list(range(1, params.max_platforms + 1)),
        tuple(params.confidences),
    )
    return PlatformsRequiredCurveOut(
        platforms=[int(n) for n in curves.platforms],
        curves=[
            ConfidenceCurveOut(confidence=g, c=c, half_interval_arcmin=row.tolist())
            for g, c, row in zip(
                curves.confidences, curves.c, curves.half_interval_arcmin, strict=True
            )
        ],
    )


# -- the acceptance tests of a repaired platform (thesis VII.A) --------------------------------


def compute_accel_scale_factor_test(params: AccelScaleFactorIn) -> AccelScaleFactorOut:
    """Accelerometer scale factor test: readings against −g sin T …, scale factor errors (VII.A.2)."""
    result = accel_scale_factor_test(
        [AccelReading(r.axis, r.tilt_deg, r.azimuth_deg, r.accel_g) for r in params.readings],
        params.limit_g,
        params.local_gravity_g,
    )
    return AccelScaleFactorOut(
        readings=[AccelReadingOut.model_validate(r) for r in result.readings],
        axes=[AccelAxisOut.model_validate(a) for a in result.axes],
        limit_g=result.limit_g,
        local_gravity_g=result.local_gravity_g,
        verdict=result.verdict,
        limit_source=ACCEPTANCE_TEST_LIMITS["accel_scale_factor_g"].source,
    )


def compute_synchro_null_test(params: SynchroNullIn) -> SynchroNullOut:
    """Synchro null test: each pickoff at the table's zero against the limits (VII.A.4)."""
    result = synchro_null_test(
        params.azimuth_arcmin,
        params.level_north_south_arcmin,
        params.level_east_west_arcmin,
        params.azimuth_limit_arcmin,
        params.level_limit_arcmin,
    )
    return SynchroNullOut(
        channels=[SynchroChannelOut.model_validate(c) for c in result.channels],
        verdict=result.verdict,
    )


def compute_synchro_linearity_test(params: SynchroLinearityIn) -> SynchroLinearityOut:
    """Synchro linearity test: the pickoffs against the table's angles (VII.A.5)."""
    result = synchro_linearity_test(
        [
            SynchroPoint(
                p.table_tilt_deg,
                p.table_azimuth_deg,
                p.azimuth_arcmin,
                p.level_north_south_arcmin,
                p.level_east_west_arcmin,
            )
            for p in params.points
        ],
        params.azimuth_limit_arcmin,
        params.level_limit_arcmin,
    )
    return SynchroLinearityOut(
        expected=[
            SynchroAnglesOut(
                azimuth_arcmin=az, level_north_south_arcmin=ns, level_east_west_arcmin=ew
            )
            for az, ns, ew in result.expected_arcmin
        ],
        channels=[SynchroChannelOut.model_validate(c) for c in result.channels],
        verdict=result.verdict,
    )


_SHEET = PLATFORM_MODELS["LN-12"]
"""The data sheet whose short-term drift process gives the drift test's run length to resolve."""
_LONGEST_RUN_S = float(
    next(p for p in ACTIONS["gyro_drift_test"].params if p.name == "duration_s").maximum or 86400.0
)
"""The longest gyro drift test run the bench records, s (its ``duration_s`` range)."""


def _drift_limit(gyro: str, given: float | None) -> tuple[float, str]:
    """A gyro drift limit and where it comes from: ``given``, else Table II's for the gyro."""
    if given is not None:
        return given, "given"
    key = "gyro_drift_azimuth_deg_per_h" if gyro == "azimuth" else "gyro_drift_level_deg_per_h"
    limit = ACCEPTANCE_TEST_LIMITS[key]
    return limit.value, limit.source


def compute_gyro_drift_test(params: GyroDriftTestIn) -> GyroDriftTestOut:
    """Gyro drift test: the drift run less the Earth rate the heading lets in (VII.A.3)."""
    limit, limit_source = _drift_limit(params.gyro, params.limit_deg_per_h)
    i = ("north", "east", "azimuth").index(params.gyro)
    result = gyro_drift_test(
        params.gyro,
        params.drift_estimate_deg_per_h,
        params.drift_estimate_std_error_deg_per_h,
        params.slewed_deg,
        params.table_azimuth_deg,
        params.azimuth_synchro_start_arcmin,
        params.azimuth_synchro_end_arcmin,
        params.latitude_deg,
        limit,
        params.heading_sigma_arcmin,
        earth_from(params.earth).earth_rate_rad_s,
        wander_std_error_deg_per_h=params.drift_wander_std_error_deg_per_h,
        table_tilt_deg=params.table_tilt_deg,
        # the data sheet's process (the LN-12, the bench's only model) for the run length
        short_term_sigma_deg_per_h=_SHEET.gyro_short_term_sigma_rad_s[i] / DEG_PER_H_RAD_S,
        correlation_time_s=_SHEET.short_term_drift_correlation_time_s,
        max_run_s=_LONGEST_RUN_S,
    )
    return GyroDriftTestOut(
        **{f: getattr(result, f) for f in GyroDriftTestOut.model_fields if f != "limit_source"},
        limit_source=limit_source,
    )


def compute_short_term_drift_test(params: ShortTermDriftTestIn) -> ShortTermDriftTestOut:
    """Short-term drift: Table II's footnote measurement against Table II (VII.A.3)."""
    limit, limit_source = _drift_limit(params.gyro, params.limit_deg_per_h)
    result = short_term_drift_test(
        params.readings_deg_per_h,
        limit,
        params.window_s,
        params.false_reject,
    )
    return ShortTermDriftTestOut(
        gyro=params.gyro,
        readings_deg_per_h=list(result.readings_deg_per_h),
        mean_deg_per_h=result.mean_deg_per_h,
        std_deg_per_h=result.std_deg_per_h,
        limit_deg_per_h=result.limit_deg_per_h,
        exceeds_table_ii=result.exceeds_table_ii,
        critical_std_deg_per_h=result.critical_std_deg_per_h,
        p_value=result.p_value,
        false_reject=result.false_reject,
        verdict=result.verdict,
        limit_source=limit_source,
    )


#: The VII.A test actions whose newest reading the bench page analyses, in page order.
ACCEPTANCE_TEST_ACTIONS: tuple[str, ...] = (
    "accel_scale_factor_test",
    "synchro_null_test",
    "synchro_linearity_test",
    "gyro_drift_test",
)

_SYNCHRO_KEYS = ("azimuth_arcmin", "level_north_south_arcmin", "level_east_west_arcmin")


def acceptance_results_of_readings(
    readings: Mapping[str, Mapping[str, Any]], latitude_deg: float, earth_preset: str = "wgs84"
) -> dict[str, AccelScaleFactorOut | SynchroNullOut | SynchroLinearityOut | GyroDriftTestOut]:
    """The analysis of one reading of each VII.A test (the bench page's Acceptance tests card).

    ``readings`` maps an action of :data:`ACCEPTANCE_TEST_ACTIONS` to its newest readings; each
    is analysed alone by the same service as its analysis endpoint (the scale factor of one
    table position judges its three readings — the scale factor error itself needs two
    positions, ``POST /api/v1/analysis/accel-scale-factor-test`` with them all — and the
    linearity its one point). Defaults are the endpoints' (``ACCEPTANCE_TEST_LIMITS``).
    """
    out: dict[str, AccelScaleFactorOut | SynchroNullOut | SynchroLinearityOut | GyroDriftTestOut]
    out = {}
    r = readings.get("accel_scale_factor_test")
    if r is not None:
        out["accel_scale_factor_test"] = compute_accel_scale_factor_test(
            AccelScaleFactorIn.model_validate(
                {
                    "readings": [
                        {
                            "axis": axis,
                            "tilt_deg": r["tilt_deg"],
                            "azimuth_deg": r["azimuth_deg"],
                            "accel_g": r[f"{axis}_accel_g"],
                        }
                        for axis in ("north", "east", "vertical")
                    ]
                }
            )
        )
    r = readings.get("synchro_null_test")
    if r is not None:
        out["synchro_null_test"] = compute_synchro_null_test(
            SynchroNullIn.model_validate({k: r[k] for k in _SYNCHRO_KEYS})
        )
    r = readings.get("synchro_linearity_test")
    if r is not None:
        point = {"table_tilt_deg": r["tilt_deg"], "table_azimuth_deg": r["azimuth_deg"]}
        out["synchro_linearity_test"] = compute_synchro_linearity_test(
            SynchroLinearityIn.model_validate(
                {"points": [{**point, **{k: r[k] for k in _SYNCHRO_KEYS}}]}
            )
        )
    r = readings.get("gyro_drift_test")
    if r is not None:
        out["gyro_drift_test"] = compute_gyro_drift_test(
            GyroDriftTestIn.model_validate(
                {
                    "gyro": r["gyro"],
                    "drift_estimate_deg_per_h": r["drift_estimate_deg_per_h"],
                    "drift_estimate_std_error_deg_per_h": r["drift_estimate_std_error_deg_per_h"],
                    "slewed_deg": r["slewed_deg"],
                    "table_azimuth_deg": r["table_azimuth_deg"],
                    "azimuth_synchro_start_arcmin": r["azimuth_synchro_start_arcmin"],
                    "azimuth_synchro_end_arcmin": r["azimuth_synchro_end_arcmin"],
                    "table_tilt_deg": r["table_tilt_deg"],
                    "drift_wander_std_error_deg_per_h": r["drift_wander_std_error_deg_per_h"],
                    "latitude_deg": latitude_deg,
                    "earth": {"preset": earth_preset},
                }
            )
        )
    return out
