"""HTTP load benchmark (issue 7 §1): the app under ``wrk`` against a bare FastAPI echo.

Run with ``make bench``, ``python -m benchmarks http`` or, alone and with options,
``python -m benchmarks.bench_http --duration 5``. It starts, in the same run and on 127.0.0.1:

* the baseline, :mod:`benchmarks.echo_app` (``GET /echo`` and ``POST /echo``) under uvicorn with
  one worker;
* Surveyless under uvicorn with one worker on a fresh temporary SQLite database with the demo
  seeded, an API token from ``surveyless token add technician``, and a page session from the
  login form; and again on a fresh PostgreSQL database when ``SURVEYLESS_BENCH_POSTGRES_URL`` is
  set (a database is created beside the one it names and dropped afterwards).

``wrk`` (``apt-get install -y wrk``) drives ``POST /api/v1/analysis/acceptance``,
``POST /api/v1/analysis/error-budget``, ``GET /api/v1/benches/{id}``, the running average of a bench with 100 000 results
(``GET /api/v1/benches/{id}/running-average``), the bench page ``GET /benches/{id}``, a run's
page and its step fragment (``GET /runs/{id}/step``) at 32 connections, and a bench action (``read_compass``, always allowed on
the demo bench) on one bench at 4. Each throughput is a ratio to the echo's measured in the same
run (echo GET for GETs, echo POST at the same connection count for POSTs), because absolute
figures depend on the machine. The goals: analysis ≥ 0.5× bare with p99 ≤ 100 ms, the step
fragment ≥ 0.3×, reads p99 ≤ 100 ms, the action p99 ≤ 50 ms at 4 connections, and no errors (non-2xx/3xx answers,
socket errors, timeouts) anywhere; each is printed PASS or MISS, followed by the server's log
lines mentioning "database is locked" or "QueuePool limit". Every process the benchmark starts
is stopped when it ends, also on Ctrl-C.

The last column, ``cpu µs``, is the server process's CPU time per answered request during the
measured run (Linux, from ``/proc``; the PostgreSQL server's own work is not in it). On a busy
machine throughput and latency move with whatever else runs, the echo's too; the CPU per
request moves much less, so compare it with the echo's to see what a request costs the app.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import Any

import httpx

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.servers import (
    DEMO_TECHNICIAN,
    Server,
    echo_server,
    lock_error_lines,
    surveyless_server,
)

__all__ = ["Figure", "main", "run"]

POSTGRES_ENV = "SURVEYLESS_BENCH_POSTGRES_URL"
WRK = os.environ.get("SURVEYLESS_WRK", "wrk")
DEMO_BENCH_NAME = "Demo bench 1"
ACCEPTANCE_BODY = {
    "platform_sigma_arcmin": 8.5,
    "acceptance_limit_arcmin": 17.0,
    "platforms_averaged": 4,
}
ERROR_BUDGET_BODY = {"latitude_deg": 37.9514}
#: Cheap actions tried in turn; the first the demo bench accepts (2xx) is benchmarked.
ACTION_CANDIDATES: tuple[dict[str, Any], ...] = (
    {"action": "read_compass"},
    {"action": "set_table", "azimuth_deg": 0.0},
    {"action": "tap_barrel", "direction": "cw"},
)
ANALYSIS_MIN_RATIO = 0.5
#: A procedure step fragment's throughput against the bare echo's (issue 11).
STEP_MIN_RATIO = 0.3
ANALYSIS_P99_MS = 100.0
READ_P99_MS = 100.0
ACTION_P99_MS = 50.0

_LUA_DONE = """
done = function(summary, latency, requests)
  local e = summary.errors
  io.write(string.format(
    'WRKJSON {"requests": %d, "duration_us": %d, "connect": %d, "read": %d, "write": %d, '
    .. '"status": %d, "timeout": %d, "p50_us": %.1f, "p99_us": %.1f, "max_us": %.1f}\\n',
    summary.requests, summary.duration, e.connect, e.read, e.write, e.status, e.timeout,
    latency:percentile(50), latency:percentile(99), latency.max))
