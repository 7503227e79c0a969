"""The ``surveyless`` command line (API.md): serve, migrate, user add/role/list/deactivate/
activate/tokens/sessions/revoke-token/revoke-sessions, token add, demo,
audit verify/checkpoint/rekey."""

from __future__ import annotations

import argparse
import getpass
import json
import os
import re
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from sqlalchemy.orm import Session

    from app.config import Settings

__all__ = ["main", "uvicorn_options"]


class CliError(Exception):
    pass


def _session() -> Session:
    from app.config import get_settings
    from app.db.session import make_engine, make_session_factory

    engine = make_engine(get_settings().database_url)
    return make_session_factory(engine)()


def _migrate() -> None:
    from app.config import get_settings
    from app.db.migrate import upgrade
    from app.services import audit

    upgrade(get_settings().database_url)
    with _session() as session:
        from app.db import append_only

        repaired = append_only.ensure(session.connection())
        session.commit()
        if repaired:  # the owner dropped or disabled them: the audit chain still verifies
            print(
                "append-only triggers were missing and are made again on: " + ", ".join(repaired),
                file=sys.stderr,
            )
        result = audit.rekey_if_unkeyed(session, actor="cli")
    if result is not None:  # a chain written before keying (migration 0007)
        print(f"audit chain: {result.message}", file=sys.stderr)


def cmd_migrate(_args: argparse.Namespace) -> None:
    _migrate()
    print("database is at the newest migration")


def _seed_demo() -> None:
    from app.config import get_settings
    from app.demo import seed_demo

    if get_settings().environment == "production":
        raise CliError("demo data is not allowed in production mode (SURVEYLESS_ENVIRONMENT)")
    with _session() as session:
        logins = seed_demo(session)
    print("Demo data ready. Demo logins (development only):")
    for login in logins:
        print(f"  {login.role.value:<11} {login.username:<11} password: {login.password}")


def cmd_demo(_args: argparse.Namespace) -> None:
    _migrate()
    _seed_demo()


def cmd_serve(args: argparse.Namespace) -> None:
    import uvicorn

    from app.config import get_settings, resolve_secret_key

    resolve_secret_key(get_settings())  # fail early on a bad production key
    _migrate()
    if args.demo:
        _seed_demo()
    print(f"Surveyless at http://{args.host}:{args.port}/")
    options = uvicorn_options(get_settings(), host=args.host, port=args.port, workers=args.workers)
    uvicorn.run("app.asgi:app", **options)


def uvicorn_options(settings: Settings, *, host: str, port: int, workers: int) -> dict[str, Any]:
    """The options ``serve`` hands to uvicorn.

    uvicorn by default believes ``X-Forwarded-For`` and ``X-Forwarded-Proto`` from 127.0.0.1,
    so anyone on the machine (or a proxy that passes the header on) could claim any address and
    step around the per-address login throttle. Here the headers are read only when
    ``SURVEYLESS_FORWARDED_ALLOW_IPS`` names the proxies allowed to set them.
    """
    options: dict[str, Any] = {
        "host": host,
        "port": port,
        "workers": workers,
        "proxy_headers": False,
    }
    if settings.forwarded_allow_ips:
        options["proxy_headers"] = True
        options["forwarded_allow_ips"] = settings.forwarded_allow_ips
    return options


def _password() -> str:
    password = os.environ.get("SURVEYLESS_PASSWORD")
    if password is not None:
        return password
    if not sys.stdin.isatty():
        raise CliError("set SURVEYLESS_PASSWORD or run in a terminal to be prompted")
    first = getpass.getpass("Password: ")
    if first != getpass.getpass("Repeat password: "):
        raise CliError("the two passwords differ")
    return first


def cmd_user_add(args: argparse.Namespace) -> None:
    from app.db.models import Role
    from app.services.accounts import USERNAME_PATTERN, add_user
    from app.services.errors import DomainError

    if not re.fullmatch(USERNAME_PATTERN, args.name):
        raise CliError("NAME must be 1 to 64 letters, digits, dots, dashes or underscores")
    password = _password()
    _migrate()
    with _session() as session:
        try:
            user = add_user(
                session, username=args.name, password=password, role=Role(args.role), actor="cli"
            )
        except DomainError as exc:
            raise CliError(exc.message) from exc
        print(f"created {user.role.value} {user.username!r}")


def cmd_user_role(args: argparse.Namespace) -> None:
    from app.db.models import Role
    from app.services.accounts import change_role
    from app.services.errors import DomainError

    _migrate()
    with _session() as session:
        try:
            user = change_role(session, args.name, Role(args.role), actor="cli")
        except DomainError as exc:
            raise CliError(exc.message) from exc
        print(f"{user.username!r} is {user.role.value}")


