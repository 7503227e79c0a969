"""The logbook's pages (thesis VIII): the browser at /logbook, a bench's logbook (running
average, control chart, histogram, recommendation, realignment form), a record with its
history, and a platform's history by serial.

Every number shown comes from :mod:`app.services.logbook`, the same functions the API serves
(``/api/v1/benches/{id}/running-average``, ``…/logbook-charts``, the listings); these routes
parse, call, and render.
"""

from __future__ import annotations

import math
import re
from datetime import UTC, date, datetime, timedelta
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Form, Path, Query, Request
from fastapi.responses import RedirectResponse, Response

from app.csvout import csv_stream
from app.db.logbook import ResultFilters
from app.db.models import Role, User
from app.deps import BenchIdPath, PageUser, ResultIdPath, SessionDep, csrf_guard
from app.schemas.logbook import (
    MAX_ID,
    ExclusionCreate,
    GyrocompassCorrectionCreate,
    GyrocompassResultCreate,
    GyrocompassResultPublic,
    RealignmentCreate,
    RunningAverageParams,
)
from app.services import benches as bench_service
from app.services import logbook as svc
from app.services import runs as runs_service
from app.services.errors import Conflict, DomainError, Invalid
from app.web.templating import render, templates

router = APIRouter(include_in_schema=False, dependencies=[Depends(csrf_guard)])

PAGE_SIZE = 50
BenchId = BenchIdPath
ResultId = ResultIdPath
_NO_CONTROL = r"^[^\x00-\x1f\x7f]*$"


# --- angle formatting: every angle with its sign and its sense ------------------------------


def _num(value: float, digits: int = 2) -> str:
    return f"{value:+.{digits}f}".replace("-", "−")


def _sensed(value: float | None, digits: int, zero: str, positive: str, negative: str) -> str:
    """A signed angle with its sense in words, the zero named (``—`` for no value)."""
    if value is None or not math.isfinite(value):
        return "—"
    if round(value, digits) == 0:
        return f"{abs(value):.{digits}f}′ ({zero})"
    return f"{_num(value, digits)}′ {positive if value > 0 else negative}"


def format_azimuth(value: float | None, digits: int = 2) -> str:
    """``+0.53′ east of north`` / ``−0.53′ west of north`` (the table against the platform)."""
    return _sensed(value, digits, "on north", "east of north", "west of north")


def format_level_ns(value: float | None) -> str:
    """North–south level: ``+1.20′ east side down``."""
    return _sensed(value, 2, "level", "east side down", "east side up")


def format_level_ew(value: float | None) -> str:
    """East–west level: ``+1.20′ north side up``."""
    return _sensed(value, 2, "level", "north side up", "north side down")


def format_half_width(value: float | None) -> str:
    """A half width, a magnitude: ``±2.41′``."""
    return "—" if value is None else f"±{value:.2f}′"


def format_signed_arcmin(value: float | None) -> str:
    """``+4.2′`` / ``−4.2′`` with a true minus (a bin edge; the heading states the sense)."""
    return "—" if value is None else f"{_num(value, 1)}′"


def format_probability(value: float | None) -> str:
    return "—" if value is None else f"{100 * value:.2f} %"


templates.env.filters.update(
    azimuth=format_azimuth,
    level_ns=format_level_ns,
    level_ew=format_level_ew,
    half_width=format_half_width,
    probability=format_probability,
    signed_arcmin=format_signed_arcmin,
)


# --- the browser ----------------------------------------------------------------------------


def _parse_filters(
    bench_id: str, serial: str, verdict: str, date_from: str, date_to: str
) -> tuple[ResultFilters, dict[str, str]]:
    errors: dict[str, str] = {}
    bench: int | None = None
    if bench_id.strip():
        try:
            bench = int(bench_id)
        except ValueError:
            errors["bench_id"] = "Choose a bench from the list."
        else:
            if not 1 <= bench <= MAX_ID:
                errors["bench_id"] = "Choose a bench from the list."
                bench = None
    accepted = {"accepted": True, "rejected": False}.get(verdict)
    if verdict and verdict not in ("accepted", "rejected"):
        errors["verdict"] = "Choose accepted, rejected or any."

    def day(raw: str, field: str, *, end_of_day: bool) -> datetime | None:
        """An ISO date (``YYYY-MM-DD``, UTC; the end of that day for ``date_to``) or an ISO
        date and time (``2026-12-15T08:30``, UTC unless it gives its offset)."""
        text = raw.strip()
        if not text:
            return None
        try:
            if len(text) <= 10:
                d = date.fromisoformat(text)
                at = datetime(d.year, d.month, d.day, tzinfo=UTC)
                return at + timedelta(days=1, microseconds=-1) if end_of_day else at
            at = datetime.fromisoformat(text.replace("Z", "+00:00"))
        except ValueError:
            errors[field] = (
                f"Enter a date as YYYY-MM-DD (an ISO date, e.g. 2026-12-15), not {text!r}."
            )
            return None
        return at.replace(tzinfo=UTC) if at.tzinfo is None else at.astimezone(UTC)

    start = day(date_from, "date_from", end_of_day=False)
    end = day(date_to, "date_to", end_of_day=True)
    filters = ResultFilters(
        bench_id=bench,
        serial=serial.strip() or None,
        accepted=accepted,
        recorded_from=start,
        recorded_to=end,
        newest_first=True,
    )
    return filters, errors


