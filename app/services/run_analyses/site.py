"""Analyses of site set-up: what the site's latitude and readout device mean for the error
budget (V.D, VI.C, VI.E), and the rough placement of the table by magnetic compass (IV, V.D).

The budget is :func:`app.services.analysis.compute_readout_combination` (the API's
``/analysis/readout-combination``): the platform's steady-state errors at the site's latitude
with the latitude error set to its uncertainty, the pickoff synchros, the readout device and the
mounting, and the *fixed floor* (latitude term and readout device, VI.E) that averaging
platforms cannot take out. The compass placement is
:func:`app.services.installation.compute_barrel_correction` with a 1° tolerance.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import Literal, cast

from app.physics.readout import READOUT_DEVICE_ERROR_ARCMIN
from app.procedures.catalog._site import ROUGH_PLACEMENT_DEG
from app.procedures.spec import Verdict
from app.schemas.analysis import ReadoutCombinationIn
from app.schemas.installation import BarrelCorrectionIn
from app.services.analysis import compute_readout_combination
from app.services.installation import compute_barrel_correction
from app.services.run_analyses import Context, Figure, StepAnalysis, Suggestion, register
from app.services.run_analyses._text import degrees_minutes, signed, small_arcmin
from app.sim.instruments import READOUT_LABELS
from app.sim.limits import FACILITY_SPEC
from app.sim.platform import PLATFORM_MODELS
from app.sim.table import TABLE_MODELS

__all__ = ["readout_device_name", "rough_placement", "site_budget", "true_heading_deg"]

_V_D_LATITUDE_ARCMIN = 1.0  # V.D: a site known to about one mile


def readout_device_name(device: str) -> str:
    """The readout device's key in :data:`~app.physics.readout.READOUT_DEVICE_ERROR_ARCMIN`.

    Parameters
    ----------
    device : str
        The site's readout device (``"synchro_bridge"``, ``"angle_indicator"``; ``"synchro"`` is
        taken as the synchro bridge).

    Returns
    -------
    str

    Raises
    ------
    ValueError
        An unknown device.

    Examples
    --------
    >>> readout_device_name("synchro")
    'synchro_bridge'
    """
    name = "synchro_bridge" if device == "synchro" else device
    if name not in READOUT_DEVICE_ERROR_ARCMIN:
        raise ValueError(
            f"readout_device: {device!r} is not known; use one of "
            + ", ".join(READOUT_DEVICE_ERROR_ARCMIN)
        )
    return name


def true_heading_deg(compass_deg: float, declination_deg: float) -> float:
    """The true heading of a magnetic compass reading, east of north, wrapped to (−180, 180].

    True = magnetic + declination (east declination positive: magnetic north lies east of
    true north).

    Parameters
    ----------
    compass_deg : float
        The magnetic heading, degrees clockwise from magnetic north.
    declination_deg : float
        The local declination, degrees, east positive.

    Returns
    -------
    float

    Examples
    --------
    >>> true_heading_deg(355.0, 2.0)
    -3.0
    """
    h = (compass_deg + declination_deg) % 360.0
    return h - 360.0 if h > 180.0 else h


def _lat_text(lat: float) -> str:
    return f"{degrees_minutes(abs(lat))[1:]} {'N' if lat >= 0 else 'S'}"


@register("site_budget")
def site_budget(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """The site's latitude and readout device and the alignment floor they set (VI.C, VI.E).

    Figures: the latitude against ±85° and against the site record (they must agree within
    the typed uncertainty), the uncertainty against V.D's 1′, the azimuth floor (latitude term
    and readout device, root-sum-square) against the facility's ±30″ (thesis II), the level
    floor (informative: the table is leveled by spirit level, VIII), σ after one platform
    (6.3–6.4), and the readout device and models.
    """
    lat = float(values["latitude_deg"])
    unc = float(values["latitude_uncertainty_arcmin"])
    device = readout_device_name(ctx.readout_device)
    platform_model = ctx.platform_model or str(ctx.extra.get("platform_model") or "")
    figures: list[Figure] = []
    lat_ok = abs(lat) <= 85.0
    figures.append(
        Figure(
            "Site latitude",
            lat,
            "°",
            _lat_text(lat),
            -85.0,
            85.0,
            "pass" if lat_ok else "fail",
            "beyond ±85° sec φ diverges: a platform cannot gyrocompass",
        )
    )
    diff_arcmin = (lat - ctx.latitude_deg) * 60.0
    agrees = abs(diff_arcmin) <= max(unc, 0.05)
    figures.append(
        Figure(
            "Against the site record",
            diff_arcmin,
            "′",
            f"{signed(diff_arcmin, '′', 2)} from the record's {_lat_text(ctx.latitude_deg)}",
            -max(unc, 0.05),
            max(unc, 0.05),
            "pass" if agrees else "fail",
            "must agree within the typed uncertainty",
        )
    )
    figures.append(
        Figure(
            "Latitude uncertainty (1σ)",
            unc,
            "′",
            f"{unc:.2f}′",
            None,
            _V_D_LATITUDE_ARCMIN,
            "pass" if unc <= _V_D_LATITUDE_ARCMIN else "marginal",
            "the thesis's budget assumes 1′ (a site known to a mile, V.D)",
        )
    )
    results: dict[str, object] = {
        "latitude_deg": lat,
        "latitude_uncertainty_arcmin": unc,
        "record_difference_arcmin": diff_arcmin,
        "readout_device": device,
        "table_model": ctx.table_model,
        "platform_model": platform_model or None,
    }
    verdicts = ["pass" if lat_ok else "fail", "pass" if agrees else "fail"]
    verdicts.append("pass" if unc <= _V_D_LATITUDE_ARCMIN else "marginal")
    spec_arcmin = FACILITY_SPEC["table_azimuth_arcsec"].value / 60.0
    if lat_ok and unc <= 600.0:
        out = compute_readout_combination(
            ReadoutCombinationIn(
                latitude_deg=lat,
                latitude_error_arcmin=unc,
                readout_devices=[cast(Literal["synchro_bridge", "angle_indicator"], device)],
            )
        )
        d = out.devices[0]
        floor = d.azimuth.fixed_floor_arcmin
        floor_ok = floor <= spec_arcmin
        figures.extend(
            (
                Figure(
                    "Readout device",
                    d.readout_device_arcmin,
                    "′",
                    f"{READOUT_LABELS.get(device, device)}: {d.readout_device_arcmin:.2f}′ (1σ)",
                    note="a fixed error of this site's equipment (VI.E)",
                ),
                Figure(
                    "Azimuth: latitude term of the budget",
                    d.azimuth.latitude_error_arcmin,
                    "′",
                    small_arcmin(d.azimuth.latitude_error_arcmin),
                    note=f"the steady-state azimuth error of a {unc:.2f}′ latitude error",
                ),
                Figure(
                    "Azimuth floor (latitude and readout device)",
                    floor,
                    "′",
                    small_arcmin(floor),
                    None,
                    spec_arcmin,
                    "pass" if floor_ok else "fail",
                    "averaging platforms cannot go below it (VI.E); the facility needs ±30″ "
                    "(thesis II)",
                ),
                Figure(
                    "Level floor (readout device)",
                    d.level_north_south.fixed_floor_arcmin,
                    "′",
                    small_arcmin(d.level_north_south.fixed_floor_arcmin),
                    note="the table is leveled by spirit level (VIII), not by the readout",
                ),
                Figure(
                    "Table azimuth σ after one platform",
                    d.azimuth.total_arcmin,
                    "′",
                    f"{d.azimuth.total_arcmin:.2f}′",
                    note="platform, pickoff synchros, readout device, mounting (6.4)",
                ),
            )
        )
        verdicts.append("pass" if floor_ok else "fail")
        results["readout_combination"] = d.model_dump()
        results["azimuth_floor_arcmin"] = floor
    table_ok = ctx.table_model in TABLE_MODELS
    platform_ok = not platform_model or platform_model in PLATFORM_MODELS
    figures.append(
        Figure(
            "Tilt table and platform models",
            None,
            "",
            f"table {ctx.table_model}" + (f", platform {platform_model}" if platform_model else ""),
            verdict="pass" if table_ok and platform_ok else "fail",
            note="their data sheets give the screw, barrel and pot scales the steps use",
        )
    )
    verdicts.append("pass" if table_ok and platform_ok else "fail")
    verdict: Verdict = (
        "fail" if "fail" in verdicts else "marginal" if "marginal" in verdicts else "pass"
    )
    if not lat_ok:
        advice = "A latitude beyond ±85° cannot be gyrocompassed: check the value."
    elif not agrees:
        advice = (
            "The latitude differs from the site record by more than its uncertainty: correct "
            "the typed value or the site record, then enter it again."
        )
    elif verdict == "fail":
        advice = (
            "This site's fixed floor exceeds the facility's ±30″: with the angle indicator the "
            "table cannot meet it; use the synchro bridge (10″) and a latitude known to 1′."
        )
    elif verdict == "marginal":
        advice = (
            "Usable, but the latitude is known worse than the thesis's 1′: its error stays in "
            "every alignment. Go on to the rough placement."
        )
    else:
        advice = "The site is set up: go on to the rough placement by compass."
    results["verdict"] = verdict
    return StepAnalysis(
        verdict=verdict,
        figures=tuple(figures),
        advice=advice,
        results=results,
    )


@register("rough_placement")
def rough_placement(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """The true heading of the platen's 0° line by compass and the barrel turn onto north (IV).

    Verdict: within ±1° (V.D) of north by the compass; otherwise the barrel's hand turn (its
    1 % + 3′ error, :func:`app.stats.barrel.barrel_correction`) is suggested.
    """
    compass = float(values["compass_heading_deg"])
    decl = float(values["magnetic_declination_deg"])
    heading = true_heading_deg(compass, decl)
    out = compute_barrel_correction(
        BarrelCorrectionIn(
            azimuth_arcmin=heading * 60.0,
            tolerance_arcmin=ROUGH_PLACEMENT_DEG * 60.0,
            table_model=ctx.table_model,
        )
    )
    ok = abs(heading) <= ROUGH_PLACEMENT_DEG
    verdict: Verdict = "pass" if ok else "fail"
    sense = "east" if heading >= 0 else "west"
    turn = -heading
    figures = (
        Figure(
            "True heading of the 0° line",
            heading,
            "°",
            f"{degrees_minutes(heading)} {sense} of north",
            -ROUGH_PLACEMENT_DEG,
            ROUGH_PLACEMENT_DEG,
            verdict,
            f"within ±{ROUGH_PLACEMENT_DEG:g}° (V.D): the gyrocompass takes out the rest",
        ),
        Figure(
            "Compass reading and declination",
            compass,
            "°",
            f"{compass:.1f}° magnetic, declination {signed(decl, '°', 1)} "
            f"({'east' if decl >= 0 else 'west'})",
        ),
        Figure(
            "Barrel turn onto north",
            0.0 if ok else turn,
            "°",
            "none"
            if ok
            else f"{degrees_minutes(turn)} ({'clockwise' if turn > 0 else 'counter-clockwise'} "
            "seen from above)",
            note=f"a hand turn leaves about {out.expected_error_arcmin:.0f}′ (1 % of the turn + 3′)",
        ),
    )
    suggestions: tuple[Suggestion, ...] = ()
    if not ok:
        label = (
            f"Turn the barrel {degrees_minutes(turn)} "
            f"{'clockwise' if turn > 0 else 'counter-clockwise'} (seen from above)"
        )
        suggestions = (
            Suggestion("rotate_barrel", MappingProxyType({"degrees": round(turn, 2)}), label),
        )
        advice = f"{label}, then read the compass again."
    else:
        advice = (
            "The table's 0° line is on north to the compass's degree: go on (platform "
            "validation, then the platform aligns the table to seconds of arc)."
        )
    return StepAnalysis(
        verdict=verdict,
        figures=figures,
        advice=advice,
        suggestions=suggestions,
        results={
            "compass_heading_deg": compass,
            "magnetic_declination_deg": decl,
            "true_heading_deg": heading,
            "barrel_turn_deg": 0.0 if ok else turn,
            "limit_deg": ROUGH_PLACEMENT_DEG,
            "barrel": out.model_dump(),
            "within_deg": math.isfinite(heading) and ok,
        },
    )
