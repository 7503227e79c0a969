"""Request and response schemas of the VII.A acceptance-test analyses (docs/api.md, Analysis).

Each request carries the readings a bench action gives (or a technician copies from a real
instrument) and the test's ± limit, defaulting to :data:`app.sim.limits.ACCEPTANCE_TEST_LIMITS`
(the one source); the responses carry the errors and verdicts of
:mod:`app.stats.platform_tests`. Angles carry their sense in the field descriptions (and in
docs/api.md): a reading's sign means what the bench's pickoffs and table scales mean.
"""

from __future__ import annotations

from typing import Annotated, ClassVar, Literal, Self

from pydantic import Field, model_validator

from app.physics.defaults import MAX_LATITUDE_DEG
from app.schemas.analysis import EarthIn
from app.schemas.base import ApiModel, RequestModel
from app.sim.limits import ACCEPTANCE_TEST_LIMITS
from app.stats.gauss_markov import FOOTNOTE_READINGS, FOOTNOTE_WINDOW_S
from app.stats.platform_tests import TWO_SIGMA_ONE_SIDED

__all__ = [
    "AccelAxisOut",
    "AccelReadingIn",
    "AccelReadingOut",
    "AccelScaleFactorIn",
    "AccelScaleFactorOut",
    "GyroDriftTestIn",
    "GyroDriftTestOut",
    "ShortTermDriftTestIn",
    "ShortTermDriftTestOut",
    "SynchroAnglesOut",
    "SynchroChannelOut",
    "SynchroLinearityIn",
    "SynchroLinearityOut",
    "SynchroNullIn",
    "SynchroNullOut",
    "SynchroPointIn",
]

_L = ACCEPTANCE_TEST_LIMITS
MAX_TEST_POINTS = 64
"""Most readings or points one analysis request takes."""

Verdict = Literal["pass", "fail"]

_AZIMUTH_SENSE = "the case clockwise of the stable element, seen from above"
_NS_SENSE = "the case's east side down"
_EW_SENSE = "the case's north side up"


def _tilt() -> float:
    return Field(ge=0, le=90, description="table tilt as set, lowering the base's 0° side")


def _rotation() -> float:
    return Field(ge=-360, le=360, description="platen rotation as set, clockwise from above")


# -- accelerometer scale factor (VII.A.2) -----------------------------------------------------


class AccelReadingIn(RequestModel):
    axis: Literal["north", "east", "vertical"]
    tilt_deg: float = _tilt()
    azimuth_deg: float = _rotation()
    accel_g: float = Field(ge=-2, le=2, description="the reading: DVM volts over the nominal V/g")


class AccelScaleFactorIn(RequestModel):
    readings: list[AccelReadingIn] = Field(min_length=1, max_length=MAX_TEST_POINTS)
    limit_g: float = Field(
        default=_L["accel_scale_factor_g"].value,
        gt=0,
        le=0.1,
        description=_L["accel_scale_factor_g"].source,
    )
    local_gravity_g: float = Field(
        default=1.0,
        ge=0.99,
        le=1.01,
        description="local gravity in the g of the scale factor (the bench's is standard)",
    )


class AccelReadingOut(ApiModel):
    axis: str
    tilt_deg: float
    azimuth_deg: float
    accel_g: float
    expected_g: float
    deviation_g: float
    verdict: Verdict


class AccelAxisOut(ApiModel):
    axis: str
    readings: int
    max_abs_deviation_g: float
    scale_factor_error: float | None
    bias_g: float | None
    scale_factor_error_g: float | None
    verdict: Verdict


class AccelScaleFactorOut(ApiModel):
    readings: list[AccelReadingOut]
    axes: list[AccelAxisOut]
    limit_g: float
    local_gravity_g: float
    verdict: Verdict
    limit_source: str


# -- synchro null and linearity (VII.A.4–5) ---------------------------------------------------


def _azimuth_limit() -> float:
    return Field(
        default=_L["synchro_azimuth_arcmin"].value,
        gt=0,
        le=600,
        description=_L["synchro_azimuth_arcmin"].source,
    )


