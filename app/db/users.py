"""Repository functions for users, API tokens, web sessions and login throttling.

Every write appends to the audit chain in the same transaction, and the chain's content of
each record is defined here once (the canonicalisers registered at the end of the module):
users (mutable: role), API tokens (mutable: ``revoked_at``, ``last_used_at``), browser
sessions (logins and logouts) and failed logins (DESIGN.md §9).
"""

from __future__ import annotations

import hashlib
import secrets
import typing
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime, timedelta
from typing import Any, Protocol

from sqlalchemy import Table, and_, bindparam, func, or_, select, text, update
from sqlalchemy.orm import Session, contains_eager

from app.db.audit import append_record, register_audited
from app.db.base import utcnow
from app.db.lookups import Lookup
from app.db.models import ApiToken, LoginAttempt, Role, User, WebSession
from app.security import hash_token, new_token

__all__ = [
    "TOKEN_DEFAULT_DAYS",
    "USERNAME_PATTERN",
    "Identity",
    "Principal",
    "check_session",
    "check_session_async",
    "count_active_admins",
    "count_users",
    "create_session",
    "create_token",
    "get_token",
    "get_user_by_username",
    "global_login_wait_s",
    "insert_user",
    "known_login",
    "list_sessions",
    "list_tokens",
    "list_users",
    "lock_users",
    "login_wait_s",
    "record_login_attempt",
    "resolve_session",
    "resolve_token",
    "resolve_token_async",
    "revoke_session",
    "revoke_token",
    "set_active",
    "set_role",
    "touch_token",
]

USERNAME_PATTERN = r"^[A-Za-z0-9_.-]{1,64}$"
#: A token's lifetime when none is asked for (days). A token stored without an expiry (issued
#: before every token had one) expires this long after it was made: the token check applies it.
TOKEN_DEFAULT_DAYS = 90
MIN_PASSWORD_LENGTH = 8


def list_users(session: Session) -> list[User]:
    return list(session.execute(select(User).order_by(User.username)).scalars())


def list_tokens(session: Session, user_id: int) -> list[ApiToken]:
    """A user's tokens, newest first."""
    return list(
        session.execute(
            select(ApiToken).where(ApiToken.user_id == user_id).order_by(ApiToken.id.desc())
        ).scalars()
    )


def get_token(session: Session, token_id: int) -> ApiToken | None:
    return session.get(ApiToken, token_id)


def list_sessions(session: Session, user_id: int) -> list[WebSession]:
    """A user's browser sessions, newest first (with the user loaded)."""
    return list(
        session.execute(
            select(WebSession)
            .join(User, WebSession.user_id == User.id)
            .options(contains_eager(WebSession.user))
            .where(WebSession.user_id == user_id)
            .order_by(WebSession.id.desc())
        ).scalars()
    )


def get_session(session: Session, session_id: int) -> WebSession | None:
    return session.get(WebSession, session_id)


def count_active_admins(session: Session) -> int:
    return int(
        session.execute(
            select(func.count())
            .select_from(User)
            .where(User.role == Role.admin, User.is_active.is_(True))
        ).scalar_one()
    )


def count_users(session: Session) -> int:
    return int(session.execute(select(func.count()).select_from(User)).scalar_one())


def lock_users(session: Session) -> None:
    """Hold back every other writer of ``users`` until this write transaction ends (the first
    run: "no user yet" must still be true when the first one is inserted).

    On SQLite the ``BEGIN IMMEDIATE`` of :func:`~app.db.session.writing` already serialises
    writers; on PostgreSQL, whose ``READ COMMITTED`` lets two transactions both count zero
    users, the table lock (``SHARE ROW EXCLUSIVE`` conflicts with itself and with inserts,
    not with reads) makes the second wait, and its next count sees the first's commit.
    """
    if session.get_bind().dialect.name == "postgresql":
        session.execute(text("LOCK TABLE users IN SHARE ROW EXCLUSIVE MODE"))


def get_user_by_username(session: Session, username: str) -> User | None:
    return session.execute(select(User).where(User.username == username)).scalar_one_or_none()


