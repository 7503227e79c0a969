"""The Analysis pages: one per calculator, a form whose results and plots update live.

Each page posts its form (htmx, debounced) to the same path; the response is the ``result``
block of the same template. A page computes nothing of its own: each calculator calls the
service functions behind the REST endpoints (:mod:`app.services.analysis`) and renders what
they return, keyed by endpoint name. Every number shown carries ``data-value="endpoint:path"``
(the field of that endpoint's response it shows) and every plotted series names its
``source``, so ``tests/web/test_analysis_pages.py`` can compare the page with the API.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from fastapi import APIRouter, Depends, HTTPException, Request
from fastapi.responses import Response
from pydantic import BaseModel, ValidationError
from starlette.concurrency import run_in_threadpool

from app.deps import PageUser, csrf_guard
from app.physics import defaults
from app.physics.defaults import MAX_LATITUDE_DEG
from app.physics.thesis import THESIS_LATITUDE_DEG
from app.schemas.analysis import (
    AcceptanceCurveIn,
    AcceptanceIn,
    AlignmentResponseIn,
    ErrorBudgetIn,
    LoopGainsIn,
    PlatformsRequiredCurveIn,
    PlatformsRequiredIn,
    ReadoutCombinationIn,
    SmallAngleIn,
)
from app.schemas.messages import RANGE_ERROR_TYPES, range_text
from app.services import analysis as svc
from app.sim import READOUT_LABELS
from app.web.templating import render

router = APIRouter(prefix="/analysis", include_in_schema=False, dependencies=[Depends(csrf_guard)])


@dataclass(frozen=True)
class FormField:
    name: str
    label: str
    unit: str = ""
    help: str = ""
    choices: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class Calculator:
    """One Analysis page: its form (``schema``, ``fields``) and ``build``, which calls the
    services and returns their responses keyed by the endpoint name under /api/v1/analysis."""

    slug: str
    title: str
    summary: str
    thesis: str
    schema: type[BaseModel]
    fields: tuple[FormField, ...]
    build: Callable[[Any], dict[str, Any]]
    defaults: dict[str, Any] = field(default_factory=dict)


EARTH_FIELD = FormField(
    "earth_preset",
    "Earth model",
    help="wgs84: today's constants; bott1971: the thesis's (ω₀ = 1.204e-3 rad/s as printed).",
    choices=(("wgs84", "WGS-84"), ("bott1971", "Bott 1971")),
)
TAU_FIELDS = (
    FormField(
        "level_time_constant_s",
        "Level loop time constant",
        "s",
        f"Thesis: {defaults.LEVEL_TIME_CONSTANT_S:g} s.",
    ),
    FormField(
        "gyrocompass_time_constant_s",
        "Gyrocompass time constant",
        "s",
        f"Thesis: {defaults.GYROCOMPASS_TIME_CONSTANT_S:g} s.",
    ),
)
LATITUDE_FIELD = FormField(
    "latitude_deg",
    "Latitude",
    "°",
    f"Within ±{MAX_LATITUDE_DEG:g}°: beyond, sec φ diverges.",
)
SOURCE_FIELDS = (
    LATITUDE_FIELD,
    FormField(
        "accel_bias_north_g",
        "North accelerometer bias",
        "g",
        f"Table I: {defaults.ACCEL_BIAS_G:g} g.",
    ),
    FormField("accel_bias_east_g", "East accelerometer bias", "g"),
    FormField(
        "gyro_drift_north_deg_per_h",
        "North gyro drift",
        "°/h",
        f"Table II: {defaults.GYRO_DRIFT_DEG_PER_H:g} °/h.",
    ),
    FormField("gyro_drift_east_deg_per_h", "East gyro drift", "°/h"),
    FormField("gyro_drift_azimuth_deg_per_h", "Azimuth gyro drift", "°/h"),
    FormField("latitude_error_arcmin", "Latitude error", "′", "Known to 1 mile ≈ 1′."),
    FormField(
        "gyro_misalignment_arcsec",
        "Gyro input-axis misalignment λ",
        "″",
        f"≈ {defaults.GYRO_MISALIGNMENT_ARCSEC:g}″.",
    ),
    FormField("initial_azimuth_error_deg", "Rough alignment error ψ₀", "°"),
)

COLORS = ("#1f5f99", "#1d7a3e", "#8a5a00", "#6b3fa0", "#444")
LIMIT_COLOR = "#b3261e"


def _plot(
    plot_id: str,
    title: str,
    x_label: str,
    y_label: str,
    x: list[float],
    x_source: str,
    series: list[dict[str, Any]],
    *,
    log_x: bool = False,
) -> dict[str, Any]:
    """A plot spec that static/js/app.js draws with uPlot. ``x_source`` and each series'
    ``source`` name the response field plotted (``"endpoint:path"``; a series with
    ``"repeat": True`` draws one value as a horizontal line)."""
    return {
        "id": plot_id,
        "title": title,
        "x_label": x_label,
        "y_label": y_label,
        "x": x,
        "x_source": x_source,
        "series": series,
        "log_x": log_x,
    }


def _series(label: str, values: list[float], source: str, color: str) -> dict[str, Any]:
    return {"label": label, "values": values, "source": source, "color": color}


def _level_line(label: str, value: float, count: int, source: str) -> dict[str, Any]:
    return {
        "label": label,
        "values": [value] * count,
        "source": source,
        "repeat": True,
        "color": LIMIT_COLOR,
        "dash": True,
    }


# --- builders: validated input → the services' responses, keyed by endpoint ----------------


def _build_loop_gains(params: LoopGainsIn) -> dict[str, Any]:
    return {"loop-gains": svc.compute_loop_gains(params)}


TERM_LABELS = {
    "accel_bias": "Accelerometer bias",
    "gyro_drift": "North gyro drift",
    "east_gyro_drift": "East gyro drift",
    "azimuth_gyro_drift": "Azimuth gyro drift",
    "latitude_error": "Latitude error",
    "initial_azimuth": "Rough alignment ψ₀ (ψ₀² coupling)",
    "initial_tilt": "Initial tilt",
}


def _term_label(key: str) -> str:
    if key in TERM_LABELS:
        return TERM_LABELS[key]
    match = re.fullmatch(r"interaxis_coupling_(north|east|azimuth)_gyro_lambda_([aen])", key)
    if match:
        return f"λ_{match.group(2)} coupling, {match.group(1)} gyro"
    return key.replace("_", " ")


BUDGET_AXES = (
    # (response key, title, equations, terms key, rss key, unit)
    ("level_north_south", "North/south level θ_N", "5.18–5.24", "terms_arcsec", "rss_arcsec", "″"),
    ("level_east_west", "East/west level θ_E", "5.35–5.44", "terms_arcsec", "rss_arcsec", "″"),
    ("azimuth", "Azimuth ψ", "5.55–5.64", "terms_arcmin", "rss_arcmin", "′"),
)


def _budget_tables(out: Any) -> list[dict[str, Any]]:
    """Presentation only: each axis's terms with their labels, largest first."""
    tables = []
    for axis, title, eqs, terms_key, rss_key, unit in BUDGET_AXES:
        budget = getattr(out, axis)
        terms: dict[str, float] = getattr(budget, terms_key)
        keys = sorted(terms, key=lambda k: abs(terms[k]), reverse=True)
        tables.append(
            {
                "axis": axis,
                "title": title,
                "eqs": eqs,
                "terms_key": terms_key,
                "rss_key": rss_key,
                "rss": getattr(budget, rss_key),
                "unit": unit,
                "rows": [
                    {
                        "key": k,
                        "term": _term_label(k),
                        "value": terms[k],
                        "share": budget.variance_percent[k],
                    }
                    for k in keys
                ],
            }
        )
    return tables


