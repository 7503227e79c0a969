"""Shared fixtures and the suite's settings.

Storage tests run on SQLite and, when ``SURVEYLESS_TEST_POSTGRES_URL`` is set, on PostgreSQL
too (in CI it must be set: a missing URL fails instead of skipping). A test is a storage test
when it reaches the database fixtures (``database_url``, ``engine``, ``db`` and everything built
on them: ``app``, ``client``, the users) — except the modules in :data:`SQLITE_ONLY_MODULES`,
which test computations and use the database only to log in; they run on SQLite alone. Each
test runs inside its own transaction, rolled back at the end
(``join_transaction_mode="create_savepoint"``).

``make test`` runs the suite in parallel with pytest-xdist (``-n auto --dist loadgroup``): each
worker has its own temporary directory (SQLite files) and its own PostgreSQL database
(:func:`postgres_url`), and the browser tests share one worker and one Chromium.

Also set here, for the whole suite: cheap argon2 parameters (tests only; production keeps
argon2-cffi's defaults) and the Hypothesis profiles — ``ci`` (no deadline, derandomised; loaded
when ``CI`` is set) and ``dev`` (no deadline: this machine is shared and noisy). Set
``HYPOTHESIS_PROFILE`` to choose one explicitly.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import hypothesis
import pytest
from argon2 import PasswordHasher
from fastapi import FastAPI
from fastapi.testclient import TestClient
from sqlalchemy import Engine, create_engine, make_url, text
from sqlalchemy.orm import Session

from app.config import Settings, resolve_secret_key
from app.db.audit import use_secret
from app.db.migrate import downgrade, upgrade
from app.db.models import Role, User
from app.db.session import make_engine
from app.db.users import create_token
from app.deps import get_db
from app.main import create_app
from app.security import use_password_hasher
from app.services.accounts import add_user

IN_CI = os.environ.get("CI", "").lower() in {"1", "true", "yes"}
PG_URL_ENV = "SURVEYLESS_TEST_POSTGRES_URL"
PASSWORD = "correct-horse-battery"
#: Every test's secret key (the ``settings`` fixture's), so the audit chain's key too.
SECRET_KEY = "t" * 48
use_secret(SECRET_KEY)

#: Test modules that use the database only to log in (computations behind the API and the
#: pages): SQLite is enough for them; everything else that touches storage runs on both.
SQLITE_ONLY_MODULES = frozenset(
    {
        "tests/api/test_analysis_api.py",
        "tests/api/test_analysis_docs.py",
        "tests/web/test_analysis_pages.py",
        "tests/api/test_typed_runs.py",  # the run service's storage is tested on both elsewhere
        "tests/api/test_installation_api.py",  # /analysis/* fed an in-memory bench's readings
        "tests/api/test_platform_tests_api.py",  # likewise
    }
)
_ROOT = Path(__file__).resolve().parent.parent

hypothesis.settings.register_profile("ci", deadline=None, derandomize=True, print_blob=True)
hypothesis.settings.register_profile("dev", deadline=None)
hypothesis.settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if IN_CI else "dev"))

# Cheap argon2 for tests only (the default costs ~64 MiB and tens of ms per hash).
use_password_hasher(PasswordHasher(time_cost=1, memory_cost=8, parallelism=1))


@pytest.fixture(autouse=True)
def _audit_key() -> None:
    """The audit chain keyed by the suite's secret key for every test (an app built with
    another key, as the browser tests' is, keys the process for its own test only)."""
    use_secret(SECRET_KEY)