def _user_command(action: str, args: argparse.Namespace) -> None:
    """The administrator's user commands (every change audited, the actor ``cli``)."""
    from app.services import accounts
    from app.services.errors import DomainError

    _migrate()
    with _session() as session:
        try:
            if action == "list":
                for u in accounts.list_users(session):
                    state = "active" if u.is_active else "deactivated"
                    print(f"{u.username:<20} {u.role.value:<11} {state}")
            elif action in ("activate", "deactivate"):
                user = accounts.set_active(session, args.name, action == "activate", actor="cli")
                print(f"{user.username!r} is {'active' if user.is_active else 'deactivated'}")
            elif action == "tokens":
                for t in reversed(accounts.list_user_tokens(session, args.name)):
                    state = "revoked" if t.revoked_at else "live"
                    expires = t.expires_at.strftime("%Y-%m-%d") if t.expires_at else "never"
                    access = "read-only" if t.read_only else "read-write"
                    print(
                        f"{t.id:<6} {t.prefix}…  {access:<10} expires {expires}  {state}  {t.label}"
                    )
            elif action == "sessions":
                for r in reversed(accounts.list_user_sessions(session, args.name)):
                    state = (
                        "ended"
                        if r.revoked_at
                        else "live until " + r.expires_at.strftime("%Y-%m-%d %H:%M UTC")
                    )
                    print(f"{r.id:<6} started {r.created_at:%Y-%m-%d %H:%M} UTC  {state}")
            elif action == "revoke-token":
                record = accounts.revoke_user_token(session, args.name, args.token_id, actor="cli")
                print(f"token {record.id} of {args.name!r} revoked")
            elif action == "revoke-sessions":
                count = accounts.revoke_user_sessions(session, args.name, actor="cli")
                print(f"{count} session(s) of {args.name!r} ended")
        except DomainError as exc:
            raise CliError(exc.message) from exc


def cmd_token_add(args: argparse.Namespace) -> None:
    from app.services.accounts import issue_token_for
    from app.services.errors import DomainError

    _migrate()
    with _session() as session:
        try:
            print(
                issue_token_for(
                    session,
                    args.name,
                    label=args.label,
                    actor="cli",
                    read_only=args.read_only,
                    expires_in_days=args.expires_in_days,
                )
            )
        except DomainError as exc:
            raise CliError(exc.message) from exc


class AuditFailed(Exception):
    """The chain did not verify: exit status 1."""


def cmd_audit_checkpoint(_args: argparse.Namespace) -> None:
    from app.services import audit
    from app.services.errors import DomainError

    _migrate()
    with _session() as session:
        try:
            issued = audit.checkpoint(session)
        except DomainError as exc:
            raise AuditFailed(exc.message) from exc
        print(json.dumps(issued.as_dict(), indent=2))


def _read_checkpoint(path: str) -> object:
    from pydantic import ValidationError

    from app.api.routes.audit import CheckpointIn
    from app.db.audit import Checkpoint

    try:
        if path == "-":
            text = sys.stdin.read()
        else:
            with open(path, encoding="utf-8") as handle:
                text = handle.read()
    except OSError as exc:
        raise CliError(f"--checkpoint: cannot read {path}: {exc.strerror}") from exc
    try:
        cp = CheckpointIn.model_validate_json(text)
    except ValidationError as exc:
        first = exc.errors()[0]
        field = ".".join(str(p) for p in first["loc"]) or "(the whole file)"
        raise CliError(f"--checkpoint: not a checkpoint: {field}: {first['msg']}") from None
    return Checkpoint(**cp.model_dump())


def cmd_audit_verify(args: argparse.Namespace) -> None:
    from app.db.audit import Checkpoint
    from app.services import audit

    cp = _read_checkpoint(args.checkpoint) if args.checkpoint else None
    _migrate()
    with _session() as session:
        if isinstance(cp, Checkpoint):
            result = audit.verify_against(session, cp)
        else:
            result = audit.verify(session)
    print(
        json.dumps(
            {
                "ok": result.ok,
                "entries": result.entries,
                "first_bad_entry": result.first_bad_entry,
                "reason": result.reason,
            },
            indent=2,
        )
    )
    if not result.ok:
        raise AuditFailed()