def _build_error_budget(params: ErrorBudgetIn) -> dict[str, Any]:
    out = svc.compute_error_budget(params)
    readout = svc.compute_readout_combination(
        ReadoutCombinationIn.model_validate(params.model_dump(), strict=False)
    )
    return {
        "error-budget": out,
        "readout-combination": readout,
        "tables": _budget_tables(out),
        "readout_labels": READOUT_LABELS,
    }


def _build_alignment(params: AlignmentResponseIn) -> dict[str, Any]:
    out = svc.compute_alignment_response(params)
    ss = out.steady_state
    n = out.samples
    axes = (
        ("ns", "North/south level θ_N", "arcsec", "θ_N", "level_north_south_arcsec",
         ss.level_north_south.steady_state_arcsec,
         "steady_state.level_north_south.steady_state_arcsec"),
        ("ew", "East/west level θ_E", "arcsec", "θ_E", "level_east_west_arcsec",
         ss.level_east_west.steady_state_arcsec,
         "steady_state.level_east_west.steady_state_arcsec"),
        ("az", "Azimuth ψ", "arcmin", "ψ", "azimuth_arcmin",
         ss.azimuth.steady_state_arcmin, "steady_state.azimuth.steady_state_arcmin"),
    )  # fmt: skip
    plots = [
        _plot(
            pid,
            title,
            "time (s)",
            unit,
            out.time_s,
            "alignment-response:time_s",
            [
                _series(label, getattr(out, key), f"alignment-response:{key}", COLORS[0]),
                _level_line("steady state", level, n, f"alignment-response:{level_path}"),
            ],
        )
        for pid, title, unit, label, key, level, level_path in axes
    ]
    return {"alignment-response": out, "plots": plots}


