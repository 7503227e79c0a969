"""The keyed audit chain: it verifies from the stored records, and every tampering case of
issue 9 ("A record that can be trusted") is found at the right entry, on SQLite and PostgreSQL.

The tamperer here is the database's owner: it switches the append-only triggers off for its
own transaction (``append_only.suspended``) and writes what it likes, but it has no key. Every
test runs in the ``db`` fixture's transaction, rolled back afterwards (triggers included).
"""

from __future__ import annotations

import hashlib
import secrets
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from typing import Any

import pytest
from sqlalchemy import Connection, delete, func, insert, select, text, update
from sqlalchemy.exc import DBAPIError
from sqlalchemy.orm import Session

from app.db import append_only
from app.db.audit import (
    GENESIS_HASH,
    AuditKey,
    append_audit,
    checkpoint,
    checkpoint_is_genuine,
    iso,
    rekey,
    verify_audit,
)
from app.db.bench_models import BenchEvent
from app.db.benches import register_platform
from app.db.models import ApiToken, AuditEntry, AuditHead, Role, User
from app.db.session import writing
from app.schemas.benches import BenchCreate
from app.schemas.sites import SiteCreate
from app.services import accounts
from app.services import benches as bench_svc
from app.services.sites import create_site
from tests.conftest import make_user

ENTRIES = AuditEntry.__table__


@contextmanager
def tampering(db: Session, *tables: str) -> Iterator[Connection]:
    """The owner's connection with the append-only triggers of ``tables`` off."""
    connection = db.connection()
    with ExitStack() as stack:
        for table in tables:
            stack.enter_context(append_only.suspended(connection, table))
        yield connection


def _append(db: Session, n: int) -> list[int]:
    with writing(db):
        ids = [
            append_audit(
                db,
                actor="tester",
                action="test.write",
                entity="things",
                entity_id=i,
                content={"i": i, "salt": secrets.token_hex(4)},
            )
            for i in range(n)
        ]
    return ids


def _sha(text_: str) -> str:
    return hashlib.sha256(text_.encode()).hexdigest()


def _plain_hash(prev: str, row: Any, content_hash: str) -> str:
    """What an attacker without the key computes: plain SHA-256 of the same fields."""
    fields = [
        prev,
        str(row.id),
        iso(row.at),
        row.actor or "",
        row.action,
        row.entity,
        row.entity_id,
        content_hash,
    ]
    return _sha("|".join(fields))


def _head(db: Session) -> Any:
    return db.execute(select(AuditHead.__table__)).one()


def test_chain_of_records_verifies(db: Session) -> None:
    before = verify_audit(db)
    assert before.ok, before
    user = make_user(db, "keyed", Role.supervisor)
    issued = accounts.issue_token(db, user, label="t", read_only=True)
    bench = bench_svc.create_bench(
        db, BenchCreate(name="chained", latitude_deg=40.0), actor="keyed"
    )
    for direction in ("cw", "ccw", "cw"):
        bench_svc.act(
            db, bench.id, action="tap_barrel", params={"direction": direction}, actor="keyed"
        )
    accounts.revoke_own_token(db, user, issued.record.id)
    accounts.change_role(db, "keyed", Role.admin, actor="test")
    create_site(db, SiteCreate(name="Chained site", latitude_deg=-33.5), actor=user)
    with writing(db):
        register_platform(db, bench.id, "LN-12", "SN-CHAIN", actor="keyed")
    result = verify_audit(db)
    assert result.ok, result
    # user, token, bench, 3 events, revocation, role change, site, platform
    assert result.entries == before.entries + 10
    entities = set(
        db.execute(select(ENTRIES.c.entity).where(ENTRIES.c.id > before.entries)).scalars()
    )
    assert entities == {"users", "api_tokens", "benches", "bench_events", "sites", "platforms"}
    assert result.first_bad_entry is None
    assert result.head == _head(db).last_hash


