"""Analyses of the table's azimuth alignment: one validated platform (VI.B–C) and the average
of several (VI.D–E, Figs 19–20).

Sign convention: the difference angle δ = azimuth synchro − platen rotation is the table's 0°
line east of north as the aligned platform sees it (positive east); the barrel turns by −δ
(:func:`app.services.installation.compute_barrel_correction`, :mod:`app.stats.barrel`).

What the run service supplies in :attr:`Context.extra` for these analyses:

``validated_serials`` : list of str
    The serials that passed ``platform_validation`` on this bench. ``platform_averaging``
    refuses (excludes from the mean, verdict fail) a platform not in it; when the key is absent
    the platform is averaged and the figure says validation was not checked.
``averaging_target`` : mapping, optional
    ``{"confidence": γ, "half_interval_arcmin": k}``; default γ = 0.95, k = 8.5′ (6.5–6.6).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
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
from app.schemas.installation import BarrelCorrectionIn, BarrelCorrectionOut
from app.services.installation import compute_barrel_correction
from app.services.run_analyses import Context, Figure, StepAnalysis, Suggestion, register
from app.services.run_analyses._plots import BLUE, GREY, ORANGE, PURPLE, RED, plot, series
from app.services.run_analyses._text import east_of_north, signed
from app.sim.limits import ACCEPTANCE_TEST_LIMITS
from app.stats.averaging import (
    confidence_curves,
    confidence_half_interval,
    half_interval_with_floor,
    mean_confidence_interval,
    platforms_required,
    platforms_required_with_floor,
)

__all__ = [
    "alignment_result",
    "averaging_correction",
    "barrel_alignment",
    "gyrocompass_settling",
    "level_circle",
    "platform_averaging",
    "site_azimuth_sigmas",
]

_LEVEL_LIMIT = ACCEPTANCE_TEST_LIMITS["synchro_level_arcmin"].value
_CIRCLE = (0, 90, 180, 270)
_FIG_CONFIDENCES = (0.90, 0.95, 0.99, 0.999)
_FIG_PLATFORMS = tuple(int(n) for n in np.unique(np.geomspace(1, 1000, 31).round()))


# -- shared ---------------------------------------------------------------------------------------


def _barrel(values: Mapping[str, float], ctx: Context, azimuth: str) -> BarrelCorrectionOut:
    return compute_barrel_correction(
        BarrelCorrectionIn(
            azimuth_arcmin=values[azimuth],
            platen_azimuth_deg=values.get("platen_azimuth_deg", 0.0),
            table_model=ctx.table_model,
        )
    )


def _turn_suggestions(c: BarrelCorrectionOut) -> tuple[Suggestion, ...]:
    """The barrel's hand turn or the next tap (VI.B); none when on north."""
    if c.method == "rotate":
        sense = "clockwise" if c.rotate_deg > 0 else "counter-clockwise"
        return (
            Suggestion(
                "rotate_barrel",
                MappingProxyType({"degrees": round(c.rotate_deg, 4)}),
                f"Rotate the barrel {signed(c.rotate_deg * 60.0, '′', 1)} ({sense} from above)",
            ),
        )
    if c.method == "tap" and c.tap_direction is not None:
        sense = "clockwise" if c.tap_direction == "cw" else "counter-clockwise"
        return (
            Suggestion(
                "tap_barrel",
                MappingProxyType({"direction": c.tap_direction}),
                f"Tap the barrel {sense} (about {c.taps} tap{'s' if c.taps != 1 else ''} "
                "to go, reading between taps)",
            ),
        )
    return ()


def _delta_figure(c: BarrelCorrectionOut, label: str = "Difference angle δ") -> Figure:
    return Figure(
        label,
        c.difference_arcmin,
        "′",
        east_of_north(c.difference_arcmin, what="north (the table's 0° line)"),
        -c.tolerance_arcmin,
        c.tolerance_arcmin,
        c.verdict,
        f"tolerance ±{c.tolerance_arcmin * 60:.0f}″ (facility spec, II); δ = synchro − platen",
    )


