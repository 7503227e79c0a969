"""The maintenance logbook's request and response bodies (API.md "Logbook", thesis VII.B, VIII).

Angles are arc minutes, in the senses of the pickoff synchros the bench reads
(``read_synchros``, docs/api.md): the azimuth difference is positive when the case — the table
it is mounted on — is turned clockwise (east) of the gyrocompassed stable element's north, seen
from above; the north–south level is positive when the case's east side is down, the east–west
level when its north side is up. A realignment's correction is the misalignment removed, in the
azimuth difference's sense (normally the running mean).

The acceptance limits default to the thesis's gyrocompass test (VII.A.1, VII.B, Table III):
azimuth ±a with a = 2σx = 17′ (σx = 8.5′, eq 6.4) and level ±12′ (2 × the 6′ level σ of
eq 6.3). A request may give its own limits within 1′…60′; the limits used are stored with the
result and its verdict.
"""

from __future__ import annotations

from datetime import datetime
from typing import ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field

from app.physics.defaults import ACCEPTANCE_LIMIT_ARCMIN, LEVEL_SIGMA_ARCMIN, PLATFORM_SIGMA_ARCMIN
from app.schemas.base import MAX_ID, ApiModel, NonBlankLine, NonBlankText, RequestModel, Text
from app.sim.platform import PLATFORM_MODELS

__all__ = [
    "DEFAULT_AZIMUTH_LIMIT_ARCMIN",
    "DEFAULT_LEVEL_LIMIT_ARCMIN",
    "MAX_ID",
    "MAX_LIMIT",
    "AcceptancePublic",
    "AdjustmentPublic",
    "AdjustmentsPublic",
    "BarrelAdjustment",
    "ChartParams",
    "ChartsPublic",
    "ControlChartPublic",
    "DetectorPublic",
    "ExclusionCreate",
    "ExclusionPublic",
    "ExclusionsPublic",
    "FloorPublic",
    "GyrocompassCorrectionCreate",
    "GyrocompassResultCreate",
    "GyrocompassResultPublic",
    "GyrocompassResultsPublic",
    "HistogramPublic",
    "LevelingAdjustment",
    "RealignmentCreate",
    "RealignmentPublic",
    "RealignmentsPublic",
    "ResultHistoryPublic",
    "RunningAverageParams",
    "RunningAveragePublic",
]

#: Thesis VII.B, Table III: the 2σ acceptance interval, a = 2 × 8.5′.
DEFAULT_AZIMUTH_LIMIT_ARCMIN = ACCEPTANCE_LIMIT_ARCMIN
#: Thesis eq 6.3 and VII.A.1: 2 × the 6′ level σ.
DEFAULT_LEVEL_LIMIT_ARCMIN = 2.0 * LEVEL_SIGMA_ARCMIN
#: Largest |angle| a gyrocompass result may report (10°): beyond, it is not a fine alignment.
MAX_ANGLE_ARCMIN = 600.0
#: Largest page of a listing.
MAX_LIMIT = 1000


class _Measured(RequestModel):
    azimuth_difference_arcmin: float = Field(
        ge=-MAX_ANGLE_ARCMIN,
        le=MAX_ANGLE_ARCMIN,
        description="table (case) azimuth against the platform's north, arc minutes, positive "
        "clockwise: east of north",
    )
    level_north_south_arcmin: float = Field(
        ge=-MAX_ANGLE_ARCMIN,
        le=MAX_ANGLE_ARCMIN,
        description="north–south level, arc minutes, positive with the case's east side down",
    )
    level_east_west_arcmin: float = Field(
        ge=-MAX_ANGLE_ARCMIN,
        le=MAX_ANGLE_ARCMIN,
        description="east–west level, arc minutes, positive with the case's north side up",
    )
    azimuth_limit_arcmin: float = Field(
        default=DEFAULT_AZIMUTH_LIMIT_ARCMIN,
        ge=1.0,
        le=60.0,
        description="accept when |azimuth difference| ≤ this (default 17′ = 2σx, VII.B Table III)",
    )
    level_limit_arcmin: float = Field(
        default=DEFAULT_LEVEL_LIMIT_ARCMIN,
        ge=1.0,
        le=60.0,
        description="accept when both |level differences| ≤ this (default 12′ = 2 × 6′, eq 6.3)",
    )
    note: Text = Field(default="", max_length=2000)


