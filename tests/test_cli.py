"""The command line of API.md: migrate, user add, token add, demo; clear errors."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from sqlalchemy import select

from app.cli import main
from app.config import get_settings
from app.db.bench_models import BenchRecord
from app.db.benches import list_platforms
from app.db.models import Role, Site, User
from app.db.session import make_engine, make_session_factory
from app.db.users import resolve_token
from app.demo import DEMO_SITE_NAME


@pytest.fixture
def cli_db(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[str]:
    url = f"sqlite:///{tmp_path / 'cli.db'}"
    monkeypatch.setenv("SURVEYLESS_DATABASE_URL", url)
    monkeypatch.setenv("SURVEYLESS_VAR_DIR", str(tmp_path / "var"))
    get_settings.cache_clear()
    yield url
    get_settings.cache_clear()


def _session(url: str):  # type: ignore[no-untyped-def]
    return make_session_factory(make_engine(url))()


def test_migrate(cli_db: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["migrate"]) == 0
    assert "newest migration" in capsys.readouterr().out


def test_user_add_and_token_add(
    cli_db: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("SURVEYLESS_PASSWORD", "a-long-password")
    assert main(["user", "add", "alice", "--role", "supervisor"]) == 0
    capsys.readouterr()
    assert main(["token", "add", "alice", "--label", "exporter"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert len(lines) == 1  # the token alone on one line
    with _session(cli_db) as session:
        bearer = resolve_token(session, lines[0])
        assert bearer is not None
        assert bearer.principal.username == "alice"
        assert bearer.principal.role is Role.supervisor
        assert not bearer.read_only


def test_user_add_errors(
    cli_db: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("SURVEYLESS_PASSWORD", "short")
    assert main(["user", "add", "bob", "--role", "technician"]) == 2
    assert "at least 8 characters" in capsys.readouterr().err
    monkeypatch.setenv("SURVEYLESS_PASSWORD", "long-enough-pw")
    assert main(["user", "add", "bob", "--role", "technician"]) == 0
    assert main(["user", "add", "bob", "--role", "technician"]) == 2
    assert "already exists" in capsys.readouterr().err
    assert main(["user", "add", "no spaces", "--role", "technician"]) == 2
    with pytest.raises(SystemExit):
        main(["user", "add", "carol", "--role", "wizard"])


def test_token_for_unknown_user(cli_db: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["token", "add", "nobody"]) == 2
    assert "no user named 'nobody'" in capsys.readouterr().err


def test_demo_is_idempotent(cli_db: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo"]) == 0
    assert main(["demo"]) == 0
    out = capsys.readouterr().out
    assert "technician-demo-pass" in out
    with _session(cli_db) as session:
        users = session.execute(select(User)).scalars().all()
        assert sorted(u.role.value for u in users) == ["admin", "supervisor", "technician"]
        site = session.execute(select(Site).where(Site.name == DEMO_SITE_NAME)).scalar_one()
        bench = session.execute(select(BenchRecord)).scalar_one()
        assert bench.site_id == site.id
        assert list_platforms(session, bench.id) == []  # none mounted yet
        assert (bench.shelf_size, bench.shelf_one_of_each_fault) == (16, True)


def test_demo_refused_in_production(
    cli_db: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("SURVEYLESS_ENVIRONMENT", "production")
    get_settings.cache_clear()
    assert main(["demo"]) == 2
    assert "not allowed in production" in capsys.readouterr().err


def test_user_role_is_changed_and_chained(
    cli_db: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from app.db.models import AuditEntry

    monkeypatch.setenv("SURVEYLESS_PASSWORD", "a-long-password")
    assert main(["user", "add", "bob", "--role", "technician"]) == 0
    assert main(["user", "role", "bob", "supervisor"]) == 0
    assert "'bob' is supervisor" in capsys.readouterr().out
    assert main(["user", "role", "nobody", "admin"]) == 2
    assert "no user named 'nobody'" in capsys.readouterr().err
    with _session(cli_db) as session:
        user = session.execute(select(User).where(User.username == "bob")).scalar_one()
        assert user.role is Role.supervisor
        actions = session.execute(
            select(AuditEntry.action, AuditEntry.actor).where(AuditEntry.entity_id == str(user.id))
        ).all()
        assert ("user.role", "cli") in [tuple(a) for a in actions]


def test_read_only_token_from_the_cli(
    cli_db: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("SURVEYLESS_PASSWORD", "a-long-password")
    assert main(["user", "add", "carol", "--role", "admin"]) == 0
    capsys.readouterr()
    assert main(["token", "add", "carol", "--read-only"]) == 0
    token = capsys.readouterr().out.strip()
    with _session(cli_db) as session:
        bearer = resolve_token(session, token)
        assert bearer is not None and bearer.read_only


def test_audit_checkpoint_and_verify(
    cli_db: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import json

    from sqlalchemy import delete, update

    from app.db import append_only
    from app.db.models import AuditEntry, AuditHead

    monkeypatch.setenv("SURVEYLESS_PASSWORD", "a-long-password")
    assert main(["user", "add", "dave", "--role", "admin"]) == 0
    capsys.readouterr()
    with _session(cli_db) as session:
        old_head = session.execute(select(AuditHead.__table__)).one()
    assert main(["user", "add", "erin", "--role", "technician"]) == 0
    capsys.readouterr()
    assert main(["audit", "checkpoint"]) == 0
    checkpoint = json.loads(capsys.readouterr().out)
    assert checkpoint["entries"] == 2
    path = tmp_path / "checkpoint.json"
    path.write_text(json.dumps(checkpoint))
    assert main(["audit", "verify", "--checkpoint", str(path)]) == 0
    assert json.loads(capsys.readouterr().out)["ok"] is True

    with _session(cli_db) as session:  # the owner removes erin's entry and restores the head
        with append_only.suspended(session.connection(), "audit_log"):
            session.execute(delete(AuditEntry).where(AuditEntry.id > old_head.last_id))
            session.execute(delete(User).where(User.username == "erin"))
            session.execute(
                update(AuditHead).values(
                    last_id=old_head.last_id,
                    last_hash=old_head.last_hash,
                    signature=old_head.signature,
                )
            )
        session.commit()
    assert main(["audit", "verify"]) == 0  # without the checkpoint: a genuine old head
    capsys.readouterr()
    assert main(["audit", "verify", "--checkpoint", str(path)]) == 1
    result = json.loads(capsys.readouterr().out)
    assert result["ok"] is False and result["first_bad_entry"] == 2

    path.write_text(json.dumps({**checkpoint, "head": "xyz"}))
    assert main(["audit", "verify", "--checkpoint", str(path)]) == 2
    assert "head" in capsys.readouterr().err
    assert main(["audit", "verify", "--checkpoint", str(tmp_path / "absent.json")]) == 2
    assert "cannot read" in capsys.readouterr().err


def test_no_checkpoint_of_a_tampered_chain(
    cli_db: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from sqlalchemy import update

    monkeypatch.setenv("SURVEYLESS_PASSWORD", "a-long-password")
    assert main(["user", "add", "fred", "--role", "technician"]) == 0
    capsys.readouterr()
    with _session(cli_db) as session:  # the owner raises fred's role behind the app
        session.execute(update(User).where(User.username == "fred").values(role="admin"))
        session.commit()
    assert main(["audit", "checkpoint"]) == 1
    captured = capsys.readouterr()
    assert captured.out == "" and "does not verify" in captured.err


def test_audit_rekey_of_a_keyed_chain_does_nothing(
    cli_db: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("SURVEYLESS_PASSWORD", "a-long-password")
    assert main(["user", "add", "frank", "--role", "admin"]) == 0
    capsys.readouterr()
    assert main(["audit", "rekey"]) == 0
    assert "keyed already" in capsys.readouterr().out


def test_migrate_rekeys_an_old_chain(
    cli_db: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from tests.db.test_audit import _make_legacy

    monkeypatch.setenv("SURVEYLESS_PASSWORD", "a-long-password")
    assert main(["user", "add", "gail", "--role", "admin"]) == 0
    with _session(cli_db) as session:
        _make_legacy(session)  # as migrations 0001-0005 left it
        session.commit()
    capsys.readouterr()
    assert main(["migrate"]) == 0
    assert "audit chain: re-keyed 1 entries (plain SHA-256 chain)" in capsys.readouterr().err
    assert main(["audit", "verify"]) == 0


def test_migrate_makes_dropped_append_only_triggers_again(
    cli_db: str, capsys: pytest.CaptureFixture[str]
) -> None:
    from sqlalchemy import text

    from app.db import append_only

    assert main(["migrate"]) == 0
    engine = make_engine(cli_db)
    with engine.begin() as conn:  # the owner drops two tables' triggers
        for statement in append_only.drop_statements("sqlite", "run_records") + (
            append_only.drop_statements("sqlite", "gyrocompass_results")
        ):
            conn.execute(text(statement))
        assert append_only.missing(conn) == ["gyrocompass_results", "run_records"]
    capsys.readouterr()
    assert main(["migrate"]) == 0
    assert "made again on: gyrocompass_results, run_records" in capsys.readouterr().err
    with engine.connect() as conn:
        assert append_only.missing(conn) == []
    engine.dispose()
