"""Analyses of the average of several validated platforms' alignments (VI.D–E, Figs 19–20):
the running mean with its interval, and the table's turn by −mean.

Sign convention as in :mod:`.alignment`: δ = azimuth synchro − platen rotation, positive east
of north; the barrel turns by −δ.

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
from types import MappingProxyType
from typing import Any

import numpy as np

from app.physics import defaults
from app.procedures.catalog._azimuth import READY_AFTER_S
from app.procedures.spec import Verdict
from app.services.run_analyses import Context, Figure, StepAnalysis, Suggestion, register
from app.services.run_analyses._barrel import barrel_correction, barrel_suggestions, delta_figure
from app.services.run_analyses._plots import BLUE, GREY, ORANGE, PURPLE, RED, plot, series
from app.services.run_analyses._text import east_of_north, plural, procedure_title, signed
from app.services.run_analyses.alignment import (
    align_more,
    serial_of,
    site_azimuth_sigmas,
    table_estimate,
)
from app.stats.averaging import (
    confidence_curves,
    half_interval_with_floor,
    mean_confidence_interval,
    platforms_required,
    platforms_required_with_floor,
)

__all__ = ["averaging_correction", "platform_averaging"]

_FIG_CONFIDENCES = (0.90, 0.95, 0.99, 0.999)
_FIG_PLATFORMS = tuple(int(n) for n in np.unique(np.geomspace(1, 1000, 31).round()))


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
    serial = serial_of(ctx) or ctx.platform_serial
    if serial is None:
        raise ValueError("platform_serial: name the platform these readings were taken with")
    delta = _delta_of(values)
    deltas, serials, ns_levels, ew_levels = _included(ctx)
    validated = ctx.extra.get("validated_serials")
    refusal = None
    if validated is not None and serial not in {str(s) for s in validated}:
        refusal = (
            f"{serial} has not passed “{procedure_title('platform_validation')}” on this bench: "
            "only a validated "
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
            align_more(0.0),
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
            suggestions = (align_more(float(values["time_in_align_s"])),)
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
        **(table_estimate(mean, floor_half) if mean is not None and floor_half is not None else {}),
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
    serial = serial_of(ctx)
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
    c = barrel_correction(remaining, ctx)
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
        delta_figure(c, "Off the target (the barrel turns the other way)"),
        Figure(
            f"The table's azimuth error now, {100 * gamma_avg:g} %",
            remaining,
            "′",
            f"{signed(remaining, '′')} ± {half:.2f}′: the table's true azimuth error lies within "
            f"{signed(remaining - half, '′')} … {signed(remaining + half, '′')} east of north",
            note="the turn still to make, with the averaging's interval (the floor included)",
        ),
    )
    suggestions = barrel_suggestions(c)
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
                    f"{procedure_title('multi_platform_averaging')}: mean of "
                    f"{plural(n, 'platform')} "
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
            **table_estimate(remaining, half),
            "half_interval_note": (
                "the averaging's interval (with the site's floor); the table's error after "
                "the turn is estimated as mean + (δ now − δ_ref), the turn still to make"
            ),
        },
        logbook=logbook,
    )