def _build_small_angle(params: SmallAngleIn) -> dict[str, Any]:
    return {"small-angle": svc.compute_small_angle(params)}


def _build_acceptance(params: AcceptanceIn) -> dict[str, Any]:
    out = svc.compute_acceptance(params)
    curve = svc.compute_acceptance_curve(
        AcceptanceCurveIn(
            platform_sigma_arcmin=params.platform_sigma_arcmin,
            acceptance_limit_arcmin=params.acceptance_limit_arcmin,
            guardband_arcmin=params.guardband_arcmin,
        )
    )
    plot = _plot(
        "risk",
        f"Acceptance vs platforms averaged (a = {params.acceptance_limit_arcmin:g}′)",
        "platforms averaged n",
        "probability",
        [float(n) for n in curve.platforms_averaged],
        "acceptance-curve:platforms_averaged",
        [
            _series(
                "P(A|G) accept a good platform",
                curve.p_accept_given_good,
                "acceptance-curve:p_accept_given_good",
                "#1d7a3e",
            ),
            _series(
                "P(A|Ḡ) accept a bad platform",
                curve.p_accept_given_bad,
                "acceptance-curve:p_accept_given_bad",
                LIMIT_COLOR,
            ),
        ],
        log_x=True,
    )
    return {"acceptance": out, "acceptance-curve": curve, "plot": plot}


#: Confidence levels always drawn on the platforms-required plot, with the one asked for.
CURVE_CONFIDENCES = (0.90, 0.95, 0.99)


def _build_platforms(params: PlatformsRequiredIn) -> dict[str, Any]:
    out = svc.compute_platforms_required(params)
    curve = svc.compute_platforms_required_curve(
        PlatformsRequiredCurveIn(
            platform_sigma_arcmin=params.platform_sigma_arcmin,
            confidences=sorted({*CURVE_CONFIDENCES, params.confidence}),
        )
    )
    series = [
        _series(
            f"γ = {c.confidence:g}",
            c.half_interval_arcmin,
            f"platforms-required-curve:curves.{i}.half_interval_arcmin",
            COLORS[i % len(COLORS)],
        )
        for i, c in enumerate(curve.curves)
    ]
    series.append(
        _level_line(
            f"k = {params.half_interval_arcmin:g}′",
            params.half_interval_arcmin,
            len(curve.platforms),
            "input:half_interval_arcmin",
        )
    )
    plot = _plot(
        "ci",
        f"Half-interval of the mean vs n (σ = {params.platform_sigma_arcmin:g}′; Figures 19–20)",
        "platforms averaged n",
        "half-interval k (arcmin)",
        [float(n) for n in curve.platforms],
        "platforms-required-curve:platforms",
        series,
        log_x=True,
    )
    return {"platforms-required": out, "platforms-required-curve": curve, "plot": plot}


