"""Request and response schemas of the analysis calculators (API.md, analysis endpoints).

Every range below is physical or practical, and each violation is reported as a 422 naming the
field and its allowed range.
"""

from __future__ import annotations

from typing import Annotated, ClassVar, Literal, Self, get_args

from pydantic import Field, model_validator

from app.physics import defaults
from app.physics.defaults import MAX_LATITUDE_DEG
from app.physics.readout import (
    MOUNTING_REPEATABILITY_ARCSEC,
    PICKOFF_SYNCHRO_ERROR_ARCMIN,
    READOUT_DEVICE_ERROR_ARCMIN,
)
from app.physics.response import MAX_RESPONSE_SAMPLES, sample_count
from app.schemas.base import ApiModel, RequestModel

#: Cost bounds of the step-by-step nonlinear integration.
MAX_NONLINEAR_DURATION_S = 6 * 3600.0
MIN_NONLINEAR_LEVEL_TAU_S = 1.0
MAX_NONLINEAR_SAMPLES = 20_000

__all__ = [
    "ACCEPTANCE_CURVE_PLATFORMS",
    "SMALL_ANGLE_INITIAL_AZIMUTHS_DEG",
    "AcceptanceCurveIn",
    "AcceptanceCurveOut",
    "AcceptanceIn",
    "AcceptanceOut",
    "AlignmentResponseIn",
    "AlignmentResponseOut",
    "EarthIn",
    "ErrorBudgetIn",
    "ErrorBudgetOut",
    "LoopGainsIn",
    "LoopGainsOut",
    "PlatformsRequiredCurveIn",
    "PlatformsRequiredCurveOut",
    "PlatformsRequiredIn",
    "PlatformsRequiredOut",
    "ReadoutCombinationIn",
    "ReadoutCombinationOut",
    "SmallAngleIn",
    "SmallAngleOut",
]

ACCEPTANCE_CURVE_PLATFORMS: tuple[int, ...] = (1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64)
"""Default n values of the acceptance curve."""
SMALL_ANGLE_INITIAL_AZIMUTHS_DEG: tuple[float, ...] = (1.0, 5.0, 10.0, 20.0)
"""Default rough alignments compared by the small-angle calculator."""

ReadoutDeviceName = Literal["synchro_bridge", "angle_indicator"]
assert set(get_args(ReadoutDeviceName)) == set(READOUT_DEVICE_ERROR_ARCMIN)


def _both_devices() -> list[ReadoutDeviceName]:
    return ["synchro_bridge", "angle_indicator"]


class EarthIn(RequestModel):
    """A preset, optionally with any of its three constants overridden."""

    preset: Literal["wgs84", "bott1971"] = "wgs84"
    earth_rate_rad_s: float | None = Field(default=None, ge=1e-6, le=1e-3)
    gravity_m_s2: float | None = Field(default=None, ge=0.1, le=100)
    earth_radius_m: float | None = Field(default=None, ge=1e5, le=1e9)


class EarthOut(ApiModel):
    preset: str
    earth_rate_rad_s: float
    gravity_m_s2: float
    earth_radius_m: float


def _level_tau() -> float:
    return Field(default=defaults.LEVEL_TIME_CONSTANT_S, ge=0.1, le=3600)


def _gyrocompass_tau() -> float:
    return Field(default=defaults.GYROCOMPASS_TIME_CONSTANT_S, ge=10, le=86400)


class LoopGainsIn(RequestModel):
    level_time_constant_s: float = _level_tau()
    gyrocompass_time_constant_s: float = _gyrocompass_tau()
    earth: EarthIn = Field(default_factory=EarthIn)


class RootOut(ApiModel):
    real_per_s: float
    imag_per_s: float


