"""A concurrent burst against a real server subprocess (issue 7 §1): reads and writes together.

The app runs under uvicorn with one worker on a fresh database (a temporary SQLite file; and a
fresh PostgreSQL database beside ``SURVEYLESS_TEST_POSTGRES_URL`` when set — required in CI),
with the demo seeded. 48 threads send 8 token-authenticated requests each, at once: analysis
POSTs, bench and event reads, and actions on two benches, some of them with
``expected_sequence``. 48 is more than the server's thread pool (40): requests must queue for
a thread while others hold database connections, which is where a server that keeps a
connection (or SQLite's write lock) across a whole request stalls, and a burst must wait and
succeed instead. Nothing here is timed. The burst must leave:

* an answer to every request, no 5xx, and no "database is locked" or "QueuePool limit" in the
  server's log (the threads stop sending after the first 5xx or dropped request, so a broken
  server fails the test soon);
* only the statuses the API allows: 200 for analyses and reads, 2xx for actions that are always
  allowed on these benches, 2xx or 409 (stale) for an action sent with ``expected_sequence``;
* every acknowledged action in ``GET /api/v1/benches/{id}/events`` exactly once, with its
  ``event_id``, ``sequence`` and action, and no event that was not acknowledged.
"""

from __future__ import annotations

import os
import threading
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import httpx
import pytest

from benchmarks.servers import Server, lock_error_lines, surveyless_server
from tests.conftest import IN_CI, PG_URL_ENV

THREADS = 48
REQUESTS_PER_THREAD = 8
#: Generous: the burst must wait and succeed, not fail; a hung server still ends the test.
CLIENT_TIMEOUT_S = 120.0

ACCEPTANCE = {
    "platform_sigma_arcmin": 8.5,
    "acceptance_limit_arcmin": 17.0,
    "platforms_averaged": 4,
}
ERROR_BUDGET = {"latitude_deg": 37.9514}
#: Actions the demo bench and a fresh bench always allow (no platform needed).
ALWAYS_ALLOWED = (
    {"action": "read_compass"},
    {"action": "tap_barrel", "direction": "cw"},
    {"action": "set_table", "azimuth_deg": 12.5},
    {"action": "tap_barrel", "direction": "ccw"},
)


@dataclass(frozen=True)
class Outcome:
    kind: str
    bench_id: int | None
    status: int
    body: Any
    sent: dict[str, Any] | None = None


@pytest.fixture(
    params=["sqlite", pytest.param("postgresql", marks=pytest.mark.postgres)],
)
def server(request: pytest.FixtureRequest) -> Iterator[Server]:
    postgres_url = None
    if request.param == "postgresql":
        postgres_url = os.environ.get(PG_URL_ENV)
        if not postgres_url:
            if IN_CI:
                pytest.fail(f"{PG_URL_ENV} must be set in CI: PostgreSQL tests may not skip")
            pytest.skip(f"PostgreSQL tests skipped: set {PG_URL_ENV} to run them")
    with surveyless_server(
        f"burst-{request.param}", postgres_url=postgres_url, database_label="burst"
    ) as running:
        yield running


#: The status recorded for a request the server dropped without an answer.
NO_ANSWER = 0


def _json(response: httpx.Response) -> Any:
    try:
        return response.json()
    except ValueError:
        return response.text[:500]


def _plan(bench_ids: tuple[int, int]) -> list[list[Callable[[httpx.Client], Outcome]]]:
    """Per thread, its requests: a deterministic mix of reads, analyses and actions."""

    def analysis(path: str, body: dict[str, Any]) -> Callable[[httpx.Client], Outcome]:
        def send(client: httpx.Client) -> Outcome:
            r = client.post(f"/api/v1/analysis/{path}", json=body)
            return Outcome(path, None, r.status_code, _json(r))

        return send

    def read(bench_id: int, suffix: str) -> Callable[[httpx.Client], Outcome]:
        def send(client: httpx.Client) -> Outcome:
            r = client.get(f"/api/v1/benches/{bench_id}{suffix}")
            return Outcome("read" + suffix, bench_id, r.status_code, _json(r))

        return send

    def act(bench_id: int, body: dict[str, Any]) -> Callable[[httpx.Client], Outcome]:
        def send(client: httpx.Client) -> Outcome:
            r = client.post(f"/api/v1/benches/{bench_id}/actions", json=body)
            return Outcome("action", bench_id, r.status_code, _json(r), body)

        return send

    def act_expecting(bench_id: int) -> Callable[[httpx.Client], Outcome]:
        def send(client: httpx.Client) -> Outcome:
            seen = client.get(f"/api/v1/benches/{bench_id}")
            if seen.status_code != 200:
                return Outcome("read", bench_id, seen.status_code, _json(seen))
            body = {"action": "read_compass", "expected_sequence": seen.json()["sequence"]}
            r = client.post(f"/api/v1/benches/{bench_id}/actions", json=body)
            return Outcome("action_expected", bench_id, r.status_code, _json(r), body)

        return send

    plans = []
    for t in range(THREADS):
        steps: list[Callable[[httpx.Client], Outcome]] = []
        for j in range(REQUESTS_PER_THREAD):
            bench_id = bench_ids[(t + j) % 2]
            k = (t * 7 + j) % 8
            if k == 0:
                steps.append(analysis("acceptance", ACCEPTANCE))
            elif k == 1:
                steps.append(analysis("error-budget", ERROR_BUDGET))
            elif k == 2:
                steps.append(read(bench_id, ""))
            elif k == 3:
                steps.append(read(bench_id, "/events"))
            elif k == 4:
                steps.append(act_expecting(bench_id))
            else:
                steps.append(act(bench_id, ALWAYS_ALLOWED[(t + j) % len(ALWAYS_ALLOWED)]))
        plans.append(steps)
    return plans