def _level_limit() -> float:
    return Field(
        default=_L["synchro_level_arcmin"].value,
        gt=0,
        le=600,
        description=_L["synchro_level_arcmin"].source,
    )


class SynchroNullIn(RequestModel):
    azimuth_arcmin: float = Field(ge=-21600, le=21600, description=_AZIMUTH_SENSE)
    level_north_south_arcmin: float = Field(ge=-5400, le=5400, description=_NS_SENSE)
    level_east_west_arcmin: float = Field(ge=-5400, le=5400, description=_EW_SENSE)
    azimuth_limit_arcmin: float = _azimuth_limit()
    level_limit_arcmin: float = _level_limit()


class SynchroChannelOut(ApiModel):
    channel: str
    errors_arcmin: list[float]
    max_abs_error_arcmin: float
    spread_arcmin: float
    limit_arcmin: float
    verdict: Verdict


class SynchroNullOut(ApiModel):
    channels: list[SynchroChannelOut]
    verdict: Verdict


class SynchroPointIn(RequestModel):
    table_tilt_deg: float = _tilt()
    table_azimuth_deg: float = _rotation()
    azimuth_arcmin: float = Field(ge=-21600, le=21600, description=_AZIMUTH_SENSE)
    level_north_south_arcmin: float = Field(ge=-5400, le=5400, description=_NS_SENSE)
    level_east_west_arcmin: float = Field(ge=-5400, le=5400, description=_EW_SENSE)


class SynchroLinearityIn(RequestModel):
    points: list[SynchroPointIn] = Field(min_length=1, max_length=MAX_TEST_POINTS)
    azimuth_limit_arcmin: float = _azimuth_limit()
    level_limit_arcmin: float = _level_limit()


class SynchroAnglesOut(ApiModel):
    azimuth_arcmin: float
    level_north_south_arcmin: float
    level_east_west_arcmin: float


class SynchroLinearityOut(ApiModel):
    expected: list[SynchroAnglesOut]
    channels: list[SynchroChannelOut]
    verdict: Verdict


# -- gyro drift test (VII.A.3) ----------------------------------------------------------------


class GyroDriftTestIn(RequestModel):
    RULES: ClassVar[dict[str, str]] = {
        "table_tilt_deg": "0 (the test needs the table level, VII.A.3)",
        "slewed_deg": "0 or 90, and 0 for the north gyro",
    }
    gyro: Literal["north", "east", "azimuth"]
    drift_estimate_deg_per_h: float = Field(ge=-100, le=100, description="the run's rate")
    drift_estimate_std_error_deg_per_h: float = Field(default=0.0, ge=0, le=100)
    slewed_deg: float = Field(default=0.0, description="0, or 90 for the slewed east gyro")
    table_azimuth_deg: float = _rotation()
    azimuth_synchro_start_arcmin: float = Field(ge=-21600, le=21600, description=_AZIMUTH_SENSE)
    azimuth_synchro_end_arcmin: float | None = Field(default=None, ge=-21600, le=21600)
    table_tilt_deg: float = Field(
        ge=0,
        le=90,
        description=(
            "table tilt as set during the run: must be 0 (the heading is compared with a level "
            "table; on a tilted one the azimuth pickoff is not the platen rotation)"
        ),
    )
    drift_wander_std_error_deg_per_h: float = Field(
        ge=0,
        le=100,
        description=(
            "the run's drift_wander_std_error_deg_per_h: its spread about the gyro's long-run "
            "drift from the short-term drift's wander, part of the verdict's uncertainty"
        ),
    )
    latitude_deg: float = Field(ge=-MAX_LATITUDE_DEG, le=MAX_LATITUDE_DEG)
    limit_deg_per_h: float | None = Field(
        default=None,
        gt=0,
        le=10,
        description=(
            f"default {_L['gyro_drift_level_deg_per_h'].value:g} °/h (level gyros), "
            f"{_L['gyro_drift_azimuth_deg_per_h'].value:g} °/h (azimuth): Table II"
        ),
    )
    heading_sigma_arcmin: float = Field(
        default=_L["drift_test_heading_sigma_arcmin"].value,
        ge=0,
        le=600,
        description=_L["drift_test_heading_sigma_arcmin"].source,
    )
    earth: EarthIn = Field(default_factory=EarthIn)

    @model_validator(mode="after")
    def _slew(self) -> Self:
        if self.table_tilt_deg != 0:
            raise ValueError(
                f"table_tilt_deg: must be 0 (the gyro drift test needs the table level, "
                f"VII.A.3), got {self.table_tilt_deg:g}"
            )
        if self.slewed_deg not in (0.0, 90.0):
            raise ValueError(f"slewed_deg: must be 0 or 90, got {self.slewed_deg:g}")
        if self.gyro == "north" and self.slewed_deg != 0:
            raise ValueError("slewed_deg: must be 0 for the north gyro (it is tested at north)")
        return self


