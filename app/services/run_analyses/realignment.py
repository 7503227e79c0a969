"""Analyses of the table's realignment by the logbook's running average (VIII): review the
running average, turn the barrel by the mean with an installed platform's synchro as the
indicator, check it and record the realignment (a new epoch).

What the run service looks up (``Context.extra``): ``running_average``, the bench's running
average as ``GET /api/v1/benches/{id}/running-average`` returns it (see
:mod:`.acceptance`): ``realignment_recommended``, ``reason``, ``trigger``, ``n``,
``mean_arcmin``, ``readjust_by_arcmin``, ``ci95_half_width_arcmin``,
``floor.ci95_half_width_with_floor_arcmin``, ``shift_detector.change_index``, ``epoch``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from app.physics.defaults import PLATFORM_SIGMA_ARCMIN
from app.procedures.spec import Limits, Verdict, worst
from app.schemas.logbook import (
    DEFAULT_AZIMUTH_LIMIT_ARCMIN,
    DEFAULT_LEVEL_LIMIT_ARCMIN,
    RealignmentCreate,
)
from app.services.run_analyses import Context, Figure, StepAnalysis, register
from app.services.run_analyses._barrel import barrel_correction, barrel_suggestions
from app.services.run_analyses._text import angle_arcmin, east_of_north, plural, signed
from app.services.run_analyses.acceptance import difference_of, level_text, running_average_of
from app.stats.averaging import confidence_half_interval

__all__ = ["realignment_check", "realignment_record", "realignment_review", "realignment_turn"]


# -- realignment by the running average (VIII) --------------------------------------------------


def _need_running_average(ctx: Context) -> Mapping[str, Any]:
    ra = running_average_of(ctx)
    if ra is None:
        raise ValueError(
            "the bench's running average is not available: the realignment needs the logbook"
        )
    return ra


def _correction(ra: Mapping[str, Any]) -> tuple[float, int]:
    """The misalignment to remove (the running mean, or the mean since a shift) and the
    number of results it is the mean of."""
    n = int(ra.get("n") or 0)
    by = ra.get("readjust_by_arcmin")
    if by is None:
        by = ra.get("mean_arcmin")
    if by is None or n < 1:
        raise ValueError("the running average has no results this epoch: nothing to correct")
    count = n
    change = (ra.get("shift_detector") or {}).get("change_index")
    if ra.get("trigger") == "shift" and change is not None:
        count = max(n - int(change), 1)
    return float(by), count


@register("realignment_review")
def realignment_review(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """The running average since the last realignment and whether the logbook recommends one
    (VIII): pass (go on) when it does; otherwise the run stops, nothing to adjust."""
    ra = _need_running_average(ctx)
    n = int(ra.get("n") or 0)
    mean = ra.get("mean_arcmin")
    half = ra.get("ci95_half_width_arcmin")
    floor = (ra.get("floor") or {}).get("ci95_half_width_with_floor_arcmin")
    recommended = bool(ra.get("realignment_recommended"))
    figures = [
        Figure("Results since the last realignment", float(n), "", f"{n}"),
        Figure(
            "Running mean difference angle",
            None if mean is None else float(mean),
            "′",
            "—" if mean is None else east_of_north(float(mean), what="north (the table's 0° line)"),
            note="each result's table 0° line east of the platform's north, averaged",
        ),
        Figure(
            "95 % interval of the mean (Student t)",
            None if half is None else float(half),
            "′",
            "—" if half is None else f"± {float(half):.2f}′",
            note="" if floor is None else f"± {float(floor):.2f}′ with the fixed floor (VI.E)",
        ),
        Figure(
            "Realignment recommended",
            1.0 if recommended else 0.0,
            "",
            ("yes" if recommended else "no") + f" ({ra.get('trigger', 'none')})",
            verdict="pass" if recommended else "fail",
            note=str(ra.get("reason", "")),
        ),
    ]
    if not recommended:
        return StepAnalysis(
            verdict="fail",
            figures=tuple(figures),
            advice=(
                f"Not due: {ra.get('reason', '')} The table stays as it is; this run ends "
                "without a realignment."
            ),
            results={"recommended": False, "n": n, "mean_arcmin": mean},
        )
    by, count = _correction(ra)
    return StepAnalysis(
        verdict="pass",
        figures=tuple(figures),
        advice=(
            f"Due: the table's 0° line is {east_of_north(by)} on average over "
            f"{plural(count, 'result')}; turn it back by {angle_arcmin(-by)} "
            f"({'counter-clockwise' if by > 0 else 'clockwise'} seen from above)."
        ),
        results={
            "recommended": True,
            "n": n,
            "mean_arcmin": mean,
            "correction_arcmin": by,
            "platforms_averaged": count,
            "ci95_half_width_arcmin": half,
            "ci95_half_width_with_floor_arcmin": floor,
            "epoch": ra.get("epoch"),
            "trigger": ra.get("trigger"),
        },
    )


def _review(ctx: Context) -> Mapping[str, Any]:
    r = ctx.earlier.get("review")
    if not r or not r.get("recommended"):
        raise ValueError("review the running average first: it must recommend a realignment")
    return r


@register("realignment_turn")
def realignment_turn(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """The barrel turn against the running mean and the synchro reading it aims at (VI.B, VIII).

    Sign convention: the correction ``m`` is the table's 0° line east of north (the results'
    sense); the barrel turns by ``−m`` (positive clockwise seen from above), so the case
    turns under the stable element and the azimuth synchro's reading falls by ``m``: the
    target is the reading before less ``m``.
    """
    review = _review(ctx)
    m = float(review["correction_arcmin"])
    before = values["azimuth_before_arcmin"]
    target = before - m
    c = barrel_correction(m, ctx)
    figures = (
        Figure("Azimuth synchro before the turn", before, "′", signed(before, "′")),
        Figure(
            "Correction: the running mean",
            m,
            "′",
            east_of_north(m, what="north (the table's 0° line)"),
            note=f"the barrel turns by {signed(-m, '′')} (+ clockwise seen from above)",
        ),
        Figure(
            "Target reading",
            target,
            "′",
            signed(target, "′"),
            target - c.tolerance_arcmin,
            target + c.tolerance_arcmin,
            note=f"the reading before less the mean, within ±{c.tolerance_arcmin * 60.0:g}″",
        ),
    )
    suggestions = barrel_suggestions(c)
    advice = (
        (suggestions[0].label + ", then read the synchros on the next step.")
        if suggestions
        else "The mean is within the tolerance already: nothing to turn; go on."
    )
    return StepAnalysis(
        verdict=None,
        figures=figures,
        advice=advice,
        suggestions=suggestions,
        results={
            "before_arcmin": before,
            "correction_arcmin": m,
            "target_arcmin": target,
            "barrel": c.model_dump(),
        },
    )


def _table_estimate(review: Mapping[str, Any], residual: float) -> dict[str, float]:
    """The table's azimuth error after the turn and its 95 % half interval, arc minutes.

    The running mean m estimated the table's error; the barrel turned the platform's reading
    by ``before − now``, so the error left is m − (before − now) = the residual from the target.
    It is known to the running mean's 95 % interval: with the site's fixed floor when the
    logbook gives it (VI.E), else Student t, else cσx/√n (6.5).
    """
    half = review.get("ci95_half_width_with_floor_arcmin")
    if half is None:
        half = review.get("ci95_half_width_arcmin")
    if half is None:
        count = max(int(review.get("platforms_averaged") or 1), 1)
        half = float(confidence_half_interval(PLATFORM_SIGMA_ARCMIN, count, 0.95))
    return {
        "table_azimuth_estimate_arcmin": float(residual),
        "table_azimuth_half_interval_arcmin": float(half),
    }


@register("realignment_check")
def realignment_check(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """Where the barrel went: the azimuth reading against the target, the taps still to make
    (VI.B), and the platform's own reading now within the gyrocompass test's ±a (VII.A.1)."""
    turn = ctx.earlier.get("turn")
    if not turn:
        raise ValueError("read the synchros before the turn first (the turn step)")
    target = float(turn["target_arcmin"])
    before = float(turn["before_arcmin"])
    m = float(turn["correction_arcmin"])
    now = values["now_azimuth_arcmin"]
    residual = now - target
    c = barrel_correction(residual, ctx)
    turn_verdict: Verdict = "pass" if c.method == "none" else "fail"
    delta = difference_of(now)
    a = DEFAULT_AZIMUTH_LIMIT_ARCMIN
    level_limit = DEFAULT_LEVEL_LIMIT_ARCMIN
    on_north = Limits.symmetric(a).verdict(delta)
    ns = values["now_level_north_south_arcmin"]
    ew = values["now_level_east_west_arcmin"]
    ns_v = Limits.symmetric(level_limit).verdict(ns)
    ew_v = Limits.symmetric(level_limit).verdict(ew)
    figures = (
        Figure(
            "Turned by",
            before - now,
            "′",
            f"{signed(-(before - now), '′')} on the synchro (aim {signed(-m, '′')})",
            note="the barrel's turn as the platform sees it (+ clockwise)",
        ),
        Figure(
            "Off the target (the barrel turns the other way)",
            residual,
            "′",
            east_of_north(residual, what="the target"),
            -c.tolerance_arcmin,
            c.tolerance_arcmin,
            turn_verdict,
            f"within ±{c.tolerance_arcmin * 60.0:g}″ (facility spec, thesis II)",
        ),
        Figure(
            "This platform's difference angle now",
            delta,
            "′",
            east_of_north(delta, what="the platform's north"),
            -a,
            a,
            on_north,
            f"one platform sees the table on north within ±{a:g}′ (its 2σx)",
        ),
        Figure(
            "North–south level",
            ns,
            "′",
            level_text(ns, "level_north_south"),
            -level_limit,
            level_limit,
            ns_v,
            "the barrel's turn must not disturb the level",
        ),
        Figure(
            "East–west level",
            ew,
            "′",
            level_text(ew, "level_east_west"),
            -level_limit,
            level_limit,
            ew_v,
            "the barrel's turn must not disturb the level",
        ),
    )
    verdict = worst([turn_verdict, on_north, ns_v, ew_v])
    suggestions = barrel_suggestions(c)
    if verdict == "pass":
        advice = "The barrel has turned by the mean: the table is on north. Record the realignment."
    elif turn_verdict == "fail":
        advice = suggestions[0].label + "; then read the synchros again."
    else:
        advice = (
            "The barrel turned by the mean, but this platform does not see the table on north "
            "(or level): check the platform and the table before recording."
        )
    return StepAnalysis(
        verdict=verdict,
        figures=figures,
        advice=advice,
        suggestions=suggestions,
        results={
            "now_arcmin": now,
            "target_arcmin": target,
            "residual_arcmin": residual,
            "turned_arcmin": before - now,
            "barrel": c.model_dump(),
            **_table_estimate(_review(ctx), residual),
        },
    )


@register("realignment_record")
def realignment_record(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """The realignment's logbook record (``RealignmentCreate``): the correction removed (the
    running mean, in the results' sense) and the platforms it averaged; a new epoch begins."""
    review = _review(ctx)
    check = ctx.earlier.get("on_north")
    if not check:
        raise ValueError(
            "confirm the table is on north first (the step “Confirm the table is on north”)"
        )
    m = float(review["correction_arcmin"])
    count = int(review["platforms_averaged"])
    record = RealignmentCreate(
        azimuth_correction_arcmin=m,
        platforms_averaged=count,
        note=(
            f"Barrel turned {signed(-float(check['turned_arcmin']), '′')} on the installed "
            f"platform's azimuth synchro (aim {signed(-m, '′')}, left "
            f"{signed(float(check['residual_arcmin']), '′')} from it)."
        ),
    )
    sx = PLATFORM_SIGMA_ARCMIN
    figures = (
        Figure(
            "Azimuth correction recorded",
            m,
            "′",
            east_of_north(m, what="north (removed)"),
            note="the misalignment removed, in the results' sense",
        ),
        Figure("Platforms averaged", float(count), "", f"{count}"),
        Figure(
            "Table σy after the realignment",
            sx / math.sqrt(count),
            "′",
            f"{sx / math.sqrt(count):.2f}′",
            note=f"σx/√n = {sx:g}′/√{count} (VII.B, Table V)",
        ),
    )
    return StepAnalysis(
        verdict="pass",
        figures=figures,
        advice="Record the realignment (supervisor): the logbook starts a new epoch.",
        results={
            **record.model_dump(),
            **_table_estimate(review, float(check["residual_arcmin"])),
        },
        logbook=(record.model_dump(),),
    )