CALCULATORS: dict[str, Calculator] = {
    c.slug: c
    for c in (
        Calculator(
            "loop-gains",
            "Loop gains",
            "Gains of the critically damped level loops and the three-equal-root gyrocompass "
            "loop from their time constants.",
            "Thesis V.D, eqs 5.65–5.70; loops of Figs 10–11 (4.4–4.6).",
            LoopGainsIn,
            (*TAU_FIELDS, EARTH_FIELD),
            _build_loop_gains,
        ),
        Calculator(
            "error-budget",
            "Error budget",
            "Steady-state level and azimuth error of a self-aligned platform, term by term, "
            "sorted by size, and what a table aligned to it inherits through the readout.",
            "Thesis V.B–D, eqs 5.18–5.24, 5.35–5.44, 5.55–5.64, 5.89–5.91; VI.C 6.3–6.4.",
            ErrorBudgetIn,
            (*SOURCE_FIELDS, *TAU_FIELDS, EARTH_FIELD),
            _build_error_budget,
            {"latitude_deg": THESIS_LATITUDE_DEG},
        ),
        Calculator(
            "alignment-response",
            "Alignment response",
            "How level and azimuth settle during self-alignment from a rough start, with the "
            "steady state each approaches.",
            "Thesis IV (4.3–4.6) and V (Figs 12–13): the loops as state-space models.",
            AlignmentResponseIn,
            (
                *SOURCE_FIELDS,
                FormField("initial_tilt_arcmin", "Initial tilt", "′"),
                FormField("duration_s", "Duration", "s"),
                FormField("sample_interval_s", "Sample interval", "s"),
                FormField(
                    "model",
                    "Model",
                    help="linear: the thesis's small-angle loops; nonlinear: finite angles.",
                    choices=(("linear", "Linear (small angle)"), ("nonlinear", "Nonlinear")),
                ),
                *TAU_FIELDS,
                EARTH_FIELD,
            ),
            _build_alignment,
            {"latitude_deg": THESIS_LATITUDE_DEG, "duration_s": 14400.0, "sample_interval_s": 20.0},
        ),
        Calculator(
            "small-angle",
            "Small-angle limits",
            "Linear against nonlinear gyrocompassing from rough alignments of 1°, 5°, 10° and "
            "20°: where the thesis's small-angle analysis stops holding.",
            'Thesis IV ("roughly aligned to within a few degrees"), 5.1–5.10.',
            SmallAngleIn,
            (
                LATITUDE_FIELD,
                FormField(
                    "initial_tilt_arcmin",
                    "Initial tilt",
                    "′",
                    "0 isolates the effect of ψ₀; a tilt adds its own nonlinear coupling.",
                ),
                FormField("duration_s", "Duration", "s", "At most 6 h (the nonlinear model)."),
                *TAU_FIELDS,
                EARTH_FIELD,
            ),
            _build_small_angle,
            {"latitude_deg": THESIS_LATITUDE_DEG},
        ),
        Calculator(
            "acceptance",
            "Acceptance risks",
            "Chance that the gyrocompass test accepts a good or a bad platform on a table "
            "aligned by averaging n platforms; guardbands for a target false-accept risk.",
            "Thesis VII.B, eqs 7.1–7.12, Tables III–V (computed exactly, not by the sum 7.12).",
            AcceptanceIn,
            (
                FormField(
                    "platform_sigma_arcmin",
                    "Platform σₓ",
                    "′",
                    f"Thesis 6.4: {defaults.PLATFORM_SIGMA_ARCMIN:g}′.",
                ),
                FormField(
                    "acceptance_limit_arcmin",
                    "Acceptance limit a",
                    "′",
                    f"2σ: {defaults.ACCEPTANCE_LIMIT_ARCMIN:g}′; "
                    f"1σ: {defaults.PLATFORM_SIGMA_ARCMIN:g}′.",
                ),
                FormField("platforms_averaged", "Platforms averaged n", "", "σᵧ = σₓ/√n."),
                FormField("guardband_arcmin", "Guardband g", "′", "Accept when |z| ≤ a − g."),
                FormField("target_false_accept", "Target false-accept risk", "", "e.g. 0.01"),
                FormField(
                    "table_offset_arcmin",
                    "This table's estimated offset",
                    "′",
                    "From its logbook; adds the risks given that estimate.",
                ),
            ),
            _build_acceptance,
            {"platforms_averaged": defaults.PLATFORMS_AVERAGED},
        ),
        Calculator(
            "platforms-required",
            "Platforms required",
            "How many platforms to average for the table's mean alignment to lie within ±k "
            "with confidence γ, and the half-interval against n.",
            "Thesis VI.D, eqs 6.5–6.6, Figures 19–20.",
            PlatformsRequiredIn,
            (
                FormField(
                    "platform_sigma_arcmin",
                    "Platform σ",
                    "′",
                    f"Azimuth {defaults.PLATFORM_SIGMA_ARCMIN:g}′, "
                    f"level {defaults.LEVEL_SIGMA_ARCMIN:g}′.",
                ),
                FormField("half_interval_arcmin", "Half-interval k", "′"),
                FormField("confidence", "Confidence γ", "", "Two-sided, 0 < γ < 1."),
            ),
            _build_platforms,
        ),
    )
}


def _form_to_payload(calc: Calculator, form: dict[str, str]) -> dict[str, Any]:
    payload: dict[str, Any] = {}
    names = {f.name for f in calc.fields}
    for key, raw in form.items():
        if key not in names:
            continue
        if not raw.strip():
            if key in calc.defaults:
                payload[key] = calc.defaults[key]
            continue
        if key == "earth_preset":
            payload["earth"] = {"preset": raw}
        else:
            payload[key] = raw.strip()
    for key, value in calc.defaults.items():
        if key not in names:
            payload.setdefault(key, value)
    return payload


