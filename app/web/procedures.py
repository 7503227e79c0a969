"""The procedure pages (DESIGN §8): the list of procedures and runs, a run's step page, its
printable report.

One template serves every procedure: a run's page is drawn from the procedure's data and the
run as ``GET /api/v1/runs/{id}`` returns it (:func:`app.services.runs.get_run`), so a page shows
nothing the API cannot return. Forms post and redirect back (post/redirect/get: a reload never
repeats a reading); a refusal re-renders the page with the service's message beside what it
refuses (422, 409 for a run that moved on, 403).
"""

from __future__ import annotations

import math
import re
from decimal import Decimal
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Form, Query, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import HTMLResponse, RedirectResponse, Response
from sqlalchemy.orm import Session
from starlette.datastructures import FormData

from app.db.models import Role, User
from app.db.users import Principal
from app.deps import PageUser, SessionDep, csrf_guard
from app.procedures.catalog import PROCEDURES
from app.schemas.base import MAX_ID
from app.schemas.runs import (
    ActionCreate,
    DecisionCreate,
    MeasurementCreate,
    RunAbort,
    RunCorrectionCreate,
    RunCreate,
    RunPublic,
    SignoffCreate,
)
from app.services import benches as bench_service
from app.services import run_grading
from app.services import runs as svc
from app.services.errors import Conflict, DomainError, Forbidden, Invalid, NotFound, Stale
from app.services.run_analyses._text import angle_arcmin
from app.sim import ACTIONS
from app.web import page_cache
from app.web.benches.controls import ActionFormError, controls_for, page_message, parse_action_form
from app.web.templating import render, templates

router = APIRouter(include_in_schema=False, dependencies=[Depends(csrf_guard)])


def _dict_without(value: dict[str, Any], *keys: str) -> dict[str, Any]:
    return {k: v for k, v in value.items() if k not in keys}


templates.env.filters["dict_without"] = _dict_without

RunIdPath = Annotated[int, Query(ge=1, le=MAX_ID)]


def _principal(user: User) -> Principal:
    return Principal.of(user)


# --- how numbers are written ---------------------------------------------------------------

#: Units written against their number, as the thesis prints them (``+0.53′``, ``30°``).
_TIGHT_UNITS = ("′", "″", "°")
_NBSP = "\u00a0"


def with_unit(number: str, unit: str) -> str:
    """``number`` with its ``unit``: ``+8.883′``, ``30°`` (′, ″ and ° take no space),
    ``+0.000123 g``, ``2 °/h`` (a rate takes one). The templates put the pair in a
    ``nowrap`` span, so it never breaks across lines.

    Examples
    --------
    >>> with_unit("+8.883", "′"), with_unit("2", "°/h")
    ('+8.883′', '2 °/h')
    """
    if not unit:
        return number
    if unit in _TIGHT_UNITS:
        return f"{number}{unit}"
    return f"{number} {unit}"


def _significant(value: float | None, figures: int) -> str:
    """``value`` to ``figures`` significant figures in fixed notation (never ``1e-05``), with a
    true minus and no trailing zeros."""
    if value is None or not math.isfinite(value):
        return "—"
    if value == 0:
        return "0"
    rounded = Decimal(f"{value:.{figures}g}")
    text = format(rounded, "f")
    if "." in text:
        text = text.rstrip("0").rstrip(".")
    return text.replace("-", "−")


def sig3(value: float | None) -> str:
    """``value`` to three significant figures, without an exponent, with a true minus:
    a limit as a technician reads it (``7.14594`` → ``7.15``, ``0.0003`` → ``0.0003``,
    ``1234`` → ``1230``).

    Examples
    --------
    >>> sig3(7.14594), sig3(-0.000312345), sig3(1234.0), sig3(20.0)
    ('7.15', '−0.000312', '1230', '20')
    """
    return _significant(value, 3)


def sig4(value: float | None) -> str:
    """A plot's number in its table: four significant figures, never an exponent.

    Examples
    --------
    >>> sig4(-0.0000123456), sig4(12345.6), sig4(0.5)
    ('−0.00001235', '12350', '0.5')
    """
    return _significant(value, 4)


def plain(value: float | None) -> str:
    """An entry range's bound as typed: up to six significant figures, never an exponent.

    Examples
    --------
    >>> plain(-0.00001), plain(21600.0)
    ('−0.00001', '21600')
    """
    return _significant(value, 6)


#: Decimals of a measured value per unit, the analyses' own (app.services.run_analyses._text):
#: a quantity reads the same in the readings table as in the figures under it.
_UNIT_DECIMALS = {"g": 6, "′": 2, "″": 1, "°/h": 4, "°": 2, "V": 4, "µg": 1}


