"""A soak (issue 11): the app under the benchmark's load for ten minutes, errors and memory.

``python -m benchmarks.soak`` (``--minutes 10`` by default, ``--postgres URL`` to soak on a
fresh PostgreSQL database instead of SQLite). One uvicorn worker on a fresh database with the
demo seeded, as :mod:`benchmarks.bench_http` starts it; then, all at once and for the whole
soak, ``wrk`` at 32 connections split over ``POST /api/v1/analysis/acceptance``,
``GET /api/v1/benches/{id}``, the bench page and a run's step fragment (8 each), and a bench
action on the same bench at 4. Every ``--sample`` seconds the server's resident memory
(``VmRSS`` from ``/proc``) is read.

Reported: each stream's requests, errors and p99; the server's RSS after the first minute (the
caches filled: the start) and at the end, with the largest seen; the server log's lines that
mention "database is locked", "QueuePool" or a traceback. The goals: 0 errors, no such lines,
and memory flat: the end within 10 % (and 20 MB) of the start.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from benchmarks.bench_http import Figure, Target, _app_targets, _check_once, _wait_for_wrk, _wrk
from benchmarks.servers import lock_error_lines, surveyless_server

#: Which of bench_http's targets the soak loads, with how many connections each.
STREAMS = {
    "acceptance": 8,
    "GET bench (API)": 8,
    "GET bench page": 8,
    "step fragment": 8,
}
ACTION_CONNECTIONS = 4
#: "Flat": the end's RSS within this fraction of the start's, and this many MB.
FLAT_FRACTION = 0.10
FLAT_MB = 20.0


def _rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def soak(minutes: float, postgres_url: str | None, sample_s: float) -> dict[str, object]:
    _wait_for_wrk(0.0)
    duration = minutes * 60.0
    with tempfile.TemporaryDirectory(prefix="surveyless-soak-") as tmp:
        workdir = Path(tmp)
        name = "postgresql" if postgres_url else "sqlite"
        with surveyless_server(f"soak-{name}", postgres_url=postgres_url, log_dir=workdir) as app:
            targets = _app_targets(app, 32, ACTION_CONNECTIONS)
            chosen: list[Target] = []
            for t in targets:
                if t.label in STREAMS:
                    t.connections = STREAMS[t.label]
                    chosen.append(t)
                elif t.label.startswith("action "):
                    chosen.append(t)
            for t in chosen:
                _check_once(t)
            pid = app.process.pid
            samples: list[tuple[float, float]] = []
            stop = threading.Event()

            def sampler() -> None:
                t0 = time.monotonic()
                while not stop.is_set():
                    rss = _rss_mb(pid)
                    if rss is not None:
                        samples.append((time.monotonic() - t0, rss))
                    stop.wait(sample_s)

            watcher = threading.Thread(target=sampler, daemon=True)
            watcher.start()
            with ThreadPoolExecutor(len(chosen)) as pool:
                futures = [pool.submit(_wrk, t, duration, workdir, 10.0) for t in chosen]
                figures: list[Figure] = [f.result() for f in futures]
            stop.set()
            watcher.join()
            log = app.log_text().splitlines()
            bad_lines = lock_error_lines(app) + [x for x in log if "Traceback" in x]
    start = next((rss for t, rss in samples if t >= min(60.0, duration / 2)), samples[0][1])
    return {
        "backend": name,
        "minutes": minutes,
        "figures": figures,
        "rss_start_mb": start,
        "rss_end_mb": samples[-1][1],
        "rss_max_mb": max(rss for _t, rss in samples),
        "rss_by_minute": [
            next((rss for t, rss in samples if t >= 60.0 * m), samples[-1][1])
            for m in range(1, int(minutes) + 1)
        ],
        "bad_lines": bad_lines,
    }


def report(r: dict[str, object]) -> str:
    figures: list[Figure] = r["figures"]  # type: ignore[assignment]
    out = [f"soak on {r['backend']}, {r['minutes']:g} min, all streams at once"]
    out.append(f"{'stream':<24}{'conns':>6}{'requests':>10}{'req/s':>9}{'p99 ms':>9}{'errors':>8}")
    for f in figures:
        out.append(
            f"{f.label:<24}{f.connections:>6}{f.requests:>10}{f.rps:>9.1f}{f.p99_ms:>9.1f}"
            f"{f.errors:>8}"
        )
    start, end, top = r["rss_start_mb"], r["rss_end_mb"], r["rss_max_mb"]
    assert isinstance(start, float) and isinstance(end, float) and isinstance(top, float)
    flat = end <= start * (1 + FLAT_FRACTION) or end - start <= FLAT_MB
    errors = sum(f.errors for f in figures)
    bad: list[str] = r["bad_lines"]  # type: ignore[assignment]
    out.append(
        f"server RSS: {start:.1f} MB after the first minute, {end:.1f} MB at the end "
        f"(largest {top:.1f} MB)"
    )
    trend: list[float] = r["rss_by_minute"]  # type: ignore[assignment]
    out.append("RSS by minute (MB): " + ", ".join(f"{x:.0f}" for x in trend))
    out.append(f"  {'PASS' if errors == 0 else 'MISS'}  0 errors ({errors})")
    out.append(f"  {'PASS' if not bad else 'MISS'}  no lock, pool or traceback lines ({len(bad)})")
    out.append(
        f"  {'PASS' if flat else 'MISS'}  memory flat (end {end - start:+.1f} MB, "
        f"{(end / start - 1) * 100:+.1f} %)"
    )
    out.extend(f"    {x}" for x in bad[:10])
    return "\n".join(out)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.soak", description=__doc__)
    parser.add_argument("--minutes", type=float, default=10.0, help="length of the soak (10)")
    parser.add_argument("--sample", type=float, default=5.0, help="seconds between RSS reads")
    parser.add_argument("--postgres", default=None, help="soak on PostgreSQL (a fresh database)")
    args = parser.parse_args(list(argv) if argv is not None else [])
    print(report(soak(args.minutes, args.postgres, args.sample)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