@router.get("/logbook")
def logbook_browser(
    request: Request,
    user: PageUser,
    session: SessionDep,
    bench_id: Annotated[str, Query(max_length=10)] = "",
    serial: Annotated[str, Query(max_length=64, pattern=_NO_CONTROL)] = "",
    verdict: Annotated[str, Query(max_length=20)] = "",
    date_from: Annotated[str, Query(max_length=20)] = "",
    date_to: Annotated[str, Query(max_length=20)] = "",
    cursor: Annotated[str, Query(max_length=200)] = "",
) -> Response:
    filters, errors = _parse_filters(bench_id, serial, verdict, date_from, date_to)
    benches = bench_service.list_summaries(session)
    page = None
    if not errors:
        try:
            page = svc.list_results(
                session, svc.ResultQuery(filters=filters, cursor=cursor or None, limit=PAGE_SIZE)
            )
        except DomainError as exc:
            errors["cursor" if "cursor" in exc.message else "bench_id"] = exc.message
    values = {
        "bench_id": bench_id,
        "serial": serial,
        "verdict": verdict,
        "date_from": date_from,
        "date_to": date_to,
    }
    query = "&".join(f"{k}={v}" for k, v in values.items() if v)
    return render(
        request,
        "logbook/browser.html",
        {
            "title": "Logbook",
            "benches": benches,
            "bench_names": {b.id: b.name for b in benches},
            "page": page,
            "errors": errors,
            "values": values,
            "query": query,
            "cursor": cursor,
        },
        status_code=422 if errors else 200,
        hx_block="content",
    )


@router.get("/logbook/export.csv")
def logbook_export(
    user: PageUser,
    session: SessionDep,
    bench_id: Annotated[str, Query(max_length=10)] = "",
    serial: Annotated[str, Query(max_length=64, pattern=_NO_CONTROL)] = "",
    verdict: Annotated[str, Query(max_length=20)] = "",
    date_from: Annotated[str, Query(max_length=20)] = "",
    date_to: Annotated[str, Query(max_length=20)] = "",
) -> Response:
    filters, errors = _parse_filters(bench_id, serial, verdict, date_from, date_to)
    if errors:
        raise Invalid("; ".join(f"{k}: {v}" for k, v in errors.items()))
    query = svc.ResultQuery(filters=filters, limit=1000)
    svc.check_listing(session, query)
    rows = svc.export_results(session, query, everything=True)
    return csv_stream(rows, list(GyrocompassResultPublic.model_fields), "logbook.csv")


# --- a bench's logbook ----------------------------------------------------------------------


def _series(label: str, values: list[float], color: str, *, dash: bool = False) -> dict[str, Any]:
    return {"label": label, "values": values, "color": color, "dash": dash}


def _plots(charts: Any, h_sigma: float) -> dict[str, dict[str, Any]]:
    cc = charts.control_chart
    hist = charts.histogram
    x = [float(p) for p in cc.positions]
    return {
        "control": {
            "id": "control",
            "title": "Azimuth differences since the last realignment, with the EWMA and its limits",
            "x_label": "result since the realignment",
            "y_label": "arcmin (+ east of north)",
            "x_whole": True,
            "x": x,
            "series": [
                _series("azimuth difference", cc.azimuth_difference_arcmin, "#1f5f99"),
                _series("running mean", cc.running_mean_arcmin, "#6b4c9a"),
                _series("EWMA", cc.ewma_arcmin, "#b35900"),
                _series("EWMA upper limit", cc.ewma_upper_limit_arcmin, "#a31515", dash=True),
                _series("EWMA lower limit", cc.ewma_lower_limit_arcmin, "#a31515", dash=True),
            ],
            "log_x": False,
        },
        "cusum": {
            "id": "cusum",
            "title": "CUSUM sums (σ units) against the decision interval h",
            "x_label": "result since the realignment",
            "y_label": "σ",
            "x_whole": True,
            "x": x,
            "series": [
                _series("C⁺ (upward)", cc.cusum_upper_sigma, "#1f5f99"),
                _series("C⁻ (downward)", cc.cusum_lower_sigma, "#b35900"),
                _series("h", [h_sigma] * len(x), "#a31515", dash=True),
            ],
            "log_x": False,
        },
        "histogram": {
            "id": "histogram",
            "title": "Histogram of the azimuth differences against N(mean, σx²)",
            "x_label": "azimuth difference, arcmin (+ east of north)",
            "y_label": "results per bin",
            "y_whole": True,
            "x": hist.bin_centers_arcmin,
            "series": [
                _series("results", [float(c) for c in hist.counts], "#1f5f99"),
                _series("expected under N(mean, σx²)", hist.normal_expected_count, "#a31515"),
            ],
            "log_x": False,
        },
    }


