"""Data sheets, as a maintenance manual gives them: one per platform model and per table model.

Every number is read from the spec sheets (:class:`~app.sim.platform.PlatformSpec`,
:class:`~app.sim.table.TableSpec`, the instruments of :mod:`app.sim.instruments` and the
limits of :mod:`app.sim.limits`) and converted to the units a technician uses; none is typed
in here. A sense ("a positive turn raises …") is read from the sign of the field it describes.
The API returns these dicts as they are and the bench page renders them row by row, so both
show the same sheet.

Shape: ``{"model", "kind", "title", "sections": [{"key", "title", "rows": [{"key",
"quantity", "value", "unit", "note"}]}]}``; ``value`` is a number or a text, ``unit`` the
unit of a number as shown (``""`` for a ratio or a text), ``note`` where it comes from.

Examples
--------
>>> sheet = platform_data_sheet(PLATFORM_MODELS["LN-12"])
>>> [s["key"] for s in sheet["sections"]][:3]
['accelerometers', 'gyros', 'potentiometers']
>>> row = data_sheet_row(sheet, "potentiometers", "drift_pot_sense_north")
>>> row["value"][:58]
"a positive turn lowers the north gyro's drift rate (drift_"
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

from app.physics.units import (
    ARCMIN_RAD,
    ARCSEC_RAD,
    DEG_PER_H_RAD_S,
    DEG_RAD,
    STANDARD_GRAVITY_M_S2,
)
from app.sim.faults import FAULT_KINDS, in_spec_fraction
from app.sim.instruments import COMPASS, DVM, READOUT_DEVICES, SPIRIT_LEVEL, STRIP_CHART
from app.sim.limits import FACILITY_SPEC, TABLE_I, TABLE_II, SpecLimit
from app.sim.platform import GYRO_AXES, PICKOFF_CHANNELS, PLATFORM_MODELS, PlatformSpec
from app.sim.table import TABLE_MODELS, TableSpec, screw_tilt_rad
from app.stats.gauss_markov import FOOTNOTE_READINGS, FOOTNOTE_WINDOW_S, footnote_expected_std

__all__ = [
    "bench_data_sheet",
    "data_sheet_row",
    "platform_data_sheet",
    "table_data_sheet",
]

_G = STANDARD_GRAVITY_M_S2

Row = dict[str, Any]


def _row(key: str, quantity: str, value: Any, unit: str = "", note: str = "") -> Row:
    if isinstance(value, float):
        value = float(f"{value:.6g}")
    return {"key": key, "quantity": quantity, "value": value, "unit": unit, "note": note}


_UNIT_SUFFIXES = ("_deg_per_h", "_ma_per_g", "_per_year", "_arcsec", "_arcmin", "_g")


def _quantity(key: str) -> str:
    """``"fixed_torque_untrimmed_deg_per_h"`` → ``"Fixed torque untrimmed"``."""
    for suffix in _UNIT_SUFFIXES:
        if key.endswith(suffix):
            key = key[: -len(suffix)] + (" per year" if suffix == "_per_year" else "")
            break
    text = key.replace("_", " ")
    return text[:1].upper() + text[1:]


def _limit_rows(prefix: str, table: dict[str, SpecLimit] | Any) -> list[Row]:
    return [
        _row(f"{prefix}_{key}", _quantity(key), limit.value, limit.unit, limit.source)
        for key, limit in table.items()
    ]


def _raises(value: float) -> str:
    return "raises" if value > 0 else "lowers"


@lru_cache(maxsize=16)
def _footnote_std(sigma: float, correlation_time_s: float) -> float:
    """What Table II's footnote measurement reads of the process (one quadrature, cached)."""
    return footnote_expected_std(sigma, correlation_time_s)


