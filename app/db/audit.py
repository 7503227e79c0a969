"""The keyed, tamper-evident audit chain (DESIGN.md §5 and §9).

Every entry is an HMAC-SHA256, keyed by a key the database never holds, over the previous
entry's MAC and the entry's own fields, the content among them as the SHA-256 of its canonical
JSON::

    mac_n = HMAC(K, canonical_json([mac_{n-1}, n, at, actor, action, entity, entity_id,
                                    sha256(content)]))

``K = HMAC-SHA256(secret key, "surveyless audit chain v1")``: derived from the app's secret
key (``SURVEYLESS_SECRET_KEY`` or ``var/secret_key``, :func:`app.config.resolve_secret_key`);
its *key id* (the first 16 hex digits of ``HMAC(K, "key id")``) names it without revealing it.
Rewriting an entry and re-hashing forward needs ``K``.

**The records themselves are verified.** A storage module registers, per entity, the table
and the *canonicaliser* that turns a row into the content that was chained
(:func:`register_audited`); the rows are appended with :func:`append_record`, which chains
exactly that content. :func:`verify_audit` recomputes every entry of a registered entity from
the row as stored now, not from the entry's stored copy: an edited or deleted record breaks its
entry. A *mutable* entity (a user's role, a token's ``revoked_at``) chains its whole state at
each change; its newest entry is recomputed from the current row, its older ones (history)
from their stored copies. Rows of a registered entity with no entry at all (inserted behind the
app's back) fail verification too, unless the entity is registered ``every_row=False``.
Entities nobody registered are verified from their stored copy.

**Truncation** is caught by the signed head (``audit_head.signature``, a MAC of the last id and
MAC, updated with every append): removing entries from the end and moving the head needs ``K``
— unless an older genuine head row is put back (from a backup, say). A checkpoint
(:func:`checkpoint`), kept outside the database, catches that too.

**Appends** lock the single ``audit_head`` row (``FOR UPDATE``; SQLite's ``BEGIN IMMEDIATE``
holds the database already), so writers in any number of processes form one linear chain.
An append is three Core statements (read the head, insert the entry, move the head) and reads
nothing else.

Chains written before the key (plain SHA-256, migration 0007 and earlier) have a head without a
key id: they verify as not ok with a reason until ``surveyless audit rekey`` (:func:`rekey`)
has checked the old hashes and re-chained them under the key (``docs/architecture.md``,
"The audit chain").
"""

from __future__ import annotations

import hashlib
import hmac
import json
import typing
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

from sqlalchemy import Table, cast, exists, func, insert, select, update
from sqlalchemy.orm import Session
from sqlalchemy.types import String

from app.db.base import utcnow
from app.db.models import AuditEntry, AuditHead

__all__ = [
    "GENESIS_HASH",
    "AuditKey",
    "AuditVerification",
    "Audited",
    "Checkpoint",
    "RekeyResult",
    "add_record",
    "append_audit",
    "append_record",
    "audit_key",
    "canonical_json",
    "checkpoint",
    "checkpoint_is_genuine",
    "is_unkeyed",
    "iso",
    "register_audited",
    "registered",
    "rekey",
    "use_secret",
    "verify_audit",
]

GENESIS_HASH = "0" * 64
KEY_LABEL = b"surveyless audit chain v1"
_ENTRIES = typing.cast(Table, AuditEntry.__table__)
_HEAD = typing.cast(Table, AuditHead.__table__)


# --- canonical content --------------------------------------------------------------------


def canonical_json(content: Any) -> str:
    """JSON with sorted keys and no whitespace; datetimes as UTC ISO strings; enums by value."""
    return json.dumps(
        content, sort_keys=True, separators=(",", ":"), default=_json_default, ensure_ascii=False
    )


def _json_default(value: Any) -> Any:
    if isinstance(value, datetime):
        return iso(value)
    if hasattr(value, "value"):  # enums
        return value.value
    raise TypeError(f"cannot serialise {type(value).__name__} for the audit log")


