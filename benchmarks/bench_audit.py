"""Audit chain verification time per 10 000 entries, and the cost of one append (issue 9).

A temporary SQLite database gets a bench and 10 000 bench events stored through the same
repository function the bench action uses (``app.db.benches.insert_event``: the event row and
its keyed audit entry), each in its own short write transaction as an action makes it, with
readings of a realistic size. Then:

* ``verify``: :func:`app.db.audit.verify_audit` over the whole chain: every entry recomputed
  from its stored record (canonical content, SHA-256 of the readings, HMAC), the head's
  signature, the search for rows with no entry;
* the baselines measured in the same run: ``hashlib``, plain SHA-256 over the same bytes the
  verification MACs (the canonical content of every entry, precomputed: pure hashing), and
  ``read+hashlib``, the same SELECTs of the audit and event rows plus that hashing (what any
  verification from the records has to do at least).

The ratios say what keying, canonicalising and checking cost over plain hashing. The append
figure is one event's write transaction (event row, audit entry, head), mean and p99. With
``SURVEYLESS_BENCH_POSTGRES_URL`` set, the same again on a fresh PostgreSQL database beside it
(dropped afterwards).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import statistics
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from sqlalchemy import select
from sqlalchemy.orm import Session, sessionmaker

from app.db import benches as store
from app.db.audit import canonical_json, use_secret, verify_audit
from app.db.bench_models import BenchEvent
from app.db.migrate import upgrade
from app.db.models import AuditEntry
from app.db.session import make_engine, writing
from app.schemas.benches import BenchCreate
from app.services.benches import create_bench

ENTRIES = 10_000


def _readings(i: int) -> dict[str, object]:
    return {
        "azimuth_deg": 12.345678 + i * 1e-6,
        "synchros": {"x": 0.1 * i, "y": -0.2 * i, "z": 0.05},
        "samples": [round(0.001 * (i + k), 6) for k in range(20)],
    }


def _populate(factory: sessionmaker[Session], n: int) -> list[float]:
    """n events, each in its own write transaction; the time of each."""
    with factory() as session:
        bench_id = create_bench(
            session, BenchCreate(name="audit", latitude_deg=40.0, seed=1), actor="bench"
        ).id
    times = []
    with factory() as session:
        chain = store.genesis_hash(store.bench_config(store.get_bench(session, bench_id)))  # type: ignore[arg-type]
        for i in range(1, n):  # the bench's entry is the first
            params = {"direction": "cw" if i % 2 else "ccw"}
            chain = store.next_chain_hash(chain, "tap_barrel", json.dumps(params, sort_keys=True))
            t0 = time.perf_counter()
            with writing(session):
                store.claim_next_sequence(session, bench_id, i - 1)
                store.insert_event(
                    session,
                    bench_id=bench_id,
                    sequence=i,
                    action="tap_barrel",
                    params=params,
                    readings=_readings(i),
                    sim_time_s=float(i),
                    chain_hash=chain,
                    actor="bench",
                )
            times.append(time.perf_counter() - t0)
    return times


def _best(fn, repeat: int = 3) -> float:  # type: ignore[no-untyped-def]
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


POSTGRES_ENV = "SURVEYLESS_BENCH_POSTGRES_URL"


@contextlib.contextmanager
def _database(postgres_url: str | None) -> Iterator[str]:
    if postgres_url:
        from benchmarks.servers import postgres_database

        with postgres_database(postgres_url, "audit") as url:
            yield url
        return
    with tempfile.TemporaryDirectory() as tmp:
        yield f"sqlite:///{Path(tmp) / 'audit.db'}"


def run(n: int = ENTRIES, postgres_url: str | None = None) -> dict[str, float]:
    use_secret("benchmark-secret-key-" + "x" * 32)
    with _database(postgres_url) as url:
        upgrade(url)
        engine = make_engine(url)
        factory = sessionmaker(bind=engine, expire_on_commit=False)
        appends = _populate(factory, n)

        with factory() as session:
            result = verify_audit(session)
        assert result.ok and result.entries == n, result

        def verify() -> None:
            with factory() as session:
                verify_audit(session)

        with factory() as session:
            contents = [c.encode() for c in session.execute(select(AuditEntry.content)).scalars()]

        def plain_hashlib() -> None:
            for data in contents:
                hashlib.sha256(data).hexdigest()

        def read_and_hash() -> None:
            with factory() as session:
                session.execute(select(BenchEvent.__table__)).all()
                for row in session.execute(select(AuditEntry.__table__)):
                    hashlib.sha256(row.content.encode()).hexdigest()
                    hashlib.sha256(canonical_json([row.prev_hash, row.id]).encode()).hexdigest()

        t_verify = _best(verify)
        t_hash = _best(plain_hashlib)
        t_read = _best(read_and_hash)
        engine.dispose()
    scale = ENTRIES / n
    appends_ms = sorted(t * 1000 for t in appends)
    return {
        "entries": n,
        "verify_s_per_10k": t_verify * scale,
        "hashlib_s_per_10k": t_hash * scale,
        "read_hashlib_s_per_10k": t_read * scale,
        "ratio_vs_hashlib": t_verify / t_hash,
        "ratio_vs_read_hashlib": t_verify / t_read,
        "append_mean_ms": statistics.fmean(appends_ms),
        "append_p99_ms": appends_ms[int(0.99 * (len(appends_ms) - 1))],
    }


def main() -> None:
    _report(run(), "SQLite")
    postgres_url = os.environ.get(POSTGRES_ENV)
    if postgres_url:
        _report(run(postgres_url=postgres_url), "PostgreSQL")
    else:
        print(f"  (set {POSTGRES_ENV} to measure on PostgreSQL too)")


def _report(r: dict[str, float], database: str) -> None:
    print(f"audit chain of {r['entries']:.0f} entries (bench events), {database}, one process")
    print(f"  verify from the records      {r['verify_s_per_10k'] * 1000:8.1f} ms per 10 000")
    print(f"  baseline: hashlib only       {r['hashlib_s_per_10k'] * 1000:8.1f} ms per 10 000")
    print(f"  baseline: read + hashlib     {r['read_hashlib_s_per_10k'] * 1000:8.1f} ms per 10 000")
    print(
        f"  ratio: {r['ratio_vs_hashlib']:.1f}× hashlib, {r['ratio_vs_read_hashlib']:.1f}× "
        "read + hashlib"
    )
    print(
        f"  append (event + entry + head, one write transaction): mean "
        f"{r['append_mean_ms']:.2f} ms, p99 {r['append_p99_ms']:.2f} ms"
    )


if __name__ == "__main__":
    main()