def _sense_rows(spec: PlatformSpec, pot: str) -> list[Row]:
    """One row per potentiometer of a kind: what a positive turn does, from the spec's fields.

    A bias pot's sentence comes from :attr:`~PlatformSpec.bias_pot_sense` (the bias change per
    positive turn; the test-point output follows the bias with the scale factor's positive
    sign) and :attr:`~PlatformSpec.bias_pot_raises`; a drift-trim pot's from
    :attr:`~PlatformSpec.drift_pot_sense` (the gyro's drift rate, what ``drift_run`` reports
    as ``drift_estimate_deg_per_h``) and :attr:`~PlatformSpec.drift_pot_raises` (the chart
    slope, ``slope_v_per_s``), both read from :meth:`PlatformSpec.potentiometers`.
    """
    rows: list[Row] = []
    for r in spec.potentiometers():
        if r["pot"] != pot:
            continue
        axis, sense, reading = str(r["axis"]), float(r["sense"]), str(r["raises"])  # type: ignore[arg-type]
        if pot == "bias":
            text = (
                f"a positive turn {_raises(sense)} the {axis} accelerometer's bias and "
                f"raises the {reading}"
            )
            quantity = f"Bias potentiometer sense, {axis} accelerometer"
        else:
            text = (
                f"a positive turn {_raises(sense)} the {axis} gyro's drift rate "
                f"(drift_run drift_estimate_deg_per_h) and raises the {reading}"
            )
            quantity = f"Drift-trim potentiometer sense, {axis} gyro"
        rows.append(_row(f"{pot}_pot_sense_{axis}", quantity, text))
    return rows