class LoopGainsOut(ApiModel):
    k_rn: float
    k_bn: float
    k_re: float
    k_be: float
    k_n: float
    schuler_frequency_rad_s: float
    schuler_period_min: float
    level_time_constant_s: float
    gyrocompass_time_constant_s: float
    earth: EarthOut
    level_roots_per_s: list[RootOut] = Field(
        description="roots of s² + K_bN s + ω₀²K_RN (4.4); designed: a double root at −1/τ"
    )
    gyrocompass_roots_per_s: list[RootOut] = Field(
        description="roots of ρ (4.5); designed: a triple root at −α = −1/τ (5.68–5.70)"
    )
    level_design_root_per_s: float
    gyrocompass_design_root_per_s: float


class SitePlatformIn(RequestModel):
    """Site, constant error sources and loop design: everything of a self-alignment but ψ₀."""

    latitude_deg: float = Field(
        ge=-MAX_LATITUDE_DEG,
        le=MAX_LATITUDE_DEG,
        description=f"site latitude; beyond ±{MAX_LATITUDE_DEG:g}° sec φ diverges",
    )
    accel_bias_north_g: float = Field(default=defaults.ACCEL_BIAS_G, ge=-0.01, le=0.01)
    accel_bias_east_g: float = Field(default=defaults.ACCEL_BIAS_G, ge=-0.01, le=0.01)
    gyro_drift_north_deg_per_h: float = Field(default=defaults.GYRO_DRIFT_DEG_PER_H, ge=-10, le=10)
    gyro_drift_east_deg_per_h: float = Field(default=defaults.GYRO_DRIFT_DEG_PER_H, ge=-10, le=10)
    gyro_drift_azimuth_deg_per_h: float = Field(
        default=defaults.GYRO_DRIFT_DEG_PER_H, ge=-10, le=10
    )
    latitude_error_arcmin: float = Field(default=defaults.LATITUDE_ERROR_ARCMIN, ge=-60, le=60)
    gyro_misalignment_arcsec: float = Field(
        default=defaults.GYRO_MISALIGNMENT_ARCSEC, ge=-600, le=600
    )


class ErrorBudgetIn(SitePlatformIn):
    initial_azimuth_error_deg: float = Field(
        default=defaults.INITIAL_AZIMUTH_ERROR_DEG, ge=-45, le=45
    )
    level_time_constant_s: float = _level_tau()
    gyrocompass_time_constant_s: float = _gyrocompass_tau()
    earth: EarthIn = Field(default_factory=EarthIn)


class LevelBudgetOut(ApiModel):
    terms_arcsec: dict[str, float]
    rss_arcsec: float
    steady_state_arcsec: float = Field(description="the signed sum of the terms")
    variance_percent: dict[str, float] = Field(description="each term's share of Σ term²")


class AzimuthBudgetOut(ApiModel):
    terms_arcmin: dict[str, float]
    rss_arcmin: float
    steady_state_arcmin: float = Field(description="the signed sum of the terms")
    variance_percent: dict[str, float] = Field(description="each term's share of Σ term²")


class ErrorBudgetOut(ApiModel):
    level_north_south: LevelBudgetOut
    level_east_west: LevelBudgetOut
    azimuth: AzimuthBudgetOut


def _checked_samples(duration_s: float, sample_interval_s: float) -> int:
    """The number of samples of a time response (a ValueError naming the field when the
    interval exceeds the duration)."""
    if sample_interval_s > duration_s:
        raise ValueError(f"sample_interval_s: must not exceed duration_s ({duration_s:g} s)")
    return sample_count(duration_s, sample_interval_s)