def insert_user(
    session: Session,
    *,
    username: str,
    password_hash: str,
    role: Role,
    full_name: str = "",
    actor: str | None = None,
) -> User:
    """Insert a user row (with its audit entry). The service has checked the name and hashed
    the password (argon2 is slow: never inside a write transaction)."""
    user = User(username=username, full_name=full_name, password_hash=password_hash, role=role)
    session.add(user)
    session.flush()
    append_record(
        session, actor=actor or username, action="user.create", entity="users", record=user
    )
    return user


def set_role(session: Session, user: User, role: Role, *, actor: str) -> None:
    """Give ``user`` the role ``role`` (with its audit entry, the user's whole new state)."""
    user.role = role
    session.flush()
    append_record(session, actor=actor, action="user.role", entity="users", record=user)


def set_active(session: Session, user: User, active: bool, *, actor: str) -> None:
    """Activate or deactivate ``user`` (``user.activate`` / ``user.deactivate``, with the
    user's whole new state). Every token and session check joins the user's ``is_active``, so
    a deactivated user's tokens and sessions are refused from the next request on."""
    user.is_active = active
    session.flush()
    action = "user.activate" if active else "user.deactivate"
    append_record(session, actor=actor, action=action, entity="users", record=user)


def record_login_attempt(
    session: Session, *, username: str, address: str, succeeded: bool
) -> LoginAttempt:
    """Store a login attempt; a failed one is chained (``user.login_failed``), a successful
    one is chained as its browser session (``user.login``)."""
    attempt = LoginAttempt(username=username[:64], address=address[:64], succeeded=succeeded)
    session.add(attempt)
    session.flush()
    if not succeeded:
        append_record(
            session,
            actor=None,
            action="user.login_failed",
            entity="login_attempts",
            record=attempt,
        )
    return attempt


def login_wait_s(
    session: Session, *, username: str, address: str, max_failures: int, window_s: int
) -> int:
    """Seconds to wait before another try, or 0 when a login may be attempted now.

    Counts failures for this user and address since the last success within the window.
    """
    now = utcnow()
    since = now - timedelta(seconds=window_s)
    last_success = session.execute(
        select(func.max(LoginAttempt.at)).where(
            LoginAttempt.username == username[:64],
            LoginAttempt.address == address[:64],
            LoginAttempt.succeeded.is_(True),
            LoginAttempt.at >= since,
        )
    ).scalar_one_or_none()
    floor = max(since, _aware(last_success)) if last_success else since
    failures = (
        session.execute(
            select(LoginAttempt.at)
            .where(
                LoginAttempt.username == username[:64],
                LoginAttempt.address == address[:64],
                LoginAttempt.succeeded.is_(False),
                LoginAttempt.at > floor,
            )
            .order_by(LoginAttempt.at.desc())
            .limit(max_failures)
        )
        .scalars()
        .all()
    )
    return _wait(failures, max_failures=max_failures, window_s=window_s, now=now)


def global_login_wait_s(session: Session, *, max_failures: int, window_s: int) -> int:
    """Seconds until the global failure budget allows a login again, or 0 when it does.

    The budget is spent when ``max_failures`` failed logins, whatever the username and
    address, fall within the last ``window_s`` seconds; it frees up as the oldest of them
    leaves the window. Successes do not refill it (spraying many usernames would otherwise
    hide behind one account the attacker owns).
    """
    now = utcnow()
    failures = (
        session.execute(
            select(LoginAttempt.at)
            .where(
                LoginAttempt.succeeded.is_(False),
                LoginAttempt.at > now - timedelta(seconds=window_s),
            )
            .order_by(LoginAttempt.at.desc())
            .limit(max_failures)
        )
        .scalars()
        .all()
    )
    return _wait(failures, max_failures=max_failures, window_s=window_s, now=now)


