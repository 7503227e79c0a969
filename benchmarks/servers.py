"""Servers in subprocesses for the HTTP benchmark and the burst test.

:func:`surveyless_server` starts the app the way an installation runs it — one uvicorn worker
on a fresh database (a temporary SQLite file, or a fresh PostgreSQL database derived from a
given URL and dropped afterwards) with the demo seeded and an API token issued through the
``surveyless`` command line — and :func:`echo_server` a bare FastAPI app
(:mod:`benchmarks.echo_app`) as a baseline. Both listen on 127.0.0.1 only, on a free port, log
to a file, and are stopped (the whole process group) when the ``with`` block ends, also on an
exception or Ctrl-C. Only HTTP goes between them and the caller, so they work against any
version of the app's internals.
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import httpx

__all__ = [
    "DEMO_TECHNICIAN",
    "LOCK_ERROR_PATTERN",
    "ROOT",
    "Server",
    "echo_server",
    "free_port",
    "lock_error_lines",
    "postgres_database",
    "surveyless_server",
    "surveyless_servers",
]

ROOT = Path(__file__).resolve().parents[1]
HOST = "127.0.0.1"
#: The demo technician's login (app/demo.py).
DEMO_TECHNICIAN = ("technician", "technician-demo-pass")
#: Server log lines that mean the database serialised or refused requests.
LOCK_ERROR_PATTERN = re.compile(r"database is locked|QueuePool limit", re.IGNORECASE)


def free_port() -> int:
    with socket.socket() as s:
        s.bind((HOST, 0))
        return int(s.getsockname()[1])


@dataclass
class Server:
    """A running server: its base URL, its log file and, for Surveyless, an API token."""

    name: str
    url: str
    log_path: Path
    process: subprocess.Popen[bytes]
    token: str = ""
    database_url: str = ""
    secret_key: str = ""

    def log_text(self) -> str:
        return self.log_path.read_text(errors="replace") if self.log_path.exists() else ""


def lock_error_lines(server: Server) -> list[str]:
    """The server's log lines mentioning "database is locked" or "QueuePool limit"."""
    return [line for line in server.log_text().splitlines() if LOCK_ERROR_PATTERN.search(line)]


def _stop(process: subprocess.Popen[bytes]) -> None:
    if process.poll() is not None:
        return
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGTERM)
    try:
        process.wait(timeout=10)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
        process.wait(timeout=10)


def _wait_until_up(process: subprocess.Popen[bytes], url: str, log_path: Path) -> None:
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"server exited with {process.returncode}:\n{log_path.read_text()}")
        try:
            if httpx.get(url, timeout=2).status_code == 200:
                return
        except httpx.TransportError:
            pass
        time.sleep(0.1)
    raise RuntimeError(f"server at {url} did not answer within 60 s:\n{log_path.read_text()}")


@contextlib.contextmanager
def _uvicorn(
    name: str, target: str, env: Mapping[str, str], log_dir: Path, health: str
) -> Iterator[tuple[str, Path, subprocess.Popen[bytes]]]:
    port = free_port()
    log_path = log_dir / f"{name}.log"
    command = [
        sys.executable,
        "-m",
        "uvicorn",
        target,
        "--host",
        HOST,
        "--port",
        str(port),
        "--workers",
        "1",
        "--no-access-log",
        "--log-level",
        "warning",
    ]
    with log_path.open("wb") as log:
        process = subprocess.Popen(
            command,
            cwd=ROOT,
            env=dict(env),
            stdout=log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
        )
    try:
        url = f"http://{HOST}:{port}"
        _wait_until_up(process, url + health, log_path)
        yield url, log_path, process
    finally:
        _stop(process)


def _base_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("SURVEYLESS_")}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env["PYTHONUNBUFFERED"] = "1"
    return env


@contextlib.contextmanager
def echo_server(log_dir: Path) -> Iterator[Server]:
    """The baseline: :mod:`benchmarks.echo_app` under uvicorn, one worker."""
    with _uvicorn("echo", "benchmarks.echo_app:app", _base_env(), log_dir, "/echo") as (
        url,
        log_path,
        process,
    ):
        yield Server("echo", url, log_path, process)


