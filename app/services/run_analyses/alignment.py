"""Analyses of the table's azimuth alignment by one validated platform (VI.B–C): the
gyrocompass's settling, the barrel onto north, the level circle and the result.

Sign convention: the difference angle δ = azimuth synchro − platen rotation is the table's 0°
line east of north as the aligned platform sees it (positive east); the barrel turns by −δ
(:func:`app.services.installation.compute_barrel_correction`, :mod:`app.stats.barrel`).
The averaging of several platforms (VI.D–E) is in :mod:`.averaging`, which uses this module's
site budget (:func:`site_azimuth_sigmas`) and helpers.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from functools import lru_cache
from types import MappingProxyType
from typing import Any

import numpy as np

from app.physics import defaults
from app.physics.budget import error_budget
from app.physics.earth import earth_model
from app.physics.loops import ErrorSources, design_loop_gains
from app.physics.readiness import READY_FRACTION, gyrocompass_envelope, level_envelope
from app.physics.readout import READOUT_DEVICE_ERROR_ARCMIN, readout_error_budget
from app.procedures.catalog._azimuth import READY_AFTER_S
from app.procedures.spec import Verdict
from app.schemas.installation import BarrelCorrectionOut
from app.services.run_analyses import Context, Figure, StepAnalysis, Suggestion, register
from app.services.run_analyses._barrel import barrel_correction, barrel_suggestions, delta_figure
from app.services.run_analyses._plots import BLUE, GREY, ORANGE, PURPLE, RED, plot, series
from app.services.run_analyses._text import east_of_north, procedure_title, signed
from app.sim.limits import ACCEPTANCE_TEST_LIMITS
from app.stats.averaging import (
    confidence_half_interval,
)

__all__ = [
    "align_more",
    "alignment_result",
    "barrel_alignment",
    "gyrocompass_settling",
    "level_circle",
    "serial_of",
    "site_azimuth_sigmas",
    "source_of",
    "table_estimate",
]

_LEVEL_LIMIT = ACCEPTANCE_TEST_LIMITS["synchro_level_arcmin"].value
_CIRCLE = (0, 90, 180, 270)


# -- shared with the averaging -------------------------------------------------------------------


def serial_of(ctx: Context) -> str | None:
    for item in ctx.data.values():
        if isinstance(item, Mapping) and item.get("platform_serial"):
            return str(item["platform_serial"])
    return None


def source_of(ctx: Context) -> str:
    return "simulated" if serial_of(ctx) is not None else "entered"


@lru_cache(maxsize=64)
def site_azimuth_sigmas(
    latitude_deg: float, latitude_uncertainty_arcmin: float, readout_device: str
) -> tuple[float, float, float, float]:
    """(σx, σ random, σ fixed, level σ) of one platform's table alignment, arc minutes.

    The platform's self-alignment budget (chapter V) at the site's latitude and latitude
    uncertainty, combined with the pickoff synchro, the readout device and the mounting (6.3–6.4,
    :func:`app.physics.readout.readout_error_budget`); the fixed part is the latitude term and
    the readout device (VI.E). An unknown device name is taken as the synchro bridge.
    """
    device = readout_device if readout_device in READOUT_DEVICE_ERROR_ARCMIN else "synchro_bridge"
    sources = ErrorSources.from_api_units(latitude_error_arcmin=latitude_uncertainty_arcmin)
    budget = error_budget(latitude_deg, sources, design_loop_gains(earth_model()))
    r = readout_error_budget(budget, device)
    return (
        r.azimuth.total_arcmin,
        r.azimuth.random_arcmin,
        r.azimuth.fixed_floor_arcmin,
        r.level_arcmin,
    )


def align_more(time_in_align_s: float) -> Suggestion:
    """Align until the ready indication: the seconds still to go (the bench's ``align`` adds
    to the time in align, also from navigate), then take the readings (navigate) again."""
    more = float(max(math.ceil(READY_AFTER_S - time_in_align_s), 1))
    return Suggestion(
        "align",
        MappingProxyType({"duration_s": more}),
        f"Align {more:.0f} s more (to at least {READY_AFTER_S:.0f} s in align, the ready "
        "indication), then navigate and read again",
    )


def table_estimate(estimate: float, half: float) -> dict[str, float]:
    """The two keys a grader reads: the run's estimate of the table's azimuth error after the
    step (+ east of north) and its 95 % half interval, arc minutes."""
    return {
        "table_azimuth_estimate_arcmin": float(estimate),
        "table_azimuth_half_interval_arcmin": float(half),
    }


# -- table_azimuth_alignment ----------------------------------------------------------------------


@register("gyrocompass_settling")
def gyrocompass_settling(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """Time in align against the ready indication, and the designed loops' convergence.

    The gyrocompass transient ψ(t)/ψ₀ = e^(−x)(1 + x + x²/2), x = t/τ, τ = 900 s (4.5,
    5.68–5.70) and the level transient e^(−x)(1 + x), τ = 10 s (5.65) from
    :mod:`app.physics.readiness`; ready after both are down to 1/60.
    """
    t = float(values["time_in_align_s"])
    tau_g = defaults.GYROCOMPASS_TIME_CONSTANT_S
    tau_l = defaults.LEVEL_TIME_CONSTANT_S
    left = gyrocompass_envelope(t / tau_g)
    rough_arcmin = defaults.INITIAL_AZIMUTH_ERROR_DEG * 60.0
    verdict: Verdict = "pass" if t >= READY_AFTER_S else "fail"
    times = np.unique(
        np.concatenate(
            [np.linspace(0.0, max(1.25 * READY_AFTER_S, t), 61), [READY_AFTER_S, min(t, 172800.0)]]
        )
    )
    figures = (
        Figure(
            "Time in align",
            t / 60.0,
            "min",
            f"{t / 60.0:.1f} min",
            READY_AFTER_S / 60.0,
            None,
            verdict,
            f"ready after {READY_AFTER_S / 60.0:.1f} min (both loops' transients down to "
            f"1/{round(1 / READY_FRACTION)})",
        ),
        Figure(
            "Rough-alignment azimuth left",
            rough_arcmin * left,
            "′",
            f"{rough_arcmin * left:.2f}′ of a 1° rough alignment",
            note="e^(−x)(1 + x + x²/2), x = t/900 s (4.5, 5.68–5.70)",
        ),
    )
    suggestions: tuple[Suggestion, ...] = ()
    if verdict == "pass":
        advice = "Settled and navigating: go on to turn the barrel onto north."
    else:
        suggestions = (align_more(t),)
        advice = (
            f"Navigate was entered {(READY_AFTER_S - t) / 60.0:.1f} min early: "
            f"{suggestions[0].label[0].lower()}{suggestions[0].label[1:]}."
        )
    azimuth_fraction = [gyrocompass_envelope(float(x) / tau_g) for x in times]
    level_fraction = [level_envelope(float(x) / tau_l) for x in times]
    minutes = [float(x) / 60.0 for x in times]
    settling_plot = plot(
        "gyrocompass_settling",
        "The loops' convergence from the rough alignment (4.5, 5.65–5.70), with the ready time "
        f"({READY_AFTER_S / 60.0:.1f} min) and this platform's time in align ({t / 60.0:.1f} min)",
        "time in align, min",
        "fraction of the rough alignment left",
        minutes,
        [
            series("azimuth (gyrocompass loop, τ = 900 s)", azimuth_fraction, BLUE),
            series("level (τ = 10 s)", level_fraction, PURPLE),
            series(
                f"ready fraction 1/{round(1 / READY_FRACTION)}",
                [READY_FRACTION] * len(minutes),
                RED,
                dash=True,
            ),
            series(
                "ready indication (0 → 1 at the ready time)",
                [1.0 if x >= READY_AFTER_S else 0.0 for x in times],
                ORANGE,
                dash=True,
            ),
            series(
                "this platform in align (0 → 1 when it navigated)",
                [1.0 if x >= t else 0.0 for x in times],
                GREY,
                dash=True,
            ),
        ],
    )
    return StepAnalysis(
        verdict=verdict,
        figures=figures,
        advice=advice,
        suggestions=suggestions,
        results={
            "plots": [settling_plot],
            "time_in_align_s": t,
            "ready_after_s": READY_AFTER_S,
            "ready": verdict == "pass",
            "azimuth_left_fraction": left,
            "convergence": {
                "time_s": [float(x) for x in times],
                "azimuth_fraction": azimuth_fraction,
                "level_fraction": level_fraction,
                "ready_after_s": READY_AFTER_S,
                "ready_fraction": READY_FRACTION,
            },
        },
    )


def _barrel_analysis(c: BarrelCorrectionOut, on_north: str) -> tuple[str, tuple[Suggestion, ...]]:
    suggestions = barrel_suggestions(c)
    if c.verdict == "pass":
        return on_north, suggestions
    label = suggestions[0].label if suggestions else "Turn the barrel"
    return (
        f"The 0° line is {east_of_north(c.difference_arcmin)}: {label[0].lower()}{label[1:]}, "
        "then set the platen to 0° and read the synchros again."
    ), suggestions


@register("barrel_alignment")
def barrel_alignment(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """δ from the azimuth synchro and the platen, and the barrel turn or taps (VI.B)."""
    c = barrel_correction(values["azimuth_arcmin"], ctx, values.get("platen_azimuth_deg", 0.0))
    advice, suggestions = _barrel_analysis(
        c, "On north within tolerance: go on to check the level through a full circle."
    )
    return StepAnalysis(
        verdict=c.verdict,
        figures=(delta_figure(c),),
        advice=advice,
        suggestions=suggestions,
        results={"barrel": c.model_dump()},
    )


@register("level_circle")
def level_circle(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """The level synchros at platen 0°, 90°, 180°, 270° against ±12′ (VI.B, 6.3, VII.A.1).

    Per channel: the largest reading (its verdict) and the swing over the circle (max − min):
    the pickoffs "should remain at null as the inertial platform is rotated through a complete
    circle" (VI.B).
    """
    figures: list[Figure] = []
    results: dict[str, Any] = {"limit_arcmin": _LEVEL_LIMIT, "channels": {}}
    verdicts: list[Verdict] = []
    for channel, title in (("north_south", "N/S"), ("east_west", "E/W")):
        readings = [float(values[f"level_{channel}_{a}_arcmin"]) for a in _CIRCLE]
        worst = max(readings, key=abs)
        channel_verdict: Verdict = "pass" if abs(worst) <= _LEVEL_LIMIT else "fail"
        verdicts.append(channel_verdict)
        swing = max(readings) - min(readings)
        figures.append(
            Figure(
                f"Level synchro {title}, largest over the circle",
                worst,
                "′",
                signed(worst, "′"),
                -_LEVEL_LIMIT,
                _LEVEL_LIMIT,
                channel_verdict,
                f"limit ±{_LEVEL_LIMIT:g}′ (2 × the 6′ level σ, 6.3)",
            )
        )
        figures.append(
            Figure(
                f"Level synchro {title}, swing over the circle",
                swing,
                "′",
                f"{swing:.2f}′ (max − min at 0°, 90°, 180°, 270°)",
            )
        )
        results["channels"][channel] = {
            "azimuths_deg": list(_CIRCLE),
            "readings_arcmin": readings,
            "largest_arcmin": worst,
            "swing_arcmin": swing,
            "verdict": channel_verdict,
        }
    verdict: Verdict = "fail" if "fail" in verdicts else "pass"
    if verdict == "pass":
        advice = "The level synchros stay near null through the circle: set the platen to 0°."
    else:
        advice = (
            f"A level synchro leaves ±{_LEVEL_LIMIT:g}′: the table is grossly tilted or a pickoff "
            f"is out of tolerance. Re-level with the spirit level ({procedure_title('table_leveling')}) "
            "or suspect "
            "the platform's pickoff; the pickoffs cannot level the table (VIII)."
        )
    return StepAnalysis(verdict=verdict, figures=tuple(figures), advice=advice, results=results)


@register("alignment_result")
def alignment_result(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """The final δ on north, recorded as this platform's gyrocompass result (VI.B–D, VIII).

    The logbook entry (on pass only) carries ``GyrocompassResultCreate``'s fields: the
    platform's serial, δ and the two level synchros at platen 0°.
    """
    c = barrel_correction(values["azimuth_arcmin"], ctx, values.get("platen_azimuth_deg", 0.0))
    ns = float(values["level_north_south_arcmin"])
    ew = float(values["level_east_west_arcmin"])
    advice, suggestions = _barrel_analysis(
        c,
        f"On north: δ = {east_of_north(c.difference_arcmin)} is recorded as this platform's "
        "gyrocompass result. The table is aligned with one platform (σx, 6.4); average more "
        f"platforms to narrow it ({procedure_title('multi_platform_averaging')}).",
    )
    sigma = site_azimuth_sigmas(
        ctx.latitude_deg, ctx.latitude_uncertainty_arcmin, ctx.readout_device
    )[0]
    gamma = defaults.CONFIDENCE
    half = float(confidence_half_interval(sigma, 1, gamma))
    figures = (
        delta_figure(c, "Final difference angle δ"),
        Figure(
            f"The table's misalignment, one platform, {100 * gamma:g} %",
            half,
            "′",
            f"the table's true azimuth error lies within {signed(c.difference_arcmin - half, '′')}"
            f" … {signed(c.difference_arcmin + half, '′')} east of north (δ ± {half:.2f}′) at "
            f"{100 * gamma:g} %",
            note=f"cσx, σx = {sigma:.2f}′ (6.4–6.5): average more platforms to narrow it",
        ),
        Figure("Level synchro N/S", ns, "′", signed(ns, "′"), note="positive: east side down"),
        Figure("Level synchro E/W", ew, "′", signed(ew, "′"), note="positive: north side up"),
    )
    serial = serial_of(ctx) or ctx.platform_serial
    logbook: tuple[Mapping[str, Any], ...] = ()
    if c.verdict == "pass" and serial is not None:
        entry: dict[str, Any] = {
            "platform_serial": serial,
            "azimuth_difference_arcmin": c.difference_arcmin,
            "level_north_south_arcmin": ns,
            "level_east_west_arcmin": ew,
            "source": source_of(ctx),
            "note": (
                f"{procedure_title('table_azimuth_alignment')}: the aligning platform's final "
                "difference angle"
            ),
        }
        if ctx.platform_model is not None:
            entry["platform_model"] = ctx.platform_model
        logbook = (entry,)
    return StepAnalysis(
        verdict=c.verdict,
        figures=figures,
        advice=advice,
        suggestions=suggestions,
        results={
            "barrel": c.model_dump(),
            "platform_serial": serial,
            "difference_arcmin": c.difference_arcmin,
            "level_north_south_arcmin": ns,
            "level_east_west_arcmin": ew,
            "sigma_arcmin": sigma,
            "confidence": gamma,
            "half_interval_arcmin": half,
            "low_arcmin": c.difference_arcmin - half,
            "high_arcmin": c.difference_arcmin + half,
            **table_estimate(c.difference_arcmin, half),
        },
        logbook=logbook,
    )
