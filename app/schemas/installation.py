"""Request and response schemas of the installation analyses: the accelerometer bias from a
±1 g reversal with its potentiometer turn (VI.A.1), and the table's tilt from spirit-level
reversal with its leveling-screw turns (II, VIII). The analyses are :mod:`app.stats.bias_reversal`
and :mod:`app.stats.leveling`; the readings come from a bench action or a real instrument.
"""

from __future__ import annotations

from typing import Annotated, ClassVar, Literal, Self

from pydantic import BeforeValidator, Field, model_validator

from app.physics.defaults import MAX_LATITUDE_DEG, PLATFORM_SIGMA_ARCMIN
from app.schemas.base import ApiModel, RequestModel, no_bool
from app.sim.limits import FACILITY_SPEC, SPEC_LIMITS
from app.sim.platform import ACCEL_AXES, GYRO_AXES, PLATFORM_MODELS
from app.sim.table import TABLE_MODELS

__all__ = [
    "BarrelCorrectionIn",
    "BarrelCorrectionOut",
    "BiasReversalIn",
    "BiasReversalOut",
    "DriftTrimIn",
    "DriftTrimOut",
    "PotTurnOut",
    "ScrewTurnOut",
    "TableLevelingIn",
    "TableLevelingOut",
]

Verdict = Literal["pass", "fail"]
#: -1, 0 or 1 (a JSON false or true is not 0 or 1).
TurnSign = Annotated[Literal[-1, 0, 1], BeforeValidator(no_bool)]


class BiasReversalIn(RequestModel):
    RULES: ClassVar[dict[str, str]] = {"axis": "given together with platform_model, or neither"}

    up_g: float = Field(
        gt=0,
        le=2,
        description="reading with the axis up (g cos β + A_B), g; the test point's "
        "volts over the unit's nominal V/g",
    )
    down_g: float = Field(
        ge=-2, lt=0, description="reading with the axis turned over (−g cos β + A_B), g"
    )
    reading_resolution_g: float | None = Field(
        default=None, gt=0, le=0.01, description="the readings' least digit, g"
    )
    platform_model: Literal[tuple(PLATFORM_MODELS)] | None = Field(  # type: ignore[valid-type]
        default=None, description="give with axis: the pot turn from this model's data sheet"
    )
    axis: Literal[tuple(ACCEL_AXES)] | None = Field(  # type: ignore[valid-type]
        default=None, description="the accelerometer read"
    )
    last_turn_sign: TurnSign = Field(
        default=0, description="sign of the last turn of this pot (0: none or unknown)"
    )
    pot_position_turns: float = Field(
        default=0.0, ge=-100, le=100, description="where the pot stands from centre, turns"
    )
    bias_limit_g: float = Field(
        default=SPEC_LIMITS["accel_bias_g"].value,
        gt=0,
        le=0.01,
        description=f"± limit of the bias, g (default: {SPEC_LIMITS['accel_bias_g'].source})",
    )

    @model_validator(mode="after")
    def _pot_needs_both(self) -> Self:
        if (self.platform_model is None) != (self.axis is None):
            raise ValueError(
                "axis: give platform_model and axis together (the pot turn needs the model's "
                "data sheet and which accelerometer was read), or neither"
            )
        return self


class PotTurnOut(ApiModel):
    turns: float
    nominal_turns: float
    backlash_turns: float
    within_range: bool
    per_turn: float
    per_turn_unit: str
    sense: int
    range_turns: float


class BiasReversalOut(ApiModel):
    bias_g: float
    gravity_component_g: float
    misalignment_arcmin: float
    resolution_g: float | None
    limit_g: float
    verdict: Verdict
    pot: PotTurnOut | None


class TableLevelingIn(RequestModel):
    r0_div: float = Field(
        ge=-100,
        le=100,
        description="spirit level at platen azimuth 0°, "
        "divisions (positive: the level's far end high)",
    )
    r90_div: float = Field(ge=-100, le=100, description="at platen azimuth 90°, divisions")
    r180_div: float = Field(ge=-100, le=100, description="at platen azimuth 180°, divisions")
    r270_div: float = Field(ge=-100, le=100, description="at platen azimuth 270°, divisions")
    division_arcsec: float = Field(
        default=5.0, gt=0, le=60, description="the level's sensitivity (Watts TB-19: 5″/div)"
    )
    table_model: Literal[tuple(TABLE_MODELS)] = Field(  # type: ignore[valid-type]
        default="PI-2", description="for the screws' geometry"
    )
    last_turn_signs: list[TurnSign] = Field(
        default=[0, 0, 0], min_length=3, max_length=3, description="each screw's last turn sign"
    )
    level_frame_deg: float = Field(
        default=0.0,
        ge=-180,
        le=180,
        description="the table's 0° line, degrees east of the "
        "leveling plate's (screw 1's) 0° line: the rough heading before the azimuth alignment",
    )
    limit_arcsec: float = Field(
        default=FACILITY_SPEC["table_leveling_target_arcsec"].value,
        gt=0,
        le=600,
        description="tilt limit, ″ (default: "
        f"{FACILITY_SPEC['table_leveling_target_arcsec'].source})",
    )


