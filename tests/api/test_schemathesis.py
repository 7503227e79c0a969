"""Schemathesis against ``/openapi.json``, with every check, as an admin and as a technician.

Every operation is called with the schema's examples, its coverage cases (each bound, each
missing field, undeclared methods, ``OPTIONS``) and random cases; every answer must be
documented (status, content type, headers, body schema), never a 500, ``Allow`` must list the
resource's methods, a schema-valid request must not be refused and a schema-violating one must
be. The app is the suite's (``tests/conftest.py``: one SQLite database rolled back per test, a
seeded admin, a technician and a bench for the path parameters).

A request the JSON Schema calls valid may still break a rule no JSON Schema can state (one
number below another, a cursor the server issued, a unit on the bench's shelf): such rules are
listed in the schema itself, under ``x-rules`` (field → rule) of the request body's schema or
the parameter's, and a 422 naming such a field is a documented refusal
(:func:`documented_rules_acceptance`); every other 422 of valid input is a failure.

Left out, and why: the operations that revoke or deactivate — ``DELETE /me/tokens/{token_id}``,
``DELETE /users/{username}/tokens/{token_id}``, ``DELETE /users/{username}/sessions`` and
``…/sessions/{session_id}``, ``PATCH /users/{username}`` — would revoke the test's own tokens
(the generated ids and usernames are the seeded ones: ``1``, ``root``, ``tech``) and turn every
later case into a 401 that tests nothing; they have their own tests in
``test_tokens_and_users.py``. Nothing else is excluded: run aborts, exclusions and corrections
are in.

CI runs two random cases per operation, derandomised, without the slow small-angle endpoint
(:data:`SLOW`). A longer run, every operation:
``SURVEYLESS_SCHEMATHESIS_EXAMPLES=200 pytest tests/api/test_schemathesis.py`` (the number of
random cases per operation; ``docs/operations.md``).
"""

from __future__ import annotations

import copy
import os
import re
from pathlib import Path
from typing import Any

import pytest
import schemathesis
from fastapi import FastAPI
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, settings
from schemathesis.specs.openapi.checks import positive_data_acceptance
from sqlalchemy.orm import Session

from app.config import Settings
from app.db.models import Role
from app.main import create_app
from app.schemas.benches import BenchCreate
from app.services import benches as bench_service
from tests.conftest import SECRET_KEY, bearer, make_user

LONG_RUN = "SURVEYLESS_SCHEMATHESIS_EXAMPLES" in os.environ
EXAMPLES = int(os.environ.get("SURVEYLESS_SCHEMATHESIS_EXAMPLES", "2"))

#: Left out of the CI-sized run only (the long run has them): one small-angle request with
#: overridden Earth constants (radius 1e5 m, gravity 0.1 m/s²) integrates for about a minute,
#: and the coverage phase sends dozens (3-5 min here). An open finding, not a 500.
SLOW = (("POST", r"^/api/v1/analysis/small-angle$"),)

#: Operations that would revoke the test's own tokens (see the module's docstring).
DESTRUCTIVE = (
    ("DELETE", r"^/api/v1/me/tokens/\{token_id\}$"),
    ("DELETE", r"^/api/v1/users/\{username\}/tokens/\{token_id\}$"),
    ("DELETE", r"^/api/v1/users/\{username\}/sessions"),
    ("PATCH", r"^/api/v1/users/\{username\}$"),
)


def _config() -> schemathesis.config.SchemathesisConfig:
    return schemathesis.config.SchemathesisConfig.from_dict(
        {
            "generation": {"max-examples": EXAMPLES, "deterministic": True},
            "phases": {
                "examples": {"enabled": True},
                "coverage": {"enabled": True},
                "fuzzing": {"enabled": True},
                "stateful": {"enabled": True},  # as_state_machine (its own test)
            },
            "suppress-health-check": ["all"],
        }
    )


@pytest.fixture(params=["admin", "technician"])
def auth(request: pytest.FixtureRequest, db: Session) -> dict[str, str]:
    admin = make_user(db, "root", Role.admin)
    tech = make_user(db, "tech", Role.technician)
    bench_service.create_bench(db, BenchCreate(name="fuzz", latitude_deg=40.0, seed=3), actor="t")
    db.commit()
    return bearer(db, admin if request.param == "admin" else tech)


