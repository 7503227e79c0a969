"""Account use cases: first run, log in and out, users, API tokens.

Used by the login and account pages, the ``/api/v1/me`` routes and the CLI. Every write is one
short ``writing`` transaction with its audit entry; checking a password (argon2, deliberately
slow) happens before the write lock is taken.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass
from datetime import UTC, datetime, timedelta

from sqlalchemy.exc import DBAPIError, OperationalError
from sqlalchemy.orm import Session

from app.db import users as store
from app.db.base import utcnow
from app.db.models import ApiToken, Role, User, WebSession
from app.db.session import end_read, is_database_busy, storage_fault, writing
from app.db.users import Identity, TokenBearer
from app.schemas.base import CONTROL_CHARACTERS
from app.security import hash_password, verify_password
from app.services.errors import Conflict, Invalid, NotFound, Throttled, Unauthenticated

__all__ = [
    "MIN_PASSWORD_LENGTH",
    "TOKEN_DEFAULT_DAYS",
    "TOKEN_MAX_DAYS",
    "TOKEN_USE_EVERY_S",
    "USERNAME_PATTERN",
    "add_user",
    "authenticate_token_async",
    "change_role",
    "change_user",
    "get_user",
    "issue_token",
    "issue_token_for",
    "list_tokens",
    "list_user_sessions",
    "list_user_tokens",
    "list_users",
    "log_in",
    "log_out",
    "record_token_use",
    "revoke_own_token",
    "revoke_user_session",
    "revoke_user_sessions",
    "revoke_user_token",
    "set_active",
    "setup_first_admin",
    "token_use_due",
    "user_count",
]

USERNAME_PATTERN = store.USERNAME_PATTERN
MIN_PASSWORD_LENGTH = store.MIN_PASSWORD_LENGTH


def user_count(session: Session) -> int:
    count = store.count_users(session)
    end_read(session)
    return count


def _check_new_user(username: str, password: str) -> None:
    if not re.fullmatch(USERNAME_PATTERN, username):
        raise Invalid(
            "username: 1 to 64 letters, digits, dots, dashes or underscores", field="username"
        )
    if len(password) < MIN_PASSWORD_LENGTH:
        raise Invalid(f"password: at least {MIN_PASSWORD_LENGTH} characters", field="password")


def add_user(
    session: Session,
    *,
    username: str,
    password: str,
    role: Role,
    full_name: str = "",
    actor: str | None = None,
) -> User:
    """Create a user (the CLI, the demo).

    Raises
    ------
    Invalid
        Bad username or too short a password.
    Conflict
        The username is taken.
    """
    _check_new_user(username, password)
    password_hash = hash_password(password)  # argon2: slow, so before the write lock
    with writing(session):
        if store.get_user_by_username(session, username) is not None:
            raise Conflict(f"username: user {username!r} already exists")
        return store.insert_user(
            session,
            username=username,
            password_hash=password_hash,
            role=role,
            full_name=full_name,
            actor=actor,
        )


def setup_first_admin(session: Session, *, username: str, full_name: str, password: str) -> User:
    """Create the first admin of an empty database (the first-run page).

    Of simultaneous first runs exactly one wins: the users table is locked for the write
    (:func:`app.db.users.lock_users`) before the count, so every other one sees the winner.

    Raises
    ------
    Conflict
        Users exist already: the first run is over.
    """
    _check_new_user(username, password)
    password_hash = hash_password(password)  # argon2: slow, so before the write lock
    with writing(session):
        store.lock_users(session)
        if store.count_users(session) > 0:
            raise Conflict("the first administrator exists already; log in instead")
        return store.insert_user(
            session,
            username=username,
            password_hash=password_hash,
            role=Role.admin,
            full_name=full_name,
        )


@dataclass(frozen=True)
class LoggedIn:
    user: User
    cookie_value: str


def log_in(
    session: Session,
    *,
    username: str,
    password: str,
    address: str,
    max_failures: int,
    window_s: int,
    lifetime_s: int,
    old_cookie: str | None = None,
    global_max_failures: int | None = None,
    global_window_s: int = 600,
    known_s: int = 30 * 86400,
) -> LoggedIn:
    """Check a login and start a browser session with a fresh id.

    Two holds are checked before the password, and a held-back attempt is refused whatever
    the password (were the right one let through, the answer would tell a guesser when a
    guess was right, and the hold would protect nothing) and not recorded (so waiting
    attempts do not prolong the hold):

    - per user and address: ``max_failures`` failures for this username from this address
      within ``window_s`` (since its last success);
    - the global failure budget (when ``global_max_failures`` is given): that many failures
      across all usernames and addresses within ``global_window_s``. A user who logged in
      from this address within ``known_s`` passes it, so spraying (or keeping the budget
      spent on purpose) can hold back only users at addresses they have not used lately,
      and only until the oldest counted failure is ``global_window_s`` old.

    Raises
    ------
    Throttled
        A hold applies; the message says which, why and until when.
    Unauthenticated
        Wrong username or password (the failure is recorded).

    A username no account can have (control characters such as NUL, or too long for the
    column) is never looked up: the attempt is a failure recorded under a stand-in,
    ``invalid:<its SHA-256 prefix>``, so it is throttled like any other and cannot reach the
    database as text it refuses.
    """
    valid = re.fullmatch(USERNAME_PATTERN, username) is not None
    key = username if valid else "invalid:" + hashlib.sha256(username.encode()).hexdigest()[:16]
    shown = key if valid else "this username"
    wait = store.login_wait_s(
        session, username=key, address=address, max_failures=max_failures, window_s=window_s
    )
    if wait:
        end_read(session)
        raise Throttled(
            f"Too many failed logins for user {shown!r} from this address "
            f"({max_failures} within {_duration(window_s)}). "
            f"Try again in {_when(wait)}.",
            wait_s=wait,
        )
    if global_max_failures is not None:
        wait = store.global_login_wait_s(
            session, max_failures=global_max_failures, window_s=global_window_s
        )
        if wait and not store.known_login(session, username=key, address=address, within_s=known_s):
            end_read(session)
            raise Throttled(
                "Too many failed logins on this server "
                f"({global_max_failures} within {_duration(global_window_s)}, across all "
                "users): someone may be guessing passwords. Until it calms down, only users "
                f"logging in from an address they used in the last {_duration(known_s)} "
                f"are let in. Try again in {_when(wait)}.",
                wait_s=wait,
            )
    candidate = store.get_user_by_username(session, username) if valid else None
    end_read(session)  # argon2 is slow: no transaction is open while it runs
    ok = verify_password(candidate.password_hash if candidate else None, password)
    user = candidate if ok and candidate is not None and candidate.is_active else None
    with writing(session):
        store.record_login_attempt(
            session, username=key, address=address, succeeded=user is not None
        )
        if user is None:
            issued = None
        else:
            if old_cookie:
                old = store.resolve_session(session, old_cookie)
                if old is not None:
                    store.revoke_session(session, old, action="session.replace")
            issued = store.create_session(session, user=user, lifetime_s=lifetime_s)
    if user is None or issued is None:
        raise Unauthenticated("Wrong username or password.")
    return LoggedIn(user=user, cookie_value=issued.cookie_value)


def _duration(seconds: int) -> str:
    """``4 min 10 s``, ``15 min``, ``30 days``: a length of time in plain words."""
    if seconds >= 86400 and seconds % 86400 == 0:
        days = seconds // 86400
        return f"{days} day" if days == 1 else f"{days} days"
    hours, rest = divmod(seconds, 3600)
    minutes, secs = divmod(rest, 60)
    parts = [f"{hours} h"] if hours else []
    parts += [f"{minutes} min"] if minutes else []
    parts += [f"{secs} s"] if secs or not parts else []
    return " ".join(parts)


def _when(wait_s: int) -> str:
    """``4 min 10 s (at 13:45 UTC)``: how long, and the clock time it ends."""
    until = utcnow() + timedelta(seconds=wait_s)
    return f"{_duration(wait_s)} (at {until:%H:%M:%S} UTC)"


def log_out(session: Session, cookie: str | None) -> None:
    """End the browser session of ``cookie`` (nothing to do for an unknown one)."""
    if not cookie:
        return
    with writing(session):
        record = store.resolve_session(session, cookie)
        if record is not None:
            store.revoke_session(session, record)


def list_tokens(session: Session, user: Identity) -> list[ApiToken]:
    """The user's tokens, newest first."""
    rows = store.list_tokens(session, user.id)
    end_read(session)
    return rows