class AlignmentResponseIn(ErrorBudgetIn):
    RULES: ClassVar[dict[str, str]] = {
        "sample_interval_s": "at most duration_s, and duration_s / sample_interval_s within the "
        "samples allowed per request",
        "duration_s": "bounded further with model 'nonlinear'",
    }

    initial_tilt_arcmin: float = Field(default=defaults.INITIAL_TILT_ARCMIN, ge=-600, le=600)
    duration_s: float = Field(default=7200.0, ge=1, le=864000)
    sample_interval_s: float = Field(default=1.0, ge=0.001, le=86400)
    model: Literal["linear", "nonlinear"] = "linear"

    @model_validator(mode="after")
    def _sample_limit(self) -> Self:
        samples = _checked_samples(self.duration_s, self.sample_interval_s)
        if samples > MAX_RESPONSE_SAMPLES:
            raise ValueError(
                f"sample_interval_s: duration_s / sample_interval_s gives {samples} samples; "
                f"at most {MAX_RESPONSE_SAMPLES} are allowed per request "
                f"(sample_interval_s ≥ {self.duration_s / (MAX_RESPONSE_SAMPLES - 1):.6g} s "
                f"for duration_s = {self.duration_s:g} s)"
            )
        if self.model == "nonlinear":
            # The nonlinear model is integrated step by step (solve_ivp); bound its cost.
            if self.duration_s > MAX_NONLINEAR_DURATION_S:
                raise ValueError(
                    f"duration_s: at most {MAX_NONLINEAR_DURATION_S:g} s with model "
                    "'nonlinear' (the linear model allows 864000 s)"
                )
            if samples > MAX_NONLINEAR_SAMPLES:
                raise ValueError(
                    f"sample_interval_s: the nonlinear model returns at most "
                    f"{MAX_NONLINEAR_SAMPLES} samples ({samples} asked); "
                    f"use sample_interval_s ≥ {self.duration_s / (MAX_NONLINEAR_SAMPLES - 1):.4g} s"
                )
            if self.level_time_constant_s < MIN_NONLINEAR_LEVEL_TAU_S:
                raise ValueError(
                    f"level_time_constant_s: at least {MIN_NONLINEAR_LEVEL_TAU_S:g} s with "
                    "model 'nonlinear' (a stiffer loop makes the integration too long)"
                )
        return self


class AlignmentResponseOut(ApiModel):
    model: str
    time_s: list[float]
    level_north_south_arcsec: list[float]
    level_east_west_arcsec: list[float]
    azimuth_arcmin: list[float]
    samples: int = Field(description="length of each array")
    steady_state: ErrorBudgetOut


class AcceptanceIn(RequestModel):
    RULES: ClassVar[dict[str, str]] = {
        "platforms_averaged": "not together with table_sigma_arcmin",
        "guardband_arcmin": "less than acceptance_limit_arcmin",
        "table_offset_sigma_arcmin": "only with table_offset_arcmin",
    }

    platform_sigma_arcmin: float = Field(default=defaults.PLATFORM_SIGMA_ARCMIN, ge=0.01, le=600)
    acceptance_limit_arcmin: float = Field(
        default=defaults.ACCEPTANCE_LIMIT_ARCMIN, ge=0.01, le=3600
    )
    platforms_averaged: int | None = Field(
        default=None,
        ge=1,
        le=1_000_000,
        description=f"n; default {defaults.PLATFORMS_AVERAGED} unless table_sigma_arcmin",
    )
    table_sigma_arcmin: float | None = Field(default=None, ge=0, le=600)
    guardband_arcmin: float = Field(default=0.0, ge=0, le=3600)
    target_false_accept: float | None = Field(
        default=None, gt=0, lt=1, description="if given, also the guardband that meets it"
    )
    table_offset_arcmin: float | None = Field(
        default=None,
        ge=-600,
        le=600,
        description="this table's estimated offset; adds the risks given that estimate",
    )
    table_offset_sigma_arcmin: float | None = Field(default=None, ge=0, le=600)

    @model_validator(mode="after")
    def _consistent(self) -> Self:
        if self.platforms_averaged is not None and self.table_sigma_arcmin is not None:
            raise ValueError(
                "platforms_averaged: give platforms_averaged or table_sigma_arcmin, not both"
            )
        if self.guardband_arcmin >= self.acceptance_limit_arcmin:
            raise ValueError(
                f"guardband_arcmin: must be less than acceptance_limit_arcmin "
                f"({self.acceptance_limit_arcmin:g}′), or nothing is ever accepted"
            )
        if self.table_offset_sigma_arcmin is not None and self.table_offset_arcmin is None:
            raise ValueError("table_offset_sigma_arcmin: only meaningful with table_offset_arcmin")
        return self


class AcceptanceRisks(ApiModel):
    p_good: float
    p_accept: float
    p_accept_and_good: float
    p_accept_given_good: float
    p_accept_given_bad: float
    false_accept: float
    false_reject: float


