"""The Analysis pages: one per calculator, a form whose results and plots update live.

Each page posts its form (htmx, debounced) to the same path; the response is the ``result``
block of the same template. The numbers come from :mod:`app.services.analysis`, the same code
as the REST API.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from fastapi import APIRouter, Depends, Request
from fastapi.responses import Response
from pydantic import BaseModel, ValidationError

from app.deps import PageUser, csrf_guard
from app.physics.readout import readout_error_budget
from app.physics.response import compare_rough_alignment
from app.schemas.analysis import (
    AcceptanceIn,
    AlignmentResponseIn,
    ErrorBudgetIn,
    LoopGainsIn,
    PlatformsRequiredIn,
)
from app.schemas.messages import RANGE_ERROR_TYPES, range_text
from app.services import analysis as svc
from app.stats.acceptance import acceptance_probabilities, table_sigma_from_platforms
from app.stats.averaging import confidence_curves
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
    FormField("level_time_constant_s", "Level loop time constant", "s", "Thesis: 10 s."),
    FormField("gyrocompass_time_constant_s", "Gyrocompass time constant", "s", "Thesis: 900 s."),
)
SOURCE_FIELDS = (
    FormField("latitude_deg", "Latitude", "°", "Within ±85°: beyond, sec φ diverges."),
    FormField("accel_bias_north_g", "North accelerometer bias", "g", "Table I: 1e-5 g."),
    FormField("accel_bias_east_g", "East accelerometer bias", "g"),
    FormField("gyro_drift_north_deg_per_h", "North gyro drift", "°/h", "Table II: 0.02 °/h."),
    FormField("gyro_drift_east_deg_per_h", "East gyro drift", "°/h"),
    FormField("gyro_drift_azimuth_deg_per_h", "Azimuth gyro drift", "°/h"),
    FormField("latitude_error_arcmin", "Latitude error", "′", "Known to 1 mile ≈ 1′."),
    FormField("gyro_misalignment_arcsec", "Gyro input-axis misalignment λ", "″", "≈ 10″."),
    FormField("initial_azimuth_error_deg", "Rough alignment error ψ₀", "°"),
)


def _plot(
    plot_id: str,
    title: str,
    x_label: str,
    y_label: str,
    x: list[float],
    series: list[dict[str, Any]],
    *,
    log_x: bool = False,
) -> dict[str, Any]:
    """A plot spec that static/js/app.js draws with uPlot."""
    return {
        "id": plot_id,
        "title": title,
        "x_label": x_label,
        "y_label": y_label,
        "x": x,
        "series": series,
        "log_x": log_x,
    }


def _finite(values: Any) -> list[float | None]:
    return [float(v) if math.isfinite(float(v)) else None for v in values]


# --- builders: validated input → template context --------------------------------------


def _build_loop_gains(params: LoopGainsIn) -> dict[str, Any]:
    out = svc.compute_loop_gains(params)
    w0 = out.schuler_frequency_rad_s
    omega = out.earth.earth_rate_rad_s
    poly = [1.0, out.k_be, w0**2 * out.k_re, w0**2 * out.k_re * out.k_n * omega]
    roots = np.roots(poly)
    return {
        "out": out,
        "roots": [complex(r) for r in roots],
        "alpha": 1 / out.gyrocompass_time_constant_s,
    }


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


def _budget_rows(terms: dict[str, float], unit: str) -> list[dict[str, Any]]:
    total = sum(v * v for v in terms.values())
    rows: list[dict[str, Any]] = [
        {
            "term": _term_label(name),
            "value": value,
            "unit": unit,
            "share": (value * value / total) if total > 0 else 0.0,
        }
        for name, value in terms.items()
    ]
    rows.sort(key=lambda r: abs(r["value"]), reverse=True)
    return rows


def _build_error_budget(params: ErrorBudgetIn) -> dict[str, Any]:
    budget = svc.error_budget_for(params)
    out = svc.budget_out(budget)
    axes = [
        (
            "North/south level θ_N",
            "5.18–5.24",
            out.level_north_south.terms_arcsec,
            out.level_north_south.rss_arcsec,
            "″",
        ),
        (
            "East/west level θ_E",
            "5.35–5.44",
            out.level_east_west.terms_arcsec,
            out.level_east_west.rss_arcsec,
            "″",
        ),
        ("Azimuth ψ", "5.55–5.64", out.azimuth.terms_arcmin, out.azimuth.rss_arcmin, "′"),
    ]
    tables = [
        {"title": t, "eqs": eqs, "rows": _budget_rows(terms, unit), "rss": rss, "unit": unit}
        for t, eqs, terms, rss, unit in axes
    ]
    readout = {
        device: readout_error_budget(budget, device)
        for device in ("synchro_bridge", "angle_indicator")
    }
    return {"out": out, "tables": tables, "readout": readout}


def _build_alignment(params: AlignmentResponseIn) -> dict[str, Any]:
    out = svc.compute_alignment_response(params)
    t_min = [t / 60.0 for t in out.time_s]
    ss = out.steady_state
    steady = {
        "ns": sum(ss.level_north_south.terms_arcsec.values()),
        "ew": sum(ss.level_east_west.terms_arcsec.values()),
        "az": sum(ss.azimuth.terms_arcmin.values()),
    }
    n = len(t_min)

    def series(label: str, values: list[float], level: float) -> list[dict[str, Any]]:
        return [
            {"label": label, "values": values, "color": "#1f5f99"},
            {"label": "steady state", "values": [level] * n, "color": "#b3261e", "dash": True},
        ]

    plots = [
        _plot(
            "ns",
            "North/south level θ_N",
            "time (min)",
            "arcsec",
            t_min,
            series("θ_N", out.level_north_south_arcsec, steady["ns"]),
        ),
        _plot(
            "ew",
            "East/west level θ_E",
            "time (min)",
            "arcsec",
            t_min,
            series("θ_E", out.level_east_west_arcsec, steady["ew"]),
        ),
        _plot(
            "az",
            "Azimuth ψ",
            "time (min)",
            "arcmin",
            t_min,
            series("ψ", out.azimuth_arcmin, steady["az"]),
        ),
    ]
    final = {
        "ns": out.level_north_south_arcsec[-1],
        "ew": out.level_east_west_arcsec[-1],
        "az": out.azimuth_arcmin[-1],
    }
    return {"out": out, "plots": plots, "steady": steady, "final": final, "samples": n}


def _build_small_angle(params: AlignmentResponseIn) -> dict[str, Any]:
    gains = svc.gains_for(params)
    sources = svc.sources_for(params, params.initial_tilt_arcmin)
    psi_list = (1.0, 5.0, 10.0, 20.0)
    rows = compare_rough_alignment(
        params.latitude_deg, sources, gains, psi_list, params.duration_s, 30.0
    )
    return {"rows": rows, "psi_list": psi_list, "duration_min": params.duration_s / 60}


PLATFORM_COUNTS = [1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64]


def _build_acceptance(params: AcceptanceIn) -> dict[str, Any]:
    out = svc.compute_acceptance(params)
    given_good, given_bad = [], []
    for n in PLATFORM_COUNTS:
        r = acceptance_probabilities(
            params.platform_sigma_arcmin,
            params.acceptance_limit_arcmin,
            table_sigma_from_platforms(params.platform_sigma_arcmin, n),
            params.guardband_arcmin,
        )
        given_good.append(r.p_accept_given_good)
        given_bad.append(r.p_accept_given_bad)
    plot = _plot(
        "risk",
        f"Acceptance vs platforms averaged (a = {params.acceptance_limit_arcmin:g}′)",
        "platforms averaged n",
        "probability",
        [float(n) for n in PLATFORM_COUNTS],
        [
            {
                "label": "P(A|G) accept a good platform",
                "values": _finite(given_good),
                "color": "#1d7a3e",
            },
            {
                "label": "P(A|Ḡ) accept a bad platform",
                "values": _finite(given_bad),
                "color": "#b3261e",
            },
        ],
        log_x=True,
    )
    return {"out": out, "plot": plot}


def _build_platforms(params: PlatformsRequiredIn) -> dict[str, Any]:
    out = svc.compute_platforms_required(params)
    ns = np.arange(1, 65)
    levels = sorted({0.90, 0.95, 0.99, round(params.confidence, 6)})
    curves = confidence_curves(params.platform_sigma_arcmin, ns, tuple(levels))
    colors = ["#1f5f99", "#1d7a3e", "#8a5a00", "#6b3fa0", "#444"]
    series: list[dict[str, Any]] = [
        {"label": f"γ = {g:g}", "values": _finite(row), "color": colors[i % len(colors)]}
        for i, (g, row) in enumerate(
            zip(curves.confidences, curves.half_interval_arcmin, strict=True)
        )
    ]
    series.append(
        {
            "label": f"k = {params.half_interval_arcmin:g}′",
            "values": [params.half_interval_arcmin] * len(ns),
            "color": "#b3261e",
            "dash": True,
        }
    )
    plot = _plot(
        "ci",
        f"Half-interval of the mean vs n (σ = {params.platform_sigma_arcmin:g}′; Figures 19–20)",
        "platforms averaged n",
        "half-interval k (arcmin)",
        [float(n) for n in ns],
        series,
        log_x=True,
    )
    return {"out": out, "plot": plot}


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
            {"latitude_deg": 40.0},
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
            {"latitude_deg": 40.0, "duration_s": 14400.0, "sample_interval_s": 20.0},
        ),
        Calculator(
            "small-angle",
            "Small-angle limits",
            "Linear against nonlinear gyrocompassing from rough alignments of 1°, 5°, 10° and "
            "20°: where the thesis's small-angle analysis stops holding.",
            'Thesis IV ("roughly aligned to within a few degrees"), 5.1–5.10.',
            AlignmentResponseIn,
            (
                FormField("latitude_deg", "Latitude", "°", "Within ±85°."),
                FormField(
                    "initial_tilt_arcmin",
                    "Initial tilt",
                    "′",
                    "0 isolates the effect of ψ₀; a tilt adds its own nonlinear coupling.",
                ),
                FormField("duration_s", "Duration", "s", "At most 6 h for the nonlinear model."),
                *TAU_FIELDS,
                EARTH_FIELD,
            ),
            _build_small_angle,
            {
                "latitude_deg": 40.0,
                "initial_tilt_arcmin": 0.0,
                "duration_s": 10800.0,
                "sample_interval_s": 30.0,
                "model": "nonlinear",
            },
        ),
        Calculator(
            "acceptance",
            "Acceptance risks",
            "Chance that the gyrocompass test accepts a good or a bad platform on a table "
            "aligned by averaging n platforms; guardbands for a target false-accept risk.",
            "Thesis VII.B, eqs 7.1–7.12, Tables III–V (computed exactly, not by the sum 7.12).",
            AcceptanceIn,
            (
                FormField("platform_sigma_arcmin", "Platform σₓ", "′", "Thesis 6.4: 8.5′."),
                FormField(
                    "acceptance_limit_arcmin", "Acceptance limit a", "′", "2σ: 17′; 1σ: 8.5′."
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
            {"platforms_averaged": 4},
        ),
        Calculator(
            "platforms-required",
            "Platforms required",
            "How many platforms to average for the table's mean alignment to lie within ±k "
            "with confidence γ, and the half-interval against n.",
            "Thesis VI.D, eqs 6.5–6.6, Figures 19–20.",
            PlatformsRequiredIn,
            (
                FormField("platform_sigma_arcmin", "Platform σ", "′", "Azimuth 8.5′, level 6′."),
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
    from fastapi import HTTPException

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
    context = _evaluate(calc, values)
    return render(
        request,
        f"analysis/{calc.slug}.html",
        {
            "title": calc.title,
            "calc": calc,
            "values": values,
            **context,
            "plot_json": _plot_json(context),
        },
    )


@router.post("/{slug}")
async def calculator_result(request: Request, slug: str, user: PageUser) -> Response:
    calc = _calculator(slug)
    form = await request.form()
    values = _defaults(calc)
    for key in values:
        raw = form.get(key)
        if isinstance(raw, str):
            values[key] = raw[:100]
    from starlette.concurrency import run_in_threadpool

    context = await run_in_threadpool(_evaluate, calc, values)
    status = 200 if context["result"] is not None else 422
    return render(
        request,
        f"analysis/{calc.slug}.html",
        {
            "title": calc.title,
            "calc": calc,
            "values": values,
            **context,
            "plot_json": _plot_json(context),
        },
        status_code=status,
        hx_block="result",
    )


def _plot_json(context: dict[str, Any]) -> dict[str, str]:
    result = context.get("result") or {}
    plots = list(result.get("plots", []))
    if "plot" in result:
        plots.append(result["plot"])
    return {p["id"]: json.dumps(p, allow_nan=False) for p in plots}