def platform_data_sheet(spec: PlatformSpec) -> dict[str, Any]:
    """The data sheet of one platform model.

    Parameters
    ----------
    spec : PlatformSpec
        The model's spec sheet.

    Returns
    -------
    dict
        Sections: accelerometers, gyros, potentiometers, pickoffs and readout, acceptance
        limits (Tables I and II, VII.A), faults of repaired units.
    """
    short = spec.gyro_short_term_sigma_rad_s
    corr = spec.short_term_drift_correlation_time_s
    accelerometers = [
        _row(
            "scale_factor_ma_per_g",
            "Scale factor",
            spec.accel_scale_factor_a_per_m_s2 * _G * 1000,
            "mA/g",
            "Table I",
        ),
        _row(
            "test_point_v_per_g",
            "Test-point output (load resistor)",
            spec.accel_volts_per_g,
            "V/g",
            f"{spec.load_resistor_ohm:g} Ω load, Fig 14",
        ),
        _row("threshold_g", "Threshold", spec.accel_threshold_m_s2 / _G, "g", "Table I"),
        _row(
            "bias_sigma_g",
            "Fixed bias before nulling (1σ)",
            spec.accel_bias_sigma_m_s2 / _G,
            "g",
            "Table I zero stability",
        ),
        _row(
            "bias_turn_on_sigma_g",
            "Turn-on to turn-on bias change (1σ)",
            spec.accel_bias_run_sigma_m_s2 / _G,
            "g",
        ),
        _row("noise_sigma_g", "Output noise (1σ)", spec.accel_noise_sigma_m_s2 / _G, "g"),
        _row(
            "scale_factor_error_sigma",
            "Scale factor error of an in-spec unit (1σ)",
            spec.accel_scale_factor_error_sigma,
            "",
            "Table I 0.03 %/year as 3σ",
        ),
    ]
    gyros = [
        _row(
            "fixed_drift_sigma_deg_per_h",
            "Untrimmed fixed drift (1σ)",
            spec.gyro_fixed_drift_sigma_rad_s[0] / DEG_PER_H_RAD_S,
            "°/h",
            "Table II allows 1 °/h",
        ),
        *(
            _row(
                f"short_term_drift_sigma_{axis}_deg_per_h",
                f"Short-term drift process σ, {axis} gyro (stationary 1σ of the drift rate)",
                short[i] / DEG_PER_H_RAD_S,
                "°/h",
                "the Gauss–Markov process whose Table II footnote measurement (row below) "
                "reads the Table II figure: not a limit",
            )
            for i, axis in enumerate(GYRO_AXES)
        ),
        *(
            _row(
                f"short_term_drift_footnote_{axis}_deg_per_h",
                f"Short-term drift as Table II's footnote measures it, {axis} gyro",
                _footnote_std(short[i], corr) / DEG_PER_H_RAD_S,
                "°/h",
                f"expected std of {FOOTNOTE_READINGS} consecutive "
                f"{FOOTNOTE_WINDOW_S / 60:g}-min drift readings (Table II footnote): the "
                "figure Table II's limit applies to",
            )
            for i, axis in enumerate(GYRO_AXES)
        ),
        _row(
            "short_term_drift_correlation_time_min",
            "Short-term drift correlation time",
            corr / 60.0,
            "min",
            "the least-variance process that reads Table II's footnote figure",
        ),
        _row(
            "misalignment_sigma_arcsec",
            "Input-axis misalignment per angle (1σ)",
            spec.gyro_misalignment_sigma_rad / ARCSEC_RAD,
            "″",
            "V.D",
        ),
        _row(
            "torquer_scale_factor_error_sigma",
            "Azimuth torquer scale factor error (1σ)",
            spec.torquer_scale_factor_error_sigma,
            "",
            "Table II torquer linearity",
        ),
    ]
    bias_sens = spec.bias_pot_m_s2_per_turn
    drift_sens = spec.drift_pot_rad_s_per_turn
    pots = [
        _row(
            "bias_pot_sense",
            "Bias potentiometer sense",
            "per accelerometer, in the rows below",
        ),
        *_sense_rows(spec, "bias"),
        _row(
            "bias_pot_g_per_turn",
            "Bias potentiometer sensitivity (nominal)",
            bias_sens / _G,
            "g/turn",
        ),
        _row(
            "bias_pot_v_per_turn",
            "Bias potentiometer, at the test point (nominal)",
            bias_sens * spec.accel_volts_per_m_s2,
            "V/turn",
        ),
        _row(
            "bias_pot_backlash_turns",
            "Bias potentiometer backlash",
            spec.bias_pot_backlash_turns,
            "turn",
        ),
        _row(
            "drift_pot_sense",
            "Drift-trim potentiometer sense",
            "per gyro, in the rows below (not the same for every gyro)",
        ),
        *_sense_rows(spec, "drift"),
        _row(
            "drift_pot_deg_per_h_per_turn",
            "Drift-trim potentiometer sensitivity (nominal)",
            drift_sens / DEG_PER_H_RAD_S,
            "°/h per turn",
        ),
        _row(
            "drift_pot_backlash_turns",
            "Drift-trim potentiometer backlash",
            spec.drift_pot_backlash_turns,
            "turn",
        ),
        _row(
            "pot_gain_error_sigma",
            "Potentiometer sensitivity error of a unit (1σ)",
            spec.pot_gain_error_sigma,
            "",
        ),
        _row(
            "pot_range_turns",
            "Potentiometer range (± from centre, end stops)",
            spec.pot_range_turns,
            "turn",
        ),
    ]
    readout = [
        _row(
            "pickoff_sigma_arcmin",
            "Gimbal pickoff synchro error (1σ, any angle)",
            spec.pickoff_sigma_rad / ARCMIN_RAD,
            "′",
            "VI.C",
        ),
        _row(
            "control_transformer_v_per_deg",
            "Control transformer gradient",
            spec.control_transformer_v_per_rad * DEG_RAD,
            "V/°",
            "Fig 18",
        ),
        _row("serial_format", "Serial format", spec.serial(0).replace("0", "N")),
    ]
    acceptance = [
        *_limit_rows("table_i", TABLE_I),
        *_limit_rows("table_ii", TABLE_II),
        _row(
            "scale_factor_test_tolerance_g",
            "Accelerometer scale factor test tolerance per reading (±)",
            spec.scale_factor_limit * 1.0,  # × the 1 g full scale of the test
            "g",
            "VII.A.2: Table I's 0.03 % of the largest input, 1 g",
        ),
        *(
            _row(
                f"synchro_null_tolerance_{channel}_arcmin",
                f"Synchro null tolerance, {channel.replace('_', ' ')} (±)",
                tol / ARCMIN_RAD,
                "′",
                "VII.A.4: the gyrocompass test's ±2σ",
            )
            for channel, tol in zip(PICKOFF_CHANNELS, spec.synchro_null_tolerance_rad, strict=True)
        ),
    ]
    rates = dict(spec.fault_rates)
    faults = [
        *(
            _row(
                f"fault_rate_{name}",
                kind.title,
                rates[name],
                "",
                f"{kind.criterion}; found by {kind.found_by}",
            )
            for name, kind in FAULT_KINDS.items()
        ),
        _row(
            "in_spec_fraction",
            "Fraction of repaired units in spec",
            in_spec_fraction(spec),
            "",
            "Π (1 − rate); rates are this simulation's choice",
        ),
    ]
    return {
        "model": spec.model,
        "kind": "platform",
        "title": f"{spec.model} inertial platform",
        "sections": [
            {"key": "accelerometers", "title": "Accelerometers", "rows": accelerometers},
            {"key": "gyros", "title": "Gyros", "rows": gyros},
            {"key": "potentiometers", "title": "Potentiometers", "rows": pots},
            {"key": "readout", "title": "Pickoffs and readout", "rows": readout},
            {
                "key": "acceptance",
                "title": "Tables I and II, acceptance limits",
                "rows": acceptance,
            },
            {"key": "faults", "title": "Faults of repaired units", "rows": faults},
        ],
    }