def test_entries_are_keyed_macs(db: Session) -> None:
    (entry_id,) = _append(db, 1)
    row = db.execute(select(ENTRIES).where(ENTRIES.c.id == entry_id)).one()
    other = AuditKey.from_secret("another-secret-key-of-enough-length-000")
    assert row.entry_hash != _plain_hash(row.prev_hash, row, row.content_hash)
    assert row.entry_hash != other.entry_mac(
        row.prev_hash,
        row.id,
        iso(row.at),
        row.actor,
        row.action,
        row.entity,
        row.entity_id,
        row.content_hash,
    )
    assert verify_audit(db, key=other).ok is False


def test_rewriting_an_entry_and_rehashing_forward_is_found(db: Session) -> None:
    ids = _append(db, 6)
    target = ids[2]  # the third of them
    with tampering(db, "audit_log") as conn:
        rows = conn.execute(
            select(ENTRIES).where(ENTRIES.c.id >= target).order_by(ENTRIES.c.id)
        ).all()
        prev = rows[0].prev_hash
        for row in rows:
            content = '{"i":99}' if row.id == target else row.content
            content_hash = _sha(content)
            new_hash = _plain_hash(prev, row, content_hash)
            conn.execute(
                update(ENTRIES)
                .where(ENTRIES.c.id == row.id)
                .values(
                    content=content, content_hash=content_hash, prev_hash=prev, entry_hash=new_hash
                )
            )
            prev = new_hash
        conn.execute(update(AuditHead.__table__).values(last_hash=prev))
    result = verify_audit(db)
    assert not result.ok
    assert result.first_bad_entry == target


def test_changed_actor_is_found(db: Session) -> None:
    ids = _append(db, 3)
    with tampering(db, "audit_log") as conn:
        conn.execute(update(ENTRIES).where(ENTRIES.c.id == ids[1]).values(actor="mallory"))
    assert verify_audit(db).first_bad_entry == ids[1]


def test_deleted_middle_entry_names_the_missing_id(db: Session) -> None:
    ids = _append(db, 4)
    with tampering(db, "audit_log") as conn:
        conn.execute(delete(ENTRIES).where(ENTRIES.c.id == ids[1]))
    result = verify_audit(db)
    assert not result.ok
    assert result.first_bad_entry == ids[1]
    assert f"entry {ids[1]} is missing" in (result.reason or "")


def _truncate(db: Session, ids: list[int], keep_head: Any) -> None:
    with tampering(db, "audit_log") as conn:
        conn.execute(delete(ENTRIES).where(ENTRIES.c.id > ids[-4]))
        conn.execute(
            update(AuditHead.__table__).values(
                last_id=keep_head.last_id,
                last_hash=keep_head.last_hash,
                signature=keep_head.signature,
            )
        )


def test_truncation_with_a_forged_head_is_found_without_a_checkpoint(db: Session) -> None:
    ids = _append(db, 6)
    last_kept = db.execute(select(ENTRIES).where(ENTRIES.c.id == ids[-4])).one()
    genuine = _head(db)
    forged = type(
        "Head",
        (),
        {
            "last_id": last_kept.id,
            "last_hash": last_kept.entry_hash,
            "signature": genuine.signature,
        },
    )
    _truncate(db, ids, forged)
    result = verify_audit(db)
    assert not result.ok
    assert result.first_bad_entry == ids[-3]


def test_truncation_to_an_old_genuine_head_needs_a_checkpoint(db: Session) -> None:
    ids = _append(db, 3)
    old_head = _head(db)  # the head as it was at ids[-1] (kept, e.g. in a backup)
    ids += _append(db, 3)
    kept = checkpoint(db)  # issued before the tampering, kept outside the database
    _truncate(db, ids, old_head)
    assert verify_audit(db).ok  # without a checkpoint: what a restored old head allows
    result = verify_audit(db, against=kept)
    assert not result.ok
    assert result.first_bad_entry == ids[-3]
    assert "removed from its end" in (result.reason or "")