class GuardbandOut(ApiModel):
    guardband_arcmin: float
    status: str
    target: float
    achieved: float
    message: str


class AcceptanceOut(AcceptanceRisks):
    table_sigma_arcmin: float
    total_sigma_arcmin: float
    platforms_averaged: int | None
    guardband_arcmin: float
    test_limit_arcmin: float
    recommended_guardband: GuardbandOut | None = None
    given_table_offset: AcceptanceRisks | None = None
    note: str


class PlatformsRequiredIn(RequestModel):
    platform_sigma_arcmin: float = Field(default=defaults.PLATFORM_SIGMA_ARCMIN, ge=0.01, le=600)
    half_interval_arcmin: float = Field(default=defaults.HALF_INTERVAL_ARCMIN, ge=0.01, le=600)
    confidence: float = Field(
        default=defaults.CONFIDENCE, gt=0, le=0.999999, description="two-sided, a fraction"
    )


class PlatformsRequiredOut(ApiModel):
    platforms: int
    platforms_exact: float
    c: float


# --- readout combination (thesis 6.3–6.4, VI.E) ---------------------------------------------


class ReadoutCombinationIn(ErrorBudgetIn):
    RULES: ClassVar[dict[str, str]] = {"readout_devices": "each device named once"}

    readout_devices: list[ReadoutDeviceName] = Field(
        default_factory=_both_devices,
        min_length=1,
        max_length=2,
        description="synchro bridge (10″) and/or precision angle indicator (6′)",
    )
    pickoff_synchro_arcmin: float = Field(default=PICKOFF_SYNCHRO_ERROR_ARCMIN, ge=0, le=60)
    mounting_repeatability_arcsec: float = Field(
        default=MOUNTING_REPEATABILITY_ARCSEC, ge=0, le=600
    )

    @model_validator(mode="after")
    def _unique(self) -> Self:
        if len(set(self.readout_devices)) != len(self.readout_devices):
            raise ValueError("readout_devices: name each device once")
        return self


class AxisReadoutOut(ApiModel):
    platform_alignment_arcmin: float
    latitude_error_arcmin: float
    pickoff_synchro_arcmin: float
    readout_device_arcmin: float
    mounting_arcmin: float
    total_arcmin: float
    random_arcmin: float
    fixed_floor_arcmin: float


class ReadoutDeviceOut(ApiModel):
    readout_device: str
    readout_device_arcmin: float
    level_arcmin: float = Field(description="the larger of the two level totals (6.3)")
    level_north_south: AxisReadoutOut
    level_east_west: AxisReadoutOut
    azimuth: AxisReadoutOut


class ReadoutCombinationOut(ApiModel):
    devices: list[ReadoutDeviceOut]


# --- small-angle limits (linear against nonlinear) -------------------------------------------


class SmallAngleIn(SitePlatformIn):
    RULES: ClassVar[dict[str, str]] = {
        "sample_interval_s": "at most duration_s, and duration_s / sample_interval_s within the "
        "samples allowed per request",
    }

    initial_azimuth_errors_deg: list[Annotated[float, Field(ge=-45, le=45)]] = Field(
        default_factory=lambda: list(SMALL_ANGLE_INITIAL_AZIMUTHS_DEG),
        min_length=1,
        max_length=6,
        description="rough alignments ψ₀ compared, each within ±45°",
    )
    initial_tilt_arcmin: float = Field(default=0.0, ge=-600, le=600)
    duration_s: float = Field(default=10800.0, ge=60, le=MAX_NONLINEAR_DURATION_S)
    sample_interval_s: float = Field(default=30.0, ge=1, le=3600)
    settle_tolerance_arcmin: float = Field(default=1.0, ge=0.01, le=600)
    level_time_constant_s: float = Field(
        default=defaults.LEVEL_TIME_CONSTANT_S, ge=MIN_NONLINEAR_LEVEL_TAU_S, le=3600
    )
    gyrocompass_time_constant_s: float = _gyrocompass_tau()
    earth: EarthIn = Field(default_factory=EarthIn)

    @model_validator(mode="after")
    def _sample_limit(self) -> Self:
        samples = _checked_samples(self.duration_s, self.sample_interval_s)
        if samples > MAX_NONLINEAR_SAMPLES:
            raise ValueError(
                f"sample_interval_s: the nonlinear model returns at most "
                f"{MAX_NONLINEAR_SAMPLES} samples ({samples} asked); "
                f"use sample_interval_s ≥ {self.duration_s / (MAX_NONLINEAR_SAMPLES - 1):.4g} s"
            )
        return self