def table_data_sheet(spec: TableSpec) -> dict[str, Any]:
    """The data sheet of one rotary tilt table model with the bench's instruments.

    Parameters
    ----------
    spec : TableSpec
        The table model.

    Returns
    -------
    dict
        Sections: leveling screws, platen and barrel, instruments, facility spec.
    """
    g = spec.geometry
    tilt_1 = screw_tilt_rad((1.0, 0.0, 0.0))
    screws = [
        _row("screw_sense", "Leveling screw sense", "a positive turn raises the screw"),
        _row(
            "screw_pitch_mm_per_turn",
            "Leveling screw lead",
            g.screw_pitch_m_per_turn * 1000,
            "mm/turn",
        ),
        _row(
            "screw_1_tilt_arcmin_per_turn",
            "Tilt per turn of screw 1 (north), about east",
            float(tilt_1[1]) / ARCMIN_RAD,
            "′/turn",
        ),
        _row("screw_range_turns", "Leveling screw range (±)", spec.screw_range_turns, "turn"),
    ]
    for key, quantity in (
        ("screw_backlash_turns", "Leveling screw backlash"),
        ("screw_resolution_turns", "Leveling screw resolution"),
    ):
        value = getattr(spec, key, None)  # fields of the screw model, where the table has them
        if isinstance(value, int | float):
            screws.append(_row(key, quantity, float(value), "turn"))
    platen = [
        _row(
            "azimuth_setting_error_arcsec",
            "Platen rotation setting error (±, vernier)",
            spec.azimuth_setting_error_rad / ARCSEC_RAD,
            "″",
            "III.A",
        ),
        _row(
            "tilt_setting_error_arcsec",
            "Platen tilt setting error (±)",
            spec.tilt_setting_error_rad / ARCSEC_RAD,
            "″",
            "III.A",
        ),
        _row("max_tilt_deg", "Largest platen tilt", spec.max_tilt_rad / DEG_RAD, "°"),
        _row(
            "barrel_scale_resolution_deg",
            "Barrel rotation scale resolution",
            spec.barrel_scale_resolution_deg,
            "°",
        ),
        _row(
            "barrel_error_percent",
            "Barrel hand-rotation error (1σ, of the turn)",
            spec.barrel_error_fraction * 100,
            "%",
        ),
        _row(
            "barrel_error_floor_arcmin",
            "Barrel hand-rotation error floor (1σ)",
            spec.barrel_error_floor_rad / ARCMIN_RAD,
            "′",
        ),
        _row(
            "tap_range_arcmin",
            "Lead-hammer tap",
            f"{spec.tap_min_rad / ARCMIN_RAD:g}′ to {spec.tap_max_rad / ARCMIN_RAD:g}′ "
            "in the tapped direction",
        ),
        _row(
            "mounting_repeatability_arcsec",
            "Mounting repeatability (±)",
            spec.mounting_repeatability_rad / ARCSEC_RAD,
            "″",
            "VI.E",
        ),
    ]
    instruments = [
        _row("dvm_resolution_v", "DVM resolution", DVM.resolution_v, "V"),
        _row("dvm_range_v", "DVM range (±)", DVM.range_v, "V"),
        _row(
            "strip_chart_scale_mv_per_cm",
            "Strip chart sensitivity",
            STRIP_CHART.scale_v_per_cm * 1000,
            "mV/cm",
            "Fig 17",
        ),
        _row("strip_chart_speed_mm_per_s", "Strip chart speed", STRIP_CHART.speed_mm_per_s, "mm/s"),
        _row(
            "spirit_level_arcsec_per_div",
            "Spirit level division (Watts TB-19)",
            SPIRIT_LEVEL.division_rad / ARCSEC_RAD,
            "″/div",
            "VII.A.2",
        ),
        _row(
            "spirit_level_resolution_div",
            "Spirit level reading resolution",
            SPIRIT_LEVEL.resolution_div,
            "div",
        ),
        _row("compass_resolution_deg", "Compass resolution", COMPASS.resolution_rad / DEG_RAD, "°"),
        *(
            _row(
                f"readout_{name}_sigma_arcmin",
                f"{device.label or name} error (1σ)",
                device.sigma_rad / ARCMIN_RAD,
                "′",
                "VI.C",
            )
            for name, device in READOUT_DEVICES.items()
        ),
    ]
    return {
        "model": spec.model,
        "kind": "table",
        "title": f"{spec.model} rotary tilt table",
        "sections": [
            {"key": "leveling_screws", "title": "Leveling screws", "rows": screws},
            {"key": "platen", "title": "Platen, barrel and mounting", "rows": platen},
            {"key": "instruments", "title": "Instruments and readout", "rows": instruments},
            {
                "key": "facility",
                "title": "Facility spec",
                "rows": _limit_rows("facility", FACILITY_SPEC),
            },
        ],
    }


def bench_data_sheet(table_model: str) -> dict[str, Any]:
    """The data sheets a bench's page shows: its table's and every platform model's.

    Parameters
    ----------
    table_model : str
        The bench's table model (a key of :data:`app.sim.table.TABLE_MODELS`).

    Returns
    -------
    dict
        ``{"table": …, "platforms": [...]}``.
    """
    return {
        "table": table_data_sheet(TABLE_MODELS[table_model]),
        "platforms": [platform_data_sheet(spec) for spec in PLATFORM_MODELS.values()],
    }


def data_sheet_row(sheet: dict[str, Any], section: str, key: str) -> Row:
    """One row of a data sheet by section and row key.

    Parameters
    ----------
    sheet : dict
        A data sheet.
    section : str
        Section key.
    key : str
        Row key.

    Returns
    -------
    dict
        The row.

    Raises
    ------
    KeyError
        No such row.
    """
    for s in sheet["sections"]:
        if s["key"] == section:
            for row in s["rows"]:
                if row["key"] == key:
                    return dict(row)
    raise KeyError(f"{section}.{key}")
