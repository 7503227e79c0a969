"""Analyses of normal maintenance, the acceptance tests of a repaired platform (VII.A, VII.B):
the gyrocompass test against the logbook's running average, the accelerometer scale factors,
the synchro null and linearity tests and the gyro drift test. The table's realignment by the
running average (VIII) is in :mod:`.realignment`.

Each turns an attempt's readings into the request of the matching ``/analysis/…`` service
(:mod:`app.services.analysis`: the acceptance tests and P(A|G), P(A|Ḡ);
:mod:`app.services.installation`: the barrel's turn), so the step page, the bench page's
Acceptance tests card and the API compute alike.

What the run service looks up for these procedures (``Context.extra``):

``running_average``
    The bench's running average as ``GET /api/v1/benches/{id}/running-average`` returns it
    (:class:`app.schemas.logbook.RunningAveragePublic`, dumped to JSON, default parameters).
    The gyrocompass test takes from it the acceptance limit and the table's σy
    (``acceptance.acceptance_limit_arcmin``, ``acceptance.platform_sigma_arcmin``,
    ``acceptance.table_sigma_arcmin``, ``acceptance.table_sigma_source``) and the table's
    estimated offset (``mean_arcmin``, ``n``); without it, the thesis's defaults: ±17′,
    σx = 8.5′, σy = σx/√4 (the initial four-platform alignment, VIII). The realignment needs it
    (``realignment_recommended``, ``reason``, ``trigger``, ``n``, ``mean_arcmin``,
    ``readjust_by_arcmin``, ``ci95_half_width_arcmin``, ``floor.ci95_half_width_with_floor_arcmin``,
    ``shift_detector.change_index``, ``epoch``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from app.physics.defaults import PLATFORM_SIGMA_ARCMIN, PLATFORMS_AVERAGED
from app.physics.units import DEG_PER_H_RAD_S
from app.procedures.catalog._maintenance import (
    DRIFT_TEST_RUN_S,
    LINEARITY_POINTS,
    SCALE_FACTOR_POSITIONS,
)
from app.procedures.spec import Limits, Verdict, worst
from app.schemas.analysis import AcceptanceIn
from app.schemas.logbook import (
    DEFAULT_AZIMUTH_LIMIT_ARCMIN,
    DEFAULT_LEVEL_LIMIT_ARCMIN,
    MAX_ANGLE_ARCMIN,
    GyrocompassResultCreate,
)
from app.schemas.platform_tests import (
    AccelScaleFactorIn,
    GyroDriftTestIn,
    SynchroChannelOut,
    SynchroLinearityIn,
    SynchroNullIn,
)
from app.services.analysis import (
    compute_accel_scale_factor_test,
    compute_acceptance,
    compute_gyro_drift_test,
    compute_synchro_linearity_test,
    compute_synchro_null_test,
)
from app.services.run_analyses import Context, Figure, StepAnalysis, Suggestion, register
from app.services.run_analyses._text import (
    and_list,
    angle_arcmin,
    east_of_north,
    plural,
    rate,
    signed,
    signed_rate,
)
from app.sim.platform import GYRO_AXES, PLATFORM_MODELS
from app.stats.barrel import difference_angle_arcmin
from app.stats.gauss_markov import slope_average_variance

__all__ = [
    "accel_scale_factor_test",
    "difference_of",
    "drift_wander_std_error_deg_per_h",
    "gyro_drift_test",
    "gyrocompass_test",
    "level_text",
    "running_average_of",
    "synchro_linearity_test",
    "synchro_null_test",
]

_CHANNELS = ("azimuth", "level_north_south", "level_east_west")
_CHANNEL_TEXT = {
    "azimuth": ("Azimuth synchro", "case clockwise of the stable element"),
    "level_north_south": ("North–south level synchro", "the case's east side down"),
    "level_east_west": ("East–west level synchro", "the case's north side up"),
}
_REJECT = "Reject the platform: it goes back to repair with this run's report."


def _deg(x: float) -> str:
    return f"{x:g}".replace(".", "p")


def running_average_of(ctx: Context) -> Mapping[str, Any] | None:
    ra = ctx.extra.get("running_average")
    return ra if isinstance(ra, Mapping) else None


def level_text(value: float, channel: str) -> str:
    sense = {
        "level_north_south": ("east side down", "west side down"),
        "level_east_west": ("north side up", "north side down"),
    }[channel]
    return f"{angle_arcmin(value)} ({sense[0] if value >= 0 else sense[1]})"


# -- gyrocompass test (VII.A.1, VII.B) ----------------------------------------------------------


def difference_of(reading_arcmin: float) -> float:
    """δ = the azimuth reading at platen rotation 0, wrapped to ±180° only when it must be
    (:func:`app.stats.barrel.difference_angle_arcmin`), so a typed value is kept exactly."""
    if -10800.0 <= reading_arcmin < 10800.0:
        return float(reading_arcmin)
    return difference_angle_arcmin(reading_arcmin, 0.0)


def _serial(ctx: Context) -> str:
    """The platform tested: the run's, checked against the one the bench had mounted."""
    mounted = {
        str(d["platform_serial"])
        for d in ctx.data.values()
        if isinstance(d, Mapping) and d.get("platform_serial")
    }
    if len(mounted) > 1:
        raise ValueError(
            "the readings come from different platforms: " + ", ".join(sorted(mounted))
        )
    if ctx.platform_serial is not None and mounted and mounted != {ctx.platform_serial}:
        raise ValueError(
            f"the bench read platform {mounted.pop()}, but this run tests {ctx.platform_serial}: "
            "mount the run's platform"
        )
    serial = ctx.platform_serial or (next(iter(mounted)) if mounted else None)
    if serial is None:
        raise ValueError("the gyrocompass test needs the platform's serial (the run names none)")
    return serial