def _serial(ctx: Context) -> str | None:
    for item in ctx.data.values():
        if isinstance(item, Mapping) and item.get("platform_serial"):
            return str(item["platform_serial"])
    return None


def _source(ctx: Context) -> str:
    return "simulated" if _serial(ctx) is not None else "entered"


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


def _align_more(time_in_align_s: float) -> Suggestion:
    """Align until the ready indication: the seconds still to go (the bench's ``align`` adds
    to the time in align, also from navigate), then take the readings (navigate) again."""
    more = float(max(math.ceil(READY_AFTER_S - time_in_align_s), 1))
    return Suggestion(
        "align",
        MappingProxyType({"duration_s": more}),
        f"Align {more:.0f} s more (to at least {READY_AFTER_S:.0f} s in align, the ready "
        "indication), then navigate and read again",
    )


def _estimate(estimate: float, half: float) -> dict[str, float]:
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
        suggestions = (_align_more(t),)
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
    suggestions = _turn_suggestions(c)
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
    c = _barrel(values, ctx, "azimuth_arcmin")
    advice, suggestions = _barrel_analysis(
        c, "On north within tolerance: go on to check the level through a full circle."
    )
    return StepAnalysis(
        verdict=c.verdict,
        figures=(_delta_figure(c),),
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
                signed(worst, "′", 1),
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
                f"{swing:.1f}′ (max − min at 0°, 90°, 180°, 270°)",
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
            "is out of tolerance. Re-level with the spirit level (table_leveling) or suspect "
            "the platform's pickoff; the pickoffs cannot level the table (VIII)."
        )
    return StepAnalysis(verdict=verdict, figures=tuple(figures), advice=advice, results=results)


@register("alignment_result")
def alignment_result(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """The final δ on north, recorded as this platform's gyrocompass result (VI.B–D, VIII).

    The logbook entry (on pass only) carries ``GyrocompassResultCreate``'s fields: the
    platform's serial, δ and the two level synchros at platen 0°.
    """
    c = _barrel(values, ctx, "azimuth_arcmin")
    ns = float(values["level_north_south_arcmin"])
    ew = float(values["level_east_west_arcmin"])
    advice, suggestions = _barrel_analysis(
        c,
        f"On north: δ = {east_of_north(c.difference_arcmin)} is recorded as this platform's "
        "gyrocompass result. The table is aligned with one platform (σx, 6.4); average more "
        "platforms to narrow it (multi_platform_averaging).",
    )
    sigma = site_azimuth_sigmas(
        ctx.latitude_deg, ctx.latitude_uncertainty_arcmin, ctx.readout_device
    )[0]
    gamma = defaults.CONFIDENCE
    half = float(confidence_half_interval(sigma, 1, gamma))
    figures = (
        _delta_figure(c, "Final difference angle δ"),
        Figure(
            f"The table's misalignment, one platform, {100 * gamma:g} %",
            half,
            "′",
            f"the table's true azimuth error lies within {signed(c.difference_arcmin - half, '′')}"
            f" … {signed(c.difference_arcmin + half, '′')} east of north (δ ± {half:.1f}′) at "
            f"{100 * gamma:g} %",
            note=f"cσx, σx = {sigma:.2f}′ (6.4–6.5): average more platforms to narrow it",
        ),
        Figure("Level synchro N/S", ns, "′", signed(ns, "′", 1), note="positive: east side down"),
        Figure("Level synchro E/W", ew, "′", signed(ew, "′", 1), note="positive: north side up"),
    )
    serial = _serial(ctx) or ctx.platform_serial
    logbook: tuple[Mapping[str, Any], ...] = ()
    if c.verdict == "pass" and serial is not None:
        entry: dict[str, Any] = {
            "platform_serial": serial,
            "azimuth_difference_arcmin": c.difference_arcmin,
            "level_north_south_arcmin": ns,
            "level_east_west_arcmin": ew,
            "source": _source(ctx),
            "note": "table_azimuth_alignment: the aligning platform's final difference angle",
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
            **_estimate(c.difference_arcmin, half),
        },
        logbook=logbook,
    )