class GyroDriftTestOut(ApiModel):
    gyro: str
    slewed_deg: float
    heading_error_arcmin: float = Field(
        description="the platform's heading east of its nominal heading (north, or east slewed)"
    )
    earth_rate_deg_per_h: float
    earth_rate_uncertainty_deg_per_h: float
    measured_drift_deg_per_h: float
    drift_deg_per_h: float
    drift_wander_std_error_deg_per_h: float
    drift_std_error_deg_per_h: float = Field(
        description="u: the chart's standard error, the Earth-rate uncertainty and the wander"
    )
    earth_rate_negligible: bool
    limit_deg_per_h: float
    coverage_factor: float = Field(description="k of the verdict (the gyrocompass test's ±2σ)")
    false_fail_probability: float = Field(
        description="largest probability that the rule fails an in-spec gyro at this u"
    )
    false_pass_probability: float = Field(
        description="largest probability that the rule passes a gyro just beyond the limit"
    )
    verdict: Literal["pass", "fail", "inconclusive"]
    run_length_to_resolve_s: float | None = Field(
        description="inconclusive: the run length that would decide it (data-sheet process)"
    )
    note: str = Field(description="what to do when the test cannot judge")
    limit_source: str


# -- short-term drift, Table II's footnote (VII.A.3) -------------------------------------------


class ShortTermDriftTestIn(RequestModel):
    gyro: Literal["north", "east", "azimuth"]
    readings_deg_per_h: list[Annotated[float, Field(ge=-100, le=100)]] = Field(
        min_length=2,
        max_length=MAX_TEST_POINTS,
        description=(
            f"consecutive drift readings (Table II's footnote: {FOOTNOTE_READINGS} in about "
            "1 h), each the angle drifted over the reading divided by its length"
        ),
    )
    limit_deg_per_h: float | None = Field(
        default=None,
        ge=1e-6,  # a limit under a micro-degree an hour squares to nothing (the test divides by it)
        le=10,
        description=(
            f"default {_L['gyro_drift_level_deg_per_h'].value:g} °/h (level gyros), "
            f"{_L['gyro_drift_azimuth_deg_per_h'].value:g} °/h (azimuth): Table II"
        ),
    )
    window_s: float = Field(
        default=FOOTNOTE_WINDOW_S, ge=60, le=14400, description="length of one reading"
    )
    false_reject: float = Field(
        default=TWO_SIGMA_ONE_SIDED,
        ge=1e-6,
        le=0.5,
        description="false-reject probability allowed a gyro exactly at Table II (1 − Φ(2))",
    )


class ShortTermDriftTestOut(ApiModel):
    gyro: str
    readings_deg_per_h: list[float]
    mean_deg_per_h: float
    std_deg_per_h: float = Field(description="sample standard deviation: the footnote's figure")
    limit_deg_per_h: float
    exceeds_table_ii: bool = Field(description="the figure above Table II's at face value")
    critical_std_deg_per_h: float
    p_value: float
    false_reject: float
    verdict: Verdict
    limit_source: str