@register("gyrocompass_test")
def gyrocompass_test(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """The gyrocompass test: the difference angle and levels against ±a and the level limit
    (VII.A.1), with P(A|G), P(A|Ḡ) of this table now (7.1–7.11, VII.B).

    The difference angle is δ = azimuth reading − platen rotation (0 here): the table's 0°
    line east of the platform's north (:func:`app.stats.barrel.difference_angle_arcmin`).
    The acceptance statistics come from :func:`app.services.analysis.compute_acceptance` (the
    ``/analysis/acceptance`` service) with the table's σy and estimated offset from the
    logbook's running average (``ctx.extra["running_average"]``).
    """
    serial = _serial(ctx)
    ra = running_average_of(ctx)
    acc: Mapping[str, Any] = (ra or {}).get("acceptance") or {}
    a = float(acc.get("acceptance_limit_arcmin", DEFAULT_AZIMUTH_LIMIT_ARCMIN))
    sx = float(acc.get("platform_sigma_arcmin", PLATFORM_SIGMA_ARCMIN))
    if "table_sigma_arcmin" in acc:
        sy = float(acc["table_sigma_arcmin"])
        sy_source = str(acc.get("table_sigma_source", "the logbook"))
    else:
        sy = sx / math.sqrt(PLATFORMS_AVERAGED)
        sy_source = (
            f"σx/√{PLATFORMS_AVERAGED}: the initial alignment's {PLATFORMS_AVERAGED} platforms "
            "(no logbook record given)"
        )
    level_limit = DEFAULT_LEVEL_LIMIT_ARCMIN
    delta = difference_of(values["azimuth_arcmin"])
    ns = values["level_north_south_arcmin"]
    ew = values["level_east_west_arcmin"]
    az_verdict = Limits.symmetric(a).verdict(delta)
    ns_verdict = Limits.symmetric(level_limit).verdict(ns)
    ew_verdict = Limits.symmetric(level_limit).verdict(ew)
    verdict = worst([az_verdict, ns_verdict, ew_verdict])

    offset = None
    offset_sigma = None
    n = int((ra or {}).get("n") or 0)
    mean = (ra or {}).get("mean_arcmin")
    if mean is not None and n >= 1 and abs(float(mean)) <= 600.0:
        offset = float(mean)
        offset_sigma = sx / math.sqrt(n)
    risks = compute_acceptance(
        AcceptanceIn(
            platform_sigma_arcmin=sx,
            acceptance_limit_arcmin=a,
            table_sigma_arcmin=sy,
            table_offset_arcmin=offset,
            table_offset_sigma_arcmin=offset_sigma,
        )
    )
    figures = [
        Figure(
            "Difference angle (azimuth synchro)",
            delta,
            "′",
            east_of_north(delta, what="the platform's north"),
            -a,
            a,
            az_verdict,
            f"accept within ±{a:g}′ (2σx, VII.A.1, VII.B)",
        ),
        Figure(
            "North–south level",
            ns,
            "′",
            level_text(ns, "level_north_south"),
            -level_limit,
            level_limit,
            ns_verdict,
            f"accept within ±{level_limit:g}′ (2 × 6′, eq 6.3)",
        ),
        Figure(
            "East–west level",
            ew,
            "′",
            level_text(ew, "level_east_west"),
            -level_limit,
            level_limit,
            ew_verdict,
            f"accept within ±{level_limit:g}′ (2 × 6′, eq 6.3)",
        ),
        Figure(
            "P(A|G): a good platform accepted on this table",
            risks.p_accept_given_good,
            "",
            f"{100.0 * risks.p_accept_given_good:.1f} %",
            note=f"limit ±{a:g}′, σx {sx:g}′, table σy {sy:.2f}′ ({sy_source}); eqs 7.1–7.11",
        ),
        Figure(
            "P(A|Ḡ): a bad platform accepted on this table",
            risks.p_accept_given_bad,
            "",
            f"{100.0 * risks.p_accept_given_bad:.1f} %",
            note=f"false accept P(A and Ḡ) {100.0 * risks.false_accept:.2f} %",
        ),
    ]
    given = risks.given_table_offset
    if given is not None and offset is not None and offset_sigma is not None:
        figures.append(
            Figure(
                "P(A|G), P(A|Ḡ) given the table's estimated offset",
                given.p_accept_given_good,
                "",
                f"{100.0 * given.p_accept_given_good:.1f} %, "
                f"{100.0 * given.p_accept_given_bad:.1f} %",
                note=(
                    f"the running mean {east_of_north(offset)} ± {offset_sigma:.2f}′ "
                    f"(σx/√{n}, {plural(n, 'result')} this epoch)"
                ),
            )
        )
    recordable = max(abs(delta), abs(ns), abs(ew)) <= MAX_ANGLE_ARCMIN
    logbook: tuple[Mapping[str, Any], ...] = ()
    if recordable:
        fields: dict[str, Any] = {
            "platform_serial": serial,
            "azimuth_difference_arcmin": delta,
            "level_north_south_arcmin": ns,
            "level_east_west_arcmin": ew,
            "azimuth_limit_arcmin": a,
            "level_limit_arcmin": level_limit,
        }
        if ctx.platform_model is not None:
            fields["platform_model"] = ctx.platform_model
        record = GyrocompassResultCreate.model_validate(fields)
        logbook = (record.model_dump(exclude={"source", "note"}, exclude_none=True),)
    if verdict == "pass":
        advice = (
            f"Accepted: {east_of_north(delta)} within ±{a:g}′ and level within ±{level_limit:g}′. "
            "The result joins the logbook's running average; go on to the scale factor test."
        )
    else:
        checks = (
            ("azimuth", az_verdict),
            ("north–south level", ns_verdict),
            ("east–west level", ew_verdict),
        )
        failed = [name for name, v in checks if v == "fail"]
        advice = (
            f"The {and_list(failed)} {'is' if len(failed) == 1 else 'are'} outside "
            f"{'its limit' if len(failed) == 1 else 'their limits'}. {_REJECT}"
        )
        if not recordable:
            advice += (
                f" Beyond {MAX_ANGLE_ARCMIN / 60.0:g}° it is no fine alignment: the logbook "
                "does not take it."
            )
    return StepAnalysis(
        verdict=verdict,
        figures=tuple(figures),
        advice=advice,
        results={
            "platform_serial": serial,
            "azimuth_difference_arcmin": delta,
            "level_north_south_arcmin": ns,
            "level_east_west_arcmin": ew,
            "azimuth_limit_arcmin": a,
            "level_limit_arcmin": level_limit,
            "table_sigma_arcmin": sy,
            "table_sigma_source": sy_source,
            "acceptance": risks.model_dump(),
        },
        logbook=logbook,
    )


# -- accelerometer scale factor (VII.A.2) -------------------------------------------------------


@register("accel_scale_factor_test")
def accel_scale_factor_test(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """Each reading against the gravity component of its table position, and each axis's scale
    factor error and bias (VII.A.2), by ``/analysis/accel-scale-factor-test``'s service."""
    readings = [
        {"axis": axis, "tilt_deg": t, "azimuth_deg": a, "accel_g": values[_sf_name(t, a, axis)]}
        for t, a in SCALE_FACTOR_POSITIONS
        for axis in ("north", "east", "vertical")
    ]
    out = compute_accel_scale_factor_test(AccelScaleFactorIn.model_validate({"readings": readings}))
    limit = out.limit_g
    figures = []
    for ax in out.axes:
        figures.append(
            Figure(
                f"{ax.axis.capitalize()} accelerometer: largest deviation",
                ax.max_abs_deviation_g,
                "g",
                f"{ax.max_abs_deviation_g:.5f} g over {ax.readings} readings",
                None,
                limit,
                ax.verdict,
                f"each reading within ±{limit:g} g ({out.limit_source})",
            )
        )
        if ax.scale_factor_error is not None:
            figures.append(
                Figure(
                    f"{ax.axis.capitalize()} accelerometer: scale factor error",
                    ax.scale_factor_error * 1e6,
                    "ppm",
                    f"{signed(ax.scale_factor_error * 1e6, ' ppm', 0)} "
                    f"({signed((ax.scale_factor_error_g or 0.0) * 1e3, ' mg', 3)} at 1 g), bias "
                    f"{signed((ax.bias_g or 0.0) * 1e6, ' µg', 1)}",
                    -limit * 1e6,
                    limit * 1e6,
                    ax.verdict,
                    "the slope of the readings on the inputs, minus 1",
                )
            )
    if out.verdict == "pass":
        advice = "Every reading within the limit: go on to the synchro null test."
    else:
        bad = [ax.axis for ax in out.axes if ax.verdict == "fail"]
        advice = (
            f"The {and_list(bad)} {'accelerometer is' if len(bad) == 1 else 'accelerometers are'}"
            f" outside ±{limit:g} g. {_REJECT}"
        )
    return StepAnalysis(
        verdict=out.verdict, figures=tuple(figures), advice=advice, results=out.model_dump()
    )


def _sf_name(t: float, a: float, axis: str) -> str:
    return f"sf_t{_deg(t)}_a{_deg(a)}_{axis}_g"


# -- synchro null and linearity (VII.A.4–5) -----------------------------------------------------


def _channel_figures(channels: list[SynchroChannelOut], null: bool) -> tuple[Figure, ...]:
    out = []
    for c in channels:
        label, sense = _CHANNEL_TEXT[c.channel]
        if null:
            err = c.errors_arcmin[0]
            text = f"{angle_arcmin(err)} ({sense} when positive)"
            value = err
            low: float | None = -c.limit_arcmin
        else:
            value = c.max_abs_error_arcmin
            text = (
                f"largest |error| {angle_arcmin(c.max_abs_error_arcmin, sign=False)}, spread "
                f"{angle_arcmin(c.spread_arcmin, sign=False)} over "
                f"{plural(len(c.errors_arcmin), 'point')}"
            )
            low = None
        out.append(
            Figure(
                f"{label}: {'null error' if null else 'error against the table'}",
                value,
                "′",
                text,
                low,
                c.limit_arcmin,
                c.verdict,
                f"the gyrocompass test's ±{c.limit_arcmin:g}′ (VII.A.4–5)",
            )
        )
    return tuple(out)


@register("synchro_null_test")
def synchro_null_test(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """Each pickoff synchro at the table's zero against the gyrocompass test's limits (VII.A.4)."""
    out = compute_synchro_null_test(
        SynchroNullIn.model_validate({f"{c}_arcmin": values[f"null_{c}_arcmin"] for c in _CHANNELS})
    )
    if out.verdict == "pass":
        advice = "Every null within its limit: go on to the linearity test."
    else:
        bad = [_CHANNEL_TEXT[c.channel][0].lower() for c in out.channels if c.verdict == "fail"]
        advice = (
            f"The {and_list(bad)} {'null is' if len(bad) == 1 else 'nulls are'} outside "
            f"{'its limit' if len(bad) == 1 else 'their limits'}. {_REJECT}"
        )
    return StepAnalysis(
        verdict=out.verdict,
        figures=_channel_figures(out.channels, null=True),
        advice=advice,
        results=out.model_dump(),
    )


@register("synchro_linearity_test")
def synchro_linearity_test(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """The pickoffs against the gimbal angles the table's settings give (VII.A.5)."""
    points = []
    for t, a in LINEARITY_POINTS:
        prefix = f"lin_t{_deg(t)}_a{_deg(a)}_"
        points.append(
            {
                "table_tilt_deg": t,
                "table_azimuth_deg": a,
                **{f"{c}_arcmin": values[f"{prefix}{c}_arcmin"] for c in _CHANNELS},
            }
        )
    out = compute_synchro_linearity_test(SynchroLinearityIn.model_validate({"points": points}))
    if out.verdict == "pass":
        advice = "Every pickoff agrees with the table: go on to the gyro drift tests."
    else:
        bad = [_CHANNEL_TEXT[c.channel][0].lower() for c in out.channels if c.verdict == "fail"]
        advice = (
            f"The {and_list(bad)} {'disagrees' if len(bad) == 1 else 'disagree'} with the table "
            f"beyond {'its limit' if len(bad) == 1 else 'their limits'}. {_REJECT}"
        )
    return StepAnalysis(
        verdict=out.verdict,
        figures=_channel_figures(out.channels, null=False),
        advice=advice,
        results=out.model_dump(),
    )


# -- gyro drift test (VII.A.3) ------------------------------------------------------------------


def drift_wander_std_error_deg_per_h(model: str, gyro: str, run_s: float) -> float:
    """The spread of a run's slope about the gyro's long-run drift, from the data sheet's
    short-term drift process (Table II's footnote), °/h: √(slope_average_variance(σ, T, L)).

    Parameters
    ----------
    model : str
        The platform model (its data sheet).
    gyro : {"north", "east", "azimuth"}
        The gyro.
    run_s : float
        The run's length L, s.

    Returns
    -------
    float

    Examples
    --------
    >>> round(drift_wander_std_error_deg_per_h("LN-12", "north", 3600.0), 4)
    0.0171
    """
    spec = PLATFORM_MODELS[model]
    sigma = spec.gyro_short_term_sigma_rad_s[GYRO_AXES.index(gyro)]
    var = slope_average_variance(sigma, spec.short_term_drift_correlation_time_s, run_s)
    return math.sqrt(var) / DEG_PER_H_RAD_S


@register("gyro_drift_test")
def gyro_drift_test(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """One gyro's drift run less the Earth rate its heading lets in, judged at ±2u (VII.A.3),
    by ``/analysis/gyro-drift-test``'s service.

    The step key is ``gyro_drift_<gyro>``; the east gyro is tested slewed 90°. The run's wander
    is the data sheet's for the step's run length (:data:`DRIFT_TEST_RUN_S`); the chart's own
    standard error (about 0.0003 °/h on the bench's recorder) is negligible beside it and is
    not asked for. An inconclusive verdict (the drift within the limit ± 2u) is *marginal*.
    """
    gyro = ctx.step.removeprefix("gyro_drift_")
    model = ctx.platform_model or "LN-12"
    wander = drift_wander_std_error_deg_per_h(model, gyro, DRIFT_TEST_RUN_S)
    out = compute_gyro_drift_test(
        GyroDriftTestIn(
            gyro=gyro,  # type: ignore[arg-type]
            drift_estimate_deg_per_h=values[f"{gyro}_drift_deg_per_h"],
            drift_estimate_std_error_deg_per_h=0.0,
            slewed_deg=90.0 if gyro == "east" else 0.0,
            table_azimuth_deg=0.0,
            azimuth_synchro_start_arcmin=values[f"{gyro}_heading_start_arcmin"],
            azimuth_synchro_end_arcmin=values[f"{gyro}_heading_end_arcmin"],
            table_tilt_deg=0.0,
            drift_wander_std_error_deg_per_h=wander,
            latitude_deg=ctx.latitude_deg,
        )
    )
    verdict: Verdict = {"pass": "pass", "fail": "fail", "inconclusive": "marginal"}[out.verdict]  # type: ignore[assignment]
    k, u, lim = out.coverage_factor, out.drift_std_error_deg_per_h, out.limit_deg_per_h
    figures = (
        Figure(
            f"{gyro.capitalize()} gyro drift, Earth rate removed",
            out.drift_deg_per_h,
            "°/h",
            f"{signed_rate(out.drift_deg_per_h)} ± {k:g} × {rate(u)} ({out.verdict})",
            -lim,
            lim,
            verdict,
            f"±{lim:g} °/h ({out.limit_source}); pass when |drift| + {k:g}u ≤ limit",
        ),
        Figure(
            "Heading against the table",
            out.heading_error_arcmin,
            "′",
            east_of_north(
                out.heading_error_arcmin, what="east" if out.slewed_deg == 90.0 else "north"
            ),
            note=(
                f"lets in {signed_rate(out.earth_rate_deg_per_h)} of Earth rate "
                f"(± {rate(out.earth_rate_uncertainty_deg_per_h)})"
            ),
        ),
        Figure(
            "Measured drift rate",
            out.measured_drift_deg_per_h,
            "°/h",
            signed_rate(out.measured_drift_deg_per_h),
            note=(
                f"the {DRIFT_TEST_RUN_S / 3600.0:g} h run's wander ±{rate(wander)} "
                "(Table II's process, data sheet)"
            ),
        ),
    )
    suggestions: tuple[Suggestion, ...] = ()
    if out.verdict == "pass":
        advice = f"Within ±{lim:g} °/h beyond doubt: go on."
    elif out.verdict == "fail":
        advice = f"Beyond ±{lim:g} °/h beyond doubt. {_REJECT}"
    else:
        face = "within" if abs(out.drift_deg_per_h) <= lim else "beyond"
        advice = (
            f"Not decided at ±{k:g}u ({out.note.rstrip('.')}). At face value the drift is "
            f"{face} ±{lim:g} °/h; the step is marginal."
        )
        if out.run_length_to_resolve_s is not None:
            run = min(out.run_length_to_resolve_s, 14400.0)
            suggestions = (
                Suggestion(
                    "gyro_drift_test",
                    MappingProxyType({"gyro": gyro, "duration_s": round(run, 0)}),
                    f"Record a {run / 3600.0:.1f} h drift run of the {gyro} gyro to decide",
                ),
            )
    return StepAnalysis(
        verdict=verdict,
        figures=figures,
        advice=advice,
        suggestions=suggestions,
        results={**out.model_dump(), "wander_run_s": DRIFT_TEST_RUN_S},
    )