def _burst(server: Server, plans: list[list[Callable[[httpx.Client], Outcome]]]) -> list[Outcome]:
    outcomes: list[Outcome] = []
    failures: list[BaseException] = []
    lock = threading.Lock()
    start = threading.Barrier(len(plans))
    broken = threading.Event()  # after the first 5xx or dropped request: stop, fail soon
    headers = {"Authorization": f"Bearer {server.token}"}

    def worker(steps: list[Callable[[httpx.Client], Outcome]]) -> None:
        try:
            with httpx.Client(
                base_url=server.url, headers=headers, timeout=CLIENT_TIMEOUT_S
            ) as client:
                start.wait(timeout=60)
                for step in steps:
                    if broken.is_set():
                        return
                    try:
                        outcome = step(client)
                    except httpx.TransportError as exc:  # dropped or reset: no answer
                        outcome = Outcome("transport", None, NO_ANSWER, repr(exc))
                    if outcome.status >= 500 or outcome.status == NO_ANSWER:
                        broken.set()
                    with lock:
                        outcomes.append(outcome)
        except BaseException as exc:  # a bug in the test itself
            with lock:
                failures.append(exc)

    threads = [threading.Thread(target=worker, args=(steps,)) for steps in plans]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not failures, f"the burst itself failed: {failures[:5]!r}"
    return outcomes


def _unexpected(o: Outcome) -> bool:
    if o.kind == "action":
        return not 200 <= o.status < 300
    if o.kind == "action_expected":
        return not (200 <= o.status < 300 or o.status == 409)
    return o.status != 200


def test_concurrent_burst_loses_nothing(server: Server) -> None:
    with httpx.Client(
        base_url=server.url,
        headers={"Authorization": f"Bearer {server.token}"},
        timeout=CLIENT_TIMEOUT_S,
    ) as client:
        listing = client.get("/api/v1/benches")
        assert listing.status_code == 200, listing.text
        demo = next(b for b in listing.json()["data"] if b["name"] == "Demo bench 1")
        new_bench = {"name": "Burst bench", "latitude_deg": 45.0}
        created = client.post("/api/v1/benches", json=new_bench)
        if created.status_code == 422 and "seed" in created.text:  # before the seed was optional
            created = client.post("/api/v1/benches", json={**new_bench, "seed": 7})
        assert created.status_code == 201, created.text
        bench_ids = (int(demo["id"]), int(created.json()["id"]))
        before = {b: client.get(f"/api/v1/benches/{b}/events").json()["count"] for b in bench_ids}

        outcomes = _burst(server, _plan(bench_ids))

        lock_lines = lock_error_lines(server)
        failed = [o for o in outcomes if o.status >= 500 or o.status == NO_ANSWER]
        assert not failed, (
            f"{len(failed)} requests got a 5xx or no answer (statuses "
            f"{dict(Counter(o.status for o in outcomes))}, 0 = none), e.g. {failed[:3]!r}; "
            f"{len(lock_lines)} lock errors in the server log, e.g. {lock_lines[:3]}"
        )
        assert not lock_lines, "\n".join(lock_lines[:10])
        assert len(outcomes) == THREADS * REQUESTS_PER_THREAD
        unexpected = [o for o in outcomes if _unexpected(o)]
        assert not unexpected, f"statuses the API does not allow here: {unexpected[:5]!r}"

        for bench_id in bench_ids:
            acked = [
                o.body
                for o in outcomes
                if o.bench_id == bench_id and o.kind.startswith("action") and 200 <= o.status < 300
            ]
            answer = client.get(f"/api/v1/benches/{bench_id}/events")
            assert answer.status_code == 200, answer.text
            events = answer.json()["data"][before[bench_id] :]
            by_id = Counter(e["id"] for e in events)
            for ack in acked:
                assert by_id[ack["event_id"]] == 1, (
                    f"acknowledged {ack} is in the log {by_id[ack['event_id']]} times"
                )
                logged = next(e for e in events if e["id"] == ack["event_id"])
                assert (logged["sequence"], logged["action"]) == (ack["sequence"], ack["action"])
            assert {e["id"] for e in events} == {a["event_id"] for a in acked}, (
                "the log holds events nobody was told about"
            )
            sequences = [e["sequence"] for e in answer.json()["data"]]
            assert sequences == sorted(set(sequences)), "sequences not unique and increasing"
        assert not lock_error_lines(server), "\n".join(lock_error_lines(server)[:10])