def _cli(env: Mapping[str, str], *args: str) -> str:
    result = subprocess.run(
        [sys.executable, "-m", "app.cli", *args],
        cwd=ROOT,
        env=dict(env),
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    if result.returncode != 0:
        raise RuntimeError(f"surveyless {' '.join(args)} failed:\n{result.stdout}{result.stderr}")
    return result.stdout


@contextlib.contextmanager
def postgres_database(url: str, label: str) -> Iterator[str]:
    """A fresh PostgreSQL database next to the one ``url`` names; dropped afterwards."""
    from sqlalchemy import create_engine, text
    from sqlalchemy.engine import make_url

    base = make_url(url)
    if base.drivername == "postgresql":
        base = base.set(drivername="postgresql+psycopg")
    name = f"{base.database or 'surveyless'}_{label}_{secrets.token_hex(4)}".lower()
    admin = create_engine(base, isolation_level="AUTOCOMMIT")
    try:
        with admin.connect() as conn:
            conn.execute(text(f'CREATE DATABASE "{name}"'))
        try:
            yield base.set(database=name).render_as_string(hide_password=False)
        finally:
            with admin.connect() as conn:
                conn.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
    finally:
        admin.dispose()


@contextlib.contextmanager
def surveyless_server(
    name: str = "surveyless",
    *,
    postgres_url: str | None = None,
    log_dir: Path | None = None,
    database_label: str = "bench",
) -> Iterator[Server]:
    """The app with the demo seeded, one uvicorn worker, on a fresh database.

    Parameters
    ----------
    name : str
        Label for the log file.
    postgres_url : str, optional
        Run on a fresh database created beside this PostgreSQL one (dropped afterwards);
        default: a temporary SQLite file.
    log_dir : Path, optional
        Where the server log goes (default: the temporary directory, deleted afterwards).
    database_label : str, optional
        Middle part of the fresh PostgreSQL database's name (``<db>_<label>_<random>``).

    Yields
    ------
    Server
        With ``token``: an API token of the demo technician (``surveyless token add``).
    """
    with surveyless_servers(
        name, count=1, postgres_url=postgres_url, log_dir=log_dir, database_label=database_label
    ) as servers:
        yield servers[0]


@contextlib.contextmanager
def surveyless_servers(
    name: str = "surveyless",
    *,
    count: int = 2,
    postgres_url: str | None = None,
    log_dir: Path | None = None,
    database_label: str = "bench",
) -> Iterator[list[Server]]:
    """``count`` server processes (one uvicorn worker each) on one fresh database with one
    secret key, as :func:`surveyless_server` starts one; each has its own demo technician
    token."""
    with contextlib.ExitStack() as stack:
        var_dir = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="surveyless-")))
        if postgres_url:
            database_url = stack.enter_context(postgres_database(postgres_url, database_label))
        else:
            database_url = f"sqlite:///{var_dir / 'surveyless.db'}"
        env = _base_env()
        secret_key = secrets.token_urlsafe(48)
        env.update(
            SURVEYLESS_VAR_DIR=str(var_dir),
            SURVEYLESS_DATABASE_URL=database_url,
            SURVEYLESS_SECRET_KEY=secret_key,
            SURVEYLESS_ENVIRONMENT="development",
        )
        _cli(env, "demo")
        servers = []
        for k in range(count):
            label = name if count == 1 else f"{name}-{k}"
            token = _cli(env, "token", "add", DEMO_TECHNICIAN[0], "--label", label)
            url, log_path, process = stack.enter_context(
                _uvicorn(label, "app.asgi:app", env, log_dir or var_dir, "/health")
            )
            servers.append(
                Server(
                    label,
                    url,
                    log_path,
                    process,
                    token=token.strip().splitlines()[-1],
                    database_url=database_url,
                    secret_key=secret_key,
                )
            )
        yield servers
