"""The audit chain verifies, and any tampering is found at the right entry."""

from __future__ import annotations

from sqlalchemy import delete, update
from sqlalchemy.orm import Session

from app.db.audit import append_audit, verify_audit
from app.db.models import AuditEntry


def _append(db: Session, n: int) -> list[int]:
    ids = []
    for i in range(n):
        entry = append_audit(
            db, actor="tester", action="test.write", entity="things", entity_id=i, content={"i": i}
        )
        ids.append(entry.id)
    db.commit()
    return ids


def test_chain_verifies(db: Session) -> None:
    before = verify_audit(db).entries
    _append(db, 5)
    result = verify_audit(db)
    assert result.ok
    assert result.entries == before + 5
    assert result.first_bad_entry is None


def test_changed_content_is_found(db: Session) -> None:
    ids = _append(db, 4)
    db.execute(update(AuditEntry).where(AuditEntry.id == ids[2]).values(content='{"i":99}'))
    db.commit()
    result = verify_audit(db)
    assert not result.ok
    assert result.first_bad_entry == ids[2]


def test_changed_actor_is_found(db: Session) -> None:
    ids = _append(db, 3)
    db.execute(update(AuditEntry).where(AuditEntry.id == ids[1]).values(actor="mallory"))
    db.commit()
    assert verify_audit(db).first_bad_entry == ids[1]


def test_deleted_middle_entry_is_found(db: Session) -> None:
    ids = _append(db, 4)
    db.execute(delete(AuditEntry).where(AuditEntry.id == ids[1]))
    db.commit()
    result = verify_audit(db)
    assert not result.ok
    assert result.first_bad_entry == ids[2]


def test_deleted_last_entry_is_found(db: Session) -> None:
    ids = _append(db, 3)
    db.execute(delete(AuditEntry).where(AuditEntry.id == ids[-1]))
    db.commit()
    result = verify_audit(db)
    assert not result.ok
    assert result.first_bad_entry == ids[-1]