def measured_text(value: float | None, unit: str, kind: str = "value") -> str:
    """A measurement as the pages write it: a strip chart by its sample count (``1801
    samples``), a g value to the µg (``+0.000123 g``), minutes to two decimals and from a
    degree up also in degrees and minutes (``+5400.00′ (+90° 0.00′)``), °/h to four, anything
    else to four significant figures; always with its sign, never with an exponent.

    Examples
    --------
    >>> measured_text(1801.0, "V", "series")
    '1801 samples'
    >>> measured_text(-0.5, "g")
    '−0.500000 g'
    >>> measured_text(0.00002, "°/h"), measured_text(-75.0, "′")
    ('+0.0000 °/h', '−75.00′ (−1° 15.00′)')
    >>> measured_text(0.000012, "mV")
    '+0.000012 mV'
    """
    if value is None:
        return "—"
    if kind == "series":
        n = round(value)
        return f"{n} sample{'' if n == 1 else 's'}"
    if not math.isfinite(value):
        return "—"
    decimals = _UNIT_DECIMALS.get(unit)
    if decimals is None:
        digits = _significant(value, 4)
        digits = digits if digits.startswith("−") else "+" + digits
    else:
        digits = f"{value:+.{decimals}f}".replace("-", "−")
    text = with_unit(digits, unit)
    if unit == "′" and round(abs(value), 2) >= 60.0:
        text += f" ({angle_arcmin(value)})"
    return text


_NUMBER_UNIT = re.compile(r"(\d) (?=[^\d\s(±≤≥+−-])")
_NUMBER_TIGHT = re.compile(r"(\d) (?=[′″°](?!/))")


def keep_together(text: str) -> str:
    """An analysis's figure text with each number bound to its unit: no space before ′, ″
    or ° (``+8.883 ′`` → ``+8.883′``) and a non-breaking one before any other unit
    (``−1.20 µg``), so a narrow cell never puts a unit on a line of its own.

    Examples
    --------
    >>> keep_together("+8.883 ′ east of north")
    '+8.883′ east of north'
    >>> keep_together("−1.20 µg") == "−1.20\u00a0µg"
    True
    """
    text = _NUMBER_TIGHT.sub(r"\1", text)
    return _NUMBER_UNIT.sub(lambda m: m.group(1) + _NBSP, text)


templates.env.filters.update(
    with_unit=with_unit,
    sig3=sig3,
    sig4=sig4,
    plain=plain,
    measured=measured_text,
    keep_together=keep_together,
)


# --- the list -------------------------------------------------------------------------------


def _procedures_page(
    request: Request,
    session: SessionDep,
    user: User,
    *,
    error: str | None = None,
    values: dict[str, str] | None = None,
    status_code: int = 200,
) -> Response:
    benches = bench_service.list_summaries(session)
    shelves: dict[int, list[dict[str, Any]]] = {}
    for b in benches:
        record = bench_service.get_bench(session, b.id)
        shelves[b.id] = bench_service.bench_public(session, record).model_dump()["shelf"] or []
    runs = svc.list_runs(session, limit=30)
    return render(
        request,
        "procedures/index.html",
        {
            "title": "Procedures",
            "procedures": list(PROCEDURES.values()),
            "benches": benches,
            "shelves": shelves,
            "runs": runs.data,
            "error": error,
            "values": values or {},
        },
        status_code=status_code,
    )


@router.get("/procedures")
def procedures_page(
    request: Request,
    user: PageUser,
    session: SessionDep,
    bench_id: Annotated[str, Query(max_length=12)] = "",
) -> Response:
    return _procedures_page(request, session, user, values={"bench_id": bench_id})


@router.post("/procedures/runs")
def start_run(
    request: Request,
    user: PageUser,
    session: SessionDep,
    procedure: Annotated[str, Form(max_length=64)] = "",
    bench_id: Annotated[str, Form(max_length=12)] = "",
    platform_serial: Annotated[str, Form(max_length=64)] = "",
) -> Response:
    values = {"procedure": procedure, "bench_id": bench_id, "platform_serial": platform_serial}
    proc = PROCEDURES.get(procedure)
    try:
        if not bench_id.strip().isdigit() or not 1 <= int(bench_id) <= MAX_ID:
            raise Invalid("Choose the bench the run is on.", field="bench_id")
        serial = platform_serial.strip() or None
        if proc is not None and not proc.needs_platform:
            serial = None
        run = svc.start_run(
            session,
            RunCreate(procedure=procedure, bench_id=int(bench_id), platform_serial=serial),
            actor=_principal(user),
        )
    except (Invalid, Conflict, NotFound) as exc:
        return _procedures_page(
            request, session, user, error=exc.message, values=values, status_code=422
        )
    except ValueError as exc:  # the request model's own checks (blank or control characters)
        return _procedures_page(
            request, session, user, error=str(exc), values=values, status_code=422
        )
    return RedirectResponse(f"/runs/{run.id}", status_code=303)