def _bench_page(
    request: Request,
    session: SessionDep,
    user: User,
    bench_id: int,
    *,
    errors: dict[str, str] | None = None,
    values: dict[str, str] | None = None,
    form: str = "",
    saved: str = "",
    status_code: int = 200,
) -> Response:
    record = bench_service.get_bench(session, bench_id)
    name = record.name
    params = RunningAverageParams()
    ra = svc.running_average(session, bench_id, params)
    charts = svc.charts(session, bench_id, params, points=200)
    recent = svc.list_results(
        session,
        svc.ResultQuery(filters=ResultFilters(bench_id=bench_id, newest_first=True), limit=10),
    )
    epochs = svc.list_realignments(session, bench_id=bench_id, cursor=None, limit=1000)
    adjustments = svc.list_adjustments(session, bench_id=bench_id, cursor=None, limit=1000)
    return render(
        request,
        "logbook/bench.html",
        {
            "title": f"Logbook — {name}",
            "bench_id": bench_id,
            "bench_name": name,
            "ra": ra,
            "charts": charts,
            "plots": _plots(charts, params.cusum_h_sigma),
            "recent": recent.data,
            "epochs": epochs.data,
            "adjustments": adjustments.data,
            "can_supervise": user.role.at_least(Role.supervisor),
            "errors": errors or {},
            "values": values or {},
            "form": form,
            "saved": _bench_saved(session, bench_id, saved, epochs.data),
        },
        status_code=status_code,
        hx_block="content",
    )


#: What a redirect after a save names (Post/Redirect/Get): ``?saved=result-<id>`` or
#: ``?saved=realignment-<epoch>`` on a bench's page, ``?saved=corrected|excluded`` on a
#: record's. Only ids travel: the line is built from the stored record.
_SAVED = re.compile(r"^(result|realignment)-(\d{1,18})$")
Saved = Annotated[str, Query(max_length=40)]


def _result_line(r: GyrocompassResultPublic) -> str:
    return (
        f"platform {r.platform_serial}, azimuth difference "
        f"{format_azimuth(r.azimuth_difference_arcmin)}, N/S level "
        f"{format_level_ns(r.level_north_south_arcmin)}, E/W level "
        f"{format_level_ew(r.level_east_west_arcmin)}: "
        f"{'accepted' if r.accepted else 'rejected'}"
    )


def _bench_saved(session: SessionDep, bench_id: int, saved: str, epochs: list[Any]) -> str:
    """The confirmation line of what was just recorded on this bench ("" when none)."""
    match = _SAVED.match(saved)
    if match is None:
        return ""
    kind, number = match.group(1), int(match.group(2))
    if kind == "realignment":
        epoch = next((e for e in epochs if e.epoch == number), None)
        if epoch is None:
            return ""
        return (
            f"Recorded the realignment by {epoch.recorded_by}: misalignment removed "
            f"{format_azimuth(epoch.azimuth_correction_arcmin)}; epoch {epoch.epoch} starts now."
        )
    if number > MAX_ID:
        return ""
    try:
        r = svc.get_result(session, number)
    except DomainError:
        return ""
    if r.bench_id != bench_id:
        return ""
    return f"Recorded gyrocompass result #{r.id} by {r.recorded_by}: {_result_line(r)}."


@router.get("/logbook/benches/{bench_id}")
def bench_logbook(
    request: Request, bench_id: BenchId, user: PageUser, session: SessionDep, saved: Saved = ""
) -> Response:
    return _bench_page(request, session, user, bench_id, saved=saved)