class _CurrentApp:
    """The ASGI app the cases are sent to: the running test's (its database, its tokens)."""

    app: FastAPI | None = None

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        assert self.app is not None, "no test app set"
        await self.app(scope, receive, send)


_current_app = _CurrentApp()


#: The schema as the app generated it, before schemathesis works on it: its stateful phase adds
#: the links it infers to the loaded schema in place, so the loaded one is compared only before.
_AS_GENERATED: dict[str, Any] = {}


def _load_schema() -> Any:
    """The schema ``/openapi.json`` serves (:func:`test_the_schema_tested_is_the_served_one`),
    loaded at collection from an app that never opens its database (one test per operation
    needs the schema before any fixture exists)."""
    settings = Settings(
        database_url="sqlite://", var_dir=Path("/nonexistent"), secret_key=SECRET_KEY
    )
    generated = create_app(settings).openapi()
    _AS_GENERATED.update(copy.deepcopy(generated))
    loaded = schemathesis.openapi.from_dict(generated, config=_config())
    loaded.app = _current_app
    for method, path in DESTRUCTIVE:
        loaded = loaded.exclude(method=method, path_regex=path)
    if not LONG_RUN:
        for method, path in SLOW:
            loaded = loaded.exclude(method=method, path_regex=path)
    return loaded


schema = _load_schema()


def test_the_schema_tested_is_the_served_one(client: TestClient, auth: dict[str, str]) -> None:
    served = client.get("/openapi.json", headers=auth)
    assert served.status_code == 200
    assert served.json() == _AS_GENERATED


def _rules(node: object, spec: dict[str, Any], seen: set[str]) -> dict[str, str]:
    """Every ``x-rules`` under ``node``, following ``$ref``s into ``spec``."""
    found: dict[str, str] = {}
    if isinstance(node, dict):
        ref = node.get("$ref")
        if isinstance(ref, str) and ref.startswith("#/") and ref not in seen:
            seen.add(ref)
            target: Any = spec
            for part in ref[2:].split("/"):
                target = target[part]
            found |= _rules(target, spec, seen)
        if isinstance(node.get("x-rules"), dict):
            found |= node["x-rules"]
        for value in node.values():
            found |= _rules(value, spec, seen)
    elif isinstance(node, list):
        for value in node:
            found |= _rules(value, spec, seen)
    return found


def _beyond_an_integer_bound(detail: object) -> bool:
    """Every error a big integer past its bound (``seed`` above 2⁶³ − 1): the generator
    compares integers beyond 2⁵³ as doubles, so it took an invalid request for a valid one."""
    if not isinstance(detail, list) or not detail:
        return False
    for error in detail:
        ctx, value = error.get("ctx") or {}, error.get("input")
        if not (isinstance(value, int) and abs(value) > 2**53):
            return False
        if not (value > ctx.get("le", value) or value < ctx.get("ge", value)):
            return False
    return True


@schemathesis.check
def documented_rules_acceptance(ctx: Any, response: Any, case: Any) -> bool | None:
    """``positive_data_acceptance``, except for a 422 that names a field whose rule the
    operation's schema lists under ``x-rules``."""
    try:
        return positive_data_acceptance(ctx, response, case)
    except AssertionError:
        if response.status_code != 422:
            raise
        operation = case.operation.definition.raw
        rules = _rules(operation, case.operation.schema.raw_schema, set())
        body = response.json()
        if _beyond_an_integer_bound(body.get("detail")):
            return None
        message = str(body.get("message", ""))
        # "field: …" or "action: field …" (a bench action's message starts with its name)
        head = message[:120]
        if any(re.match(rf"^(\w+: )?{re.escape(field)}\b", head) for field in rules):
            return None
        raise


@schema.parametrize()
def test_api_conforms_to_its_schema(case: Any, app: FastAPI, auth: dict[str, str]) -> None:
    _current_app.app = app
    case.call_and_validate(
        headers=dict(auth),
        excluded_checks=[positive_data_acceptance],
        additional_checks=[documented_rules_acceptance],
    )


