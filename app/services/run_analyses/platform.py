"""Analyses of the platform's steps: drift runs trimmed or checked (VI.A.2), the east gyro's
slew explained (6.1–6.2), every bias checked (VI.A.1).

A drift run arrives as its strip chart (a ``series`` measurement: ``{"time_s": [...],
"volts": [...]}`` in :attr:`Context.data`), from the simulated bench or typed from a real
chart. The slope and its standard error come from :func:`app.stats.drift.fit_drift` with the
platform model's system scale factor (the data sheet, never the unit's hidden truth), the
short-term wander the run leaves from the data sheet's process
(:func:`app.stats.gauss_markov.slope_average_variance`), and the verdict, the pot turn and the
run length the spec needs from :func:`app.services.installation.compute_drift_trim` — the
``/analysis/drift-trim`` endpoint's function.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any, Literal

from app.physics.defaults import PLATFORM_SIGMA_ARCMIN
from app.physics.earth import earth_model
from app.physics.units import ARCMIN_RAD, DEG_PER_H_RAD_S, DEG_RAD
from app.procedures.spec import Verdict
from app.schemas.installation import BiasReversalIn, DriftTrimIn, TurnSign
from app.services.installation import compute_bias_reversal, compute_drift_trim
from app.services.run_analyses import Context, Figure, StepAnalysis, Suggestion, register
from app.services.run_analyses._plots import BLUE, RED, downsample_indices, plot, series
from app.services.run_analyses._text import (
    and_list,
    angle_arcmin,
    procedure_title,
    rate,
    signed,
    signed_rate,
    turns_text,
)
from app.sim.limits import SPEC_LIMITS
from app.sim.platform import GYRO_AXES, PLATFORM_MODELS, PlatformSpec
from app.stats.drift import DriftFit, fit_drift
from app.stats.gauss_markov import slope_average_variance
from app.stats.platform_tests.gyro_drift import earth_rate_in_drift_run

__all__ = [
    "bias_check",
    "chart_samples",
    "drift_check",
    "drift_run_scale_v_per_rad",
    "drift_trim",
    "east_slew",
    "fit_chart",
]

_UG = 1e6
_ROUGH_DEG = 1.0  # the thesis's example heading error of 6.1–6.2 (V.D's rough alignment)


def _spec(ctx: Context) -> tuple[str, PlatformSpec]:
    model = ctx.platform_model or "LN-12"
    if model not in PLATFORM_MODELS:
        raise ValueError(
            f"platform_model: {model!r} has no data sheet; known: {', '.join(PLATFORM_MODELS)}"
        )
    return model, PLATFORM_MODELS[model]


def drift_run_scale_v_per_rad(spec: PlatformSpec, gyro: str, gravity_m_s2: float) -> float:
    """The system scale factor of a drift run's test point, V per radian of the opened angle.

    The north gyro's run is read at the east accelerometer, which senses −g θ_N; the east
    gyro's, slewed 90°, at the north accelerometer, sensing a world N/S tilt of the same sign
    convention with +g; the azimuth gyro's at the control transformer (VI.A.2 step 4, Fig 18;
    :attr:`PlatformSpec.drift_pot_sense` states the senses).

    Parameters
    ----------
    spec : PlatformSpec
        The model's data sheet.
    gyro : {"north", "east", "azimuth"}
        The gyro run.
    gravity_m_s2 : float
        g, m/s².

    Returns
    -------
    float
        k, V/rad (nonzero).

    Examples
    --------
    >>> round(drift_run_scale_v_per_rad(PLATFORM_MODELS["LN-12"], "north", 9.80665), 4)
    -4.9475
    """
    if gyro == "azimuth":
        return spec.control_transformer_v_per_rad
    k = spec.accel_volts_per_m_s2 * gravity_m_s2
    return -k if gyro == "north" else k


def chart_samples(data: Any, name: str) -> tuple[list[float], list[float]]:
    """The (time_s, volts) lists of a series measurement's data.

    Parameters
    ----------
    data : mapping or None
        The measurement's data: ``{"time_s": [...], "volts": [...]}`` (another list key is
        taken as the values when ``volts`` is absent; ``platform_serial`` and other scalars are
        ignored).
    name : str
        The measurement's name (for the message).

    Returns
    -------
    tuple of list of float

    Raises
    ------
    ValueError
        No samples, or times and values of different lengths.
    """
    if isinstance(data, Mapping) and isinstance(data.get("series"), Mapping):
        data = data["series"]  # as the run service stores it: {"series": {...}, "platform_serial"}
    if not isinstance(data, Mapping) or "time_s" not in data:
        raise ValueError(f"{name}: the drift run's chart samples are missing (time_s, volts)")
    values = data.get("volts")
    if values is None:
        values = next(
            (v for k, v in data.items() if k != "time_s" and isinstance(v, list | tuple)), None
        )
    if values is None:
        raise ValueError(f"{name}: the chart has times but no values")
    t = [float(x) for x in data["time_s"]]
    v = [float(x) for x in values]
    if len(t) != len(v):
        raise ValueError(f"{name}: {len(t)} times but {len(v)} values")
    return t, v


def fit_chart(gyro: str, data: Any, ctx: Context, name: str) -> tuple[DriftFit, float, float]:
    """Fit one drift run's chart: (the fit, the wander's standard error °/h, the run length s).

    Parameters
    ----------
    gyro : {"north", "east", "azimuth"}
        The gyro run.
    data : mapping
        The series' data (:func:`chart_samples`).
    ctx : Context
        The run's platform model.
    name : str
        The measurement's name.

    Returns
    -------
    tuple
        The :class:`~app.stats.drift.DriftFit`, the short-term wander's standard error of the
        slope from the data sheet's process, °/h, and the run's length, s.
    """
    _, spec = _spec(ctx)
    t, v = chart_samples(data, name)
    k = drift_run_scale_v_per_rad(spec, gyro, earth_model().gravity_m_s2)
    fit = fit_drift(t, v, scale_v_per_rad=k)
    run_s = max(t) - min(t)
    i = GYRO_AXES.index(gyro)
    wander = (
        math.sqrt(
            slope_average_variance(
                spec.gyro_short_term_sigma_rad_s[i],
                spec.short_term_drift_correlation_time_s,
                run_s,
            )
        )
        / DEG_PER_H_RAD_S
    )
    return fit, wander, run_s


def _last_sign(ctx: Context) -> TurnSign:
    if not ctx.previous:
        return 0
    pot = ctx.previous[-1].get("pot") or {}
    turns = pot.get("turns")
    if not turns or ctx.previous[-1].get("verdict") == "pass":
        return 0
    return 1 if float(turns) > 0 else -1


def _slewed(ctx: Context, gyro: str) -> Literal[0, 90]:
    if gyro != "east":
        return 0
    earlier = ctx.earlier.get("slew_east") or {}
    return 90 if abs(float(earlier.get("slewed_deg", 90.0)) - 90.0) < 1.0 else 0


def _drift(values: Mapping[str, float], ctx: Context, *, trim: bool) -> StepAnalysis:
    """One drift run: the estimate's verdict, and apart from it whether it is decided beyond doubt.

    The statistics (thesis VI.A.2; :mod:`app.stats.drift_trim`). The run's slope estimates the
    gyro's drift d with a standard error u = √(chart² + wander² + Earth rate²), 1σ: the chart's
    scatter about its fitted line, the short-term drift's wander averaged over the run (Table
    II's Gauss–Markov process, which no trim removes) and the Earth rate the heading's σ lets
    in. Table II's 0.02 °/h for the level gyros is itself a 1σ figure (V.D): a gyro exactly on
    the data sheet wanders about its trimmed drift by that much, and a 30-minute run averages
    that wander only down to about 0.021 °/h. With the coverage factor k = 2 (about 95 %) the
    interval d ± k u is then about ±0.04 °/h, twice the limit's width.

    Two questions, two answers:

    - *the estimate*: is |d| within the limit? This is what the thesis trims on ("until the rate
      of change of voltage at T.P. is zero", VI.A.2 step 5) and what the step's verdict says;
    - *beyond doubt*: is the whole interval d ± k u within (or beyond) the limit? Shown as its
      own figure, with the run length that would decide it (a gyro trimmed to zero passes beyond
      doubt 9 times in 10, :data:`app.stats.drift_trim.PASS_PROBABILITY`).

    When the run cannot resolve the limit at all (k u ≥ limit: no drift, not even zero, has its
    whole interval inside ±limit) asking for "beyond doubt" would make every run of that length
    marginal whatever the trim, a verdict that says nothing about the gyro; the verdict then
    follows the estimate: within the limit, pass; beyond it, fail and turn the pot (trimming) or
    marginal unless beyond it beyond doubt (validation, which turns nothing). When the run can
    resolve it (k u < limit) the verdict is the beyond-doubt rule: marginal when the interval
    straddles the limit. The run's grade (:mod:`app.services.run_grading`) counts pass and
    marginal alike as passed, so only the wording of a within-the-limit step changes.
    """
    gyro = ctx.step.removesuffix("_drift")
    name = f"{gyro}_chart"
    fit, wander, run_s = fit_chart(gyro, ctx.data.get(name), ctx, name)
    t_samples, v_samples = chart_samples(ctx.data.get(name), name)
    model, spec = _spec(ctx)
    slewed = _slewed(ctx, gyro)
    out = compute_drift_trim(
        DriftTrimIn(
            gyro=gyro,
            measured_drift_deg_per_h=fit.drift_deg_per_h,
            measured_std_error_deg_per_h=fit.drift_std_error_deg_per_h,
            wander_std_error_deg_per_h=wander,
            latitude_deg=ctx.latitude_deg,
            slewed_deg=slewed,
            platform_model=model,
            last_turn_sign=_last_sign(ctx),
        )
    )
    limit = out.limit_deg_per_h
    k = out.coverage_factor
    u = out.drift_std_error_deg_per_h
    drift = out.drift_deg_per_h
    spread = k * u
    # Can a run of this length show |drift| within the limit beyond doubt at all? Only when
    # its interval k u is narrower than the limit (VI.A.2; Table II's 0.02 °/h is 1σ, V.D).
    resolvable = spread < limit
    within_beyond_doubt = abs(drift) + spread <= limit
    beyond_beyond_doubt = abs(drift) - spread > limit
    decided = within_beyond_doubt or beyond_beyond_doubt
    verdict: Verdict
    if out.verdict == "inconclusive":
        verdict = "fail"
    elif not resolvable and abs(drift) <= limit:
        verdict = "pass"  # the estimate decides: no run this long can do better
    elif trim or out.verdict != "fail":
        verdict = out.verdict
    else:
        # Validation turns nothing: a drift is failed only when it is beyond the limit beyond
        # doubt (|drift| − k u > limit); beyond it by the estimate alone is marginal.
        verdict = "fail" if beyond_beyond_doubt else "marginal"
    run_min = run_s / 60.0
    decisive_s = out.run_length_for_spec_s
    more_min = None if decisive_s is None else max(0.0, decisive_s - run_s) / 60.0
    decisive_text = (
        "no run length decides it: the chart's own error is too large"
        if decisive_s is None
        else (
            "this run is long enough to decide it"
            if more_min == 0.0
            else f"a {decisive_s / 60:.0f}-min run ({decisive_s / 3600:.1f} h, "
            f"{more_min:.0f} min more than this one) would decide it"
        )
    )
    if within_beyond_doubt:
        decided_text = f"yes: the whole interval lies within ±{limit:g} °/h"
    elif beyond_beyond_doubt:
        decided_text = f"yes: the whole interval lies beyond ±{limit:g} °/h"
    elif resolvable:
        decided_text = f"no: the interval straddles ±{limit:g} °/h; {decisive_text}"
    else:
        decided_text = (
            f"no: a {run_min:.0f}-min run resolves the drift only to ±{rate(spread)}, wider "
            f"than the ±{limit:g} °/h limit; {decisive_text}"
        )
    figures: list[Figure] = [
        Figure(
            f"{gyro.capitalize()} gyro drift (fitted slope)",
            drift,
            "°/h",
            signed_rate(drift),
            -limit,
            limit,
            verdict,
            f"limit ±{limit:g} °/h (Table II's short-term drift, a 1σ figure, V.D); judged by "
            + (
                f"the estimate and beyond doubt (|drift| + {k:g}u within it)"
                if resolvable
                else f"the estimate: a {run_min:.0f}-min run cannot show it beyond doubt "
                "(see “Decided beyond doubt”)"
            ),
        ),
        Figure(
            "Slope of the chart",
            fit.slope_v_per_s * 1e6,
            "µV/s",
            signed(fit.slope_v_per_s * 1e6, " µV/s", 4)
            + f" ± {fit.slope_std_error_v_per_s * 1e6:.4f} µV/s",
            note=f"{fit.samples} samples over {run_min:.1f} min",
        ),
        Figure(
            f"What a {run_min:.0f}-min run resolves: standard error u (1σ)",
            u,
            "°/h",
            f"±{rate(u)}",
            note=(
                f"short-term wander {rate(wander)} (Table II's process averaged over the run: "
                f"it cannot be trimmed), chart {rate(fit.drift_std_error_deg_per_h)}, Earth "
                f"rate {rate(out.earth_rate_uncertainty_deg_per_h)}, root-sum-square"
            ),
        ),
        Figure(
            f"Interval of the drift (±{k:g}u, about 95 %)",
            spread,
            "°/h",
            f"{signed_rate(drift - spread)} to {signed_rate(drift + spread)}"
            + ("" if resolvable else f": ±{rate(spread)} is wider than the ±{limit:g} °/h limit"),
            note=(
                "within the limit beyond doubt when the whole interval is"
                if resolvable
                else f"no {run_min:.0f}-min run can put the whole interval inside the limit, "
                "whatever the trim"
            ),
        ),
        Figure(
            "Decided beyond doubt",
            None if decisive_s is None else decisive_s / 60.0,
            "min",
            decided_text,
            note=(
                "the run length given is the one at which a gyro trimmed to zero passes beyond "
                "doubt 9 times in 10. "
                + (
                    "Trimming does not need it: the pot is turned against the slope's size "
                    f"and sign, which this run gives to ±{rate(spread)}"
                    if trim
                    else "Validation turns nothing: only a run that long would settle it"
                )
            ),
        ),
    ]
    suggestions: tuple[Suggestion, ...] = ()
    if trim and verdict == "fail" and out.verdict != "inconclusive":
        label = f"Turn the {gyro} drift-trim pot " + turns_text(
            out.pot.turns, "raises the chart slope", "lowers the chart slope"
        )
        suggestions = (
            Suggestion(
                "adjust_drift_pot",
                MappingProxyType({"gyro": gyro, "turns": round(out.pot.turns, 3)}),
                label,
            ),
        )
    longer = (
        ""
        if decisive_s is None or more_min == 0.0
        else f" A {decisive_s / 60:.0f}-min run would decide it beyond doubt."
    )
    trimming = procedure_title("gyro_drift_trimming")
    if out.verdict == "inconclusive":
        advice = (
            "The east gyro was run at north: the heading's Earth rate swamps its drift (6.2). "
            "Slew 90° first (the slew step) and record again."
        )
    elif verdict == "fail" and trim:
        advice = (
            f"The drift's estimate {signed_rate(drift)} is beyond ±{limit:g} °/h: "
            f"{suggestions[0].label[0].lower()}{suggestions[0].label[1:]} "
            f"({rate(out.pot.per_turn)} a turn, backlash included), then record again."
        )
    elif verdict == "fail":
        advice = (
            f"The {gyro} gyro drifts beyond ±{limit:g} °/h beyond doubt: the platform is not "
            f"validated. Trim it ({trimming}) or send it back to repair."
        )
    elif verdict == "pass" and not decided:
        advice = (
            f"Within ±{limit:g} °/h by the estimate ({signed_rate(drift)}): "
            + ("trimmed" if trim else "accepted")
            + f"; go on. Not decided beyond doubt: a {run_min:.0f}-min run resolves the drift "
            f"only to ±{rate(spread)} (its short-term wander alone {rate(wander)} 1σ), wider "
            f"than the limit whatever the trim.{longer}"
        )
    elif verdict == "marginal" and abs(drift) <= limit:
        advice = (
            f"Within ±{limit:g} °/h by the estimate, not beyond doubt: a {run_min:.0f}-min run "
            f"resolves the drift only to ±{rate(spread)} (its short-term wander alone "
            f"{rate(wander)} 1σ). "
            + ("Trimmed as far as this run can tell" if trim else "Accepted as this run can tell")
            + f": go on.{longer}"
        )
    elif verdict == "marginal":
        advice = (
            f"Beyond ±{limit:g} °/h by the estimate ({signed_rate(drift)}) but not beyond "
            f"doubt (±{rate(spread)} at about 95 %): not failed on this run; trim it again "
            f"({trimming}) if in doubt.{longer}"
        )
    else:
        advice = f"Within ±{limit:g} °/h beyond doubt: go on."
    idx = downsample_indices(len(t_samples))
    t_min = [t_samples[i] / 60.0 for i in idx]
    chart_mv = [v_samples[i] * 1e3 for i in idx]
    line_mv = [(fit.intercept_v + fit.slope_v_per_s * t_samples[i]) * 1e3 for i in idx]
    chart_plot = plot(
        f"{gyro}_drift_run",
        f"{gyro.capitalize()} gyro drift run: the chart and its fitted slope "
        f"({signed_rate(drift)} ± {rate(u)} 1σ)",
        "time, min",
        "test point, mV",
        t_min,
        [
            series("chart samples", chart_mv, BLUE),
            series("fitted line", line_mv, RED, dash=True),
        ],
    )
    results: dict[str, Any] = out.model_dump()
    results.update(
        verdict_judged=verdict,
        run_s=run_s,
        more_minutes=more_min,
        samples=fit.samples,
        slope_v_per_s=fit.slope_v_per_s,
        slope_std_error_v_per_s=fit.slope_std_error_v_per_s,
        chart_std_error_deg_per_h=fit.drift_std_error_deg_per_h,
        wander_std_error_deg_per_h=wander,
        platform_model=model,
        per_turn_deg_per_h=spec.drift_pot_rad_s_per_turn / DEG_PER_H_RAD_S,
        resolvable_by_this_run=resolvable,
        decided_beyond_doubt=decided,
        decisive_run_s=decisive_s,
        plots=[chart_plot],
    )
    return StepAnalysis(
        verdict=verdict,
        figures=tuple(figures),
        advice=advice,
        suggestions=suggestions,
        results=results,
    )


@register("drift_trim")
def drift_trim(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """A gyro's drift run judged against Table II with the drift-trim pot's turn (VI.A.2).

    The step's key is ``<gyro>_drift``, the series ``<gyro>_chart``; the east gyro's slew is
    the ``slew_east`` step's result. The last turn's sign (for the pot's backlash) is the
    previous attempt's suggestion.
    """
    return _ct_checked(values, ctx, _drift(values, ctx, trim=True))


@register("drift_check")
def drift_check(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """A gyro's drift run judged against Table II, nothing turned (validation, VI.A)."""
    return _ct_checked(values, ctx, _drift(values, ctx, trim=False))


def _ct_checked(values: Mapping[str, float], ctx: Context, a: StepAnalysis) -> StepAnalysis:
    """Add the control transformer's null (Fig 18) to the azimuth gyro's analysis."""
    if "ct_null_v" not in values:
        return a
    _, spec = _spec(ctx)
    volts = values["ct_null_v"]
    angle_deg = volts / (spec.control_transformer_v_per_rad * DEG_RAD)
    ok = abs(angle_deg) <= _ROUGH_DEG
    fig = Figure(
        "Control transformer before the run",
        volts,
        "V",
        f"{signed(volts, ' V', 3)} ({angle_arcmin(angle_deg * 60.0)} of azimuth)",
        -spec.control_transformer_v_per_rad * _ROUGH_DEG * DEG_RAD,
        spec.control_transformer_v_per_rad * _ROUGH_DEG * DEG_RAD,
        "pass" if ok else "fail",
        "nulled at the end of alignment (Fig 18); within 1° the chart starts near null",
    )
    verdict = a.verdict if ok else "fail"
    advice = (
        a.advice
        if ok
        else "The control transformer is far from null: align again (which nulls it), "
        "navigate, and record the azimuth run again."
    )
    return StepAnalysis(
        verdict=verdict,
        figures=(fig, *a.figures),
        advice=advice,
        suggestions=a.suggestions if ok else (),
        results={**a.results, "ct_null_v": volts, "ct_null_deg": angle_deg},
    )


@register("east_slew")
def east_slew(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """Why the east gyro is run slewed, with the site's numbers (thesis 6.1–6.2).

    At north a heading error ψ lets ψ Ω cos φ into the east gyro's run (6.2); slewed 90° the
    east gyro sees −ψ²/2 Ω cos φ (as the north gyro does at north, 6.1). Both are evaluated
    for the thesis's 1° and for the aligned platform's σx (eq 6.4) at the site's latitude
    (:func:`app.stats.platform_tests.gyro_drift.earth_rate_in_drift_run`), beside Table II's
    level limit.
    """
    slewed = float(values["slewed_deg"])
    lat = ctx.latitude_deg
    om_c = earth_model().earth_rate_rad_s * math.cos(math.radians(lat))
    limit = SPEC_LIMITS["gyro_drift_level_deg_per_h"].value

    def earth_part(slew: float, psi_arcmin: float) -> float:
        part, _ = earth_rate_in_drift_run("east", slew, psi_arcmin * ARCMIN_RAD, 0.0, om_c)
        return part / DEG_PER_H_RAD_S

    at_north_1 = earth_part(0.0, 60.0)
    slewed_1 = earth_part(90.0, 60.0)
    at_north_sx = earth_part(0.0, PLATFORM_SIGMA_ARCMIN)
    slewed_sx = earth_part(90.0, PLATFORM_SIGMA_ARCMIN)
    om_c_deg_h = om_c / DEG_PER_H_RAD_S
    on_meridian = abs(slewed - 90.0) < 1.0
    figures = (
        Figure(
            "Heading after the slew",
            slewed,
            "°",
            f"{slewed:+.0f}° from north (east gyro on the meridian)"
            if on_meridian
            else f"{slewed:+.0f}° from north",
            89.0,
            91.0,
            "pass" if on_meridian else "fail",
        ),
        Figure(
            f"Horizontal Earth rate Ω cos φ at {abs(lat):.2f}° {'N' if lat >= 0 else 'S'}",
            om_c_deg_h,
            "°/h",
            rate(om_c_deg_h),
        ),
        Figure(
            "Into the east gyro at north, 1° off (6.2: ψ Ω cos φ)",
            at_north_1,
            "°/h",
            f"{signed_rate(at_north_1)}, {abs(at_north_1) / limit:.0f}× the ±{limit:g} °/h limit",
            note="the thesis prints 0.261 °/h; ψ Ω cos φ at this latitude is this value",
        ),
        Figure(
            "Into the slewed east gyro, 1° off (6.1: ψ²/2 Ω cos φ)",
            slewed_1,
            "°/h",
            f"{signed_rate(slewed_1)}, {abs(slewed_1) / limit:.2f}× the limit",
        ),
        Figure(
            f"At north with the aligned platform's σx = {PLATFORM_SIGMA_ARCMIN:g}′",
            at_north_sx,
            "°/h",
            signed_rate(at_north_sx),
        ),
        Figure(
            f"Slewed, with σx = {PLATFORM_SIGMA_ARCMIN:g}′",
            slewed_sx,
            "°/h",
            signed_rate(slewed_sx),
        ),
    )
    advice = (
        "Slewed: record the east gyro's drift run now."
        if on_meridian
        else "The platform is not at 90°: slew it +90° from north before the east gyro's run."
    )
    return StepAnalysis(
        verdict="pass" if on_meridian else "fail",
        figures=figures,
        advice=advice,
        results={
            "slewed_deg": slewed,
            "latitude_deg": lat,
            "horizontal_earth_rate_deg_per_h": om_c_deg_h,
            "east_at_north_1deg_deg_per_h": at_north_1,
            "east_slewed_1deg_deg_per_h": slewed_1,
            "east_at_north_sigma_x_deg_per_h": at_north_sx,
            "east_slewed_sigma_x_deg_per_h": slewed_sx,
            "limit_deg_per_h": limit,
        },
    )


@register("bias_check")
def bias_check(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """Every accelerometer's A_B = (up + down)/2 against Table I, nothing turned (VI.A.1)."""
    figures: list[Figure] = []
    axes: dict[str, Any] = {}
    verdicts: list[str] = []
    for axis in ("north", "east", "vertical"):
        out = compute_bias_reversal(
            BiasReversalIn(up_g=values[f"{axis}_up_g"], down_g=values[f"{axis}_down_g"])
        )
        lim = out.limit_g * _UG
        figures.append(
            Figure(
                f"{axis.capitalize()} accelerometer bias A_B",
                out.bias_g * _UG,
                "µg",
                signed(out.bias_g * _UG, " µg", 1),
                -lim,
                lim,
                out.verdict,
                f"limit ±{lim:g} µg (Table I zero stability)",
            )
        )
        verdicts.append(out.verdict)
        axes[axis] = out.model_dump()
    failed = [
        a for a, v in zip(("north", "east", "vertical"), verdicts, strict=True) if v != "pass"
    ]
    verdict: Verdict = "fail" if failed else "pass"
    advice = (
        "Every bias within the limit: go on to the drift runs."
        if not failed
        else f"The {and_list(failed)} accelerometer "
        f"{'bias is' if len(failed) == 1 else 'biases are'} beyond the limit: the platform is "
        f"not validated; null {'it' if len(failed) == 1 else 'them'} "
        f"({procedure_title('accelerometer_bias_nulling')}) or send the unit to repair."
    )
    return StepAnalysis(
        verdict=verdict,
        figures=tuple(figures),
        advice=advice,
        results={"axes": axes, "failed": failed},
    )