end
"""


@dataclass
class Target:
    """One thing to load: a request and the connections to use."""

    label: str
    server: Server
    method: str
    path: str
    connections: int
    body: dict[str, Any] | None = None
    headers: dict[str, str] = field(default_factory=dict)

    def lua(self) -> str:
        lines = [f'wrk.method = "{self.method}"']
        if self.body is not None:
            lines.append(f"wrk.body = [==[{json.dumps(self.body)}]==]")
            lines.append('wrk.headers["Content-Type"] = "application/json"')
        for name, value in self.headers.items():
            lines.append(f'wrk.headers["{name}"] = [==[{value}]==]')
        return "\n".join(lines) + "\n" + _LUA_DONE


@dataclass
class Figure:
    """What ``wrk`` measured for one target."""

    label: str
    connections: int
    requests: int
    duration_s: float
    p50_ms: float
    p99_ms: float
    max_ms: float
    non_2xx: int
    socket_errors: int
    baseline: str = ""
    ratio: float | None = None
    cpu_us: float | None = None
    """The server process's CPU time per answered request (Linux), None where unknown."""

    @property
    def rps(self) -> float:
        return self.requests / self.duration_s if self.duration_s > 0 else 0.0

    @property
    def errors(self) -> int:
        return self.non_2xx + self.socket_errors


def _cpu_s(pid: int) -> float | None:
    """User + system CPU seconds of process ``pid`` so far (from /proc), None elsewhere."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


def _wrk(target: Target, duration_s: float, workdir: Path, timeout_s: float) -> Figure:
    script = workdir / f"{abs(hash((target.label, target.server.name))):x}.lua"
    script.write_text(target.lua())
    threads = min(2, target.connections)
    command = [
        WRK,
        f"-t{threads}",
        f"-c{target.connections}",
        f"-d{max(1, round(duration_s))}s",
        f"--timeout={max(1, round(timeout_s))}s",
        "-s",
        str(script),
        target.server.url + target.path,
    ]
    cpu_before = _cpu_s(target.server.process.pid)
    result = subprocess.run(
        command, capture_output=True, text=True, timeout=duration_s + timeout_s + 60, check=False
    )
    cpu_after = _cpu_s(target.server.process.pid)
    line = next((x for x in result.stdout.splitlines() if x.startswith("WRKJSON ")), None)
    if result.returncode != 0 or line is None:
        raise RuntimeError(f"wrk failed ({result.returncode}):\n{result.stdout}{result.stderr}")
    raw = json.loads(line.removeprefix("WRKJSON "))
    if raw["requests"] == 0:  # nothing answered within the run: the latency is unbounded
        raw.update(p50_us=math.inf, p99_us=math.inf, max_us=math.inf)
    return Figure(
        label=target.label,
        connections=target.connections,
        requests=raw["requests"],
        duration_s=raw["duration_us"] / 1e6,
        p50_ms=raw["p50_us"] / 1e3,
        p99_ms=raw["p99_us"] / 1e3,
        max_ms=raw["max_us"] / 1e3,
        non_2xx=raw["status"],
        socket_errors=raw["connect"] + raw["read"] + raw["write"] + raw["timeout"],
        cpu_us=(
            (cpu_after - cpu_before) / raw["requests"] * 1e6
            if cpu_before is not None and cpu_after is not None and raw["requests"]
            else None
        ),
    )


def _check_once(target: Target) -> None:
    """One request with httpx first: the target must answer 2xx (wrk counts 3xx as fine)."""
    response = httpx.request(
        target.method,
        target.server.url + target.path,
        json=target.body,
        headers=target.headers,
        timeout=60,
    )
    if not response.is_success:
        raise RuntimeError(
            f"{target.label}: {target.method} {target.path} answered {response.status_code}: "
            f"{response.text[:300]}"
        )


def _login_cookie(server: Server) -> str:
    """Log the demo technician in through the form (CSRF double-submit cookie)."""
    import re

    with httpx.Client(base_url=server.url, follow_redirects=False, timeout=60) as client:
        page = client.get("/login")
        match = re.search(r'name="csrf_token" value="([^"]+)"', page.text)
        if page.status_code != 200 or match is None:
            raise RuntimeError(f"login page: {page.status_code} without a CSRF field")
        username, password = DEMO_TECHNICIAN
        answer = client.post(
            "/login",
            data={"username": username, "password": password, "csrf_token": match.group(1)},
        )
        if answer.status_code != 303:
            raise RuntimeError(f"login failed: {answer.status_code} {answer.text[:300]}")
        cookies = "; ".join(f"{k}={v}" for k, v in client.cookies.items())
    return cookies


def _demo_bench_id(server: Server, auth: dict[str, str]) -> int:
    listing = httpx.get(server.url + "/api/v1/benches", headers=auth, timeout=60)
    listing.raise_for_status()
    for bench in listing.json()["data"]:
        if bench["name"] == DEMO_BENCH_NAME:
            return int(bench["id"])
    raise RuntimeError(f"no bench named {DEMO_BENCH_NAME!r}: {listing.text[:300]}")


def _allowed_action(server: Server, auth: dict[str, str], bench_id: int) -> dict[str, Any]:
    answers = []
    for body in ACTION_CANDIDATES:
        response = httpx.post(
            f"{server.url}/api/v1/benches/{bench_id}/actions", json=body, headers=auth, timeout=60
        )
        if response.is_success:
            return body
        answers.append(f"{body['action']}: {response.status_code}")
    raise RuntimeError(f"no cheap action is allowed on the demo bench ({', '.join(answers)})")


def _step_run(server: Server, auth: dict[str, str], bench_id: int) -> int:
    """A table-leveling run on the demo bench, on its reading step with a reading taken and the
    step's bench controls showing: the step page under load (issue 11: ≥ 0.3× bare)."""
    base = f"{server.url}/api/v1/runs"
    run = httpx.post(
        base, json={"procedure": "table_leveling", "bench_id": bench_id}, headers=auth, timeout=60
    )
    run.raise_for_status()
    run_id = int(run.json()["id"])
    for path, body in (
        ("decisions", {"step": "clear_platen"}),
        (
            "measurements",
            {"step": "level", "name": "level_0_div", "source": "entered", "value": 1.5},
        ),
    ):
        httpx.post(
            f"{base}/{run_id}/{path}", json=body, headers=auth, timeout=60
        ).raise_for_status()
    return run_id