# --- a run ----------------------------------------------------------------------------------


def _plots(run: RunPublic) -> dict[str, dict[str, Any]]:
    """The curves an analysis gave (``results["plots"]``, each a ready plot spec)."""
    out: dict[str, dict[str, Any]] = {}
    analyses = [run.live] if run.live is not None else []
    for step in run.steps:
        if step.key == run.current_step and step.attempts:
            last = step.attempts[-1].analysis
            if last is not None and run.live is None:
                analyses.append(last)
    for a in analyses:
        for plot in a.results.get("plots", []) or []:
            if isinstance(plot, dict) and "id" in plot:
                out[str(plot["id"])] = plot
    return out


def _run_page(
    request: Request,
    session: SessionDep,
    user: User,
    run_id: int,
    *,
    error: str | None = None,
    error_field: str | None = None,
    values: dict[str, str] | None = None,
    status_code: int = 200,
    readings: dict[str, Any] | None = None,
    block: str | None = None,
) -> Response:
    run = svc.get_run(session, run_id)
    proc = PROCEDURES[run.procedure]
    record = bench_service.get_bench(session, run.bench_id)
    bench = bench_service.bench_public(session, record)
    public = bench.model_dump()
    current = proc.step(run.current_step) if run.current_step else None
    step_view = next((s for s in run.steps if s.key == run.current_step), None)
    supervisor = user.role.at_least(Role.supervisor)
    controls = []
    suggestions = []
    if current is not None:
        controls = controls_for(
            current.actions,
            public.get("table") or {},
            public.get("shelf") or [],
            state=public,
            supervisor=supervisor,
        )
        suggestions = run.suggestions
    grade = run_grading.grade_run(session, run_id) if supervisor else None
    truth = bench_service.truth(session, record) if supervisor else None
    return render(
        request,
        "procedures/run.html",
        {
            "title": f"{run.title} — run {run.id}",
            "run": run,
            "proc": proc,
            "current": current,
            "step_view": step_view,
            "bench": bench,
            "controls": controls,
            "suggestions": suggestions,
            "live_suggestions": run.live.suggestions if run.live is not None else [],
            "supervisor": supervisor,
            "grade": grade,
            "truth": truth,
            "error": page_message(error) if error else None,
            "error_field": error_field,
            "values": values or {},
            "readings": readings,
            "plots": _plots(run),
            "actions": ACTIONS,
            "waiting": _waiting_on_other(run, current, supervisor),
        },
        status_code=status_code,
        block=block,
    )


def _waiting_on_other(run: RunPublic, current: Any, supervisor: bool) -> bool:
    """Whether this viewer can only wait: the current step is a supervisor's and they are not
    one. Their page then asks for the step again now and then (``GET /runs/{id}/step``) and
    moves on when the supervisor records it."""
    return current is not None and current.role == "supervisor" and not supervisor


def _refused(
    request: Request,
    session: SessionDep,
    user: User,
    run_id: int,
    exc: DomainError,
    values: dict[str, str] | None = None,
) -> Response:
    code = 403 if isinstance(exc, Forbidden) else 409 if isinstance(exc, Conflict) else 422
    if isinstance(exc, NotFound):
        raise exc
    field = getattr(exc, "field", None)
    message = exc.message
    if isinstance(exc, Stale):
        message = (
            "Someone else recorded on this run meanwhile: nothing of yours was stored. The "
            "page now shows the run as it is; go on from there."
        )
    return _run_page(
        request,
        session,
        user,
        run_id,
        error=message,
        error_field=field,
        values=values,
        status_code=code,
    )


def _back(run_id: int, anchor: str = "step") -> Response:
    return RedirectResponse(f"/runs/{run_id}#{anchor}", status_code=303)


def _expected(raw: str) -> int | None:
    raw = raw.strip()
    return int(raw) if raw.isdigit() and len(raw) <= 10 else None


@router.get("/runs/{run_id}")
async def run_page(request: Request, run_id: int, user: PageUser, session: SessionDep) -> Response:
    return await _cached_run_page(request, session, user, run_id, None)