def known_login(session: Session, *, username: str, address: str, within_s: int) -> bool:
    """Whether ``username`` logged in successfully from ``address`` in the last
    ``within_s`` seconds (such a pair passes the global failure budget's hold)."""
    since = utcnow() - timedelta(seconds=within_s)
    found = session.execute(
        select(LoginAttempt.id)
        .where(
            LoginAttempt.username == username[:64],
            LoginAttempt.address == address[:64],
            LoginAttempt.succeeded.is_(True),
            LoginAttempt.at >= since,
        )
        .limit(1)
    ).scalar_one_or_none()
    return found is not None


def _wait(
    newest_first: Sequence[datetime], *, max_failures: int, window_s: int, now: datetime
) -> int:
    """Seconds until the ``max_failures``-th newest failure leaves the window (0 if fewer)."""
    if len(newest_first) < max_failures:
        return 0
    oldest_counted = _aware(newest_first[max_failures - 1])
    wait = (oldest_counted + timedelta(seconds=window_s) - now).total_seconds()
    return max(1, int(wait) + 1)


def _aware(value: datetime) -> datetime:
    from datetime import UTC

    return value if value.tzinfo else value.replace(tzinfo=UTC)


@dataclass(frozen=True)
class IssuedToken:
    token: str
    record: ApiToken


def create_token(
    session: Session,
    *,
    user: Identity,
    label: str = "",
    expires_at: datetime | None = None,
    actor: str | None = None,
    read_only: bool = False,
) -> IssuedToken:
    """Issue an API bearer token; only its hash is stored. The plain token is returned once.

    A ``read_only`` token may only read (``GET``, ``HEAD``)."""
    token = new_token()
    record = ApiToken(
        user_id=user.id,
        label=label,
        token_hash=hash_token(token),
        prefix=token[:10],
        expires_at=expires_at,
        read_only=read_only,
    )
    session.add(record)
    session.flush()
    append_record(
        session,
        actor=actor or user.username,
        action="token.create",
        entity="api_tokens",
        record=record,
    )
    return IssuedToken(token=token, record=record)


class Identity(Protocol):
    """Anything that names a user: an ORM ``User`` or a :class:`Principal`."""

    @property
    def id(self) -> int: ...

    @property
    def username(self) -> str: ...


@dataclass(frozen=True)
class Principal:
    """Who is making a request, as plain values (no ORM state): what a bearer token or a
    browser session resolves to, and what templates and error pages show."""

    id: int
    username: str
    full_name: str
    role: Role
    created_at: datetime

    @classmethod
    def of(cls, user: User) -> Principal:
        return cls(
            id=user.id,
            username=user.username,
            full_name=user.full_name,
            role=user.role,
            created_at=user.created_at,
        )


_PRINCIPAL_COLUMNS = (User.id, User.username, User.full_name, User.role, User.created_at)


@dataclass(frozen=True)
class TokenBearer:
    """What a bearer token resolves to: its user, and the token's own id, flags and last use."""

    principal: Principal
    token_id: int
    read_only: bool
    last_used_at: datetime | None


#: The token check of every API request: one statement, compiled once, on the unique index of
#: ``token_hash``, joined to the user; plain rows, no ORM identity map.
_TOKEN_LOOKUP = (
    select(*_PRINCIPAL_COLUMNS, ApiToken.id, ApiToken.read_only, ApiToken.last_used_at)
    .join(ApiToken, ApiToken.user_id == User.id)
    .where(
        ApiToken.token_hash == bindparam("token_hash"),
        ApiToken.revoked_at.is_(None),
        or_(
            ApiToken.expires_at > bindparam("now"),
            and_(ApiToken.expires_at.is_(None), ApiToken.created_at > bindparam("made_since")),
        ),
        User.is_active.is_(True),
    )
)


def _token_params(token: str) -> dict[str, Any]:
    now = utcnow()
    return {
        "token_hash": hash_token(token),
        "now": now,
        "made_since": now - timedelta(days=TOKEN_DEFAULT_DAYS),
    }


#: Run at the driver's cost, outside any transaction (``app/db/lookups.py``).
_TOKEN_CHECK = Lookup(_TOKEN_LOOKUP)