#: Results on the running-average target's bench (issue 11: the running average with 100 000).
RUNNING_AVERAGE_RESULTS = 100_000


def _logbook_bench(server: Server, auth: dict[str, str], n: int) -> int:
    """A bench of its own with ``n`` gyrocompass results, stored in bulk into the server's
    database from here (``benchmarks.bench_logbook``: the rows the service would store, without
    their audit entries, which the running average never reads)."""
    from sqlalchemy.orm import sessionmaker

    from app.db.session import make_engine
    from benchmarks.bench_logbook import _bulk_results

    r = httpx.post(
        f"{server.url}/api/v1/benches",
        json={"name": "Logbook load bench", "latitude_deg": 40.0},
        headers=auth,
        timeout=60,
    )
    r.raise_for_status()
    bench_id = int(r.json()["id"])
    engine = make_engine(server.database_url)
    try:
        _bulk_results(sessionmaker(bind=engine), bench_id, n, seed=11)
    finally:
        engine.dispose()
    return bench_id


def _app_targets(server: Server, connections: int, action_connections: int) -> list[Target]:
    auth = {"Authorization": f"Bearer {server.token}"}
    bench_id = _demo_bench_id(server, auth)
    action = _allowed_action(server, auth, bench_id)
    cookie = _login_cookie(server)
    run_id = _step_run(server, auth, bench_id)
    logbook_bench = _logbook_bench(server, auth, RUNNING_AVERAGE_RESULTS)
    return [
        Target(
            "acceptance",
            server,
            "POST",
            "/api/v1/analysis/acceptance",
            connections,
            ACCEPTANCE_BODY,
            auth,
        ),
        Target(
            "error-budget",
            server,
            "POST",
            "/api/v1/analysis/error-budget",
            connections,
            ERROR_BUDGET_BODY,
            auth,
        ),
        Target(
            "GET bench (API)", server, "GET", f"/api/v1/benches/{bench_id}", connections, None, auth
        ),
        Target(
            "running average (100k)",
            server,
            "GET",
            f"/api/v1/benches/{logbook_bench}/running-average",
            connections,
            None,
            auth,
        ),
        Target(
            "GET bench page",
            server,
            "GET",
            f"/benches/{bench_id}",
            connections,
            None,
            {"Cookie": cookie},
        ),
        Target(
            "step page",
            server,
            "GET",
            f"/runs/{run_id}",
            connections,
            None,
            {"Cookie": cookie},
        ),
        Target(
            "step fragment",
            server,
            "GET",
            f"/runs/{run_id}/step",
            connections,
            None,
            {"Cookie": cookie, "HX-Request": "true"},
        ),
        Target(
            f"action {action['action']}",
            server,
            "POST",
            f"/api/v1/benches/{bench_id}/actions",
            action_connections,
            action,
            auth,
        ),
    ]