# -- multi_platform_averaging ---------------------------------------------------------------------


def _target(ctx: Context) -> tuple[float, float]:
    t = ctx.extra.get("averaging_target") or {}
    gamma = float(t.get("confidence", defaults.CONFIDENCE))
    k = float(t.get("half_interval_arcmin", defaults.HALF_INTERVAL_ARCMIN))
    if not 0.0 < gamma < 1.0:
        raise ValueError("averaging_target.confidence must lie between 0 and 1")
    if not k > 0.0:
        raise ValueError("averaging_target.half_interval_arcmin must be positive")
    return gamma, k


def _delta_of(values: Mapping[str, float]) -> float:
    return (
        float(values["azimuth_arcmin"])
        - float(values.get("platen_azimuth_deg", 0.0)) * 60.0
        + 10800.0
    ) % 21600.0 - 10800.0


def _curves(
    sigma: float, sigma_r: float, sigma_f: float, gamma: float, k: float, n_now: int
) -> dict[str, Any]:
    ns = sorted({*_FIG_PLATFORMS, *range(1, max(n_now, 1) + 1)})
    curves = confidence_curves(sigma, ns, _FIG_CONFIDENCES)
    floor = half_interval_with_floor(sigma_r, sigma_f, ns, gamma)
    return {
        "sigma_arcmin": sigma,
        "platforms": ns,
        "curves": [
            {"confidence": g, "half_interval_arcmin": [float(x) for x in row]}
            for g, row in zip(curves.confidences, curves.half_interval_arcmin, strict=True)
        ],
        "with_floor": {
            "confidence": gamma,
            "half_interval_arcmin": [float(x) for x in floor.half_interval_arcmin],
            "floor_arcmin": floor.floor_arcmin,
        },
        "target_half_interval_arcmin": k,
    }


def _included(ctx: Context) -> tuple[list[float], list[str], list[float], list[float]]:
    deltas: list[float] = []
    serials: list[str] = []
    ns: list[float] = []
    ew: list[float] = []
    for res, vals in zip(ctx.previous, ctx.previous_values, strict=False):
        platform = res.get("platform") or {}
        if not platform.get("included"):
            continue
        deltas.append(_delta_of(vals))
        serials.append(str(platform.get("serial")))
        ns.append(float(vals["level_north_south_arcmin"]))
        ew.append(float(vals["level_east_west_arcmin"]))
    return deltas, serials, ns, ew