@router.get("/runs/{run_id}/step")
async def run_step(request: Request, run_id: int, user: PageUser, session: SessionDep) -> Response:
    """The step fragment of a run's page (htmx): the Next box, the steps rail and the current
    step with its readings, live analysis and controls."""
    return await _cached_run_page(request, session, user, run_id, "step")


async def _cached_run_page(
    request: Request, session: Session, user: User, run_id: int, block: str | None
) -> Response:
    """A run's page (or its step fragment) as rendered at the run's stored stamp.

    The stamp first (one indexed query, awaited on the loop as the session check is: the audit
    chain's head and the bench's stamp, :func:`app.services.runs.run_stamp`), then the render
    made at that stamp for this viewer, else a new one in a worker thread. A run's page at 50 or
    at 5 000 bench events, after one reading or forty, costs one lookup when nothing changed.
    """
    if not 1 <= run_id <= MAX_ID:
        raise NotFound(f"no run with id {run_id}")
    stamp = await svc.run_stamp_async(session, run_id)
    html = page_cache.pages.get(_key(user, request, run_id, block), stamp)
    if html is None:
        html = await run_in_threadpool(
            _render_run_page, request, session, user, run_id, block, stamp
        )
    response = HTMLResponse(page_cache.with_csrf(html, request))
    response.headers["Vary"] = "HX-Request"
    return response


def _key(user: User, request: Request, run_id: int, block: str | None) -> tuple[Any, ...]:
    return page_cache.page_key(user, request, "run", run_id, block)


def _render_run_page(
    request: Request,
    session: Session,
    user: User,
    run_id: int,
    block: str | None,
    stamp: svc.RunStamp,
) -> str:
    """Render with the CSRF placeholder and keep the render under ``stamp``, read before any of
    what it shows (so what it shows is at least as new as its key)."""
    token = getattr(request.state, "csrf_token", None)
    request.state.csrf_token = page_cache.CSRF_PLACEHOLDER
    try:
        response = _run_page(request, session, user, run_id, block=block)
    finally:
        request.state.csrf_token = token
    html = bytes(response.body).decode()
    page_cache.pages.put(_key(user, request, run_id, block), stamp, html)
    return html


@router.post("/runs/{run_id}/measure")
def measure(
    request: Request,
    run_id: int,
    user: PageUser,
    session: SessionDep,
    step: Annotated[str, Form(max_length=64)] = "",
    name: Annotated[str, Form(max_length=64)] = "",
    source: Annotated[str, Form(max_length=16)] = "",
    value: Annotated[str, Form(max_length=60)] = "",
    series: Annotated[str, Form(max_length=200_000)] = "",
    platform_serial: Annotated[str, Form(max_length=64)] = "",
    expected_sequence: Annotated[str, Form(max_length=12)] = "",
) -> Response:
    values = {
        "name": name,
        "source": source,
        "value": value,
        "series": series,
        "platform_serial": platform_serial,
    }
    try:
        number: float | None = None
        if source == "entered" and value.strip():
            try:
                number = float(value.replace("−", "-").replace(",", "."))
            except ValueError:
                raise Invalid(f"value: {value!r} is not a number", field="value") from None
            if not math.isfinite(number):
                raise Invalid("value: must be a finite number", field="value")
        body = MeasurementCreate(
            step=step or "-",
            name=name or "-",
            source="entered" if source == "entered" else "simulated",
            value=number if number is None or abs(number) <= 1e9 else None,
            series=series if series.strip() else None,
            platform_serial=platform_serial.strip() or None,
            expected_sequence=_expected(expected_sequence),
        )
        svc.take_measurement(session, run_id, body, actor=_principal(user))
    except DomainError as exc:
        return _refused(request, session, user, run_id, exc, values)
    except ValueError as exc:
        return _refused(request, session, user, run_id, Invalid(str(exc).splitlines()[0]), values)
    return _back(run_id)


@router.post("/runs/{run_id}/read-all")
def read_all(
    request: Request,
    run_id: int,
    user: PageUser,
    session: SessionDep,
    step: Annotated[str, Form(max_length=64)] = "",
    expected_sequence: Annotated[str, Form(max_length=12)] = "",
) -> Response:
    try:
        svc.take_bench_readings(
            session,
            run_id,
            step,
            expected_sequence=_expected(expected_sequence),
            actor=_principal(user),
        )
    except DomainError as exc:
        return _refused(request, session, user, run_id, exc)
    return _back(run_id)