@dataclass
class Goal:
    text: str
    met: bool
    value: str


def goals(figure: Figure) -> list[Goal]:
    """The issue's goals that apply to one figure."""
    if figure.requests == 0:
        return [Goal("any answer at all", False, "none within the run: the server stalled")]
    out = [Goal("0 errors", figure.errors == 0, f"{figure.errors}")]
    if figure.label in {"acceptance", "error-budget"}:
        ratio = figure.ratio or 0.0
        out.append(
            Goal(f"≥ {ANALYSIS_MIN_RATIO:g}× bare", ratio >= ANALYSIS_MIN_RATIO, f"{ratio:.3f}×")
        )
        out.append(
            Goal(
                f"p99 ≤ {ANALYSIS_P99_MS:g} ms",
                figure.p99_ms <= ANALYSIS_P99_MS,
                f"{figure.p99_ms:.1f} ms",
            )
        )
    elif figure.label in ("step page", "step fragment"):
        ratio = figure.ratio or 0.0
        if figure.label == "step fragment":  # issue 11's figure; the whole page is shown beside
            out.append(
                Goal(f"≥ {STEP_MIN_RATIO:g}× bare", ratio >= STEP_MIN_RATIO, f"{ratio:.3f}×")
            )
        out.append(
            Goal(
                f"p99 ≤ {READ_P99_MS:g} ms", figure.p99_ms <= READ_P99_MS, f"{figure.p99_ms:.1f} ms"
            )
        )
    elif figure.label.startswith(("GET bench", "running average")):
        out.append(
            Goal(
                f"p99 ≤ {READ_P99_MS:g} ms", figure.p99_ms <= READ_P99_MS, f"{figure.p99_ms:.1f} ms"
            )
        )
    elif figure.label.startswith("action"):
        out.append(
            Goal(
                f"p99 ≤ {ACTION_P99_MS:g} ms at {figure.connections} connections",
                figure.p99_ms <= ACTION_P99_MS,
                f"{figure.p99_ms:.1f} ms",
            )
        )
    return out


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """Let SIGTERM unwind like Ctrl-C (and Ctrl-C raise even where a shell ignored SIGINT for
    a background job), so the servers are stopped either way."""

    def handler(_signum: int, _frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    previous_term = signal.signal(signal.SIGTERM, handler)
    previous_int = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous_term)
        signal.signal(signal.SIGINT, previous_int)


def _wait_for_wrk(wait_s: float) -> str:
    deadline = time.monotonic() + wait_s
    while True:
        found = shutil.which(WRK)
        if found:
            return found
        if time.monotonic() >= deadline:
            raise SystemExit(f"wrk not found ({WRK}): apt-get install -y wrk")
        time.sleep(2)


def run(
    *,
    duration_s: float = 10.0,
    warmup_s: float = 1.0,
    connections: int = 32,
    action_connections: int = 4,
    postgres_url: str | None = None,
    timeout_s: float = 10.0,
    wait_for_wrk_s: float = 0.0,
) -> dict[str, Any]:
    """Start the servers, load each target with wrk, stop everything; return the figures.

    Parameters
    ----------
    duration_s : float, optional
        Seconds of load per target (default 10).
    warmup_s : float, optional
        Seconds of unmeasured load before each target (default 1; 0 for none).
    connections : int, optional
        Connections for the analysis and read targets (default 32).
    action_connections : int, optional
        Connections for the bench action, all on one bench (default 4).
    postgres_url : str, optional
        Also run the app on a fresh database beside this PostgreSQL one.
    timeout_s : float, optional
        wrk's per-request timeout; slower answers count as errors (default 10).
    wait_for_wrk_s : float, optional
        How long to wait for ``wrk`` to appear (it may be installing), default 0.

    Returns
    -------
    dict
        ``figures`` (a list of :class:`Figure`, per server label), ``lock_lines`` (server label →
        log lines mentioning "database is locked" or "QueuePool limit").
    """
    _wait_for_wrk(wait_for_wrk_s)
    backends = [("sqlite", None)] + ([("postgresql", postgres_url)] if postgres_url else [])
    figures: dict[str, list[Figure]] = {}
    lock_lines: dict[str, list[str]] = {}
    with (
        _sigterm_as_interrupt(),
        tempfile.TemporaryDirectory(prefix="surveyless-bench-") as tmp,
    ):
        workdir = Path(tmp)

        def measure(target: Target) -> Figure:
            _check_once(target)
            if warmup_s > 0:
                _wrk(target, warmup_s, workdir, timeout_s)
            return _wrk(target, duration_s, workdir, timeout_s)

        with echo_server(workdir) as echo:
            baselines = {
                ("GET", connections): measure(
                    Target("echo GET", echo, "GET", "/echo", connections)
                ),
                ("POST", connections): measure(
                    Target("echo POST", echo, "POST", "/echo", connections, ACCEPTANCE_BODY)
                ),
            }
            if action_connections != connections:
                baselines[("POST", action_connections)] = measure(
                    Target("echo POST", echo, "POST", "/echo", action_connections, ACCEPTANCE_BODY)
                )
        figures["bare FastAPI echo"] = list(baselines.values())
        for name, url in backends:
            with surveyless_server(f"surveyless-{name}", postgres_url=url, log_dir=workdir) as app:
                rows = []
                for target in _app_targets(app, connections, action_connections):
                    figure = measure(target)
                    base = baselines[(target.method, target.connections)]
                    figure.baseline = f"{base.label} @{base.connections}"
                    figure.ratio = figure.rps / base.rps if base.rps else None
                    rows.append(figure)
                figures[f"Surveyless on {name}"] = rows
                lock_lines[name] = lock_error_lines(app)
    return {"figures": figures, "lock_lines": lock_lines}