#: Browser tests long enough to run on a worker (and a Chromium) of their own while the other
#: browser tests run on another: the whole installation through the pages (about 2 min).
LONG_BROWSER_TESTS = frozenset({"test_installation_walkthrough"})


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Under ``--dist loadgroup``, keep the browser tests on one worker (one Chromium), the
    long walkthrough on another."""
    for item in items:
        if item.get_closest_marker("browser"):
            group = "walkthrough" if item.name in LONG_BROWSER_TESTS else "browser"
            item.add_marker(pytest.mark.xdist_group(group))


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    """Run storage tests on SQLite and PostgreSQL; the others once, on SQLite."""
    if "database_url" not in metafunc.fixturenames:
        return
    module = metafunc.definition.path.resolve().relative_to(_ROOT).as_posix()
    backends = ["sqlite"] if module in SQLITE_ONLY_MODULES else ["sqlite", "postgresql"]
    metafunc.parametrize("database_url", backends, indirect=True, scope="session")


def _reset_postgres(url: str) -> None:
    engine = make_engine(url)
    with engine.begin() as conn:
        conn.execute(text("DROP SCHEMA public CASCADE"))
        conn.execute(text("CREATE SCHEMA public"))
    engine.dispose()


def _admin_engine(url: str) -> Engine:
    base = make_url(url)
    if base.drivername == "postgresql":
        base = base.set(drivername="postgresql+psycopg")
    return create_engine(base, isolation_level="AUTOCOMMIT")


@pytest.fixture(scope="session")
def postgres_url() -> Iterator[str]:
    """The PostgreSQL database of this test process, with an empty schema.

    Run alone, the suite uses the database ``SURVEYLESS_TEST_POSTGRES_URL`` names (its schema
    reset). Under pytest-xdist each worker gets its own database beside it,
    ``<name>_<worker id>`` (e.g. ``surveyless_test_gw0``), created here and dropped at the end.
    """
    pg = os.environ.get(PG_URL_ENV)
    if not pg:
        if IN_CI:
            pytest.fail(f"{PG_URL_ENV} must be set in CI: PostgreSQL tests may not skip")
        pytest.skip(f"PostgreSQL tests skipped: set {PG_URL_ENV} to run them")
    worker = os.environ.get("PYTEST_XDIST_WORKER")
    if not worker:
        _reset_postgres(pg)
        yield pg
        return
    base = make_url(pg)
    name = f"{base.database or 'surveyless'}_{worker}".lower()
    drop = text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')
    admin = _admin_engine(pg)
    try:
        with admin.connect() as conn:
            conn.execute(drop)  # left over from an interrupted run
            conn.execute(text(f'CREATE DATABASE "{name}"'))
        try:
            yield base.set(database=name).render_as_string(hide_password=False)
        finally:
            with admin.connect() as conn:
                conn.execute(drop)
    finally:
        admin.dispose()


@pytest.fixture(scope="session")
def database_url(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> str:
    if request.param == "sqlite":
        url = f"sqlite:///{tmp_path_factory.mktemp('db') / 'test.db'}"
    else:
        url = request.getfixturevalue("postgres_url")
    upgrade(url)
    return url


@pytest.fixture(scope="session")
def engine(database_url: str) -> Iterator[Engine]:
    eng = make_engine(database_url)
    yield eng
    eng.dispose()


@pytest.fixture(scope="module")
def own_engine(
    database_url: str, tmp_path_factory: pytest.TempPathFactory, request: pytest.FixtureRequest
) -> Iterator[Engine]:
    """A database of the test module's own, migrated, for tests that must commit.

    Committed rows cannot be deleted afterwards (the audit chain and the append-only tables
    keep them), so a module that commits works here rather than in the shared database, where
    its rows would show up in other tests.
    """
    if database_url.startswith("sqlite"):
        url = f"sqlite:///{tmp_path_factory.mktemp('own') / 'own.db'}"
        upgrade(url)
        eng = make_engine(url)
        yield eng
        eng.dispose()
        return
    base = make_url(database_url)
    name = f"{base.database}_{abs(hash(request.module.__name__)) % 10**8}".lower()
    admin = _admin_engine(database_url)
    drop = text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')
    try:
        with admin.connect() as conn:
            conn.execute(drop)
            conn.execute(text(f'CREATE DATABASE "{name}"'))
        url = base.set(database=name).render_as_string(hide_password=False)
        upgrade(url)
        eng = make_engine(url)
        try:
            yield eng
        finally:
            eng.dispose()
            with admin.connect() as conn:
                conn.execute(drop)
    finally:
        admin.dispose()


@pytest.fixture
def db(engine: Engine) -> Iterator[Session]:
    connection = engine.connect()
    transaction = connection.begin()
    session = Session(
        bind=connection, join_transaction_mode="create_savepoint", expire_on_commit=False
    )
    try:
        yield session
    finally:
        session.close()
        transaction.rollback()
        connection.close()


@pytest.fixture
def settings(database_url: str, tmp_path: Path) -> Settings:
    return Settings(
        database_url=database_url,
        var_dir=tmp_path / "var",
        secret_key=SECRET_KEY,
        environment="test",
    )


@pytest.fixture(scope="session")
def _apps() -> dict[str, FastAPI]:
    """One app per database for the whole session (see :func:`app`)."""
    return {}


@pytest.fixture
def app(
    settings: Settings, engine: Engine, db: Session, _apps: dict[str, FastAPI]
) -> Iterator[FastAPI]:
    """The app on this test's database session, with this test's settings.

    Built once per database and reused, as a server reuses it for every request: FastAPI
    compiles its routes on an app's first request (~0.2 s, which per test was a large part of
    the suite). Its whole state is set here for each test (settings, secret key, the session
    override), and the override is removed afterwards. Each test still has its own client
    (cookies), transaction and settings.
    """
    application = _apps.get(settings.database_url)
    if application is None:
        application = _apps[settings.database_url] = create_app(settings, engine=engine)
    assert application.state.engine is engine
    application.state.settings = settings
    application.state.secret_key = resolve_secret_key(settings)

    def _db() -> Iterator[Session]:
        yield db

    application.dependency_overrides = {get_db: _db}
    yield application
    application.dependency_overrides = {}


@pytest.fixture
def client(app: FastAPI) -> Iterator[TestClient]:
    with TestClient(app, base_url="http://testserver", follow_redirects=False) as c:
        yield c


def make_user(db: Session, username: str, role: Role = Role.technician) -> User:
    return add_user(db, username=username, password=PASSWORD, role=role)


@pytest.fixture
def technician(db: Session) -> User:
    return make_user(db, "tech", Role.technician)


@pytest.fixture
def supervisor(db: Session) -> User:
    return make_user(db, "super", Role.supervisor)


@pytest.fixture
def admin(db: Session) -> User:
    return make_user(db, "root", Role.admin)


def bearer(db: Session, user: User) -> dict[str, str]:
    issued = create_token(db, user=user, label="test")
    db.commit()
    return {"Authorization": f"Bearer {issued.token}"}


def csrf_from(html: str) -> str:
    import re

    match = re.search(r'name="csrf_token" value="([^"]+)"', html)
    assert match, "page has no CSRF field"
    return match.group(1)


def login(client: TestClient, username: str, password: str = PASSWORD) -> TestClient:
    page = client.get("/login")
    token = csrf_from(page.text)
    response = client.post(
        "/login", data={"username": username, "password": password, "csrf_token": token}
    )
    assert response.status_code == 303, response.text
    return client


__all__ = ["PASSWORD", "bearer", "csrf_from", "downgrade", "login", "make_user"]


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    """One line per distinct skip reason (instead of one per test)."""
    from collections import Counter

    reasons: Counter[str] = Counter()
    for report in terminalreporter.stats.get("skipped", []):
        longrepr = report.longrepr
        reason = longrepr[2] if isinstance(longrepr, tuple) else str(longrepr)
        reasons[reason.removeprefix("Skipped: ")] += 1
    for reason, count in reasons.items():
        terminalreporter.write_line(f"SKIPPED {count} tests: {reason}", yellow=True)
