"""Password hashing (argon2id), random tokens and their stored hashes."""

from __future__ import annotations

import hashlib
import hmac
import secrets

from argon2 import PasswordHasher
from argon2.exceptions import InvalidHashError, VerificationError, VerifyMismatchError

__all__ = [
    "constant_time_equal",
    "hash_password",
    "hash_token",
    "new_token",
    "password_needs_rehash",
    "use_password_hasher",
    "verify_password",
]

#: The argon2id hasher in use: argon2-cffi's defaults (RFC 9106 low-memory profile) unless
#: :func:`use_password_hasher` replaced it (the test suite does, with cheap parameters).
_hasher = PasswordHasher()
# Verifying against this keeps an unknown user as slow as a wrong password.
_DUMMY_HASH = _hasher.hash("surveyless-dummy-password")


def use_password_hasher(hasher: PasswordHasher) -> None:
    """Hash and verify passwords with ``hasher`` from now on (process-wide).

    For tests, which need cheap parameters; production keeps the default. Hashes made with
    other parameters still verify (argon2 hashes carry their parameters) and are reported by
    :func:`password_needs_rehash`.
    """
    global _hasher, _DUMMY_HASH
    _hasher = hasher
    _DUMMY_HASH = hasher.hash("surveyless-dummy-password")


TOKEN_PREFIX = "svl_"


def hash_password(password: str) -> str:
    return _hasher.hash(password)


def verify_password(password_hash: str | None, password: str) -> bool:
    """True when ``password`` matches; always spends the argon2 time, even for no user."""
    try:
        return _hasher.verify(password_hash or _DUMMY_HASH, password) and password_hash is not None
    except (VerifyMismatchError, VerificationError, InvalidHashError):
        return False


def password_needs_rehash(password_hash: str) -> bool:
    return _hasher.check_needs_rehash(password_hash)


def new_token(prefix: str = TOKEN_PREFIX) -> str:
    """A fresh random token (256 bits)."""
    return prefix + secrets.token_urlsafe(32)


def hash_token(token: str) -> str:
    """SHA-256 of a high-entropy token: what is stored and looked up."""
    return hashlib.sha256(token.encode("utf-8")).hexdigest()


def constant_time_equal(a: str, b: str) -> bool:
    return hmac.compare_digest(a.encode("utf-8"), b.encode("utf-8"))