def resolve_token(session: Session, token: str) -> TokenBearer | None:
    """The active user for a bearer token and the token's flags, or None (unknown, revoked,
    expired, inactive).

    Checked against the database on every request, so a revoked token is refused at once.
    A token stored without an expiry expires :data:`TOKEN_DEFAULT_DAYS` after it was made.
    """
    row = _TOKEN_CHECK.one_or_none(session, _token_params(token))
    return _bearer(row) if row is not None else None


def _bearer(row: tuple[Any, ...]) -> TokenBearer:
    *user, token_id, read_only, last_used_at = row
    return TokenBearer(Principal(*user), token_id, bool(read_only), last_used_at)


_TOKENS = typing.cast(Table, ApiToken.__table__)


def touch_token(session: Session, token_id: int, *, now: datetime, every_s: float) -> bool:
    """Record a use of the token at ``now`` unless one was recorded less than ``every_s``
    seconds ago (a compare-and-set: of two processes, one records it), with its audit entry
    (``token.use``). In the caller's write transaction; True when recorded."""
    since = now - timedelta(seconds=every_s)
    result = session.connection().execute(
        update(_TOKENS)
        .where(
            _TOKENS.c.id == token_id,
            or_(_TOKENS.c.last_used_at.is_(None), _TOKENS.c.last_used_at < since),
        )
        .values(last_used_at=now)
    )
    if getattr(result, "rowcount", 0) != 1:
        return False
    row = session.connection().execute(select(_TOKENS).where(_TOKENS.c.id == token_id)).one()
    user = (
        session.connection()
        .execute(select(User.username).where(User.id == row.user_id))
        .scalar_one()
    )
    append_record(session, actor=user, action="token.use", entity="api_tokens", record=row)
    return True


async def resolve_token_async(session: Session, token: str) -> TokenBearer | None:
    """:func:`resolve_token` for the event loop (``Lookup.one_or_none_async``)."""
    row = await _TOKEN_CHECK.one_or_none_async(session, _token_params(token))
    return _bearer(row) if row is not None else None


def revoke_token(session: Session, record: ApiToken, *, actor: str) -> None:
    if record.revoked_at is None:
        record.revoked_at = utcnow()
        session.flush()
        append_record(
            session, actor=actor, action="token.revoke", entity="api_tokens", record=record
        )


@dataclass(frozen=True)
class IssuedSession:
    cookie_value: str
    record: WebSession


def create_session(session: Session, *, user: User, lifetime_s: int) -> IssuedSession:
    """A new browser session with a fresh id (never reusing a pre-login id)."""
    cookie_value = secrets.token_urlsafe(32)
    record = WebSession(
        token_hash=hash_token(cookie_value),
        user_id=user.id,
        csrf_token=secrets.token_urlsafe(32),
        expires_at=utcnow() + timedelta(seconds=lifetime_s),
    )
    session.add(record)
    session.flush()
    append_record(
        session, actor=user.username, action="user.login", entity="web_sessions", record=record
    )
    return IssuedSession(cookie_value=cookie_value, record=record)


#: The session check of every page request: one statement, built once (so SQLAlchemy derives
#: its cache key once, not on every request), on the unique ``token_hash`` index, joined to the
#: user.
_SESSION_LOOKUP = (
    select(WebSession)
    .join(User, WebSession.user_id == User.id)
    .options(contains_eager(WebSession.user))
    .where(
        WebSession.token_hash == bindparam("token_hash"),
        WebSession.revoked_at.is_(None),
        WebSession.expires_at > bindparam("now"),
        User.is_active.is_(True),
    )
)


def resolve_session(session: Session, cookie_value: str) -> WebSession | None:
    """The live browser session for a cookie, with its user loaded, or None.

    One query on the unique ``token_hash`` index, joined to the user (no lazy load).
    """
    return session.execute(
        _SESSION_LOOKUP, {"token_hash": hash_token(cookie_value), "now": utcnow()}
    ).scalar_one_or_none()