def _field_errors(calc: Calculator, exc: ValidationError) -> tuple[dict[str, str], list[str]]:
    errors: dict[str, str] = {}
    general: list[str] = []
    for err in exc.errors():
        loc = [str(p) for p in err["loc"]]
        name = "earth_preset" if loc[:1] == ["earth"] else (loc[0] if loc else "")
        message = err["msg"].removeprefix("Value error, ")
        if err["type"] in RANGE_ERROR_TYPES:
            message += range_text(calc.schema, loc)
        elif err["type"] in {"float_parsing", "int_parsing", "float_type", "int_type"}:
            message = "Enter a number" + (range_text(calc.schema, loc) or ".")
        if not name and ":" in message:
            # A cross-field check names its field first ("guardband_arcmin: must be ...").
            head, _, rest = message.partition(":")
            if head in {f.name for f in calc.fields}:
                name, message = head, rest.strip()
        if name:
            errors[name] = message
        else:
            general.append(message)
    return errors, general


def _defaults(calc: Calculator) -> dict[str, str]:
    values: dict[str, str] = {}
    model = calc.schema
    for f in calc.fields:
        if f.name == "earth_preset":
            values[f.name] = "wgs84"
            continue
        if f.name in calc.defaults:
            values[f.name] = (
                f"{calc.defaults[f.name]:g}"
                if isinstance(calc.defaults[f.name], float)
                else str(calc.defaults[f.name])
            )
            continue
        info = model.model_fields.get(f.name)
        default = info.default if info is not None else None
        if isinstance(default, float):
            values[f.name] = f"{default:g}"
        elif default is not None and not callable(default):
            values[f.name] = str(default)
        else:
            values[f.name] = ""
    return values


def _evaluate(calc: Calculator, values: dict[str, str]) -> dict[str, Any]:
    payload = _form_to_payload(calc, values)
    try:
        params = calc.schema.model_validate(payload, strict=False)
        result = calc.build(params)
    except ValidationError as exc:
        errors, general = _field_errors(calc, exc)
        return {"errors": errors, "general_errors": general, "result": None}
    except (ValueError, ArithmeticError) as exc:
        return {"errors": {}, "general_errors": [str(exc)], "result": None}
    return {"errors": {}, "general_errors": [], "result": result}


@router.get("")
def analysis_index(request: Request, user: PageUser) -> Response:
    return render(
        request,
        "analysis/index.html",
        {"title": "Analysis", "calculators": list(CALCULATORS.values())},
    )


def _calculator(slug: str) -> Calculator:
    calc = CALCULATORS.get(slug)
    if calc is None:
        raise HTTPException(status_code=404, detail=f"No calculator named {slug!r}.")
    return calc


@router.get("/{slug}")
def calculator_page(request: Request, slug: str, user: PageUser) -> Response:
    calc = _calculator(slug)
    values = _defaults(calc)
    for key in values:
        if key in request.query_params:
            values[key] = request.query_params[key]
    return _render_calculator(request, calc, values)


@router.post("/{slug}")
async def calculator_result(request: Request, slug: str, user: PageUser) -> Response:
    calc = _calculator(slug)
    form = await request.form()
    values = _defaults(calc)
    for key in values:
        raw = form.get(key)
        if isinstance(raw, str):
            values[key] = raw[:100]

    # The computation and the render (a long time response is megabytes of plot data) run in
    # a worker thread, never on the event loop.
    return await run_in_threadpool(_render_calculator, request, calc, values, hx_block="result")


def _render_calculator(
    request: Request, calc: Calculator, values: dict[str, str], *, hx_block: str | None = None
) -> Response:
    """Compute ``calc`` from the form ``values`` and render its page, or for the form's post
    its ``hx_block`` (422 with the errors when the input is invalid)."""
    context = _evaluate(calc, values)
    return render(
        request,
        f"analysis/{calc.slug}.html",
        {
            "title": calc.title,
            "calc": calc,
            "values": values,
            **context,
            "plots": _plots(context),
        },
        status_code=422 if hx_block is not None and context["result"] is None else 200,
        hx_block=hx_block,
    )


def _plots(context: dict[str, Any]) -> dict[str, dict[str, Any]]:
    result = context.get("result") or {}
    plots = list(result.get("plots", []))
    if "plot" in result:
        plots.append(result["plot"])
    return {p["id"]: p for p in plots}