def report(results: dict[str, Any]) -> str:
    """The figures as a plain-text table, the goals PASS/MISS, and the lock lines."""
    out = [
        f"{'target':<24}{'conns':>6}{'req/s':>10}{'× bare':>9}{'p50 ms':>9}{'p99 ms':>9}"
        f"{'max ms':>9}{'non-2xx':>9}{'sock err':>9}{'cpu µs':>9}"
    ]
    for server, rows in results["figures"].items():
        out.append(f"-- {server}")
        for f in rows:
            ratio = f"{f.ratio:.3f}" if f.ratio is not None else "-"
            cpu = f"{f.cpu_us:.0f}" if f.cpu_us is not None else "-"
            out.append(
                f"{f.label:<24}{f.connections:>6}{f.rps:>10.1f}{ratio:>9}{f.p50_ms:>9.1f}"
                f"{f.p99_ms:>9.1f}{f.max_ms:>9.1f}{f.non_2xx:>9}{f.socket_errors:>9}{cpu:>9}"
            )
    out.append("")
    out.append("Goals (issue 7 §1):")
    for server, rows in results["figures"].items():
        if server.startswith("bare"):
            continue
        for f in rows:
            for goal in goals(f):
                verdict = "PASS" if goal.met else "MISS"
                out.append(f"  {verdict}  {server}: {f.label}: {goal.text} ({goal.value})")
    out.append("")
    for name, lines in results["lock_lines"].items():
        out.append(
            f'Server log lines with "database is locked" or "QueuePool" ({name}): {len(lines)}'
        )
        for line in dict.fromkeys(x.strip()[:200] for x in lines[:200]):
            out.append(f"  {line}")
    return "\n".join(out)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.bench_http", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--duration", type=float, default=10.0, help="seconds per target (10)")
    parser.add_argument("--warmup", type=float, default=1.0, help="unmeasured seconds first (1)")
    parser.add_argument("--connections", type=int, default=32, help="for analysis and reads (32)")
    parser.add_argument(
        "--action-connections", type=int, default=4, help="for the bench action (4)"
    )
    parser.add_argument("--timeout", type=float, default=10.0, help="wrk request timeout, s (10)")
    parser.add_argument(
        "--postgres",
        default=os.environ.get(POSTGRES_ENV) or None,
        help=f"PostgreSQL URL to run on as well (default ${POSTGRES_ENV})",
    )
    parser.add_argument(
        "--wait-for-wrk", type=float, default=0.0, help="seconds to wait for wrk to appear (0)"
    )
    args = parser.parse_args(list(argv) if argv is not None else [])
    try:
        results = run(
            duration_s=args.duration,
            warmup_s=args.warmup,
            connections=args.connections,
            action_connections=args.action_connections,
            postgres_url=args.postgres,
            timeout_s=args.timeout,
            wait_for_wrk_s=args.wait_for_wrk,
        )
    except KeyboardInterrupt:
        print("interrupted: every server the benchmark started is stopped", file=sys.stderr)
        return 130
    print(report(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
