"""A Surveyless installation whose server can be killed and started again on the same database
(issue 11, "Faults"): for the kill -9, disk-fault and backup tests.

:class:`Installation` is one database (a temporary SQLite file, or a fresh PostgreSQL database
beside ``SURVEYLESS_TEST_POSTGRES_URL``, dropped afterwards) with the demo seeded, one secret key
and a token of the demo technician; :meth:`Installation.start` runs one uvicorn worker on it
(as ``benchmarks/servers.py`` does), :meth:`Installation.cli` the ``surveyless`` command line.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import signal
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import httpx
import pytest

from benchmarks.servers import (
    DEMO_TECHNICIAN,
    HOST,
    ROOT,
    _base_env,
    _wait_until_up,
    free_port,
    postgres_database,
)
from tests.conftest import IN_CI, PG_URL_ENV

__all__ = ["Installation", "Running", "installation", "postgres_url_or_skip"]


def postgres_url_or_skip() -> str:
    """The test PostgreSQL URL; a skip without it, a failure in CI (PostgreSQL may not skip)."""
    url = os.environ.get(PG_URL_ENV)
    if not url:
        if IN_CI:
            pytest.fail(f"{PG_URL_ENV} must be set in CI: PostgreSQL tests may not skip")
        pytest.skip(f"PostgreSQL tests skipped: set {PG_URL_ENV} to run them")
    return url


@dataclass
class Running:
    """One server process of an installation."""

    url: str
    process: subprocess.Popen[bytes]
    log_path: Path

    def log_text(self) -> str:
        return self.log_path.read_text(errors="replace") if self.log_path.exists() else ""

    def kill9(self) -> None:
        """``kill -9`` the server (its whole process group) and reap it."""
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self.process.pid, signal.SIGKILL)
        self.process.wait(timeout=10)

    def stop(self) -> None:
        if self.process.poll() is not None:
            return
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self.process.pid, signal.SIGTERM)
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.kill9()


@dataclass
class Installation:
    """A database with the demo seeded, its environment, and the demo technician's token."""

    backend: str
    database_url: str
    var_dir: Path
    env: dict[str, str]
    token: str = ""
    started: list[Running] = field(default_factory=list)

    @property
    def sqlite_path(self) -> Path:
        assert self.backend == "sqlite"
        return Path(self.database_url.removeprefix("sqlite:///"))

    def cli(
        self, *args: str, env: Mapping[str, str] | None = None
    ) -> subprocess.CompletedProcess[str]:
        """Run ``surveyless ARGS`` on this installation (not checked)."""
        return subprocess.run(
            [sys.executable, "-m", "app.cli", *args],
            cwd=ROOT,
            env={**self.env, **(env or {})},
            capture_output=True,
            text=True,
            timeout=120,
            check=False,
        )

    def start(
        self,
        label: str,
        *,
        env: Mapping[str, str] | None = None,
        preexec_fn: Callable[[], None] | None = None,
    ) -> Running:
        """One uvicorn worker on this database, up (``/health`` answers) when it returns."""
        port = free_port()
        log_path = self.var_dir / f"{label}.log"
        command = [
            sys.executable,
            "-m",
            "uvicorn",
            "app.asgi:app",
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
                env={**self.env, **(env or {})},
                stdout=log,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                start_new_session=True,
                preexec_fn=preexec_fn,
            )
        running = Running(f"http://{HOST}:{port}", process, log_path)
        self.started.append(running)
        _wait_until_up(process, running.url + "/health", log_path)
        return running

    def client(self, running: Running, timeout: float = 30.0) -> httpx.Client:
        return httpx.Client(
            base_url=running.url,
            headers={"Authorization": f"Bearer {self.token}"},
            timeout=timeout,
        )


@contextlib.contextmanager
def installation(backend: str, label: str) -> Iterator[Installation]:
    """A fresh installation on ``backend`` (``sqlite`` or ``postgresql``); every server started
    on it is stopped, and its PostgreSQL database dropped, afterwards."""
    with contextlib.ExitStack() as stack:
        var_dir = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="surveyless-")))
        if backend == "postgresql":
            database_url = stack.enter_context(postgres_database(postgres_url_or_skip(), label))
        else:
            database_url = f"sqlite:///{var_dir / 'surveyless.db'}"
        env = _base_env()
        env.update(
            SURVEYLESS_VAR_DIR=str(var_dir),
            SURVEYLESS_DATABASE_URL=database_url,
            SURVEYLESS_SECRET_KEY=secrets.token_urlsafe(48),
            SURVEYLESS_ENVIRONMENT="development",
        )
        inst = Installation(backend, database_url, var_dir, env)
        for args in (("demo",), ("token", "add", DEMO_TECHNICIAN[0], "--label", label)):
            done = inst.cli(*args)
            if done.returncode != 0:
                raise RuntimeError(
                    f"surveyless {' '.join(args)} failed:\n{done.stdout}{done.stderr}"
                )
        inst.token = done.stdout.strip().splitlines()[-1]
        try:
            yield inst
        finally:
            for running in inst.started:
                running.stop()