class GyrocompassResultCreate(_Measured):
    """A gyrocompass test result on a bench's tilt table (API.md)."""

    platform_serial: NonBlankLine = Field(min_length=1, max_length=64)
    platform_model: Literal[tuple(PLATFORM_MODELS)] | None = Field(  # type: ignore[valid-type]
        default=None,
        description="the platform model, one of the facility's: "
        + ", ".join(PLATFORM_MODELS)
        + "; default the model mounted with that serial on the bench, else the site's "
        "platform model when it is one of these",
    )
    source: Literal["entered", "simulated"] = Field(
        default="entered",
        description="entered from a real instrument (default) or from the simulated bench",
    )


class GyrocompassCorrectionCreate(_Measured):
    """A correction: a new record that takes the corrected one's place, with the reason."""

    reason: NonBlankText = Field(min_length=1, max_length=2000)


class ExclusionCreate(RequestModel):
    reason: NonBlankText = Field(min_length=1, max_length=2000)


class RealignmentCreate(RequestModel):
    RULES: ClassVar[dict[str, str]] = {
        "platforms_averaged": "required while no result counts in the bench's running average"
    }

    azimuth_correction_arcmin: float = Field(
        ge=-MAX_ANGLE_ARCMIN,
        le=MAX_ANGLE_ARCMIN,
        description="the azimuth misalignment removed, arc minutes, in the results' sense "
        "(+: the table was east of north and was turned back west); normally the running mean",
    )
    platforms_averaged: int | None = Field(
        default=None,
        ge=1,
        le=100_000,
        description="how many platforms' results the correction is the mean of (σy = σx/√n "
        "afterwards); default the results in the running average now",
    )
    note: Text = Field(default="", max_length=2000)


class LevelingAdjustment(RequestModel):
    """A leveling screw of the leveling plate turned (VI.B, VII.A)."""

    kind: Literal["leveling"]
    screw: Literal[1, 2, 3] = Field(description="1 at north, 2 at 120°, 3 at 240°")
    turns: float = Field(ge=-5.0, le=5.0, description="turns, + raises the screw")
    note: Text = Field(default="", max_length=2000)


class BarrelAdjustment(RequestModel):
    """The table's barrel rotated in azimuth (VI.B)."""

    kind: Literal["barrel"]
    degrees: float = Field(
        ge=-360.0, le=360.0, description="rotation, degrees, + clockwise seen from above"
    )
    note: Text = Field(default="", max_length=2000)


class AdjustmentPublic(ApiModel):
    id: int
    bench_id: int
    kind: str
    screw: int | None
    amount: float
    unit: str
    note: str
    recorded_at: datetime
    recorded_by: str


class AdjustmentsPublic(ApiModel):
    data: list[AdjustmentPublic]
    count: int
    next_cursor: str | None = None


class GyrocompassResultPublic(ApiModel):
    id: int
    bench_id: int
    epoch: int
    platform_model: str
    platform_serial: str
    azimuth_difference_arcmin: float
    level_north_south_arcmin: float
    level_east_west_arcmin: float
    azimuth_limit_arcmin: float
    level_limit_arcmin: float
    accepted: bool
    source: str
    note: str
    corrects_id: int | None
    reason: str
    recorded_at: datetime
    recorded_by: str
    excluded: bool = False
    exclusion_reason: str | None = None
    superseded_by: int | None = None


class GyrocompassResultsPublic(ApiModel):
    data: list[GyrocompassResultPublic]
    count: int
    next_cursor: str | None = None


class ResultHistoryPublic(ApiModel):
    """A record and its history: the original and each correction, oldest first."""

    current: GyrocompassResultPublic
    history: list[GyrocompassResultPublic]
    bench_epoch: int = Field(
        description="the bench's epoch now: a record of an earlier one is no longer in the "
        "running average (a realignment closed its epoch)"
    )


class RealignmentPublic(ApiModel):
    id: int
    bench_id: int
    epoch: int
    azimuth_correction_arcmin: float
    platforms_averaged: int
    note: str
    recorded_at: datetime
    recorded_by: str


class RealignmentsPublic(ApiModel):
    data: list[RealignmentPublic]
    count: int
    next_cursor: str | None = None


class ExclusionPublic(ApiModel):
    id: int
    bench_id: int
    epoch: int
    result_id: int
    reason: str
    recorded_at: datetime
    recorded_by: str


class ExclusionsPublic(ApiModel):
    data: list[ExclusionPublic]
    count: int
    next_cursor: str | None = None