def test_checkpoint_is_signed(db: Session) -> None:
    _append(db, 2)
    cp = checkpoint(db)
    assert checkpoint_is_genuine(cp)
    assert verify_audit(db, against=cp).ok
    forged = type(cp)(**{**cp.as_dict(), "entries": cp.entries + 5})
    assert not checkpoint_is_genuine(forged)
    other = AuditKey.from_secret("another-secret-key-of-enough-length-000")
    assert not checkpoint_is_genuine(cp, key=other)


def test_checkpoint_of_another_chain_is_found(db: Session) -> None:
    ids = _append(db, 2)
    cp = checkpoint(db)
    with tampering(db, "audit_log") as conn:  # a different entry at the checkpoint's place
        conn.execute(update(ENTRIES).where(ENTRIES.c.id == ids[-1]).values(action="test.other"))
    assert verify_audit(db, against=cp).first_bad_entry == ids[-1]


def _bench_with_events(db: Session) -> tuple[int, list[BenchEvent]]:
    bench = bench_svc.create_bench(db, BenchCreate(name="tampered", latitude_deg=40.0), actor="t")
    events = [
        bench_svc.act(db, bench.id, action="tap_barrel", params={"direction": d}, actor="t").event
        for d in ("cw", "ccw", "cw")
    ]
    assert verify_audit(db).ok
    return bench.id, events


def _entry_of(db: Session, entity: str, entity_id: int) -> int:
    return int(
        db.execute(
            select(func.max(ENTRIES.c.id)).where(
                ENTRIES.c.entity == entity, ENTRIES.c.entity_id == str(entity_id)
            )
        ).scalar_one()
    )


def test_edited_bench_event_params_are_found(db: Session) -> None:
    _bench, events = _bench_with_events(db)
    target = events[1]
    with tampering(db, "bench_events") as conn:
        conn.execute(
            update(BenchEvent.__table__)
            .where(BenchEvent.__table__.c.id == target.id)
            .values(params='{"direction": "cw"}')
        )
    result = verify_audit(db)
    assert not result.ok
    assert result.first_bad_entry == _entry_of(db, "bench_events", target.id)


def test_deleted_bench_event_is_found(db: Session) -> None:
    _bench, events = _bench_with_events(db)
    target = events[-1]
    entry = _entry_of(db, "bench_events", target.id)
    with tampering(db, "bench_events") as conn:
        conn.execute(delete(BenchEvent.__table__).where(BenchEvent.__table__.c.id == target.id))
    result = verify_audit(db)
    assert not result.ok
    assert result.first_bad_entry == entry
    assert "missing" in (result.reason or "")


def test_raised_role_is_found(db: Session) -> None:
    user = make_user(db, "lowly", Role.technician)
    entry = _entry_of(db, "users", user.id)
    db.execute(update(User).where(User.id == user.id).values(role=Role.admin))
    result = verify_audit(db)
    assert not result.ok
    assert result.first_bad_entry == entry


def test_role_change_through_the_service_verifies(db: Session) -> None:
    make_user(db, "promoted", Role.technician)
    accounts.change_role(db, "promoted", Role.supervisor, actor="test")
    assert verify_audit(db).ok
    row = db.execute(
        select(ENTRIES).where(ENTRIES.c.action == "user.role").order_by(ENTRIES.c.id.desc())
    ).first()
    assert row is not None and '"role":"supervisor"' in row.content


def test_cleared_revocation_is_found(db: Session) -> None:
    user = make_user(db, "revoker", Role.technician)
    issued = accounts.issue_token(db, user, label="gone")
    accounts.revoke_own_token(db, user, issued.record.id)
    entry = _entry_of(db, "api_tokens", issued.record.id)
    assert verify_audit(db).ok
    db.execute(update(ApiToken).where(ApiToken.id == issued.record.id).values(revoked_at=None))
    result = verify_audit(db)
    assert not result.ok
    assert result.first_bad_entry == entry