#: A token's lifetime when the request names none (days); a token stored without an expiry
#: (from before every token had one) expires this long after it was made.
TOKEN_DEFAULT_DAYS = store.TOKEN_DEFAULT_DAYS
#: The longest lifetime a request may ask for (days): every token expires.
TOKEN_MAX_DAYS = 365


def issue_token(
    session: Session,
    user: Identity,
    *,
    label: str = "",
    expires_in_days: int | None = None,
    actor: str | None = None,
    read_only: bool = False,
) -> store.IssuedToken:
    """Issue an API token; the plain token is in the result, once. A ``read_only`` token
    may only read (every other request is a 403).

    Every token expires: after ``expires_in_days`` (1 to :data:`TOKEN_MAX_DAYS`), by default
    :data:`TOKEN_DEFAULT_DAYS`. Tokens are issued from a signed-in browser session (the
    account page) or the CLI, never by another token (``POST /api/v1/me/tokens`` is a 403).
    """
    if expires_in_days is None:
        expires_in_days = TOKEN_DEFAULT_DAYS
    if not 1 <= expires_in_days <= TOKEN_MAX_DAYS:
        raise Invalid(
            f"expires_in_days: a whole number of days from 1 to {TOKEN_MAX_DAYS}",
            field="expires_in_days",
        )
    if len(label) > 200 or CONTROL_CHARACTERS.search(label):
        raise Invalid(
            "label: at most 200 characters, with no control characters (such as NUL, tab or "
            "newline)",
            field="label",
        )
    expires = utcnow() + timedelta(days=expires_in_days)
    with writing(session):
        return store.create_token(
            session,
            user=user,
            label=label,
            expires_at=expires,
            actor=actor,
            read_only=read_only,
        )