def test_options_and_405_list_every_method_of_the_resource(client: TestClient) -> None:
    """OPTIONS was a 405 and a 405's Allow named only the path's first route (``GET`` on
    ``/api/v1/benches``, which also takes ``POST``)."""
    r = client.options("/api/v1/benches")
    assert r.status_code == 204
    assert r.headers["allow"] == "GET, HEAD, OPTIONS, POST"
    r = client.put("/api/v1/benches")
    assert r.status_code == 405
    assert r.headers["allow"] == "GET, HEAD, OPTIONS, POST"
    assert client.options("/api/v1/runs/7/abort").headers["allow"] == "OPTIONS, POST"
    assert client.options("/no-such-page").status_code == 404


def test_a_json_false_is_not_a_turn_sign(client: TestClient, auth: dict[str, str]) -> None:
    body = {"up_g": 1.0, "down_g": -1.0, "last_turn_sign": False}
    r = client.post("/api/v1/analysis/bias-reversal", json=body, headers=auth)
    assert r.status_code == 422
    assert r.json()["message"].startswith("last_turn_sign")


def test_a_bare_number_is_no_time_filter(client: TestClient, auth: dict[str, str]) -> None:
    """pydantic read ``recorded_to=0.5`` as a Unix time: a 200 for a schema-invalid query."""
    r = client.get("/api/v1/gyrocompass-results?recorded_to=0.5", headers=auth)
    assert r.status_code == 422
    assert r.json()["message"].startswith("recorded_to")
    ok = client.get("/api/v1/gyrocompass-results?recorded_to=2026-01-31", headers=auth)
    assert ok.status_code == 200


def test_a_json_integer_may_be_written_with_a_zero_fraction(
    client: TestClient, auth: dict[str, str]
) -> None:
    r = client.post(
        "/api/v1/analysis/platforms-required-curve", json={"max_platforms": 50.0}, headers=auth
    )
    assert r.status_code == 200, r.text
    r = client.post(
        "/api/v1/analysis/platforms-required-curve", json={"max_platforms": 50.5}, headers=auth
    )
    assert r.status_code == 422


def test_a_slewed_north_gyro_is_refused_naming_slewed_deg(
    client: TestClient, auth: dict[str, str]
) -> None:
    body = {
        "gyro": "north",
        "measured_drift_deg_per_h": 0.0,
        "measured_std_error_deg_per_h": 0.01,
        "wander_std_error_deg_per_h": 0.01,
        "latitude_deg": 40.0,
        "slewed_deg": 90,
    }
    r = client.post("/api/v1/analysis/drift-trim", json=body, headers=auth)
    assert r.status_code == 422
    assert r.json()["message"].startswith("slewed_deg:")


@pytest.mark.parametrize("fmt", ["csv", "json"])
def test_an_export_from_a_bad_cursor_is_a_422_before_the_stream(
    client: TestClient, auth: dict[str, str], fmt: str
) -> None:
    """The export read its first page while streaming: a bad cursor raised after the 200's
    headers had gone (a broken answer)."""
    r = client.get(f"/api/v1/realignments?cursor={'0' * 40}&format={fmt}", headers=auth)
    assert r.status_code == 422
    assert r.json()["message"].startswith("cursor")


def test_stateful_sequences_conform(app: FastAPI, auth: dict[str, str]) -> None:
    """Schemathesis's stateful phase: chains of calls along the links it infers (a bench
    created, then acted on, read, listed...), every answer checked as above."""
    _current_app.app = app
    machine = schema.as_state_machine()

    class Workflow(machine):  # type: ignore[misc,valid-type]
        def get_call_kwargs(self, case: Any) -> dict[str, Any]:
            return {"headers": dict(auth)}

        def validate_response(self, response: Any, case: Any, **kwargs: Any) -> None:
            case.validate_response(
                response,
                excluded_checks=[positive_data_acceptance],
                additional_checks=[documented_rules_acceptance],
                transport_kwargs=kwargs or None,
            )

    Workflow.run(
        settings=settings(
            max_examples=EXAMPLES,
            stateful_step_count=6,
            suppress_health_check=list(HealthCheck),
        )
    )