def test_row_inserted_behind_the_app_is_found(db: Session) -> None:
    db.execute(
        insert(User).values(
            username="intruder", full_name="", password_hash="x", role=Role.admin, is_active=True
        )
    )
    result = verify_audit(db)
    assert not result.ok
    assert result.first_bad_entry is None
    assert "users" in (result.reason or "") and "no audit entry" in (result.reason or "")


@pytest.mark.parametrize("table", ["audit_log", "bench_events"])
def test_append_only_tables_refuse_update_and_delete(db: Session, table: str) -> None:
    _bench_with_events(db)
    for statement in (f"UPDATE {table} SET id = id", f"DELETE FROM {table}"):
        with pytest.raises(DBAPIError) as caught, db.begin_nested():
            db.execute(text(statement))
        assert append_only.is_violation(caught.value)
    assert verify_audit(db).ok


def _make_legacy(db: Session) -> None:
    """Turn the chain into what migrations 0001–0005 wrote: plain SHA-256, no key id."""
    with tampering(db, "audit_log") as conn:
        prev = GENESIS_HASH
        for row in conn.execute(select(ENTRIES).order_by(ENTRIES.c.id)).all():
            new = _plain_hash(prev, row, row.content_hash)
            conn.execute(
                update(ENTRIES).where(ENTRIES.c.id == row.id).values(prev_hash=prev, entry_hash=new)
            )
            prev = new
        conn.execute(
            update(AuditHead.__table__).values(last_hash=prev, key_id=None, signature=None)
        )


def test_old_chain_is_reported_then_rekeyed(db: Session) -> None:
    make_user(db, "legacy", Role.technician)
    _append(db, 2)
    _make_legacy(db)
    result = verify_audit(db)
    assert not result.ok
    assert "rekey" in (result.reason or "")
    with writing(db):
        outcome = rekey(db, actor="test")
    assert outcome.rekeyed, outcome.message
    after = verify_audit(db)
    assert after.ok, after
    assert db.execute(select(ENTRIES.c.action).order_by(ENTRIES.c.id.desc())).first() == (
        "audit.rekey",
    )


def test_rekey_refuses_a_broken_old_chain(db: Session) -> None:
    ids = _append(db, 3)
    _make_legacy(db)
    with tampering(db, "audit_log") as conn:
        conn.execute(update(ENTRIES).where(ENTRIES.c.id == ids[1]).values(content='{"i":7}'))
    with writing(db):
        outcome = rekey(db, actor="test")
    assert not outcome.rekeyed
    assert outcome.message.startswith("refused") and f"entry {ids[1]}" in outcome.message
    assert not verify_audit(db).ok


def test_bench_events_follow_their_own_bench_chain(db: Session) -> None:
    from app.db import benches as store

    bench_id, events = _bench_with_events(db)
    with writing(db):  # a well-keyed entry for an event that does not continue the bench chain
        store.claim_next_sequence(db, bench_id, len(events))
        event = store.insert_event(
            db,
            bench_id=bench_id,
            sequence=len(events) + 1,
            action="tap_barrel",
            params={"direction": "cw"},
            readings={},
            sim_time_s=0.0,
            chain_hash="f" * 64,
            actor="t",
        )
    result = verify_audit(db)
    assert not result.ok
    assert result.first_bad_entry == _entry_of(db, "bench_events", event.id)
    assert "chain hash does not follow" in (result.reason or "")


# --- the logbook's records (app/db/logbook.py registers them) ------------------------------


