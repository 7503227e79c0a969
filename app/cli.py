"""The ``surveyless`` command line (API.md): serve, migrate, user add, token add, demo."""

from __future__ import annotations

import argparse
import getpass
import os
import re
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from sqlalchemy.orm import Session

__all__ = ["main"]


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

    upgrade(get_settings().database_url)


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
    uvicorn.run("app.asgi:app", host=args.host, port=args.port, workers=args.workers)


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


def cmd_token_add(args: argparse.Namespace) -> None:
    from app.services.accounts import issue_token_for
    from app.services.errors import DomainError

    _migrate()
    with _session() as session:
        try:
            print(issue_token_for(session, args.name, label=args.label, actor="cli"))
        except DomainError as exc:
            raise CliError(exc.message) from exc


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

    token = sub.add_parser("token", help="manage API tokens")
    token_sub = token.add_subparsers(dest="token_command", required=True)
    token_add = token_sub.add_parser("add", help="create an API token and print it alone")
    token_add.add_argument("name", help="the user the token acts as")
    token_add.add_argument("--label", default="")
    token_add.set_defaults(func=cmd_token_add)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        args.func(args)
    except CliError as exc:
        print(f"surveyless: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
