"""Procedure runs are records to trust (DESIGN §8, §9), on SQLite and PostgreSQL: their tables
refuse UPDATE and DELETE, a record or signature edited behind the app's back is found by the
audit verification, two writers of one run end in one stored record and one conflict, a
decision's logbook result is written with it, and a signature binds the run's content."""

from __future__ import annotations

import pytest
from sqlalchemy import text
from sqlalchemy.exc import DBAPIError
from sqlalchemy.orm import Session

from app.db import append_only
from app.db.audit import verify_audit
from app.db.models import Role
from app.db.users import Principal
from app.procedures.run import StepDecided
from app.schemas.benches import BenchCreate
from app.schemas.runs import DecisionCreate, MeasurementCreate, RunCreate, SignoffCreate
from app.services import benches as bench_svc
from app.services import runs as svc
from app.services.errors import Stale
from app.services.runs import _state
from tests.conftest import PASSWORD, make_user
from tests.db.test_audit import _entry_of, tampering

TABLES = ("procedure_runs", "run_records", "run_signoffs")


def _leveled_run(db: Session) -> tuple[Principal, int]:
    """A table-leveling run from typed values, completed and signed performed."""
    user = Principal.of(make_user(db, "runner", Role.technician))
    bench = bench_svc.create_bench(
        db, BenchCreate(name="runs", latitude_deg=40.0, seed=3), actor="t", role=Role.supervisor
    )
    run = svc.start_run(db, RunCreate(procedure="table_leveling", bench_id=bench.id), actor=user)
    svc.decide_step(db, run.id, DecisionCreate(step="clear_platen"), actor=user)
    for az, value in ((0, 0.4), (90, 0.2), (180, -0.2), (270, 0.1)):
        svc.take_measurement(
            db,
            run.id,
            MeasurementCreate(step="level", name=f"level_{az}_div", source="entered", value=value),
            actor=user,
        )
    done = svc.decide_step(db, run.id, DecisionCreate(step="level"), actor=user)
    assert done.status == "completed" and done.verdict == "pass"
    svc.sign_run(db, run.id, SignoffCreate(meaning="performed", password=PASSWORD), actor=user)
    return user, run.id


def test_runs_verify_and_refuse_update_and_delete(db: Session) -> None:
    _leveled_run(db)
    assert verify_audit(db).ok
    for table in TABLES:
        for statement in (f"UPDATE {table} SET id = id", f"DELETE FROM {table}"):
            with pytest.raises(DBAPIError) as caught, db.begin_nested():
                db.execute(text(statement))
            assert append_only.is_violation(caught.value)
    assert verify_audit(db).ok


@pytest.mark.parametrize(
    "table,column,value",
    [
        ("run_records", "value", 9.0),  # a reading typed in afterwards
        ("run_records", "verdict", "fail"),
        ("run_signoffs", "signer", "someone-else"),
        ("procedure_runs", "platform_serial", "12-0000"),
    ],
)
def test_edited_run_record_is_found(db: Session, table: str, column: str, value: object) -> None:
    _user, run_id = _leveled_run(db)
    key = {"procedure_runs": "id", "run_records": "run_id", "run_signoffs": "run_id"}[table]
    where = f"{key} = :run" + (" AND kind = 'decision'" if column == "verdict" else "")
    where += " AND kind = 'measurement'" if column == "value" else ""
    row_id = db.execute(
        text(f"SELECT max(id) FROM {table} WHERE {where}"), {"run": run_id}
    ).scalar_one()
    entry = _entry_of(db, table, row_id)
    with tampering(db, table) as conn:
        conn.execute(
            text(f"UPDATE {table} SET {column} = :v WHERE id = :id"), {"v": value, "id": row_id}
        )
    result = verify_audit(db)
    assert not result.ok and result.first_bad_entry == entry


def test_signature_binds_the_content(db: Session) -> None:
    _user, run_id = _leveled_run(db)
    run = svc.get_run(db, run_id)
    assert run.status == "signed"
    assert run.signoffs[0].content_sha256 == run.content_sha256
    with tampering(db, "run_records") as conn:
        conn.execute(
            text("UPDATE run_records SET value = 0.0 WHERE run_id = :r AND kind = 'measurement'"),
            {"r": run_id},
        )
    assert svc.get_run(db, run_id).content_sha256 != run.signoffs[0].content_sha256


def test_two_writers_one_record_one_conflict(db: Session) -> None:
    user = Principal.of(make_user(db, "writer", Role.technician))
    bench = bench_svc.create_bench(
        db, BenchCreate(name="race", latitude_deg=40.0, seed=4), actor="t", role=Role.supervisor
    )
    run = svc.start_run(db, RunCreate(procedure="table_leveling", bench_id=bench.id), actor=user)
    first = _state._load(db, run.id)  # both read the run at sequence 0
    second = _state._load(db, run.id)
    record = StepDecided("clear_platen", 1, None, "continue")
    fields = dict(kind="decision", step="clear_platen", attempt=1, verdict=None, outcome="continue")
    _state._insert(db, first, record, actor="a", **fields)
    with pytest.raises(Stale):
        _state._insert(
            db, second, StepDecided("clear_platen", 1, None, "continue"), actor="b", **fields
        )
    after = svc.get_run(db, run.id)
    assert after.sequence == 1 and after.current_step == "level"
    assert after.steps[0].attempts[0].decided_by == "a"
    # a form read before the first write carries the old sequence: refused before anything runs
    with pytest.raises(Stale):
        svc.decide_step(db, run.id, DecisionCreate(step="level", expected_sequence=0), actor=user)