def _logbook(db: Session) -> tuple[int, Any, Any, Any]:
    from app.schemas.logbook import (
        BarrelAdjustment,
        ExclusionCreate,
        GyrocompassResultCreate,
        RealignmentCreate,
    )
    from app.services import logbook as log_svc

    bench = bench_svc.create_bench(
        db, BenchCreate(name="logbook", latitude_deg=40.0, seed=9), actor="t", role=Role.supervisor
    )
    results = [
        log_svc.record_result(
            db,
            bench.id,
            GyrocompassResultCreate(
                platform_serial=f"12-{i}",
                platform_model="LN-12",
                azimuth_difference_arcmin=float(i) - 1.5,
                level_north_south_arcmin=0.5,
                level_east_west_arcmin=-0.25,
            ),
            actor="tech",
        )
        for i in range(3)
    ]
    exclusion = log_svc.exclude_result(
        db, results[0].id, ExclusionCreate(reason="bumped"), actor="boss", role=Role.supervisor
    )
    realignment = log_svc.record_realignment(
        db,
        bench.id,
        RealignmentCreate(azimuth_correction_arcmin=-0.5),
        actor="boss",
        role=Role.supervisor,
    )
    log_svc.record_adjustment(
        db, bench.id, BarrelAdjustment(kind="barrel", degrees=-0.5 / 60.0), actor="tech"
    )
    return bench.id, results, exclusion, realignment


def test_logbook_records_verify(db: Session) -> None:
    _logbook(db)
    assert verify_audit(db).ok


@pytest.mark.parametrize(
    "table,column,value",
    [
        ("gyrocompass_results", "azimuth_difference_arcmin", 0.0),
        ("gyrocompass_results", "accepted", False),  # it was accepted
        ("logbook_exclusions", "reason", "never happened"),
        ("realignments", "azimuth_correction_arcmin", 12.0),
    ],
)
def test_edited_logbook_record_is_found(db: Session, table: str, column: str, value: Any) -> None:
    _bench, results, exclusion, realignment = _logbook(db)
    target = {
        "gyrocompass_results": results[1],
        "logbook_exclusions": exclusion,
        "realignments": realignment,
    }[table]
    entry = _entry_of(db, table, target.id)
    with tampering(db, table) as conn:
        conn.execute(
            text(f"UPDATE {table} SET {column} = :v WHERE id = :id"), {"v": value, "id": target.id}
        )
    result = verify_audit(db)
    assert not result.ok
    assert result.first_bad_entry == entry


def test_deleted_logbook_result_is_found(db: Session) -> None:
    _bench, results, _exclusion, _realignment = _logbook(db)
    entry = _entry_of(db, "gyrocompass_results", results[2].id)
    with tampering(db, "gyrocompass_results") as conn:
        conn.execute(text("DELETE FROM gyrocompass_results WHERE id = :id"), {"id": results[2].id})
    result = verify_audit(db)
    assert not result.ok and result.first_bad_entry == entry


@pytest.mark.parametrize(
    "table", ["gyrocompass_results", "realignments", "logbook_exclusions", "logbook_adjustments"]
)
def test_logbook_tables_refuse_update_and_delete(db: Session, table: str) -> None:
    _logbook(db)
    for statement in (f"UPDATE {table} SET id = id", f"DELETE FROM {table}"):
        with pytest.raises(DBAPIError) as caught, db.begin_nested():
            db.execute(text(statement))
        assert append_only.is_violation(caught.value)
    assert verify_audit(db).ok


def test_entries_cut_from_the_end_are_named_even_when_a_record_outlives_them(db: Session) -> None:
    """The head left in place, the last entry deleted — a token's revocation, whose row still
    says revoked: the answer is the missing tail, not the token's older entry 'differing'."""
    user = make_user(db, "cut", Role.technician)
    accounts.issue_token(db, user, label="t")
    record = db.execute(select(ApiToken).where(ApiToken.user_id == user.id)).scalar_one()
    with writing(db):
        from app.db.users import revoke_token

        revoke_token(db, record, actor="admin")
    last = _head(db).last_id
    with tampering(db, "audit_log") as conn:  # the revocation's entry goes; the row stays revoked
        conn.execute(delete(ENTRIES).where(ENTRIES.c.id == last))
    result = verify_audit(db)
    assert not result.ok
    assert result.first_bad_entry == last
    assert f"entries {last} to {last} are missing" in (result.reason or "")