def issue_token_for(
    session: Session,
    username: str,
    *,
    label: str,
    actor: str,
    read_only: bool = False,
    expires_in_days: int | None = None,
) -> str:
    """Issue a token for the user named ``username`` (the CLI); return the plain token."""
    user = store.get_user_by_username(session, username)
    if user is None:
        end_read(session)
        raise NotFound(f"no user named {username!r} (create one with 'surveyless user add')")
    if not user.is_active:
        end_read(session)
        raise Conflict(f"user {username!r} is deactivated: activate it first")
    return issue_token(
        session,
        user,
        label=label,
        actor=actor,
        read_only=read_only,
        expires_in_days=expires_in_days,
    ).token


#: A token's use is recorded (``last_used_at`` and a ``token.use`` audit entry) at most this
#: often: a request in between changes nothing and takes no write lock.
TOKEN_USE_EVERY_S = 600.0


async def authenticate_token_async(session: Session, token: str) -> TokenBearer | None:
    """The bearer of an API token, or None (unknown, revoked, expired, inactive user): one
    driver-level indexed lookup, no transaction, no write, awaited on the event loop without
    blocking it (``app/db/lookups.py``: ``Lookup.one_or_none_async``)."""
    bearer = await store.resolve_token_async(session, token)
    end_read(session)
    return bearer


def token_use_due(bearer: TokenBearer) -> bool:
    """Whether the token's recorded use is older than :data:`TOKEN_USE_EVERY_S`."""
    last = bearer.last_used_at
    return last is None or (utcnow() - last).total_seconds() >= TOKEN_USE_EVERY_S


def record_token_use(session: Session, bearer: TokenBearer) -> None:
    """Record the token's use now (``last_used_at`` and a ``token.use`` audit entry) in one
    short write, unless another request recorded one within :data:`TOKEN_USE_EVERY_S`.

    At most once per ten minutes per token, so an ordinary read almost never writes. A
    database too busy for the write, read-only or full does not fail the request (a read goes on
    while the disk cannot take writes): a later one records the use.
    """
    try:
        with writing(session):
            store.touch_token(session, bearer.token_id, now=utcnow(), every_s=TOKEN_USE_EVERY_S)
    except (OperationalError, DBAPIError) as exc:
        if not (is_database_busy(exc) or storage_fault(exc)):
            raise


def _user_named(session: Session, username: str) -> User:
    user = store.get_user_by_username(session, username)
    if user is None:
        raise NotFound(f"no user named {username!r}")
    return user


def _keep_an_admin(session: Session, user: User, what: str) -> None:
    """Refuse to leave the facility without an active administrator."""
    if user.role == Role.admin and user.is_active and store.count_active_admins(session) <= 1:
        raise Conflict(
            f"{user.username!r} is the only active administrator: {what} would leave nobody "
            "to manage users; make another administrator first"
        )


def change_role(session: Session, username: str, role: Role, *, actor: str) -> User:
    """Give the user ``username`` the role ``role`` (audited as ``user.role``); it applies to
    the user's next request (every token and session check reads the role).

    Raises
    ------
    NotFound
        No such user.
    Conflict
        The user is the only active administrator and would lose the role.
    """
    with writing(session):
        user = _user_named(session, username)
        _change_role(session, user, role, actor)
    return user


def _change_role(session: Session, user: User, role: Role, actor: str) -> None:
    if user.role != role:
        if role != Role.admin:
            _keep_an_admin(session, user, "taking the admin role away")
        store.set_role(session, user, role, actor=actor)


