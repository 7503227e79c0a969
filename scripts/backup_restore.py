"""Back up and restore a Surveyless database (docs/operations.md).

    python scripts/backup_restore.py backup FILE [--database-url URL]
    python scripts/backup_restore.py restore FILE [--to URL] [--force]

The database is ``SURVEYLESS_DATABASE_URL`` (as the server reads it) unless given.

- **SQLite**: ``backup`` copies the live database with SQLite's online backup
  (:meth:`sqlite3.Connection.backup`: a consistent snapshot, safe while the server runs in WAL
  mode — writers wait at most a moment, nothing is locked for long), checks the copy with
  ``PRAGMA integrity_check`` and moves it into place (owner-only, 0600). ``restore`` copies the
  backup into the target file the same way (stop the server first when it is the live file).
- **PostgreSQL**: ``backup`` runs ``pg_dump --format=custom``; ``restore`` runs ``pg_restore
  --no-owner --exit-on-error`` into an existing (normally empty) database. The password, if
  the URL has one, goes to them in ``PGPASSWORD``, not on the command line.

A restore refuses a target that already holds data unless ``--force``. After it, run
``surveyless migrate`` (a backup from an older version is brought up to date) and
``surveyless audit verify`` with the same ``SURVEYLESS_SECRET_KEY`` as the backed-up
installation: the audit chain is keyed by it (keep the key with the backups, apart from them).
Exit status 0 when done, 2 with a one-line message otherwise.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sqlite3
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

from sqlalchemy.engine import URL, make_url

SQLITE_MAGIC = b"SQLite format 3\x00"
PG_DUMP_MAGIC = b"PGDMP"


class Refused(Exception):
    """A one-line reason the command did not do what it was asked (exit status 2)."""


def _url(value: str | None) -> URL:
    text = value or os.environ.get("SURVEYLESS_DATABASE_URL") or "sqlite:///./var/surveyless.db"
    return make_url(text)


def _sqlite_path(url: URL) -> Path:
    if not url.database or url.database == ":memory:" or url.database.startswith("file:"):
        raise Refused(f"not a SQLite file: {url.render_as_string(hide_password=True)}")
    return Path(url.database)


def _libpq(url: URL) -> tuple[str, dict[str, str]]:
    """A libpq connection URL (no driver, no password) and the environment with PGPASSWORD."""
    env = dict(os.environ)
    if url.password is not None:
        env["PGPASSWORD"] = str(url.password)
    plain = url.set(drivername="postgresql", password=None)
    return plain.render_as_string(hide_password=False), env


def _tool(name: str) -> str:
    found = shutil.which(name)
    if found is None:
        raise Refused(f"{name} not found: install PostgreSQL's client tools (postgresql-client)")
    return found


def _sqlite_copy(source: Path, target: Path) -> None:
    """Copy ``source`` to ``target`` with SQLite's online backup, checked, then renamed."""
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=target.name + ".", suffix=".tmp", dir=target.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        src = sqlite3.connect(source)  # reads only; a live WAL database is copied as one snapshot
        try:
            dst = sqlite3.connect(tmp)
            try:
                src.backup(dst)
                check = dst.execute("PRAGMA integrity_check").fetchall()
                if check != [("ok",)]:
                    raise Refused(f"the copy failed its integrity check: {check[:3]}")
                dst.execute("PRAGMA journal_mode=DELETE")  # one self-contained file
            finally:
                dst.close()
        finally:
            src.close()
        tmp.chmod(0o600)
        with tmp.open("rb") as handle:
            os.fsync(handle.fileno())
        tmp.replace(target)
    finally:
        tmp.unlink(missing_ok=True)


def backup(file: Path, database_url: str | None) -> str:
    url = _url(database_url)
    if url.get_backend_name() == "sqlite":
        source = _sqlite_path(url)
        if not source.exists():
            raise Refused(f"no database at {source}")
        _sqlite_copy(source, file)
    elif url.get_backend_name() == "postgresql":
        conninfo, env = _libpq(url)
        command = [_tool("pg_dump"), "--format=custom", "--file", str(file), "--dbname", conninfo]
        done = subprocess.run(command, env=env, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            raise Refused(f"pg_dump failed: {done.stderr.strip()[:500]}")
        file.chmod(0o600)
    else:
        raise Refused(f"cannot back up a {url.get_backend_name()} database")
    return f"backed up {url.render_as_string(hide_password=True)} to {file}"


def _kind(file: Path) -> str:
    try:
        with file.open("rb") as handle:
            head = handle.read(len(SQLITE_MAGIC))
    except OSError as exc:
        raise Refused(f"cannot read {file}: {exc.strerror}") from exc
    if head.startswith(SQLITE_MAGIC):
        return "sqlite"
    if head.startswith(PG_DUMP_MAGIC):
        return "postgresql"
    raise Refused(f"{file} is neither a SQLite backup nor a pg_dump custom-format archive")


def _pg_has_tables(conninfo: str, env: dict[str, str]) -> bool:
    query = "SELECT count(*) FROM pg_tables WHERE schemaname = 'public'"
    done = subprocess.run(
        [_tool("psql"), "--no-psqlrc", "-tA", "-c", query, conninfo],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        raise Refused(f"cannot reach the target database: {done.stderr.strip()[:500]}")
    return int(done.stdout.strip() or 0) > 0


def restore(file: Path, to: str | None, *, force: bool) -> str:
    url = _url(to)
    kind = _kind(file)
    if kind != url.get_backend_name():
        raise Refused(f"{file} is a {kind} backup; the target is {url.get_backend_name()}")
    if kind == "sqlite":
        target = _sqlite_path(url)
        if target.exists() and target.stat().st_size > 0 and not force:
            raise Refused(f"{target} exists: stop the server and pass --force to replace it")
        for stale in (target.with_name(target.name + s) for s in ("-wal", "-shm")):
            stale.unlink(missing_ok=True)  # the old file's journal must not meet the new file
        _sqlite_copy(file, target)
    else:
        conninfo, env = _libpq(url)
        if _pg_has_tables(conninfo, env) and not force:
            raise Refused(
                "the target database holds tables: restore into a new one (createdb), or pass "
                "--force to drop and replace what the backup holds"
            )
        command = [_tool("pg_restore"), "--no-owner", "--exit-on-error", "--dbname", conninfo]
        if force:
            command += ["--clean", "--if-exists"]
        done = subprocess.run(
            [*command, str(file)], env=env, capture_output=True, text=True, check=False
        )
        if done.returncode != 0:
            raise Refused(f"pg_restore failed: {done.stderr.strip()[:500]}")
    return (
        f"restored {file} to {url.render_as_string(hide_password=True)}; now run "
        "'surveyless migrate' and 'surveyless audit verify' with the installation's "
        "SURVEYLESS_SECRET_KEY"
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    b = sub.add_parser("backup", help="copy the live database to FILE")
    b.add_argument("file", type=Path)
    b.add_argument("--database-url", help="default: SURVEYLESS_DATABASE_URL")
    r = sub.add_parser("restore", help="restore FILE into a database")
    r.add_argument("file", type=Path)
    r.add_argument("--to", help="the target database URL (default: SURVEYLESS_DATABASE_URL)")
    r.add_argument("--force", action="store_true", help="replace a target that holds data")
    args = parser.parse_args(argv)
    try:
        if args.command == "backup":
            print(backup(args.file, args.database_url))
        else:
            print(restore(args.file, args.to, force=args.force))
    except Refused as exc:
        print(f"backup_restore: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