class RunningAverageParams(BaseModel):
    """The running average's configuration (query parameters)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    platform_sigma_arcmin: float = Field(
        default=PLATFORM_SIGMA_ARCMIN,
        ge=0.1,
        le=60.0,
        description="σx of one result (8.5′, eq 6.4): the detectors' scale and P(A|G)'s",
    )
    realign_every: int = Field(
        default=16, ge=1, le=10_000, description="count rule: results per epoch (thesis VIII)"
    )
    offset_tolerance_arcmin: float = Field(
        default=1.0,
        ge=0.0,
        le=60.0,
        description="recommend when the 95 % interval excludes zero by more than this",
    )
    detector: Literal["cusum", "ewma", "both", "none"] = "cusum"
    cusum_k_sigma: float = Field(default=0.5, ge=0.0, le=5.0, description="CUSUM k, σ units")
    cusum_h_sigma: float = Field(default=5.0, gt=0.0, le=50.0, description="CUSUM h, σ units")
    ewma_lambda: float = Field(default=0.2, gt=0.0, le=1.0, description="EWMA λ")
    ewma_l_sigma: float = Field(default=3.0, gt=0.0, le=10.0, description="EWMA L, σ units")
    acceptance_limit_arcmin: float = Field(
        default=DEFAULT_AZIMUTH_LIMIT_ARCMIN,
        ge=1.0,
        le=60.0,
        description="a of P(A|G), P(A|Ḡ) (17′, VII.B)",
    )
    initial_platforms_averaged: int = Field(
        default=4,
        ge=1,
        le=100_000,
        description="platforms averaged for the table's alignment before its first recorded "
        "realignment (4, thesis VIII)",
    )


class ChartParams(RunningAverageParams):
    """The running average's configuration and how many of the latest results to plot."""

    points: int = Field(default=200, ge=1, le=5000, description="latest results to plot")


class FloorPublic(ApiModel):
    """The fixed errors that do not average out (thesis VI.E) and the interval with them."""

    readout_device: str
    readout_device_arcmin: float
    latitude_error_arcmin: float
    fixed_floor_arcmin: float
    floor_half_width_arcmin: float
    ci95_half_width_with_floor_arcmin: float | None


class DetectorPublic(ApiModel):
    """The shift detector's parameters, limits and latest values."""

    detector: str
    platform_sigma_arcmin: float
    cusum_k_sigma: float
    cusum_h_sigma: float
    cusum_limit_arcmin: float
    cusum_upper_sigma: float
    cusum_lower_sigma: float
    ewma_lambda: float
    ewma_l_sigma: float
    ewma_arcmin: float
    ewma_limit_arcmin: float
    alarm_index: int | None
    alarm_direction: str | None
    change_index: int | None


class AcceptancePublic(ApiModel):
    """Acceptance statistics tied to this bench's record (thesis VII.B, eqs 7.1–7.11)."""

    acceptance_limit_arcmin: float
    platform_sigma_arcmin: float
    platforms_averaged: int
    table_sigma_arcmin: float
    table_sigma_source: str
    p_accept_given_good: float
    p_accept_given_bad: float
    false_accept: float
    false_reject: float
    table_offset_arcmin: float | None
    offset_sigma_arcmin: float | None
    given_offset_p_accept_given_good: float | None
    given_offset_p_accept_given_bad: float | None
    given_offset_false_accept: float | None
    note: str


class RunningAveragePublic(ApiModel):
    """API.md's running average, with the floor, the detector and the acceptance statistics."""

    bench_id: int
    epoch: int
    n: int
    mean_arcmin: float | None
    std_arcmin: float | None
    ci95_half_width_arcmin: float | None
    since: datetime | None
    realignment_recommended: bool
    reason: str
    trigger: str
    readjust_by_arcmin: float | None
    results_until_due: int
    realign_every: int
    offset_tolerance_arcmin: float
    floor: FloorPublic
    shift_detector: DetectorPublic
    acceptance: AcceptancePublic


class ControlChartPublic(ApiModel):
    """The epoch's results in order with the detector's statistic and limits (last ``limit``)."""

    first_index: int
    positions: list[int]
    result_ids: list[int]
    azimuth_difference_arcmin: list[float]
    cusum_upper_sigma: list[float]
    cusum_lower_sigma: list[float]
    cusum_h_sigma: float
    ewma_arcmin: list[float]
    ewma_upper_limit_arcmin: list[float]
    ewma_lower_limit_arcmin: list[float]
    running_mean_arcmin: list[float]


class HistogramPublic(ApiModel):
    """The epoch's azimuth differences in bins, against N(mean, σx²) scaled to counts."""

    bin_edges_arcmin: list[float]
    bin_centers_arcmin: list[float]
    counts: list[int]
    normal_mean_arcmin: float | None
    normal_sigma_arcmin: float
    normal_expected_count: list[float]


class ChartsPublic(ApiModel):
    bench_id: int
    epoch: int
    n: int
    control_chart: ControlChartPublic
    histogram: HistogramPublic