def change_user(
    session: Session,
    username: str,
    *,
    role: Role | None = None,
    active: bool | None = None,
    actor: str,
) -> User:
    """Change the user's role and/or active flag in one transaction (``PATCH /users/{name}``):
    both or neither; each change audited as :func:`change_role` and :func:`set_active` audit it.

    Raises
    ------
    NotFound
        No such user.
    Conflict
        The change would leave no active administrator.
    """
    with writing(session):
        user = _user_named(session, username)
        if role is not None:
            _change_role(session, user, role, actor)
        if active is not None:
            _set_active(session, user, active, actor)
    return user


def get_user(session: Session, username: str) -> User:
    """The user named ``username``.

    Raises
    ------
    NotFound
        No such user.
    """
    user = store.get_user_by_username(session, username)
    end_read(session)
    if user is None:
        raise NotFound(f"no user named {username!r}")
    return user


def set_active(session: Session, username: str, active: bool, *, actor: str) -> User:
    """Activate or deactivate the user ``username`` (audited: ``user.activate`` /
    ``user.deactivate``).

    Deactivation stops the user at once: every token and session check joins the user's
    active flag, and the user's live tokens and sessions are revoked besides (each audited),
    so activating the user again brings none of them back.

    Raises
    ------
    NotFound
        No such user.
    Conflict
        The user is the only active administrator.
    """
    with writing(session):
        user = _user_named(session, username)
        _set_active(session, user, active, actor)
    return user


def _set_active(session: Session, user: User, active: bool, actor: str) -> None:
    if user.is_active == active:
        return
    if not active:
        _keep_an_admin(session, user, "deactivating them")
    store.set_active(session, user, active, actor=actor)
    if not active:
        for token in store.list_tokens(session, user.id):
            store.revoke_token(session, token, actor=actor)
        now = utcnow()
        for record in store.list_sessions(session, user.id):
            if record.revoked_at is None and _aware(record.expires_at) > now:
                store.revoke_session(session, record, action="session.revoke", actor=actor)


def list_user_tokens(session: Session, username: str) -> list[ApiToken]:
    """The tokens of the user ``username``, newest first (an administrator's view).

    Raises
    ------
    NotFound
        No such user.
    """
    try:
        return store.list_tokens(session, _user_named(session, username).id)
    finally:
        end_read(session)


def list_user_sessions(session: Session, username: str) -> list[WebSession]:
    """The browser sessions of the user ``username``, newest first.

    Raises
    ------
    NotFound
        No such user.
    """
    try:
        return store.list_sessions(session, _user_named(session, username).id)
    finally:
        end_read(session)


def revoke_user_token(session: Session, username: str, token_id: int, *, actor: str) -> ApiToken:
    """Revoke a token of the user ``username`` at once (``token.revoke``, by ``actor``).

    Raises
    ------
    NotFound
        No such user, or the user has no token with that id.
    """
    with writing(session):
        user = _user_named(session, username)
        record = store.get_token(session, token_id)
        if record is None or record.user_id != user.id:
            raise NotFound(f"{username!r} has no token with id {token_id}")
        store.revoke_token(session, record, actor=actor)
    return record


def revoke_user_session(
    session: Session, username: str, session_id: int, *, actor: str
) -> WebSession:
    """End a browser session of the user ``username`` at once (``session.revoke``).

    Raises
    ------
    NotFound
        No such user, or the user has no session with that id.
    """
    with writing(session):
        user = _user_named(session, username)
        record = store.get_session(session, session_id)
        if record is None or record.user_id != user.id:
            raise NotFound(f"{username!r} has no session with id {session_id}")
        if record.revoked_at is None:
            store.revoke_session(session, record, action="session.revoke", actor=actor)
    return record


def revoke_user_sessions(session: Session, username: str, *, actor: str) -> int:
    """End every live browser session of the user ``username``; return how many.

    Raises
    ------
    NotFound
        No such user.
    """
    now = utcnow()
    count = 0
    with writing(session):
        user = _user_named(session, username)
        for record in store.list_sessions(session, user.id):
            if record.revoked_at is None and _aware(record.expires_at) > now:
                store.revoke_session(session, record, action="session.revoke", actor=actor)
                count += 1
    return count


def _aware(value: datetime) -> datetime:
    return value if value.tzinfo else value.replace(tzinfo=UTC)


def revoke_own_token(session: Session, user: Identity, token_id: int) -> ApiToken:
    """Revoke one of ``user``'s tokens at once.

    Raises
    ------
    NotFound
        ``user`` has no token with that id.
    """
    with writing(session):
        record = store.get_token(session, token_id)
        if record is None or record.user_id != user.id:
            raise NotFound(f"you have no token with id {token_id}")
        store.revoke_token(session, record, actor=user.username)
    return record


def list_users(session: Session) -> list[User]:
    rows = store.list_users(session)
    end_read(session)
    return rows
