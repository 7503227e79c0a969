"""Installation analyses: what the technician's readings say and what to turn.

The accelerometer bias from a ±1 g reversal and the potentiometer turn from the platform
model's data sheet (thesis VI.A.1); the table's tilt from spirit-level reversal and the
leveling-screw turns from the table model's geometry (II, VIII); the difference angle of an
aligned platform and the barrel turn or taps that bring the table's 0° line onto north (VI.B). Pure computation over
:mod:`app.stats.bias_reversal`, :mod:`app.stats.leveling` and :mod:`app.stats.barrel`: the API's
``/analysis/bias-reversal``, ``/analysis/table-leveling`` and ``/analysis/barrel-correction``
and the procedures call these.
"""

from __future__ import annotations

from dataclasses import asdict
from typing import cast

from app.physics.units import ARCMIN_RAD, DEG_PER_H_RAD_S
from app.schemas.installation import (
    BarrelCorrectionIn,
    BarrelCorrectionOut,
    BiasReversalIn,
    BiasReversalOut,
    DriftTrimIn,
    DriftTrimOut,
    PotTurnOut,
    ScrewTurnOut,
    TableLevelingIn,
    TableLevelingOut,
)
from app.sim.limits import SPEC_LIMITS
from app.sim.platform import GYRO_AXES, PLATFORM_MODELS
from app.sim.table import TABLE_MODELS
from app.stats.barrel import barrel_correction, difference_angle_arcmin
from app.stats.bias_reversal import bias_from_reversal
from app.stats.drift_trim import drift_trim
from app.stats.leveling import leveling_screw_turns, tilt_from_reversal
from app.stats.potentiometer import pot_turns_to_null

__all__ = [
    "compute_barrel_correction",
    "compute_bias_reversal",
    "compute_drift_trim",
    "compute_table_leveling",
]


def compute_bias_reversal(params: BiasReversalIn) -> BiasReversalOut:
    """A_B from the pair, its verdict against the limit, and (with a model and axis) the turn
    of that accelerometer's bias pot that nulls it (VI.A.1)."""
    est = bias_from_reversal(
        params.up_g, params.down_g, reading_resolution_g=params.reading_resolution_g
    )
    pot = None
    if params.platform_model is not None and params.axis is not None:
        row = next(
            r
            for r in PLATFORM_MODELS[params.platform_model].potentiometers()
            if r["pot"] == "bias" and r["axis"] == params.axis
        )
        per_turn = cast(float, row["per_turn"])
        sense = cast(int, row["sense"])
        range_turns = cast(float, row["range_turns"])
        turn = pot_turns_to_null(
            est.bias_g,
            per_turn=per_turn,
            sense=sense,
            backlash_turns=cast(float, row["backlash_turns"]),
            last_turn_sign=params.last_turn_sign,
            position_turns=params.pot_position_turns,
            range_turns=range_turns,
        )
        pot = PotTurnOut(
            **asdict(turn),
            per_turn=per_turn,
            per_turn_unit="g",
            sense=sense,
            range_turns=range_turns,
        )
    return BiasReversalOut(
        **asdict(est),
        limit_g=params.bias_limit_g,
        verdict="pass" if abs(est.bias_g) <= params.bias_limit_g else "fail",
        pot=pot,
    )


def compute_table_leveling(params: TableLevelingIn) -> TableLevelingOut:
    """The plate's tilt by reversal, its verdict against the limit, and the screw turns that
    take it out with the plate's centre height kept (II, VIII)."""
    tilt = tilt_from_reversal(
        r0=params.r0_div,
        r90=params.r90_div,
        r180=params.r180_div,
        r270=params.r270_div,
        division_arcsec=params.division_arcsec,
    )
    table = TABLE_MODELS[params.table_model]
    turns = leveling_screw_turns(
        rise_0_arcsec=tilt.rise_0_arcsec,
        rise_90_arcsec=tilt.rise_90_arcsec,
        screw_positions_m=table.geometry.screw_positions_m(),
        pitch_m_per_turn=table.geometry.screw_pitch_m_per_turn,
        backlash_turns=table.screw_backlash_turns,
        last_turn_signs=params.last_turn_signs,
        resolution_turns=table.screw_resolution_turns,
        level_frame_deg=params.level_frame_deg,
    )
    return TableLevelingOut(
        **asdict(tilt),
        limit_arcsec=params.limit_arcsec,
        verdict="pass" if tilt.tilt_arcsec <= params.limit_arcsec else "fail",
        screws=[
            ScrewTurnOut(
                screw=i + 1,
                turns=t,
                nominal_turns=n,
                backlash_turns=b,
                below_resolution=tiny,
            )
            for i, (t, n, b, tiny) in enumerate(
                zip(
                    turns.turns,
                    turns.nominal_turns,
                    turns.backlash_turns,
                    turns.below_resolution,
                    strict=True,
                )
            )
        ],
    )


def compute_barrel_correction(params: BarrelCorrectionIn) -> BarrelCorrectionOut:
    """The difference angle δ (the table's 0° line east of north, as this platform sees it)
    and the hand turn or taps of the barrel that bring it onto north (VI.B–D)."""
    table = TABLE_MODELS[params.table_model]
    delta = difference_angle_arcmin(params.azimuth_arcmin, params.platen_azimuth_deg)
    c = barrel_correction(
        delta,
        tolerance_arcmin=params.tolerance_arcmin,
        hand_error_fraction=table.barrel_error_fraction,
        hand_error_floor_arcmin=table.barrel_error_floor_rad / ARCMIN_RAD,
        tap_min_arcmin=table.tap_min_rad / ARCMIN_RAD,
        tap_max_arcmin=table.tap_max_rad / ARCMIN_RAD,
    )
    return BarrelCorrectionOut(**asdict(c), verdict="pass" if c.method == "none" else "fail")


def compute_drift_trim(params: DriftTrimIn) -> DriftTrimOut:
    """A drift run judged against Table II (pass, marginal, fail, inconclusive), the
    drift-trim pot's turn from the data sheet, and the run length the limit needs (VI.A.2)."""
    spec = PLATFORM_MODELS[params.platform_model]
    i = GYRO_AXES.index(params.gyro)
    limit = params.limit_deg_per_h
    if limit is None:
        key = (
            "gyro_drift_azimuth_deg_per_h"
            if params.gyro == "azimuth"
            else "gyro_drift_level_deg_per_h"
        )
        limit = SPEC_LIMITS[key].value
    per_turn = spec.drift_pot_rad_s_per_turn / DEG_PER_H_RAD_S
    trim = drift_trim(
        params.gyro,
        params.measured_drift_deg_per_h,
        params.measured_std_error_deg_per_h,
        params.wander_std_error_deg_per_h,
        latitude_deg=params.latitude_deg,
        limit_deg_per_h=limit,
        heading_sigma_arcmin=params.heading_sigma_arcmin,
        per_turn_deg_per_h=per_turn,
        sense=spec.drift_pot_sense[i],
        slewed_deg=float(params.slewed_deg),
        backlash_turns=spec.drift_pot_backlash_turns,
        last_turn_sign=params.last_turn_sign,
        short_term_sigma_deg_per_h=spec.gyro_short_term_sigma_rad_s[i] / DEG_PER_H_RAD_S,
        correlation_time_s=spec.short_term_drift_correlation_time_s,
    )
    fields = asdict(trim)
    fields["pot"] = PotTurnOut(
        **fields["pot"],
        per_turn=per_turn,
        per_turn_unit="°/h",
        sense=spec.drift_pot_sense[i],
        range_turns=spec.pot_range_turns,
    )
    return DriftTrimOut(**fields)
