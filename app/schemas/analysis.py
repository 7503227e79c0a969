"""Request and response schemas of the analysis calculators (API.md, analysis endpoints).

Every range below is physical or practical, and each violation is reported as a 422 naming the
field and its allowed range.
"""

from __future__ import annotations

from typing import Literal, Self

from pydantic import Field, model_validator

from app.physics.response import MAX_RESPONSE_SAMPLES, sample_count
from app.schemas.base import ApiModel, RequestModel

#: Cost bounds of the step-by-step nonlinear integration.
MAX_NONLINEAR_DURATION_S = 6 * 3600.0
MIN_NONLINEAR_LEVEL_TAU_S = 1.0
MAX_NONLINEAR_SAMPLES = 20_000

__all__ = [
    "AcceptanceIn",
    "AcceptanceOut",
    "AlignmentResponseIn",
    "AlignmentResponseOut",
    "EarthIn",
    "ErrorBudgetIn",
    "ErrorBudgetOut",
    "LoopGainsIn",
    "LoopGainsOut",
    "PlatformsRequiredIn",
    "PlatformsRequiredOut",
]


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


class LoopGainsIn(RequestModel):
    level_time_constant_s: float = Field(default=10.0, ge=0.1, le=3600)
    gyrocompass_time_constant_s: float = Field(default=900.0, ge=10, le=86400)
    earth: EarthIn = Field(default_factory=EarthIn)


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


class ErrorBudgetIn(RequestModel):
    latitude_deg: float = Field(
        ge=-85, le=85, description="site latitude; beyond ±85° sec φ diverges"
    )
    accel_bias_north_g: float = Field(default=1e-5, ge=-0.01, le=0.01)
    accel_bias_east_g: float = Field(default=1e-5, ge=-0.01, le=0.01)
    gyro_drift_north_deg_per_h: float = Field(default=0.02, ge=-10, le=10)
    gyro_drift_east_deg_per_h: float = Field(default=0.02, ge=-10, le=10)
    gyro_drift_azimuth_deg_per_h: float = Field(default=0.02, ge=-10, le=10)
    latitude_error_arcmin: float = Field(default=1.0, ge=-60, le=60)
    gyro_misalignment_arcsec: float = Field(default=10.0, ge=-600, le=600)
    initial_azimuth_error_deg: float = Field(default=1.0, ge=-45, le=45)
    level_time_constant_s: float = Field(default=10.0, ge=0.1, le=3600)
    gyrocompass_time_constant_s: float = Field(default=900.0, ge=10, le=86400)
    earth: EarthIn = Field(default_factory=EarthIn)


class LevelBudgetOut(ApiModel):
    terms_arcsec: dict[str, float]
    rss_arcsec: float


class AzimuthBudgetOut(ApiModel):
    terms_arcmin: dict[str, float]
    rss_arcmin: float


class ErrorBudgetOut(ApiModel):
    level_north_south: LevelBudgetOut
    level_east_west: LevelBudgetOut
    azimuth: AzimuthBudgetOut


class AlignmentResponseIn(ErrorBudgetIn):
    initial_tilt_arcmin: float = Field(default=30.0, ge=-600, le=600)
    duration_s: float = Field(default=7200.0, ge=1, le=864000)
    sample_interval_s: float = Field(default=1.0, ge=0.001, le=86400)
    model: Literal["linear", "nonlinear"] = "linear"

    @model_validator(mode="after")
    def _sample_limit(self) -> Self:
        if self.sample_interval_s > self.duration_s:
            raise ValueError(
                f"sample_interval_s: must not exceed duration_s ({self.duration_s:g} s)"
            )
        samples = sample_count(self.duration_s, self.sample_interval_s)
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
    steady_state: ErrorBudgetOut


class AcceptanceIn(RequestModel):
    platform_sigma_arcmin: float = Field(default=8.5, ge=0.01, le=600)
    acceptance_limit_arcmin: float = Field(default=17.0, ge=0.01, le=3600)
    platforms_averaged: int | None = Field(
        default=None, ge=1, le=1_000_000, description="n; default 4 unless table_sigma_arcmin"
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
    platform_sigma_arcmin: float = Field(default=8.5, ge=0.01, le=600)
    half_interval_arcmin: float = Field(default=8.5, ge=0.01, le=600)
    confidence: float = Field(default=0.95, gt=0, le=0.999999, description="two-sided, a fraction")


class PlatformsRequiredOut(ApiModel):
    platforms: int
    platforms_exact: float
    c: float
