"""The bench pages' routes: the list of benches with a create form, one page per bench, its
strip chart and truth fragments, its event log as CSV, and the action forms' endpoint.

Every action form posts to ``POST /benches/{id}/actions``; htmx swaps the ``live`` block of
``benches/bench.html`` (the same block the full page renders), the acting form's feedback and
the controls prefilled from the bench's state out of band. Errors come back as the
``action_error`` block with ``HX-Retarget`` to the form's feedback box (409: what must come
first or a stale page; 422: a bad parameter).

The numbers come from :mod:`app.services` (the bench use cases and the grade), the same code
as the REST API. Technicians never get the truth: it is computed only for supervisor+ requests.
A page reads a bounded number of rows (:mod:`app.web.benches.panels`), never the whole log.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Form, HTTPException, Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response
from pydantic import ValidationError
from sqlalchemy.orm import Session
from starlette.concurrency import run_in_threadpool

from app.csvout import csv_response
from app.db.models import Role, User
from app.deps import BenchIdPath, PageUser, SessionDep, csrf_guard, require_page_role
from app.errors import status_for
from app.physics.defaults import MAX_LATITUDE_DEG
from app.physics.earth import PRESETS
from app.schemas.benches import MAX_SEED, BenchCreate
from app.schemas.sites import SitePublic
from app.services import bench_views
from app.services import benches as svc
from app.services import sites as site_service
from app.services.errors import DomainError, Forbidden, Invalid, NotFound, Stale
from app.sim import ACTIONS, READOUT_LABELS
from app.web import page_cache
from app.web.benches.controls import (
    ActionFormError,
    action_groups,
    page_message,
    parse_action_form,
)
from app.web.benches.drawing import table_drawing
from app.web.benches.formatting import format_hms, key_readings
from app.web.benches.panels import LOG_ROWS, instruments, log_rows, strip_chart
from app.web.templating import render

__all__ = ["EARTH_LABELS", "READOUT_LABELS", "router"]

router = APIRouter(include_in_schema=False, dependencies=[Depends(csrf_guard)])

SupervisorPage = Annotated[User, Depends(require_page_role(Role.supervisor))]

EARTH_LABELS = {"wgs84": "WGS-84", "bott1971": "Bott 1971 (thesis constants)"}


# --- pages --------------------------------------------------------------------------------------


def _bench_context(
    request: Request,
    session: Session,
    bench_id: BenchIdPath,
    user: User,
    *,
    chart_sequence: int | None = None,
    feedback: Mapping[str, dict[str, Any]] | None = None,
) -> dict[str, Any]:
    data = bench_views.bench_page_data(
        session,
        bench_id,
        log_rows=LOG_ROWS,
        drift_run_sequence=chart_sequence,
        with_truth=user.role.at_least(Role.supervisor),
        refresh=feedback is not None,
    )
    record, public, show_truth = data.record, data.public, data.truth is not None
    table = public.table or {}
    platform = public.platform
    context: dict[str, Any] = {
        "title": record.name,
        "bench": public,
        "record": record,
        "site": data.site,
        "readout_labels": READOUT_LABELS,
        "earth_labels": EARTH_LABELS,
        "clock": format_hms(public.sim_time_s),
        "drawing": table_drawing(table, platform is not None),
        "platform": platform,
        "instruments": instruments(data.instruments, data.units, platform),
        "log": log_rows(data.recent_events),
        "event_count": data.event_count,
        "log_limit": LOG_ROWS,
        "chart": strip_chart(data.drift_run, data.units, platform),
        "groups": action_groups(
            table,
            [u.model_dump() for u in public.shelf],
            supervisor=show_truth,
            state={"mode": public.mode},
        ),
        "shelf": public.shelf,
        "shelf_faults": {
            (u["model"], u["serial"]): u["faults"] for u in (data.truth or {}).get("shelf", [])
        },
        "data_sheet": data.data_sheet,
        "feedback": feedback or {},
        "show_truth": show_truth,
        "acceptance": data.acceptance,
    }
    if data.truth is not None:
        context.update({"truth": data.truth, "grade": data.grade})
    return context


@router.get("/benches/{bench_id}")
async def bench_page(
    request: Request,
    bench_id: BenchIdPath,
    user: PageUser,
    session: SessionDep,
    run: int | None = None,
) -> Response:
    # The bench's stored stamp first (one indexed query; awaited on the loop, as the session
    # check), then the render made at that stamp for this viewer, else a new one in a thread.
    stamp = await svc.bench_stamp_async(session, bench_id)
    key = page_cache.page_key(user, request, "page", bench_id, run)
    html = page_cache.pages.get(key, stamp)
    if html is None:
        html = await run_in_threadpool(_render_bench_page, request, session, bench_id, user, run)
    response = HTMLResponse(page_cache.with_csrf(html, request))
    response.headers["Vary"] = "HX-Request"
    return response


def _render_bench_page(
    request: Request, session: Session, bench_id: int, user: User, run: int | None
) -> str:
    """Render the bench page with the CSRF placeholder and keep it under the stamp it was
    computed at (which may be newer than the one checked before)."""
    context = _bench_context(request, session, bench_id, user, chart_sequence=run)
    token = getattr(request.state, "csrf_token", None)
    request.state.csrf_token = page_cache.CSRF_PLACEHOLDER
    try:
        response = render(request, "benches/bench.html", context, hx_block="content")
    finally:
        request.state.csrf_token = token
    html = bytes(response.body).decode()
    key = page_cache.page_key(user, request, "page", bench_id, run)
    page_cache.pages.put(key, svc.stamp_of(context["record"]), html)
    return html


@router.get("/benches/{bench_id}/strip-chart")
def bench_strip_chart(
    request: Request,
    bench_id: BenchIdPath,
    user: PageUser,
    session: SessionDep,
    sequence: int | None = None,
) -> Response:
    """The strip chart of one drift run (htmx: the ``strip_chart`` block)."""
    context = _bench_context(request, session, bench_id, user, chart_sequence=sequence)
    if sequence is not None and context["chart"] is None:
        raise HTTPException(
            status_code=404,
            detail=f"bench {bench_id} has no drift run or gyro drift test at sequence {sequence}",
        )
    return render(request, "benches/bench.html", context, hx_block="strip_chart")


@router.get("/benches/{bench_id}/truth")
def bench_truth(
    request: Request, bench_id: BenchIdPath, user: SupervisorPage, session: SessionDep
) -> Response:
    """The hidden truth and the grade (supervisor or admin only)."""
    return render(
        request,
        "benches/bench.html",
        _bench_context(request, session, bench_id, user),
        block="truth_panel",
    )


@router.get("/benches/{bench_id}/events.csv")
def bench_events_csv(bench_id: BenchIdPath, user: PageUser, session: SessionDep) -> Response:
    """The event log as CSV for the logged-in user (same columns as the REST API's)."""
    return csv_response(
        svc.events_public(session, bench_id),
        ["id", "sequence", "action", "params", "readings", "sim_time_s", "user", "at"],
        f"bench-{bench_id}-events.csv",
    )


async def _form_fields(request: Request) -> dict[str, str]:
    form = await request.form()
    return {k: v[:500] for k, v in form.items() if isinstance(v, str)}


FormFields = Annotated[dict[str, str], Depends(_form_fields)]


@router.post("/benches/{bench_id}/actions")
def bench_action(
    request: Request,
    bench_id: BenchIdPath,
    user: PageUser,
    session: SessionDep,
    form: FormFields,
) -> Response:
    """Apply one action from a control form; htmx gets the live block (or the error box)."""
    record = svc.get_bench(session, bench_id)
    name = (form.get("action") or "").strip()
    status = 200
    feedback: dict[str, Any]
    try:
        action, params, expected = parse_action_form(form)
        applied = svc.act(
            session,
            bench_id,
            action=action,
            params=params,
            actor=user.username,
            expected_sequence=expected,
            role=user.role,
        )
        feedback = {
            "ok": True,
            "sequence": applied.event.sequence,
            "sim_time": format_hms(applied.event.sim_time_s),
            "readings": key_readings(applied.readings),
        }
    except ActionFormError as exc:
        status, feedback = 422, {"ok": False, "status": 422, "message": page_message(exc.message)}
    except NotFound:
        raise
    except DomainError as exc:
        status = status_for(exc)
        # the API's message with action names written as the controls' titles (display only)
        feedback = {"ok": False, "status": status, "message": page_message(exc.message)}
        if isinstance(exc, Stale):
            feedback["stale"] = True
    target = name if name in ACTIONS else "general"
    htmx = bool(request.headers.get("hx-request"))
    if not feedback["ok"] and htmx and not feedback.get("stale"):
        context = {"fb_name": target, "fb": feedback, "record": record}
        return render(
            request,
            "benches/bench.html",
            context,
            block="action_error",
            status_code=status,
            headers={"HX-Retarget": f"#fb-{target}", "HX-Reswap": "innerHTML"},
        )
    context = _bench_context(
        request,
        session,
        bench_id,
        user,
        feedback={target: feedback},
    )
    context.update({"fb_name": target, "fb": feedback})
    return render(
        request,
        "benches/bench.html",
        context,
        status_code=status,
        hx_block="action_response",
    )


# --- the list and the create form ----------------------------------------------------------------


def _benches_page(
    request: Request,
    session: Session,
    user: User,
    *,
    errors: dict[str, str] | None = None,
    values: dict[str, str] | None = None,
    status_code: int = 200,
) -> Response:
    rows = [{"record": r.bench, "platform": r.platform} for r in bench_views.bench_list(session)]
    sites = site_service.list_sites(session)
    # The seed field is a supervisor's or admin's (training replays); blank draws one at random.
    can_seed = svc.may_see_seed(user.role)
    defaults = {
        "name": "",
        "latitude_deg": "",
        "seed": "",
        "readout_device": "synchro_bridge",
        "earth_preset": "wgs84",
        "site_id": "",
    }
    return render(
        request,
        "benches/list.html",
        {
            "title": "Benches",
            "rows": rows,
            "sites": sites,
            "site_names": {s.id: s.name for s in sites},
            "errors": errors or {},
            "values": {**defaults, **(values or {})},
            "readout_labels": READOUT_LABELS,
            "earth_labels": {k: EARTH_LABELS.get(k, k) for k in PRESETS},
            "max_seed": MAX_SEED,
            "can_seed": can_seed,
        },
        status_code=status_code,
        hx_block="content",
    )


@router.get("/benches")
def benches_page(request: Request, user: PageUser, session: SessionDep) -> Response:
    return _benches_page(request, session, user)


def _create_errors(exc: ValidationError) -> dict[str, str]:
    errors: dict[str, str] = {}
    for err in exc.errors():
        name = str(err["loc"][0]) if err["loc"] else "name"
        message = err["msg"].removeprefix("Value error, ")
        if name == "latitude_deg" and err["type"] in (
            "greater_than_equal",
            "less_than_equal",
        ):
            message = (
                f"Must be from {-MAX_LATITUDE_DEG:g} to {MAX_LATITUDE_DEG:g}: nearer the poles "
                "a platform cannot gyrocompass."
            )
        errors.setdefault(name, message)
    return errors


@router.post("/benches")
def benches_create(
    request: Request,
    user: PageUser,
    session: SessionDep,
    name: Annotated[str, Form(max_length=200)] = "",
    latitude_deg: Annotated[str, Form(max_length=50)] = "",
    seed: Annotated[str, Form(max_length=50)] = "",
    readout_device: Annotated[str, Form(max_length=50)] = "synchro_bridge",
    earth_preset: Annotated[str, Form(max_length=50)] = "wgs84",
    site_id: Annotated[str, Form(max_length=20)] = "",
) -> Response:
    values = {
        "name": name,
        "latitude_deg": latitude_deg,
        "seed": seed,
        "readout_device": readout_device,
        "earth_preset": earth_preset,
        "site_id": site_id,
    }
    errors: dict[str, str] = {}
    site: SitePublic | None = None
    if site_id.strip():
        raw_site = site_id.strip()
        site = (
            site_service.get_site(session, int(raw_site))
            if raw_site.isdigit() and len(raw_site) < 10
            else None
        )
        if site is None:
            errors["site_id"] = "Choose a site from the list, or none."
    latitude_raw = latitude_deg.strip()
    if not latitude_raw and site is not None:
        latitude_raw = repr(site.latitude_deg)
    payload: dict[str, Any] = {
        "name": name.strip(),
        "latitude_deg": latitude_raw,
        "seed": seed.strip() or None,  # blank: the server draws one
        "readout_device": readout_device,
        "earth_preset": earth_preset,
        "site_id": site.id if site is not None else None,
    }
    body: BenchCreate | None = None
    try:
        body = BenchCreate.model_validate(payload, strict=False)  # form values are text
    except ValidationError as exc:
        for key, message in _create_errors(exc).items():
            errors.setdefault(key, message)
    if not latitude_raw:
        errors["latitude_deg"] = "Enter the latitude in degrees (north positive), or choose a site."
    status_code = 422
    if body is not None and not errors:
        try:
            record = svc.create_bench(session, body, actor=user.username, role=user.role)
            return RedirectResponse(f"/benches/{record.id}", status_code=303)
        except Forbidden as exc:  # a technician posted a seed (the form has no such field)
            errors["seed"], status_code = exc.message, status_for(exc)
            values["seed"] = ""
        except Invalid as exc:
            errors[exc.field if exc.field in values else "latitude_deg"] = exc.message
    if not svc.may_see_seed(user.role):
        values["seed"] = ""  # never echo a seed into a technician's page
    return _benches_page(
        request, session, user, errors=errors, values=values, status_code=status_code
    )