def cmd_audit_rekey(args: argparse.Namespace) -> None:
    from app.config import get_settings
    from app.db.migrate import upgrade
    from app.services import audit

    upgrade(get_settings().database_url)
    with _session() as session:
        result = audit.rekey(session, actor="cli", force=args.force)
    print(result.message)
    if not result.rekeyed and result.message.startswith("refused"):
        raise AuditFailed()


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="surveyless",
        description="Tilt table alignment without a surveyed site (M. E. Bott, 1971).",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    serve = sub.add_parser("serve", help="apply migrations, then serve the app")
    serve.add_argument("--host", default="127.0.0.1")
    serve.add_argument("--port", type=int, default=8000)
    serve.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    serve.add_argument("--demo", action="store_true", help="seed demo data (development only)")
    serve.set_defaults(func=cmd_serve)

    migrate = sub.add_parser("migrate", help="apply migrations (alembic upgrade head)")
    migrate.set_defaults(func=cmd_migrate)

    demo = sub.add_parser("demo", help="apply migrations and seed the demo data")
    demo.set_defaults(func=cmd_demo)

    user = sub.add_parser("user", help="manage users")
    user_sub = user.add_subparsers(dest="user_command", required=True)
    user_add = user_sub.add_parser(
        "add", help="create a user; password from SURVEYLESS_PASSWORD or a prompt"
    )
    user_add.add_argument("name")
    user_add.add_argument("--role", required=True, choices=["technician", "supervisor", "admin"])
    user_add.set_defaults(func=cmd_user_add)
    user_role = user_sub.add_parser("role", help="change a user's role (audited)")
    user_role.add_argument("name")
    user_role.add_argument("role", choices=["technician", "supervisor", "admin"])
    user_role.set_defaults(func=cmd_user_role)
    simple = {
        "list": "list users: name, role, active or deactivated",
        "tokens": "list a user's API tokens (id, prefix, access, expiry, state)",
        "sessions": "list a user's browser sessions",
        "deactivate": "deactivate a user: their tokens and sessions stop at once (audited)",
        "activate": "activate a deactivated user again (audited; revoked tokens stay revoked)",
        "revoke-sessions": "end every live browser session of a user (audited)",
    }
    for action, text in simple.items():
        command = user_sub.add_parser(action, help=text)
        if action != "list":
            command.add_argument("name")
        command.set_defaults(func=lambda a, action=action: _user_command(action, a))
    revoke = user_sub.add_parser("revoke-token", help="revoke one of a user's tokens (audited)")
    revoke.add_argument("name")
    revoke.add_argument("token_id", type=int, help="the token's id (see 'user tokens NAME')")
    revoke.set_defaults(func=lambda a: _user_command("revoke-token", a))

    token = sub.add_parser("token", help="manage API tokens")
    token_sub = token.add_subparsers(dest="token_command", required=True)
    token_add = token_sub.add_parser("add", help="create an API token and print it alone")
    token_add.add_argument("name", help="the user the token acts as")
    token_add.add_argument("--label", default="")
    token_add.add_argument(
        "--read-only", action="store_true", help="the token may only GET and HEAD"
    )
    token_add.add_argument(
        "--expires-in-days",
        type=int,
        default=None,
        metavar="DAYS",
        help="lifetime in days (default 90, at most 365)",
    )
    token_add.set_defaults(func=cmd_token_add)

    audit = sub.add_parser("audit", help="the keyed audit chain")
    audit_sub = audit.add_subparsers(dest="audit_command", required=True)
    audit_verify = audit_sub.add_parser(
        "verify", help="recompute the chain from the records; exit status 1 when not ok"
    )
    audit_verify.add_argument(
        "--checkpoint",
        metavar="FILE",
        help="also check the chain reaches this checkpoint (- for stdin)",
    )
    audit_verify.set_defaults(func=cmd_audit_verify)
    audit_checkpoint = audit_sub.add_parser(
        "checkpoint", help="print a signed checkpoint of the chain's head (keep it elsewhere)"
    )
    audit_checkpoint.set_defaults(func=cmd_audit_checkpoint)
    audit_rekey = audit_sub.add_parser(
        "rekey", help="chain an old (plain SHA-256) chain under the secret key, after checking it"
    )
    audit_rekey.add_argument(
        "--force",
        action="store_true",
        help="re-key even if the old chain does not verify or is keyed by another key",
    )
    audit_rekey.set_defaults(func=cmd_audit_rekey)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        args.func(args)
    except CliError as exc:
        print(f"surveyless: error: {exc}", file=sys.stderr)
        return 2
    except AuditFailed as exc:
        if str(exc):
            print(f"surveyless: {exc}", file=sys.stderr)
        return 1
    except Exception as exc:
        from app.db.session import is_database_unreachable

        if not is_database_unreachable(exc):
            raise
        print(f"surveyless: error: {_unreachable_text(exc)}", file=sys.stderr)
        return 2
    return 0


def _unreachable_text(exc: BaseException) -> str:
    """One line for a database that cannot be reached: where, and the driver's reason."""
    from sqlalchemy.engine import make_url

    from app.config import get_settings

    url = make_url(get_settings().database_url).render_as_string(hide_password=True)
    cause = getattr(exc, "orig", None) or exc
    reason = " ".join(str(cause).split())[:200]
    return f"cannot reach the database at {url} ({reason}); is it running and the URL right?"


if __name__ == "__main__":
    raise SystemExit(main())