def iso(value: datetime) -> str:
    """A timestamp as the chain writes it: UTC, microseconds, ``Z``."""
    if value.tzinfo is None:
        value = value.replace(tzinfo=UTC)
    return value.astimezone(UTC).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def _sha256(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


# --- the key ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class AuditKey:
    """The chain's MAC key, derived from the app's secret key (never stored)."""

    key: bytes
    key_id: str

    @classmethod
    def from_secret(cls, secret: str) -> AuditKey:
        key = hmac.new(secret.encode("utf-8"), KEY_LABEL, hashlib.sha256).digest()
        key_id = hmac.new(key, b"key id", hashlib.sha256).hexdigest()[:16]
        return cls(key=key, key_id=key_id)

    def mac(self, message: str) -> str:
        return hmac.new(self.key, message.encode("utf-8"), hashlib.sha256).hexdigest()

    def entry_mac(
        self,
        prev: str,
        entry_id: int,
        at: str,
        actor: str | None,
        action: str,
        entity: str,
        entity_id: str,
        content_hash: str,
    ) -> str:
        return self.mac(
            canonical_json(
                [prev, entry_id, at, actor or "", action, entity, entity_id, content_hash]
            )
        )

    def head_signature(self, last_id: int, last_hash: str) -> str:
        return self.mac(canonical_json(["head", last_id, last_hash]))

    def checkpoint_signature(self, entries: int, head: str, issued_at: str) -> str:
        return self.mac(canonical_json(["checkpoint", entries, head, issued_at, self.key_id]))


_key: AuditKey | None = None


def use_secret(secret: str) -> AuditKey:
    """Key the chain of this process with ``secret`` (the app does it at start-up)."""
    global _key
    _key = AuditKey.from_secret(secret)
    return _key


def audit_key() -> AuditKey:
    """This process's chain key: set by :func:`use_secret`, else derived from the settings'
    secret key (``SURVEYLESS_SECRET_KEY`` or ``var/secret_key``) on first use."""
    if _key is None:
        from app.config import get_settings, resolve_secret_key

        return use_secret(resolve_secret_key(get_settings()))
    return _key


# --- the registry of audited records ------------------------------------------------------


@dataclass(frozen=True)
class Audited:
    """How the records of one entity are chained and verified."""

    entity: str
    table: Table
    canonical: Callable[[Any], Mapping[str, Any]]
    mutable: bool
    every_row: bool
    follows: Follows | None = None


#: ``follows(row, state, session)``: checks a record against those of its entity before it in
#: the chain (``state``: a dict the check keeps for itself during one verification); a message
#: when it does not follow, else None.
Follows = Callable[[Any, dict[Any, Any], Session], str | None]

_registry: dict[str, Audited] = {}


def register_audited(
    entity: str,
    model: Any,
    canonical: Callable[[Any], Mapping[str, Any]],
    *,
    mutable: bool = False,
    every_row: bool = True,
    follows: Follows | None = None,
) -> None:
    """Declare that rows of ``model`` are chained as ``entity`` with content
    ``canonical(row)``.

    ``canonical`` receives an ORM instance when appending and a Core row (same attribute
    names) when verifying, and must give equal content for both: plain values of the row's
    columns (stored text as it is stored, e.g. JSON columns as their text or its SHA-256).
    The row's primary key is ``id`` (the entry's ``entity_id``).

    ``mutable``: the row may change later, each change appended with its whole new state; the
    newest entry must match the current row. ``every_row``: every row must have an entry
    (False for tables only some of whose rows are chained, e.g. failed logins). ``follows``:
    an extra check of each current record in chain order (:data:`Follows`; bench events check
    their own bench's sequence and chain hash with it).
    Registering an entity again replaces it (a module imported twice).
    """
    table = getattr(model, "__table__", model)
    _registry[entity] = Audited(entity, table, canonical, mutable, every_row, follows)


def registered() -> dict[str, Audited]:
    """Every registered entity (after importing the storage modules that register them)."""
    import app.db.all_audited  # noqa: F401  (registers every audited entity)

    return dict(_registry)


# --- appending ----------------------------------------------------------------------------


def append_record(
    session: Session, *, actor: str | None, action: str, entity: str, record: Any
) -> int:
    """Chain ``record`` (a row of the registered ``entity``) as it is now; the entry's id."""
    audited = _registry[entity]
    return append_audit(
        session,
        actor=actor,
        action=action,
        entity=entity,
        entity_id=record.id,
        content=audited.canonical(record),
    )


def add_record(
    session: Session, *, actor: str | None, action: str, entity: str, record: Any
) -> int:
    """Insert ``record`` (a new row of the registered ``entity``) and chain it, in the caller's
    write transaction: the one way an audited row is written. The entry's id."""
    session.add(record)
    session.flush()
    return append_record(session, actor=actor, action=action, entity=entity, record=record)


def append_audit(
    session: Session,
    *,
    actor: str | None,
    action: str,
    entity: str,
    entity_id: str | int,
    content: Any,
) -> int:
    """Append one entry in the caller's (write) transaction; its id. ``content`` is chained
    as its canonical JSON (for a registered entity use :func:`append_record`)."""
    key = audit_key()
    connection = session.connection()
    head = connection.execute(
        select(_HEAD.c.last_id, _HEAD.c.last_hash, _HEAD.c.key_id)
        .where(_HEAD.c.id == 1)
        .with_for_update()
    ).first()
    if head is None:
        last_id, last_hash, key_id = 0, GENESIS_HASH, key.key_id
        connection.execute(
            insert(_HEAD).values(
                id=1,
                last_id=0,
                last_hash=GENESIS_HASH,
                key_id=key.key_id,
                signature=key.head_signature(0, GENESIS_HASH),
            )
        )
    else:
        last_id, last_hash, key_id = head
        if key_id is None and last_id == 0:
            key_id = key.key_id  # an empty chain: keyed from its first entry
    text = canonical_json(content)
    content_hash = _sha256(text)
    at = utcnow()
    entry_id = last_id + 1
    entity_id = str(entity_id)
    mac = key.entry_mac(
        last_hash, entry_id, iso(at), actor, action, entity, entity_id, content_hash
    )
    connection.execute(
        insert(_ENTRIES).values(
            id=entry_id,
            at=at,
            actor=actor,
            action=action,
            entity=entity,
            entity_id=entity_id,
            content=text,
            content_hash=content_hash,
            prev_hash=last_hash,
            entry_hash=mac,
        )
    )
    connection.execute(
        update(_HEAD)
        .where(_HEAD.c.id == 1)
        .values(
            last_id=entry_id,
            last_hash=mac,
            key_id=key_id,
            signature=key.head_signature(entry_id, mac),
        )
    )
    return entry_id


# --- verifying ----------------------------------------------------------------------------


@dataclass(frozen=True)
class AuditVerification:
    """``ok``; ``entries`` checked; the first bad or missing entry's id (None when the fault
    is not one entry's, e.g. a row with no entry); ``reason`` in words."""

    ok: bool
    entries: int
    first_bad_entry: int | None
    reason: str | None = None
    head: str | None = None


@dataclass(frozen=True)
class Checkpoint:
    """A signed statement of the chain's head: ``entries`` entries, the last one's MAC."""

    entries: int
    head: str
    issued_at: str
    key_id: str
    signature: str

    def as_dict(self) -> dict[str, Any]:
        return {
            "entries": self.entries,
            "head": self.head,
            "issued_at": self.issued_at,
            "key_id": self.key_id,
            "signature": self.signature,
        }


def _bad(count: int, entry_id: int | None, reason: str) -> AuditVerification:
    return AuditVerification(ok=False, entries=count, first_bad_entry=entry_id, reason=reason)


def _load_records(session: Session, audited: Audited, ids: Iterable[str]) -> dict[str, Any]:
    numeric = sorted({int(i) for i in ids if i.isdigit()})
    rows: dict[str, Any] = {}
    for start in range(0, len(numeric), 5000):
        chunk = numeric[start : start + 5000]
        for row in session.execute(select(audited.table).where(audited.table.c.id.in_(chunk))):
            rows[str(row.id)] = row
    return rows


def _newest_entries(session: Session, entities: list[str]) -> set[int]:
    """The id of the newest entry of each mutable record."""
    if not entities:
        return set()
    return set(
        session.execute(
            select(func.max(_ENTRIES.c.id))
            .where(_ENTRIES.c.entity.in_(entities))
            .group_by(_ENTRIES.c.entity, _ENTRIES.c.entity_id)
        ).scalars()
    )


def verify_audit(
    session: Session,
    *,
    key: AuditKey | None = None,
    against: Checkpoint | None = None,
    batch: int = 2000,
) -> AuditVerification:
    """Recompute the whole chain from the stored records; the first bad or missing entry.

    With ``against`` (a checkpoint, its signature already checked by the caller or not): also
    not ok when the chain no longer reaches it (fewer entries, or another MAC at its entry).
    """
    key = key or audit_key()
    audited = registered()
    head = session.execute(
        select(_HEAD.c.last_id, _HEAD.c.last_hash, _HEAD.c.key_id, _HEAD.c.signature).where(
            _HEAD.c.id == 1
        )
    ).first()
    if head is not None and head.last_id > 0 and head.key_id is None:
        return _bad(
            0,
            1,
            "the chain was written before entries were keyed (plain SHA-256): run "
            "'surveyless audit rekey' to check it and chain it under the key",
        )
    if head is not None and head.key_id is not None and head.key_id != key.key_id:
        return _bad(
            0,
            None,
            f"the chain is keyed by key id {head.key_id}, this server's secret key gives "
            f"{key.key_id}: use the secret key the chain was written with",
        )
    # Entries removed from the end are named first: a record whose newest entry went with them
    # would otherwise be reported as "differs", further up the chain, for what is a truncation.
    present = int(session.execute(select(func.max(_ENTRIES.c.id))).scalar() or 0)
    if head is not None and head.last_id > present:
        return _bad(
            0,
            present + 1,
            f"entries {present + 1} to {head.last_id} are missing: removed from the end of the "
            "chain",
        )
    if against is not None and against.entries > present:
        return _bad(
            0,
            present + 1,
            f"the chain ends at entry {present}; the checkpoint names {against.entries} entries: "
            "entries were removed from its end",
        )
    newest = _newest_entries(session, [e for e, a in audited.items() if a.mutable])
    follow_state: dict[str, dict[Any, Any]] = {entity: {} for entity in audited}
    prev = GENESIS_HASH
    count = 0
    last_id = 0
    at_checkpoint: str | None = None
    while True:
        rows = session.execute(
            select(_ENTRIES).where(_ENTRIES.c.id > last_id).order_by(_ENTRIES.c.id).limit(batch)
        ).all()
        if not rows:
            break
        wanted: dict[str, list[str]] = {}
        for row in rows:
            if row.entity in audited:
                wanted.setdefault(row.entity, []).append(row.entity_id)
        records = {
            entity: _load_records(session, audited[entity], ids) for entity, ids in wanted.items()
        }
        for row in rows:
            if row.id != last_id + 1:
                return _bad(count, last_id + 1, f"entry {last_id + 1} is missing")
            if row.prev_hash != prev:
                return _bad(count, row.id, f"entry {row.id} does not follow entry {last_id}")
            spec = audited.get(row.entity)
            content = row.content
            if spec is not None and (not spec.mutable or row.id in newest):
                record = records[row.entity].get(row.entity_id)
                if record is None:
                    return _bad(
                        count,
                        row.id,
                        f"entry {row.id}: its record {row.entity} {row.entity_id} is missing",
                    )
                content = canonical_json(spec.canonical(record))
                if content != row.content:
                    return _bad(
                        count,
                        row.id,
                        f"entry {row.id}: {row.entity} {row.entity_id} differs from what was "
                        "recorded",
                    )
                if spec.follows is not None:
                    problem = spec.follows(record, follow_state[row.entity], session)
                    if problem is not None:
                        return _bad(count, row.id, f"entry {row.id}: {problem}")
            mac = key.entry_mac(
                prev,
                row.id,
                iso(row.at),
                row.actor,
                row.action,
                row.entity,
                row.entity_id,
                _sha256(content),
            )
            if not hmac.compare_digest(mac, row.entry_hash) or row.content_hash != _sha256(content):
                return _bad(count, row.id, f"entry {row.id}: its MAC does not match")
            count += 1
            prev = mac
            last_id = row.id
            if against is not None and row.id == against.entries:
                at_checkpoint = mac
    if head is None:
        if last_id:
            return _bad(count, None, "the chain's head row is missing")
    elif head.last_id != last_id or head.last_hash != prev:
        if head.last_id > last_id:
            return _bad(count, last_id + 1, f"entries {last_id + 1} to {head.last_id} are missing")
        return _bad(count, None, "the chain's head does not name its last entry")
    elif head.signature is None or not hmac.compare_digest(
        head.signature, key.head_signature(head.last_id, head.last_hash)
    ):
        return _bad(
            count,
            last_id + 1,
            "the chain's head is not signed by the key: entries after it may have been removed",
        )
    if against is not None:
        if against.entries > last_id:
            return _bad(
                count,
                last_id + 1,
                f"the chain ends at entry {last_id}; the checkpoint names {against.entries} "
                "entries: entries were removed from its end",
            )
        if against.entries > 0 and at_checkpoint != against.head:
            return _bad(
                count,
                against.entries,
                f"entry {against.entries} is not the one the checkpoint names",
            )
    unaudited = _first_unaudited(session, audited)
    if unaudited is not None:
        return _bad(count, None, unaudited)
    return AuditVerification(ok=True, entries=count, first_bad_entry=None, head=prev)


def _first_unaudited(session: Session, audited: Mapping[str, Audited]) -> str | None:
    """A row of a registered entity (``every_row``) that no entry covers, in words."""
    for entity, spec in sorted(audited.items()):
        if not spec.every_row:
            continue
        covered = exists().where(
            _ENTRIES.c.entity == entity,
            _ENTRIES.c.entity_id == cast(spec.table.c.id, String),
        )
        row_id = session.execute(
            select(spec.table.c.id).where(~covered).order_by(spec.table.c.id).limit(1)
        ).scalar_one_or_none()
        if row_id is not None:
            return f"{entity} {row_id} has no audit entry (inserted behind the application)"
    return None


def checkpoint(session: Session, *, key: AuditKey | None = None) -> Checkpoint:
    """A signed statement of the chain's head as stored now."""
    key = key or audit_key()
    head = session.execute(
        select(_HEAD.c.last_id, _HEAD.c.last_hash).where(_HEAD.c.id == 1)
    ).first()
    entries, last = (head.last_id, head.last_hash) if head is not None else (0, GENESIS_HASH)
    issued_at = iso(utcnow())
    return Checkpoint(
        entries=entries,
        head=last,
        issued_at=issued_at,
        key_id=key.key_id,
        signature=key.checkpoint_signature(entries, last, issued_at),
    )


def checkpoint_is_genuine(cp: Checkpoint, *, key: AuditKey | None = None) -> bool:
    """Whether ``cp`` was signed with this server's key, exactly as it stands."""
    key = key or audit_key()
    return cp.key_id == key.key_id and hmac.compare_digest(
        cp.signature, key.checkpoint_signature(cp.entries, cp.head, cp.issued_at)
    )


# --- re-keying (chains written before the key) --------------------------------------------


def is_unkeyed(session: Session) -> bool:
    """Whether the chain has entries written before keying (its head has no key id)."""
    head = session.execute(select(_HEAD.c.last_id, _HEAD.c.key_id).where(_HEAD.c.id == 1)).first()
    return head is not None and head.last_id > 0 and head.key_id is None


@dataclass(frozen=True)
class RekeyResult:
    entries: int
    rekeyed: bool
    message: str


def _legacy_hash(prev: str, row: Any) -> str:
    """The plain SHA-256 entry hash of chains written before migration 0007."""
    parts = [
        prev,
        str(row.id),
        iso(row.at),
        row.actor or "",
        row.action,
        row.entity,
        row.entity_id,
        row.content_hash,
    ]
    return _sha256("|".join(parts))


def _old_chain_problem(session: Session, key: AuditKey) -> str | None:
    """Check the chain as written before keying: plain SHA-256 entries over their stored
    copies (or keyed entries, appended after the upgrade and before the re-keying)."""
    prev = GENESIS_HASH
    expected = 1
    for row in session.execute(select(_ENTRIES).order_by(_ENTRIES.c.id)):
        if row.id != expected:
            return f"entry {expected} is missing"
        keyed = key.entry_mac(
            prev,
            row.id,
            iso(row.at),
            row.actor,
            row.action,
            row.entity,
            row.entity_id,
            row.content_hash,
        )
        if (
            row.prev_hash != prev
            or row.content_hash != _sha256(row.content)
            or row.entry_hash not in (_legacy_hash(prev, row), keyed)
        ):
            return f"entry {row.id} does not verify"
        prev = row.entry_hash
        expected += 1
    return None


def rekey(session: Session, *, actor: str, force: bool = False) -> RekeyResult:
    """Chain every entry under this server's key, in the caller's write transaction.

    A chain without a key id (written before keying) is checked first as it was written
    (plain SHA-256 over the stored copies) and refused if it does not verify, unless
    ``force``. A chain keyed by another key (the secret key changed) is re-keyed only with
    ``force``: its old MACs cannot be checked without the old key. Entries of registered
    records take their content from the records as they are now (the old chain covered only
    its copies); history entries of mutable records keep theirs. The re-keying is itself
    chained (``audit.rekey``). Needs the right to suspend the append-only triggers.
    """
    from app.db import append_only

    key = audit_key()
    head = session.execute(select(_HEAD.c.last_id, _HEAD.c.key_id).where(_HEAD.c.id == 1)).first()
    if head is None or head.last_id == 0:
        return RekeyResult(0, False, "the chain is empty: nothing to re-key")
    if head.key_id == key.key_id and not force:
        return RekeyResult(head.last_id, False, f"the chain is keyed already (key id {key.key_id})")
    if head.key_id is None:
        problem = _old_chain_problem(session, key)
        if problem is not None and not force:
            return RekeyResult(
                head.last_id,
                False,
                f"refused: the old chain does not verify ({problem}); re-key anyway with "
                "--force once the cause is known",
            )
        source = "plain SHA-256 chain" + (f" ({problem})" if problem else "")
    elif not force:
        return RekeyResult(
            head.last_id,
            False,
            f"refused: the chain is keyed by key id {head.key_id}, not this server's "
            f"{key.key_id}; re-key with --force to trust it as it stands",
        )
    else:
        source = f"key id {head.key_id}"
    audited = registered()
    newest = _newest_entries(session, [e for e, a in audited.items() if a.mutable])
    connection = session.connection()
    prev = GENESIS_HASH
    count = 0
    with append_only.suspended(connection, "audit_log"):
        for row in session.execute(select(_ENTRIES).order_by(_ENTRIES.c.id)).all():
            spec = audited.get(row.entity)
            content = row.content
            if spec is not None and (not spec.mutable or row.id in newest):
                record = _load_records(session, spec, [row.entity_id]).get(row.entity_id)
                if record is not None:
                    content = canonical_json(spec.canonical(record))
            content_hash = _sha256(content)
            mac = key.entry_mac(
                prev,
                row.id,
                iso(row.at),
                row.actor,
                row.action,
                row.entity,
                row.entity_id,
                content_hash,
            )
            connection.execute(
                update(_ENTRIES)
                .where(_ENTRIES.c.id == row.id)
                .values(content=content, content_hash=content_hash, prev_hash=prev, entry_hash=mac)
            )
            prev = mac
            count += 1
    connection.execute(
        update(_HEAD)
        .where(_HEAD.c.id == 1)
        .values(
            last_id=count,
            last_hash=prev,
            key_id=key.key_id,
            signature=key.head_signature(count, prev),
        )
    )
    append_audit(
        session,
        actor=actor,
        action="audit.rekey",
        entity="audit_log",
        entity_id=count,
        content={"entries": count, "from": source, "key_id": key.key_id, "forced": force},
    )
    return RekeyResult(
        count, True, f"re-keyed {count} entries ({source}) under key id {key.key_id}"
    )