@router.post("/runs/{run_id}/decide")
def decide(
    request: Request,
    run_id: int,
    user: PageUser,
    session: SessionDep,
    step: Annotated[str, Form(max_length=64)] = "",
    expected_sequence: Annotated[str, Form(max_length=12)] = "",
) -> Response:
    try:
        svc.decide_step(
            session,
            run_id,
            DecisionCreate(step=step or "-", expected_sequence=_expected(expected_sequence)),
            actor=_principal(user),
        )
    except DomainError as exc:
        return _refused(request, session, user, run_id, exc)
    return _back(run_id)


@router.post("/runs/{run_id}/act")
async def act(request: Request, run_id: int, user: PageUser, session: SessionDep) -> Response:
    form: FormData = await request.form()
    fields = {k: str(v) for k, v in form.items() if isinstance(v, str)}
    # the form read on the loop; the action, its write and the page in a worker thread
    return await run_in_threadpool(_act, request, run_id, user, session, fields)


def _act(
    request: Request, run_id: int, user: User, session: Session, fields: dict[str, str]
) -> Response:
    try:
        action, params, expected = parse_action_form(fields)
    except ActionFormError as exc:
        return _refused(request, session, user, run_id, Invalid(exc.message))
    try:
        readings, _run = svc.bench_action(
            session,
            run_id,
            ActionCreate(action=action, params=params, expected_sequence=expected),
            actor=_principal(user),
        )
    except DomainError as exc:
        return _refused(request, session, user, run_id, exc)
    shown = {k: v for k, v in readings.items() if not isinstance(v, dict | list)}
    return _run_page(request, session, user, run_id, readings={"action": action, **shown})


@router.post("/runs/{run_id}/abort")
def abort(
    request: Request,
    run_id: int,
    user: PageUser,
    session: SessionDep,
    reason: Annotated[str, Form(max_length=2000)] = "",
    expected_sequence: Annotated[str, Form(max_length=12)] = "",
) -> Response:
    try:
        if not reason.strip():
            raise Invalid("reason: say why the run is abandoned", field="reason")
        svc.abort_run(
            session,
            run_id,
            RunAbort(reason=reason.strip(), expected_sequence=_expected(expected_sequence)),
            actor=_principal(user),
        )
    except DomainError as exc:
        return _refused(request, session, user, run_id, exc, {"reason": reason})
    except ValueError as exc:
        return _refused(request, session, user, run_id, Invalid(str(exc).splitlines()[0]))
    return _back(run_id, "top")


@router.post("/runs/{run_id}/sign")
def sign(
    request: Request,
    run_id: int,
    user: PageUser,
    session: SessionDep,
    meaning: Annotated[str, Form(max_length=16)] = "",
    password: Annotated[str, Form(max_length=1024)] = "",
) -> Response:
    try:
        if meaning not in ("performed", "reviewed"):
            raise Invalid("meaning: performed or reviewed", field="meaning")
        if not password:
            raise Invalid("password: enter your password to sign", field="password")
        svc.sign_run(
            session,
            run_id,
            SignoffCreate(meaning=meaning, password=password),  # type: ignore[arg-type]
            actor=_principal(user),
        )
    except DomainError as exc:
        return _refused(request, session, user, run_id, exc)
    return _back(run_id, "signoffs")


@router.post("/runs/{run_id}/correct")
def correct(
    request: Request,
    run_id: int,
    user: PageUser,
    session: SessionDep,
    reason: Annotated[str, Form(max_length=2000)] = "",
) -> Response:
    try:
        if not reason.strip():
            raise Invalid("reason: say what the correction corrects", field="reason")
        new = svc.correct_run(
            session, run_id, RunCorrectionCreate(reason=reason.strip()), actor=_principal(user)
        )
    except DomainError as exc:
        return _refused(request, session, user, run_id, exc)
    except ValueError as exc:
        return _refused(request, session, user, run_id, Invalid(str(exc).splitlines()[0]))
    return RedirectResponse(f"/runs/{new.id}", status_code=303)


@router.get("/runs/{run_id}/report")
def report(request: Request, run_id: int, user: PageUser, session: SessionDep) -> Response:
    if not 1 <= run_id <= MAX_ID:
        raise NotFound(f"no run with id {run_id}")
    run = svc.get_run(session, run_id)
    proc = PROCEDURES[run.procedure]
    bench = bench_service.get_bench(session, run.bench_id)
    return render(
        request,
        "procedures/report.html",
        {
            "title": f"Run report {run.id} — {run.title}",
            "run": run,
            "proc": proc,
            "specs": {s.key: svc.step_spec(s) for s in proc.steps},
            "bench_name": bench.name,
        },
    )
