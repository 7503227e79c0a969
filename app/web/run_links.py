"""The bench page's panel of procedure runs: the run in progress one click away.

The bench page is cached under the bench's stamp, which a run's records do not change, so the
panel is its own fragment, fetched by htmx when the page loads (without script, the panel's
link leads to the runs of the bench).
"""

from __future__ import annotations

from fastapi import APIRouter, Depends, Request
from fastapi.responses import Response

from app.deps import BenchIdPath, PageUser, SessionDep, csrf_guard
from app.services import runs as svc
from app.web.templating import render

router = APIRouter(include_in_schema=False, dependencies=[Depends(csrf_guard)])


@router.get("/benches/{bench_id}/runs-panel")
def runs_panel(
    request: Request, bench_id: BenchIdPath, user: PageUser, session: SessionDep
) -> Response:
    active = svc.list_runs(session, bench_id=bench_id, status="in_progress", limit=10).data
    recent = [
        r
        for r in svc.list_runs(session, bench_id=bench_id, limit=6).data
        if r.status != "in_progress"
    ]
    return render(
        request,
        "procedures/_bench_runs.html",
        {"bench_id": bench_id, "active": active, "recent": recent[:5]},
    )