def _float(raw: str, field: str, errors: dict[str, str]) -> float:
    try:
        value = float(raw)
    except ValueError:
        errors[field] = "Enter a number of arc minutes from −600 to 600."
        return 0.0
    if not math.isfinite(value) or not -600.0 <= value <= 600.0:
        errors[field] = "Must be from −600′ to 600′."
    return value


@router.post("/logbook/benches/{bench_id}/realignments")
def bench_realign(
    request: Request,
    bench_id: BenchId,
    user: PageUser,
    session: SessionDep,
    azimuth_correction_arcmin: Annotated[str, Form(max_length=50)] = "",
    platforms_averaged: Annotated[str, Form(max_length=20)] = "",
    note: Annotated[str, Form(max_length=2000)] = "",
) -> Response:
    errors: dict[str, str] = {}
    values = {
        "azimuth_correction_arcmin": azimuth_correction_arcmin,
        "platforms_averaged": platforms_averaged,
        "note": note,
    }
    correction = _float(azimuth_correction_arcmin, "azimuth_correction_arcmin", errors)
    averaged: int | None = None
    if platforms_averaged.strip():
        if platforms_averaged.strip().isdigit() and 1 <= int(platforms_averaged) <= 100_000:
            averaged = int(platforms_averaged)
        else:
            errors["platforms_averaged"] = "platforms_averaged: a whole number from 1 to 100000"
    if not errors:
        try:
            done = svc.record_realignment(
                session,
                bench_id,
                RealignmentCreate(
                    azimuth_correction_arcmin=correction,
                    platforms_averaged=averaged,
                    note=note.strip(),
                ),
                actor=user.username,
                role=user.role,
            )
            return RedirectResponse(
                f"/logbook/benches/{bench_id}?saved=realignment-{done.epoch}",
                status_code=303,
            )
        except (Invalid, Conflict) as exc:  # Forbidden and NotFound: the error page
            field = getattr(exc, "field", None)
            errors[field if field == "platforms_averaged" else "azimuth_correction_arcmin"] = (
                exc.message
            )
    return _bench_page(
        request,
        session,
        user,
        bench_id,
        errors=errors,
        values=values,
        form="realignment",
        status_code=422,
    )


@router.post("/logbook/benches/{bench_id}/results")
def bench_record_result(
    request: Request,
    bench_id: BenchId,
    user: PageUser,
    session: SessionDep,
    platform_serial: Annotated[str, Form(max_length=64)] = "",
    azimuth_difference_arcmin: Annotated[str, Form(max_length=50)] = "",
    level_north_south_arcmin: Annotated[str, Form(max_length=50)] = "",
    level_east_west_arcmin: Annotated[str, Form(max_length=50)] = "",
) -> Response:
    errors: dict[str, str] = {}
    values = {
        "platform_serial": platform_serial,
        "azimuth_difference_arcmin": azimuth_difference_arcmin,
        "level_north_south_arcmin": level_north_south_arcmin,
        "level_east_west_arcmin": level_east_west_arcmin,
    }
    if not platform_serial.strip():
        errors["platform_serial"] = "Give the platform's serial."
    az = _float(azimuth_difference_arcmin, "azimuth_difference_arcmin", errors)
    ns = _float(level_north_south_arcmin, "level_north_south_arcmin", errors)
    ew = _float(level_east_west_arcmin, "level_east_west_arcmin", errors)
    if not errors:
        try:
            body = GyrocompassResultCreate(
                platform_serial=platform_serial.strip(),
                azimuth_difference_arcmin=az,
                level_north_south_arcmin=ns,
                level_east_west_arcmin=ew,
            )
            new = svc.record_result(session, bench_id, body, actor=user.username)
            return RedirectResponse(
                f"/logbook/benches/{bench_id}?saved=result-{new.id}", status_code=303
            )
        except Invalid as exc:
            errors[exc.field or "platform_serial"] = exc.message
    return _bench_page(
        request,
        session,
        user,
        bench_id,
        errors=errors,
        values=values,
        form="result",
        status_code=422,
    )


# --- a record and its history ---------------------------------------------------------------


def _result_page(
    request: Request,
    session: SessionDep,
    user: User,
    result_id: int,
    *,
    errors: dict[str, str] | None = None,
    form: str = "",
    saved: str = "",
    status_code: int = 200,
) -> Response:
    history = svc.result_history(session, result_id)
    shown = next((h for h in history.history if h.id == result_id), history.current)
    is_supervisor = user.role.at_least(Role.supervisor)
    current = history.current
    return render(
        request,
        "logbook/result.html",
        {
            "title": f"Gyrocompass result {result_id}",
            "shown": shown,
            "runs": runs_service.runs_writing(session, "gyrocompass_result", shown.id),
            "history": history,
            "can_exclude": is_supervisor and not current.excluded,
            "can_correct": (is_supervisor or current.recorded_by == user.username)
            and not current.excluded,
            "errors": errors or {},
            "form": form,
            "saved": _result_saved(shown, saved),
        },
        status_code=status_code,
        hx_block="content",
    )


