"""A procedure step page on a long bench (issue 10: a step renders in ≤ 50 ms server time on a
bench with 5 000 events; no page reads a whole event log to show its last readings).

A temporary SQLite database gets a bench with 5 000 events (the mix of ``bench_bench``) and an
accelerometer bias nulling run on it, on its second step with both readings taken and the live
analysis showing. Timed in process through the app (``TestClient``: the server's own time plus
the in-process transport): ``GET /runs/{id}`` (the whole run page), ``GET /api/v1/runs/{id}``,
and as the baseline measured in the same run, a bare FastAPI echo through the same transport.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

from fastapi.testclient import TestClient
from sqlalchemy.orm import sessionmaker

from app.config import Settings
from app.db.migrate import upgrade
from app.db.models import Role
from app.db.session import make_engine
from app.main import create_app
from app.services.accounts import add_user, issue_token
from app.sim import Bench, BenchConfig
from benchmarks.bench_bench import _populate
from benchmarks.echo_app import app as echo_app
from tests.conftest import csrf_from

PASSWORD = "benchmark-password-1"


def _times(
    client: TestClient, path: str, repeat: int, headers: dict[str, str] | None = None
) -> list[float]:
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = client.get(path, headers=headers)
        out.append(time.perf_counter() - t0)
        assert r.status_code == 200, (path, r.status_code, r.text[:200])
    return out


def run(n_events: int = 5000, repeat: int = 40) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        url = f"sqlite:///{Path(tmp) / 'run.db'}"
        upgrade(url)
        engine = make_engine(url)
        factory = sessionmaker(bind=engine, expire_on_commit=False)
        bench_id = _populate(factory, n_events)
        with factory() as session:
            user = add_user(session, username="tech", password=PASSWORD, role=Role.technician)
            issued = issue_token(session, user, label="bench")
            session.commit()
        settings = Settings(database_url=url, var_dir=Path(tmp) / "var", secret_key="k" * 48)
        app = create_app(settings, engine=engine)
        serial = Bench.new(BenchConfig(latitude_deg=40.0, seed=3)).shelf()[0]["serial"]
        api = {"headers": {"Authorization": f"Bearer {issued.token}"}}
        with TestClient(app) as client:
            page = client.get("/login")
            client.post(
                "/login",
                data={"username": "tech", "password": PASSWORD, "csrf_token": csrf_from(page.text)},
            )
            run = client.post(
                "/api/v1/runs",
                json={
                    "procedure": "accelerometer_bias_nulling",
                    "bench_id": bench_id,
                    "platform_serial": serial,
                },
                **api,
            )
            if run.status_code != 201:
                raise RuntimeError(run.text)
            run_id = run.json()["id"]
            for action, params in (
                ("unmount_platform", {}),
                ("mount_platform", {"model": "LN-12", "serial": serial}),
                ("set_mode", {"mode": "manual"}),
            ):
                client.post(
                    f"/api/v1/runs/{run_id}/actions",
                    json={"action": action, "params": params},
                    **api,
                )
            client.post(f"/api/v1/runs/{run_id}/decisions", json={"step": "manual_gimbals"}, **api)
            for o in ("up", "down"):
                r = client.post(
                    f"/api/v1/runs/{run_id}/measurements",
                    json={"step": "null_north", "name": f"north_{o}_g", "source": "simulated"},
                    **api,
                )
                assert r.status_code == 201, r.text
            _times(client, f"/runs/{run_id}", 3)  # warm
            page = _times(client, f"/runs/{run_id}", repeat)
            api_times = _times(client, f"/api/v1/runs/{run_id}", repeat, api["headers"])
        with TestClient(echo_app) as bare:
            base = _times(bare, "/echo", repeat)
        engine.dispose()
    med = statistics.median
    return {
        "events": float(n_events),
        "page_p50_ms": med(page) * 1e3,
        "page_max_ms": max(page) * 1e3,
        "api_p50_ms": med(api_times) * 1e3,
        "bare_p50_ms": med(base) * 1e3,
        "page_over_bare": med(page) / med(base),
    }


def main() -> None:
    r = run()
    print(f"bench with {r['events']:.0f} events, accelerometer bias nulling run on step 2")
    print(
        f"  GET /runs/{{id}} (step page)   p50 {r['page_p50_ms']:.1f} ms, max {r['page_max_ms']:.1f} ms (goal ≤ 50 ms)"
    )
    print(f"  GET /api/v1/runs/{{id}}          p50 {r['api_p50_ms']:.1f} ms")
    print(
        f"  bare FastAPI echo (baseline)   p50 {r['bare_p50_ms']:.2f} ms; page / bare = {r['page_over_bare']:.0f}×"
    )


if __name__ == "__main__":
    main()