class EndStateOut(ApiModel):
    level_north_south_arcsec: float
    level_east_west_arcsec: float
    azimuth_arcmin: float


class SmallAngleRowOut(ApiModel):
    initial_azimuth_deg: float
    linear_final: EndStateOut
    nonlinear_final: EndStateOut
    final_difference: EndStateOut
    max_azimuth_difference_arcmin: float
    max_level_north_south_difference_arcsec: float
    max_level_east_west_difference_arcsec: float
    settling_time_linear_s: float | None
    settling_time_nonlinear_s: float | None
    settling_time_linear_min: float | None
    settling_time_nonlinear_min: float | None
    small_angle_holds: bool = Field(
        description="the largest ψ difference is within settle_tolerance_arcmin"
    )


class SmallAngleOut(ApiModel):
    duration_s: float
    duration_min: float
    settle_tolerance_arcmin: float
    rows: list[SmallAngleRowOut]


# --- curves: acceptance risks against n, half-interval against n (Figs 19–20) ----------------


class AcceptanceCurveIn(RequestModel):
    RULES: ClassVar[dict[str, str]] = {"guardband_arcmin": "less than acceptance_limit_arcmin"}

    platform_sigma_arcmin: float = Field(default=defaults.PLATFORM_SIGMA_ARCMIN, ge=0.01, le=600)
    acceptance_limit_arcmin: float = Field(
        default=defaults.ACCEPTANCE_LIMIT_ARCMIN, ge=0.01, le=3600
    )
    guardband_arcmin: float = Field(default=0.0, ge=0, le=3600)
    platforms_averaged: list[Annotated[int, Field(ge=1, le=1_000_000)]] = Field(
        default_factory=lambda: list(ACCEPTANCE_CURVE_PLATFORMS),
        min_length=1,
        max_length=64,
        description="the n values, each 1 ≤ n ≤ 1000000",
    )

    @model_validator(mode="after")
    def _consistent(self) -> Self:
        if self.guardband_arcmin >= self.acceptance_limit_arcmin:
            raise ValueError(
                f"guardband_arcmin: must be less than acceptance_limit_arcmin "
                f"({self.acceptance_limit_arcmin:g}′), or nothing is ever accepted"
            )
        return self


class AcceptanceCurveOut(ApiModel):
    platforms_averaged: list[int]
    table_sigma_arcmin: list[float]
    total_sigma_arcmin: list[float]
    p_good: float
    p_accept: list[float]
    p_accept_and_good: list[float]
    p_accept_given_good: list[float]
    p_accept_given_bad: list[float]
    false_accept: list[float]
    false_reject: list[float]


class PlatformsRequiredCurveIn(RequestModel):
    platform_sigma_arcmin: float = Field(default=defaults.PLATFORM_SIGMA_ARCMIN, ge=0.01, le=600)
    confidences: list[Annotated[float, Field(gt=0, le=0.999999)]] = Field(
        default_factory=lambda: [0.90, 0.95, 0.99],
        min_length=1,
        max_length=8,
        description="two-sided confidence levels γ, each 0 < γ ≤ 0.999999",
    )
    max_platforms: int = Field(default=64, ge=1, le=10_000, description="n runs 1 … max_platforms")


class ConfidenceCurveOut(ApiModel):
    confidence: float
    c: float
    half_interval_arcmin: list[float]


class PlatformsRequiredCurveOut(ApiModel):
    platforms: list[int]
    curves: list[ConfidenceCurveOut]