def _result_saved(shown: GyrocompassResultPublic, saved: str) -> str:
    """The confirmation line of the correction or exclusion just recorded ("" when none)."""
    if saved == "excluded" and shown.excluded:
        return (
            f"Excluded result #{shown.id} from the running average; "
            f"reason: {shown.exclusion_reason}."
        )
    if saved == "corrected" and shown.corrects_id is not None:
        return (
            f"Recorded correction #{shown.id} of result #{shown.corrects_id} by "
            f"{shown.recorded_by}: {_result_line(shown)}; reason: {shown.reason}."
        )
    return ""


@router.get("/logbook/results/{result_id}")
def result_page(
    request: Request, result_id: ResultId, user: PageUser, session: SessionDep, saved: Saved = ""
) -> Response:
    return _result_page(request, session, user, result_id, saved=saved)


@router.post("/logbook/results/{result_id}/exclusion")
def result_exclude(
    request: Request,
    result_id: ResultId,
    user: PageUser,
    session: SessionDep,
    reason: Annotated[str, Form(max_length=2000)] = "",
) -> Response:
    errors: dict[str, str] = {}
    if not reason.strip():
        errors["reason"] = "Give the reason for the exclusion."
    else:
        try:
            svc.exclude_result(
                session,
                result_id,
                ExclusionCreate(reason=reason.strip()),
                actor=user.username,
                role=user.role,
            )
            return RedirectResponse(f"/logbook/results/{result_id}?saved=excluded", status_code=303)
        except Conflict as exc:  # Forbidden: the 403 page, naming the role needed
            errors["reason"] = exc.message
    return _result_page(
        request, session, user, result_id, errors=errors, form="exclusion", status_code=422
    )


@router.post("/logbook/results/{result_id}/corrections")
def result_correct(
    request: Request,
    result_id: ResultId,
    user: PageUser,
    session: SessionDep,
    azimuth_difference_arcmin: Annotated[str, Form(max_length=50)] = "",
    level_north_south_arcmin: Annotated[str, Form(max_length=50)] = "",
    level_east_west_arcmin: Annotated[str, Form(max_length=50)] = "",
    reason: Annotated[str, Form(max_length=2000)] = "",
) -> Response:
    errors: dict[str, str] = {}
    az = _float(azimuth_difference_arcmin, "correct_azimuth", errors)
    ns = _float(level_north_south_arcmin, "correct_ns", errors)
    ew = _float(level_east_west_arcmin, "correct_ew", errors)
    if not reason.strip():
        errors["correct_reason"] = "Give the reason for the correction."
    if not errors:
        try:
            new = svc.correct_result(
                session,
                result_id,
                GyrocompassCorrectionCreate(
                    azimuth_difference_arcmin=az,
                    level_north_south_arcmin=ns,
                    level_east_west_arcmin=ew,
                    reason=reason.strip(),
                ),
                actor=user.username,
                role=user.role,
            )
            return RedirectResponse(f"/logbook/results/{new.id}?saved=corrected", status_code=303)
        except Conflict as exc:  # Forbidden: the 403 page, naming the role needed
            errors["correct_reason"] = exc.message
    return _result_page(
        request, session, user, result_id, errors=errors, form="correction", status_code=422
    )


# --- a platform's history -------------------------------------------------------------------


@router.get("/logbook/platforms/{serial:path}")
def platform_page(
    request: Request,
    serial: Annotated[str, Path(max_length=64, pattern=r"^[^\x00-\x1f\x7f]+$")],
    user: PageUser,
    session: SessionDep,
    cursor: Annotated[str, Query(max_length=200)] = "",
) -> Response:
    filters = ResultFilters(serial=serial, current_only=False)
    page = svc.list_results(
        session, svc.ResultQuery(filters=filters, cursor=cursor or None, limit=PAGE_SIZE)
    )
    benches = {b.id: b.name for b in bench_service.list_summaries(session)}
    return render(
        request,
        "logbook/platform.html",
        {
            "title": f"Platform {serial}",
            "serial": serial,
            "page": page,
            "bench_names": benches,
            "cursor": cursor,
        },
        hx_block="content",
    )