#: The page session check, at the driver's cost (``app/db/lookups.py``): the same conditions as
#: :data:`_SESSION_LOOKUP`, the columns a page request uses (never the password hash).
_SESSION_CHECK = Lookup(
    select(
        WebSession.id,
        WebSession.csrf_token,
        WebSession.created_at,
        WebSession.expires_at,
        User.id,
        User.username,
        User.full_name,
        User.role,
        User.created_at,
    )
    .join(User, WebSession.user_id == User.id)
    .where(
        WebSession.token_hash == bindparam("token_hash"),
        WebSession.revoked_at.is_(None),
        WebSession.expires_at > bindparam("now"),
        User.is_active.is_(True),
    )
)


def check_session(session: Session, cookie_value: str) -> WebSession | None:
    """The live browser session for a cookie with its user, as copies that belong to no
    session (a page request reads them and changes nothing), or None.

    One lookup on the unique ``token_hash`` index at the driver's cost, every request, so a
    revoked session or a deactivated user is refused at once. Use :func:`resolve_session` for
    a session to change (logout, login).
    """
    row = _SESSION_CHECK.one_or_none(
        session, {"token_hash": hash_token(cookie_value), "now": utcnow()}
    )
    return _web_session(row) if row is not None else None


async def check_session_async(session: Session, cookie_value: str) -> WebSession | None:
    """:func:`check_session` for the event loop (``Lookup.one_or_none_async``)."""
    row = await _SESSION_CHECK.one_or_none_async(
        session, {"token_hash": hash_token(cookie_value), "now": utcnow()}
    )
    return _web_session(row) if row is not None else None


def _web_session(row: tuple[Any, ...]) -> WebSession:
    (sid, csrf, created, expires, uid, username, full_name, role, user_created) = row
    user = User(
        id=uid,
        username=username,
        full_name=full_name,
        role=role,
        is_active=True,
        created_at=user_created,
    )
    return WebSession(
        id=sid,
        user_id=uid,
        csrf_token=csrf,
        created_at=created,
        expires_at=expires,
        revoked_at=None,
        user=user,
    )


def revoke_session(
    session: Session,
    record: WebSession,
    *,
    action: str = "user.logout",
    actor: str | None = None,
) -> None:
    """End a browser session (``user.logout``; ``session.replace`` when a new login replaces
    it; ``session.revoke`` when an administrator ends it), with its audit entry. The actor is
    the session's user unless given."""
    record.revoked_at = utcnow()
    session.flush()
    append_record(
        session,
        actor=actor or record.user.username,
        action=action,
        entity="web_sessions",
        record=record,
    )


# --- what the chain holds of each record (DESIGN.md §9) ---------------------------------


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _user_content(row: Any) -> dict[str, Any]:
    return {
        "username": row.username,
        "full_name": row.full_name,
        "role": row.role,
        "is_active": bool(row.is_active),
        "created_at": row.created_at,
        "password_sha256": _sha(row.password_hash),
    }


def _token_content(row: Any) -> dict[str, Any]:
    return {
        "user_id": row.user_id,
        "label": row.label,
        "token_hash": row.token_hash,
        "prefix": row.prefix,
        "created_at": row.created_at,
        "expires_at": row.expires_at,
        "revoked_at": row.revoked_at,
        "last_used_at": row.last_used_at,
        "read_only": bool(row.read_only),
    }


def _session_content(row: Any) -> dict[str, Any]:
    return {
        "user_id": row.user_id,
        "token_hash": row.token_hash,
        "created_at": row.created_at,
        "expires_at": row.expires_at,
        "revoked_at": row.revoked_at,
    }


def _attempt_content(row: Any) -> dict[str, Any]:
    return {
        "username": row.username,
        "address": row.address,
        "at": row.at,
        "succeeded": bool(row.succeeded),
    }


register_audited("users", User, _user_content, mutable=True)
register_audited("api_tokens", ApiToken, _token_content, mutable=True)
#: Sessions from before sessions were chained have no entry: not every row is required.
register_audited("web_sessions", WebSession, _session_content, mutable=True, every_row=False)
#: Only failed attempts are chained (a success is its session's ``user.login``).
register_audited("login_attempts", LoginAttempt, _attempt_content, every_row=False)