class ScrewTurnOut(ApiModel):
    screw: int
    turns: float
    nominal_turns: float
    backlash_turns: float
    below_resolution: bool


class TableLevelingOut(ApiModel):
    rise_0_arcsec: float
    rise_90_arcsec: float
    tilt_arcsec: float
    high_azimuth_deg: float
    vial_zero_div: float
    zero_disagreement_div: float
    limit_arcsec: float
    verdict: Verdict
    screws: list[ScrewTurnOut]


class BarrelCorrectionIn(RequestModel):
    azimuth_arcmin: float = Field(
        ge=-21600,
        le=21600,
        description="an aligned platform's azimuth synchro (read_synchros: the case clockwise "
        "of the stable element), arc minutes",
    )
    platen_azimuth_deg: float = Field(
        default=0.0, ge=-360, le=360, description="the platen's rotation, clockwise from above"
    )
    tolerance_arcmin: float = Field(
        default=FACILITY_SPEC["table_azimuth_arcsec"].value / 60.0,
        gt=0,
        le=60,
        description="|difference| accepted as on north, ′ (default: "
        f"{FACILITY_SPEC['table_azimuth_arcsec'].source})",
    )
    table_model: Literal[tuple(TABLE_MODELS)] = Field(  # type: ignore[valid-type]
        default="PI-2", description="for the hand turn's error and the tap's size"
    )


class BarrelCorrectionOut(ApiModel):
    difference_arcmin: float
    method: Literal["none", "rotate", "tap"]
    rotate_deg: float
    tap_direction: Literal["cw", "ccw"] | None
    taps: int
    expected_error_arcmin: float
    tolerance_arcmin: float
    verdict: Verdict


class DriftTrimIn(RequestModel):
    RULES: ClassVar[dict[str, str]] = {"slewed_deg": "0 for the north gyro"}

    gyro: Literal[tuple(GYRO_AXES)] = Field(  # type: ignore[valid-type]
        description="the gyro run (north, east, azimuth)"
    )
    measured_drift_deg_per_h: float = Field(
        ge=-100, le=100, description="the run's drift (drift_run's drift_estimate_deg_per_h), °/h"
    )
    measured_std_error_deg_per_h: float = Field(
        ge=0, le=100, description="its chart standard error, °/h"
    )
    wander_std_error_deg_per_h: float = Field(
        ge=0, le=100, description="its short-term wander standard error, °/h"
    )
    latitude_deg: float = Field(
        ge=-MAX_LATITUDE_DEG, le=MAX_LATITUDE_DEG, description="site latitude, degrees"
    )
    slewed_deg: Annotated[Literal[0, 90], BeforeValidator(no_bool)] = Field(
        default=0, description="90 for the east gyro slewed onto the meridian (VI.A.2.b)"
    )
    platform_model: Literal[tuple(PLATFORM_MODELS)] = Field(  # type: ignore[valid-type]
        default="LN-12", description="for the drift-trim pot and the short-term drift process"
    )
    last_turn_sign: TurnSign = Field(default=0, description="sign of this pot's last turn")
    heading_sigma_arcmin: float = Field(
        default=PLATFORM_SIGMA_ARCMIN,
        ge=0,
        le=600,
        description="1σ of the aligned platform's heading, ′ (default σx, eq 6.4)",
    )
    limit_deg_per_h: float | None = Field(
        default=None,
        gt=0,
        le=10,
        description="± limit, °/h (default: Table II's short-term drift for the gyro)",
    )

    @model_validator(mode="after")
    def _north_not_slewed(self) -> Self:
        if self.gyro == "north" and self.slewed_deg != 0:
            raise ValueError("slewed_deg: must be 0 for the north gyro (it is tested at north)")
        return self


class DriftTrimOut(ApiModel):
    gyro: str
    slewed_deg: float
    drift_deg_per_h: float
    earth_rate_uncertainty_deg_per_h: float
    drift_std_error_deg_per_h: float
    limit_deg_per_h: float
    coverage_factor: float
    verdict: Literal["pass", "marginal", "fail", "inconclusive"]
    pot: PotTurnOut
    run_length_for_spec_s: float | None
    note: str
