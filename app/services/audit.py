"""Audit use cases: verify the keyed chain, issue and check checkpoints, re-key an old chain
(the logbook's trust model, DESIGN.md §9)."""

from __future__ import annotations

from sqlalchemy import Engine
from sqlalchemy.orm import Session

from app.db import audit as store
from app.db.audit import AuditVerification, Checkpoint, RekeyResult
from app.db.session import end_read, writing
from app.services.errors import Conflict

__all__ = ["checkpoint", "rekey", "rekey_if_unkeyed", "verify", "verify_against"]


def _snapshot(session: Session) -> None:
    """Read the chain and the records at one point in time, while others append.

    SQLite's read transaction has one snapshot (WAL) from its first read; PostgreSQL's default
    READ COMMITTED gives each statement its own, so the walk runs REPEATABLE READ there (else an
    entry appended, or a token's use recorded, between two batches would look like tampering).
    """
    bind = session.get_bind()
    if (
        isinstance(bind, Engine)  # (not a test's connection, already in its transaction)
        and bind.dialect.name == "postgresql"
        and not session.in_transaction()
    ):
        session.connection(execution_options={"isolation_level": "REPEATABLE READ"})


def verify(session: Session) -> AuditVerification:
    """Recompute the chain from the stored records; the first bad or missing entry, if any."""
    _snapshot(session)
    result = store.verify_audit(session)
    end_read(session)
    return result


def checkpoint(session: Session) -> Checkpoint:
    """A signed statement of the chain's head, to keep outside the database — only of a chain
    that verifies, in the same snapshot: a checkpoint vouches for everything before it, so one
    of a tampered chain would bless the tampering.

    Raises
    ------
    Conflict
        The chain does not verify (the message says where and why).
    """
    _snapshot(session)
    result = store.verify_audit(session)
    if not result.ok:
        end_read(session)
        where = f"entry {result.first_bad_entry}" if result.first_bad_entry is not None else "it"
        raise Conflict(
            f"no checkpoint: the chain does not verify ({where}: {result.reason}); a checkpoint "
            "would vouch for it. Keep the database as it is and tell the administrator."
        )
    issued = store.checkpoint(session)
    end_read(session)
    return issued


def verify_against(session: Session, cp: Checkpoint) -> AuditVerification:
    """Verify the chain and that it still reaches ``cp``.

    A checkpoint whose signature is not this server's key's (forged, altered, or from another
    installation) is not ok, with the reason, and the chain is not walked.
    """
    if not store.checkpoint_is_genuine(cp):
        return AuditVerification(
            ok=False,
            entries=0,
            first_bad_entry=None,
            reason="the checkpoint's signature is not this server's: it was altered, forged "
            "or issued with another secret key",
        )
    _snapshot(session)
    result = store.verify_audit(session, against=cp)
    end_read(session)
    return result


def rekey(session: Session, *, actor: str, force: bool = False) -> RekeyResult:
    """Chain every entry under this server's key (``surveyless audit rekey``)."""
    with writing(session):
        return store.rekey(session, actor=actor, force=force)


def rekey_if_unkeyed(session: Session, *, actor: str) -> RekeyResult | None:
    """After an upgrade: re-key a chain written before keying, when it verifies as written;
    None when the chain is keyed (or empty) already."""
    unkeyed = store.is_unkeyed(session)
    end_read(session)
    if not unkeyed:
        return None
    return rekey(session, actor=actor)
