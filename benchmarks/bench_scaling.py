"""What a read costs as history grows (issue 11): the bench page and a run's step fragment at 50
and at 5 000 events on the bench, the bench list per bench at 10 and at 200 benches.

Each size gets a temporary SQLite database. The bench carries its events (the mix of
``bench_bench``) and an accelerometer bias nulling run on its second step with both readings
taken. Timed in process through the app (``TestClient``: the server's own time plus the
in-process transport), each figure as a ratio to a bare FastAPI echo timed through the same
transport in the same run:

* **warm**: nothing changed since the last request (a cache hit: one stamp lookup);
* **after a write**: a new event on the bench (a ``read_synchros`` through the API) before each
  request for the bench page, a new typed reading on the run before each step fragment. Only the
  read is timed. This is what a technician's page costs while someone works the bench.
* the bench list (``GET /benches``, the page) per bench listed, at 10 and at 200 benches.

"The same" is read as the 5 000-event figure within 1.5× the 50-event one (and 200 benches'
per-bench cost within 1.5× ten's): the noise of this machine, not a growth with history.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from fastapi.testclient import TestClient
from sqlalchemy.orm import sessionmaker

from app.config import Settings
from app.db.migrate import upgrade
from app.db.models import Role
from app.db.session import make_engine
from app.main import create_app
from app.schemas.benches import BenchCreate
from app.services.accounts import add_user, issue_token
from app.services.benches import act, create_bench
from app.sim import Bench, BenchConfig
from benchmarks.bench_bench import _populate
from benchmarks.echo_app import app as echo_app
from tests.conftest import csrf_from

PASSWORD = "benchmark-password-1"
#: How much more a figure may cost at the larger size and still count as "the same".
SAME_WITHIN = 1.5


def _timed(fn: Callable[[], Any], repeat: int, before: Callable[[], Any] | None = None) -> float:
    """Median seconds of ``fn`` over ``repeat`` calls, ``before`` run untimed ahead of each."""
    out = []
    for _ in range(repeat):
        if before is not None:
            before()
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return statistics.median(out)


def _ok(client: TestClient, path: str, **kw: Any) -> Callable[[], None]:
    def get() -> None:
        r = client.get(path, **kw)
        assert r.status_code == 200, (path, r.status_code, r.text[:200])

    return get


def _app(tmp: str) -> tuple[Any, sessionmaker[Any], str, Any]:
    url = f"sqlite:///{Path(tmp) / 'scale.db'}"
    upgrade(url)
    engine = make_engine(url)
    factory = sessionmaker(bind=engine, expire_on_commit=False)
    with factory() as session:
        user = add_user(session, username="tech", password=PASSWORD, role=Role.technician)
        issued = issue_token(session, user, label="bench")
        session.commit()
    settings = Settings(database_url=url, var_dir=Path(tmp) / "var", secret_key="k" * 48)
    return create_app(settings, engine=engine), factory, issued.token, engine


def _login(client: TestClient) -> None:
    page = client.get("/login")
    client.post(
        "/login",
        data={"username": "tech", "password": PASSWORD, "csrf_token": csrf_from(page.text)},
    )


def bench_and_run(n_events: int, repeat: int) -> dict[str, float]:
    """Milliseconds of the bench page and the step fragment, warm and after a write."""
    with tempfile.TemporaryDirectory() as tmp:
        app, factory, token, engine = _app(tmp)
        bench_id = _populate(factory, n_events)
        serial = Bench.new(BenchConfig(latitude_deg=40.0, seed=3)).shelf()[0]["serial"]
        api = {"Authorization": f"Bearer {token}"}
        with TestClient(app) as client:
            _login(client)
            run = client.post(
                "/api/v1/runs",
                json={
                    "procedure": "accelerometer_bias_nulling",
                    "bench_id": bench_id,
                    "platform_serial": serial,
                },
                headers=api,
            )
            assert run.status_code == 201, run.text
            run_id = run.json()["id"]
            for action, params in (
                ("unmount_platform", {}),
                ("mount_platform", {"model": "LN-12", "serial": serial}),
                ("set_mode", {"mode": "manual"}),
            ):
                r = client.post(
                    f"/api/v1/runs/{run_id}/actions",
                    json={"action": action, "params": params},
                    headers=api,
                )
                assert r.status_code in (200, 201), r.text
            client.post(
                f"/api/v1/runs/{run_id}/decisions", json={"step": "manual_gimbals"}, headers=api
            )
            for o in ("up", "down"):
                r = client.post(
                    f"/api/v1/runs/{run_id}/measurements",
                    json={"step": "null_north", "name": f"north_{o}_g", "source": "simulated"},
                    headers=api,
                )
                assert r.status_code == 201, r.text

            def new_event() -> None:
                r = client.post(
                    f"/api/v1/benches/{bench_id}/actions",
                    json={"action": "wait", "duration_s": 1},
                    headers=api,
                )
                assert r.status_code in (200, 201), r.text

            def new_reading() -> None:
                r = client.post(
                    f"/api/v1/runs/{run_id}/measurements",
                    json={
                        "step": "null_north",
                        "name": "north_up_g",
                        "source": "entered",
                        "value": 1.0e-5,
                    },
                    headers=api,
                )
                assert r.status_code == 201, r.text

            page = _ok(client, f"/benches/{bench_id}")
            step = _ok(client, f"/runs/{run_id}/step", headers={"HX-Request": "true"})
            page(), step()  # warm
            sizes = {
                "page_kb": len(client.get(f"/benches/{bench_id}").content) / 1e3,
                "step_kb": len(
                    client.get(f"/runs/{run_id}/step", headers={"HX-Request": "true"}).content
                )
                / 1e3,
            }
            out = {
                "page_warm": _timed(page, repeat),
                "page_after_write": _timed(page, repeat, new_event),
                "step_warm": _timed(step, repeat),
                "step_after_write": _timed(step, repeat, new_reading),
            }
        engine.dispose()
    return {**{k: v * 1e3 for k, v in out.items()}, **sizes}


def bench_list(n_benches: int, repeat: int) -> dict[str, float]:
    """Milliseconds per bench listed of the bench list page (each bench with a platform on)."""
    with tempfile.TemporaryDirectory() as tmp:
        app, factory, _token, engine = _app(tmp)
        for i in range(n_benches):
            with factory() as session:
                record = create_bench(
                    session, BenchCreate(name=f"bay {i}", latitude_deg=40.0, seed=i + 1), actor="b"
                )
                serial = Bench.new(BenchConfig(latitude_deg=40.0, seed=i + 1)).shelf()[0]["serial"]
                act(
                    session,
                    record.id,
                    action="mount_platform",
                    params={"model": "LN-12", "serial": serial},
                    actor="b",
                )
        with TestClient(app) as client:
            _login(client)
            listing = _ok(client, "/benches")
            listing()
            per_bench = _timed(listing, repeat) / n_benches
        engine.dispose()
    return {"list_per_bench": per_bench * 1e3}


def run(repeat: int = 100) -> dict[str, Any]:
    with TestClient(echo_app) as bare:
        base = _timed(_ok(bare, "/echo"), 200) * 1e3
    small, large = bench_and_run(50, repeat), bench_and_run(5000, repeat)
    few, many = bench_list(10, repeat), bench_list(200, repeat)
    return {"bare_ms": base, "50": small, "5000": large, "10": few, "200": many}


def report(r: dict[str, Any]) -> str:
    lines = [f"bare FastAPI echo through the same transport: {r['bare_ms']:.2f} ms (baseline)"]
    lines.append(f"{'read':<50}{'small':>12}{'large':>12}{'large/small':>13}  same?")

    def row(label: str, a: float, b: float, unit: str) -> None:
        same = "yes" if b <= SAME_WITHIN * a else "NO"
        lines.append(
            f"{label:<50}{a / r['bare_ms']:>10.1f}×b{b / r['bare_ms']:>10.1f}×b{b / a:>13.2f}  {same}"
            f"   ({a:.2f} → {b:.2f} {unit})"
        )

    for key, label in (
        ("page_warm", "bench page, warm"),
        ("page_after_write", "bench page, after a new event"),
        ("step_warm", "step fragment, warm"),
        ("step_after_write", "step fragment, after a reading"),
    ):
        row(f"{label} (50→5 000 ev)", r["50"][key], r["5000"][key], "ms")
    lines.append(
        f"page sizes: bench page {r['50']['page_kb']:.0f} → {r['5000']['page_kb']:.0f} kB, "
        f"step fragment {r['50']['step_kb']:.0f} → {r['5000']['step_kb']:.0f} kB"
    )
    row(
        "bench list per bench (10→200)",
        r["10"]["list_per_bench"],
        r["200"]["list_per_bench"],
        "ms/bench",
    )
    return "\n".join(lines)


def main() -> None:
    print(report(run()))


if __name__ == "__main__":
    main()
