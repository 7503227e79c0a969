"""Backup of a live database and its restore elsewhere (issue 11, "Operations";
``scripts/backup_restore.py``, docs/operations.md).

A server runs on a fresh installation (SQLite; PostgreSQL with ``pg_dump``/``pg_restore``) and
records logbook results, bench actions and a procedure run; an audit checkpoint is taken
(``surveyless audit checkpoint``) and kept outside the database. The backup is made while the
server runs and a client goes on writing; the backup is restored into another database. The
restored copy holds every record acknowledged before the backup began (and, being one
snapshot, passes the checks however many of the later ones it caught), ``surveyless audit
verify`` exits 0 on it, also ``--checkpoint`` the checkpoint taken before; on SQLite it passes
``PRAGMA integrity_check``. A restore over a database that holds data is refused without
``--force``.
"""

from __future__ import annotations

import contextlib
import json
import shutil
import sqlite3
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
from sqlalchemy import select

from app.db.logbook_models import GyrocompassResult
from app.db.session import make_engine, make_session_factory
from benchmarks.servers import ROOT, postgres_database
from tests.integration.restartable import Installation, installation, postgres_url_or_skip

SCRIPT = ROOT / "scripts" / "backup_restore.py"
RESULT = {
    "platform_serial": "BK-1",
    "azimuth_difference_arcmin": -2.5,
    "level_north_south_arcmin": 0.5,
    "level_east_west_arcmin": 0.25,
}


@pytest.fixture(params=["sqlite", pytest.param("postgresql", marks=pytest.mark.postgres)])
def inst(request: pytest.FixtureRequest) -> Iterator[Installation]:
    if request.param == "postgresql" and not (
        shutil.which("pg_dump") and shutil.which("pg_restore")
    ):
        pytest.skip("pg_dump and pg_restore are not installed")
    with installation(request.param, "backup") as it:
        yield it


def _script(inst: Installation, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(SCRIPT), *args],
        cwd=ROOT,
        env=inst.env,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


@contextlib.contextmanager
def _elsewhere(inst: Installation) -> Iterator[str]:
    """An empty database to restore into: a new SQLite path, or a new PostgreSQL database."""
    if inst.backend == "sqlite":
        yield f"sqlite:///{inst.var_dir / 'restored' / 'surveyless.db'}"
    else:
        with postgres_database(postgres_url_or_skip(), "restored") as url:
            yield url


def _result_ids(database_url: str) -> set[int]:
    engine = make_engine(database_url)
    try:
        with make_session_factory(engine)() as session:
            return set(session.execute(select(GyrocompassResult.id)).scalars())
    finally:
        engine.dispose()


def test_backup_of_a_live_database_restores_elsewhere(inst: Installation) -> None:
    server = inst.start("live")
    with inst.client(server) as client:
        bench = client.post("/api/v1/benches", json={"name": "backed up", "latitude_deg": 40.0})
        assert bench.status_code == 201, bench.text
        bench_id = bench.json()["id"]
        path = f"/api/v1/benches/{bench_id}/gyrocompass-results"
        before = {int(client.post(path, json=RESULT).json()["id"]) for _ in range(5)}
        action = client.post(f"/api/v1/benches/{bench_id}/actions", json={"action": "read_compass"})
        assert action.status_code in (200, 201), action.text
        run = client.post(
            "/api/v1/runs", json={"procedure": "table_leveling", "bench_id": bench_id}
        )
        assert run.status_code == 201, run.text

    checkpoint = inst.cli("audit", "checkpoint")
    assert checkpoint.returncode == 0, checkpoint.stderr
    checkpoint_file = inst.var_dir / "checkpoint.json"  # in operation: kept on another machine
    checkpoint_file.write_text(checkpoint.stdout)

    # the backup, while a client goes on writing
    stop = threading.Event()
    during: list[int] = []

    def writer() -> None:
        with inst.client(server) as client:
            while not stop.is_set():
                r = client.post(path, json=RESULT)
                assert r.status_code == 201, r.text
                during.append(int(r.json()["id"]))

    thread = threading.Thread(target=writer)
    thread.start()
    backup_file = inst.var_dir / "backups" / "surveyless.backup"
    backup_file.parent.mkdir()
    try:
        done = _script(inst, "backup", str(backup_file))
    finally:
        stop.set()
        thread.join(timeout=60)
    assert done.returncode == 0, done.stdout + done.stderr
    assert backup_file.stat().st_mode & 0o077 == 0  # owner-only, like the database

    with _elsewhere(inst) as target:
        restored = _script(inst, "restore", str(backup_file), "--to", target)
        assert restored.returncode == 0, restored.stdout + restored.stderr
        ids = _result_ids(target)
        assert before <= ids, f"results lost by the backup: {sorted(before - ids)}"
        assert ids <= before | set(during), "the copy holds results nobody wrote"
        on_copy = {"SURVEYLESS_DATABASE_URL": target}
        for args in (
            ("audit", "verify"),
            ("audit", "verify", "--checkpoint", str(checkpoint_file)),
        ):
            verified = inst.cli(*args, env=on_copy)
            assert verified.returncode == 0, verified.stdout + verified.stderr
            assert json.loads(verified.stdout)["ok"] is True
        if inst.backend == "sqlite":
            with sqlite3.connect(Path(target.removeprefix("sqlite:///"))) as conn:
                assert conn.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
        # a second restore over the copy, now holding data, needs --force
        again = _script(inst, "restore", str(backup_file), "--to", target)
        assert again.returncode == 2 and "--force" in again.stderr, again.stdout + again.stderr
        forced = _script(inst, "restore", str(backup_file), "--to", target, "--force")
        assert forced.returncode == 0, forced.stdout + forced.stderr
        assert _result_ids(target) == ids
    assert "Traceback" not in server.log_text(), server.log_text()[-3000:]


def test_restore_refuses_what_is_not_a_backup(tmp_path: Path) -> None:
    not_backup = tmp_path / "notes.txt"
    not_backup.write_text("hello")
    done = subprocess.run(
        [
            sys.executable,
            str(SCRIPT),
            "restore",
            str(not_backup),
            "--to",
            f"sqlite:///{tmp_path / 'x.db'}",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 2
    assert "neither a SQLite backup nor a pg_dump" in done.stderr
    assert not (tmp_path / "x.db").exists()