@register("platform_averaging")
def platform_averaging(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """This platform's δ added to the mean of the platforms so far (VI.D–E, eqs 6.5–6.6).

    The mean's half-interval with σ from the specification: ``c σx/√n`` (6.5, the thesis's) and
    ``c √(σr²/n + σf²)`` with the site's fixed floor (VI.E), σ from
    :func:`site_azimuth_sigmas`; the Student-t interval of the values themselves beside it
    (:func:`app.stats.averaging.mean_confidence_interval`); the platforms still needed
    (:func:`~app.stats.averaging.platforms_required`, ``…_with_floor``); and the curves of
    Figs 19–20 for the plot. Verdict pass when the interval with the floor is within the target
    k; fail (next platform) otherwise. A platform not validated on the bench, not ready, or
    already averaged is refused: its attempt fails and it is left out of the mean.
    """
    gamma, k = _target(ctx)
    sigma, sigma_r, sigma_f, sigma_level = site_azimuth_sigmas(
        ctx.latitude_deg, ctx.latitude_uncertainty_arcmin, ctx.readout_device
    )
    serial = _serial(ctx) or ctx.platform_serial
    if serial is None:
        raise ValueError("platform_serial: name the platform these readings were taken with")
    delta = _delta_of(values)
    deltas, serials, ns_levels, ew_levels = _included(ctx)
    validated = ctx.extra.get("validated_serials")
    refusal = None
    if validated is not None and serial not in {str(s) for s in validated}:
        refusal = (
            f"{serial} has not passed platform_validation on this bench: only a validated "
            "platform may align the table (VI.B). It is not averaged."
        )
    elif serial in serials:
        refusal = f"{serial} is already averaged: mount a different platform (VI.D: independent)."
    elif float(values["time_in_align_s"]) < READY_AFTER_S:
        refusal = (
            f"{serial} was navigated before its ready indication ({READY_AFTER_S:.0f} s): "
            "align it longer and read again. It is not averaged."
        )
    if refusal is None:
        deltas.append(delta)
        serials.append(serial)
        ns_levels.append(float(values["level_north_south_arcmin"]))
        ew_levels.append(float(values["level_east_west_arcmin"]))
    n = len(deltas)
    t_interval = mean_confidence_interval(deltas, gamma) if n else None
    mean = float(np.mean(deltas)) if n else None
    c_k = platforms_required(sigma, k, gamma)
    spec_half = c_k.c * sigma / math.sqrt(n) if n else None
    floor = half_interval_with_floor(sigma_r, sigma_f, max(n, 1), gamma)
    floor_half = float(floor.half_interval_arcmin[0]) if n else None
    try:
        need_floor: int | None = platforms_required_with_floor(sigma_r, sigma_f, k, gamma).platforms
    except ValueError:
        need_floor = None
    reached = floor_half is not None and floor_half <= k
    verdict: Verdict = "pass" if reached and refusal is None else "fail"
    level_half = c_k.c * sigma_level / math.sqrt(n) if n else None
    pct = f"{100 * gamma:g} %"
    figures: list[Figure] = [
        Figure(
            "This platform's difference angle δ",
            delta,
            "′",
            east_of_north(delta, what="north (the table's 0° line)"),
            verdict=None if refusal is None else "fail",
            note=f"{serial}"
            + ("" if refusal is None else f": refused — {refusal}")
            + ("" if validated is not None else " (validation not checked: no list given)"),
        )
    ]
    if mean is not None and floor_half is not None and spec_half is not None:
        figures += [
            Figure(
                f"Mean of {n} platform{'s' if n != 1 else ''}",
                mean,
                "′",
                east_of_north(mean, what="north (the table's 0° line)"),
                note="the table's 0° line east of north, as the platforms see it",
            ),
            Figure(
                f"Interval of the mean at {pct}, with the site's floor",
                floor_half,
                "′",
                f"±{floor_half:.2f}′: the table's true azimuth error lies within "
                f"{signed(mean - floor_half, '′')} … {signed(mean + floor_half, '′')} east of "
                f"north at {pct}",
                None,
                k,
                "pass" if reached else "fail",
                f"c√(σr²/n + σf²), σr = {sigma_r:.2f}′, σf = {sigma_f:.2f}′ (VI.E); target ±{k:g}′",
            ),
            Figure(
                f"Interval of the mean at {pct}, without the floor",
                spec_half,
                "′",
                f"±{spec_half:.2f}′",
                note=f"cσx/√n, σx = {sigma:.2f}′ (6.4–6.5)",
            ),
        ]
    if t_interval is not None and t_interval.half_width is not None:
        figures.append(
            Figure(
                f"Student-t interval of these values at {pct}",
                t_interval.half_width,
                "′",
                f"±{t_interval.half_width:.2f}′ (sample σ {t_interval.std:.2f}′ "
                f"against σx {sigma:.2f}′)",
                note="σ estimated from the values themselves (n − 1 degrees of freedom)",
            )
        )
    still = None if need_floor is None else max(need_floor - n, 0)
    figures.append(
        Figure(
            "Platforms still needed",
            None if still is None else float(still),
            "",
            (
                "none: the floor is wider than the target"
                if still is None
                else f"{still} more (n = {need_floor} with the floor, {c_k.platforms} by 6.5)"
            ),
            note=f"for ±{k:g}′ at {pct}",
        )
    )
    if level_half is not None:
        figures.append(
            Figure(
                f"Level interval at {pct} (Fig 20)",
                level_half,
                "′",
                f"±{level_half:.2f}′ for n = {n}",
                note=f"cσ/√n with the level σ {sigma_level:.2f}′ (6.3)",
            )
        )
    suggestions: tuple[Suggestion, ...] = ()
    unused = (
        []
        if validated is None
        else [str(s) for s in validated if str(s) not in serials and str(s) != serial]
    )
    swap = (
        (
            Suggestion("unmount_platform", MappingProxyType({}), f"Unmount {serial}"),
            Suggestion(
                "mount_platform",
                MappingProxyType({"model": ctx.platform_model or "LN-12", "serial": unused[0]}),
                f"Mount {unused[0]} (validated, not yet averaged)",
            ),
            _align_more(0.0),
        )
        if unused
        else ()
    )
    if refusal is not None:
        advice = refusal
        if (
            float(values["time_in_align_s"]) < READY_AFTER_S
            and serial not in serials
            and (validated is None or serial in {str(s) for s in validated})
        ):
            suggestions = (_align_more(float(values["time_in_align_s"])),)
        else:
            suggestions = swap
        if suggestions:
            advice += " Next: " + "; ".join(x.label for x in suggestions) + "."
    elif reached:
        advice = (
            f"The mean {east_of_north(mean or 0.0)} is known within ±{floor_half:.2f}′ at {pct}: "
            "keep this platform mounted and navigating and go on to turn the table by the mean."
        )
    elif still is None:
        advice = (
            f"The site's fixed floor (±{floor.floor_arcmin:.2f}′ at {pct}) is wider than the "
            f"target ±{k:g}′: no number of platforms reaches it. Use a better readout device "
            "or a wider interval (VI.E)."
        )
    else:
        advice = (
            f"{still} more platform{'s' if still != 1 else ''} needed: unmount this one, mount "
            f"the next validated platform and align it for at least {READY_AFTER_S:.0f} s "
            "before navigating and reading."
        )
        suggestions = swap
        if suggestions:
            advice += " Next: " + "; ".join(x.label for x in suggestions) + "."
    history = []
    for i in range(1, n + 1):
        part = deltas[:i]
        ti = mean_confidence_interval(part, gamma)
        history.append(
            {
                "n": i,
                "mean_arcmin": float(np.mean(part)),
                "half_interval_with_floor_arcmin": float(
                    half_interval_with_floor(sigma_r, sigma_f, i, gamma).half_interval_arcmin[0]
                ),
                "half_interval_arcmin": c_k.c * sigma / math.sqrt(i),
                "t_half_width_arcmin": ti.half_width,
            }
        )
    figure_19 = _curves(sigma, sigma_r, sigma_f, gamma, k, n)
    plots: list[dict[str, Any]] = []
    if n and floor_half is not None and mean is not None:
        plots = _averaging_plots(figure_19, history, deltas, gamma, k, n, floor_half)
    results: dict[str, Any] = {
        "plots": plots,
        **(_estimate(mean, floor_half) if mean is not None and floor_half is not None else {}),
        "platform": {
            "serial": serial,
            "difference_arcmin": delta,
            "level_north_south_arcmin": float(values["level_north_south_arcmin"]),
            "level_east_west_arcmin": float(values["level_east_west_arcmin"]),
            "included": refusal is None,
            "refusal": refusal,
            "validation_checked": validated is not None,
        },
        "n": n,
        "serials": serials,
        "differences_arcmin": deltas,
        "mean_arcmin": mean,
        "confidence": gamma,
        "target_half_interval_arcmin": k,
        "sigma_arcmin": sigma,
        "sigma_random_arcmin": sigma_r,
        "sigma_fixed_arcmin": sigma_f,
        "half_interval_arcmin": spec_half,
        "half_interval_with_floor_arcmin": floor_half,
        "floor_half_interval_arcmin": floor.floor_arcmin,
        "low_arcmin": None if mean is None or floor_half is None else mean - floor_half,
        "high_arcmin": None if mean is None or floor_half is None else mean + floor_half,
        "t_interval": None
        if t_interval is None
        else {
            "mean": t_interval.mean,
            "std": t_interval.std,
            "half_width": t_interval.half_width,
        },
        "platforms_required": c_k.platforms,
        "platforms_required_exact": c_k.platforms_exact,
        "platforms_required_with_floor": need_floor,
        "platforms_still_needed": still,
        "reached": reached,
        "level": {
            "sigma_arcmin": sigma_level,
            "mean_north_south_arcmin": float(np.mean(ns_levels)) if n else None,
            "mean_east_west_arcmin": float(np.mean(ew_levels)) if n else None,
            "half_interval_arcmin": level_half,
        },
        "history": history,
        "figure_19": figure_19,
        "figure_20": _curves(sigma_level, sigma_level, 0.0, gamma, k, n)
        if sigma_level > 0
        else None,
    }
    return StepAnalysis(
        verdict=verdict,
        figures=tuple(figures),
        advice=advice,
        suggestions=suggestions,
        results=results,
    )


def _averaging_plots(
    fig19: Mapping[str, Any],
    history: Sequence[Mapping[str, Any]],
    deltas: Sequence[float],
    gamma: float,
    k: float,
    n: int,
    half_now: float,
) -> list[dict[str, Any]]:
    """Figure 19 (the mean's half interval against the number of platforms, VI.D–E) with the
    target and the interval now, and the running mean with its interval per n."""
    ns = [float(x) for x in fig19["platforms"]]
    pct = f"{100 * gamma:g} %"
    colors = (GREY, BLUE, PURPLE, ORANGE)
    lines = [
        series(
            f"cσx/√n at {100 * c['confidence']:g} % (6.5)",
            c["half_interval_arcmin"],
            colors[i % len(colors)],
        )
        for i, c in enumerate(fig19["curves"])
    ]
    lines += [
        series(
            f"with the site's fixed floor at {pct} (VI.E)",
            fig19["with_floor"]["half_interval_arcmin"],
            RED,
        ),
        series(f"target ±{k:g}′", [k] * len(ns), RED, dash=True),
        series(f"now: n = {n}, ±{half_now:.2f}′", [half_now] * len(ns), BLUE, dash=True),
    ]
    fig19_plot = plot(
        "figure_19",
        f"Figure 19: the mean's {pct} half interval against the number of platforms "
        f"(n = {n} now, target ±{k:g}′)",
        "platforms averaged n",
        "half interval, arcmin",
        ns,
        lines,
        log_x=True,
    )
    xs = [float(h["n"]) for h in history]
    means = [float(h["mean_arcmin"]) for h in history]
    halves = [float(h["half_interval_with_floor_arcmin"]) for h in history]
    running_plot = plot(
        "running_mean",
        f"The mean difference angle after each platform, with its {pct} interval (the table's "
        "true azimuth error lies within it)",
        "platforms averaged n",
        "arcmin (+ east of north)",
        xs,
        [
            series("each platform's δ", deltas, GREY),
            series("mean", means, BLUE),
            series(
                f"mean + half interval ({pct}, with the floor)",
                [m + h for m, h in zip(means, halves, strict=True)],
                RED,
                dash=True,
            ),
            series(
                f"mean − half interval ({pct}, with the floor)",
                [m - h for m, h in zip(means, halves, strict=True)],
                RED,
                dash=True,
            ),
        ],
    )
    return [fig19_plot, running_plot]


def _reference(ctx: Context) -> tuple[Mapping[str, Any], str | None, float]:
    """The averaging's last result, the platform to read the correction with, and its δ."""
    avg = ctx.earlier.get("platform_difference")
    if not avg or avg.get("mean_arcmin") is None:
        raise ValueError("platform_difference: average at least one platform first")
    serials: Sequence[str] = avg.get("serials") or []
    deltas: Sequence[float] = avg.get("differences_arcmin") or []
    if not serials:
        raise ValueError("platform_difference: no platform was averaged")
    serial = _serial(ctx)
    if serial is None:
        serial = str(serials[-1])  # entered values: the platform still mounted from the last
    if serial not in serials:
        raise ValueError(
            f"platform_serial: {serial} was not averaged; read the correction with one that "
            f"was ({', '.join(serials)})"
        )
    return avg, serial, float(deltas[list(serials).index(serial)])


@register("averaging_correction")
def averaging_correction(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """Turn the table by −mean, read with an averaged platform, and record it (VI.D, VIII).

    The mounted platform read δ_ref in the averaging; once the table has turned by −mean it
    reads δ_ref − mean. The remaining turn δ_now − (δ_ref − mean) goes through the barrel
    analysis (hand turn or taps, :func:`app.services.installation.compute_barrel_correction`);
    within the tolerance, the realignment's logbook entry carries ``RealignmentCreate``'s
    fields: the correction (the mean, positive: the table was east and was turned west) and the
    platforms averaged.
    """
    avg, serial, ref = _reference(ctx)
    mean = float(avg["mean_arcmin"])
    n = int(avg["n"])
    now = _delta_of(values)
    target = ref - mean
    remaining = (now - target + 10800.0) % 21600.0 - 10800.0
    # After the turn the table's error is estimated as mean + (δ now − δ_ref) = the turn still
    # to make; the averaging's interval (with the floor) is what it is known to (6.5, VI.E).
    half = float(avg.get("half_interval_with_floor_arcmin") or 0.0)
    gamma_avg = float(avg.get("confidence", defaults.CONFIDENCE))
    c = compute_barrel_correction(
        BarrelCorrectionIn(azimuth_arcmin=remaining, table_model=ctx.table_model)
    )
    figures = (
        Figure(
            "Correction to apply (−mean)",
            -mean,
            "′",
            f"turn the 0° line {signed(-mean, '′')} "
            f"({'west' if mean >= 0 else 'east'}), the mean of {n} platforms",
        ),
        Figure(
            f"{serial}'s δ now, against its target δ_ref − mean",
            now,
            "′",
            f"{east_of_north(now)}; target {east_of_north(target)}",
        ),
        _delta_figure(c, "Off the target (the barrel turns the other way)"),
        Figure(
            f"The table's azimuth error now, {100 * gamma_avg:g} %",
            remaining,
            "′",
            f"{signed(remaining, '′')} ± {half:.2f}′: the table's true azimuth error lies within "
            f"{signed(remaining - half, '′')} … {signed(remaining + half, '′')} east of north",
            note="the turn still to make, with the averaging's interval (the floor included)",
        ),
    )
    suggestions = _turn_suggestions(c)
    logbook: tuple[Mapping[str, Any], ...] = ()
    if c.verdict == "pass":
        advice = (
            f"The table is turned by {signed(-mean, '′')}: record the realignment (the running "
            "average starts a new epoch)."
        )
        logbook = (
            {
                "azimuth_correction_arcmin": mean,
                "platforms_averaged": n,
                "note": (
                    f"multi_platform_averaging: mean of {n} platforms "
                    f"({', '.join(str(s) for s in avg.get('serials', []))}), "
                    f"±{float(avg.get('half_interval_with_floor_arcmin') or 0.0):.2f}′ at "
                    f"{100 * float(avg.get('confidence', 0.95)):g} %"
                ),
            },
        )
    else:
        label = suggestions[0].label if suggestions else "Turn the barrel"
        advice = f"{label}, then read {serial}'s synchro again (platen at 0°)."
    return StepAnalysis(
        verdict=c.verdict,
        figures=figures,
        advice=advice,
        suggestions=suggestions,
        results={
            "barrel": c.model_dump(),
            "mean_arcmin": mean,
            "platforms_averaged": n,
            "reference_serial": serial,
            "reference_difference_arcmin": ref,
            "target_difference_arcmin": target,
            "difference_now_arcmin": now,
            "remaining_arcmin": remaining,
            **_estimate(remaining, half),
            "half_interval_note": (
                "the averaging's interval (with the site's floor); the table's error after "
                "the turn is estimated as mean + (δ now − δ_ref), the turn still to make"
            ),
        },
        logbook=logbook,
    )
