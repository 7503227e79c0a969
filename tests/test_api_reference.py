"""docs/api.md is the project's own API reference: it must describe exactly what is served.

Every endpoint in ``/openapi.json`` has a section in docs/api.md and every section names an
endpoint that exists; every bench action is listed; and everything the fixed public contract
(``../shared/API.md``, when it is beside the project) names appears in the reference.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from fastapi import FastAPI

from app.sim import ACTIONS

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "docs" / "api.md"
CONTRACT = ROOT.parent / "shared" / "API.md"
HEADING = re.compile(r"^### `(GET|POST|PUT|PATCH|DELETE) (/[^`]*)`", re.MULTILINE)
ENDPOINT = re.compile(r"`(?:(GET|POST|PUT|PATCH|DELETE) )?(/(?:api/v1|health)[^`?\s]*)")


def _reference() -> str:
    return REFERENCE.read_text(encoding="utf-8")


def _served(app: FastAPI) -> set[tuple[str, str]]:
    return {
        (method.upper(), path)
        for path, operations in app.openapi()["paths"].items()
        for method in operations
    }


def _documented() -> set[tuple[str, str]]:
    return {(m, p) for m, p in HEADING.findall(_reference())}


def test_every_served_endpoint_is_documented(app: FastAPI) -> None:
    missing = _served(app) - _documented()
    assert not missing, f"endpoints served but not in docs/api.md: {sorted(missing)}"


def test_every_documented_endpoint_is_served(app: FastAPI) -> None:
    extra = _documented() - _served(app)
    assert not extra, f"docs/api.md describes endpoints that are not served: {sorted(extra)}"


def test_every_bench_action_is_listed() -> None:
    text = _reference()
    missing = [name for name in ACTIONS if f"| `{name}` |" not in text]
    assert not missing, missing


def _normal(path: str) -> str:
    """/api/v1/benches/{id}/truth and /api/v1/benches/{bench_id}/truth are the same."""
    return re.sub(r"\{[^}]*\}", "{}", path.rstrip("/."))


@pytest.mark.skipif(not CONTRACT.exists(), reason="../shared/API.md is not beside this clone")
def test_reference_covers_the_contract() -> None:
    reference = {_normal(p) for _m, p in ENDPOINT.findall(_reference())}
    contract = {_normal(p) for _m, p in ENDPOINT.findall(CONTRACT.read_text(encoding="utf-8"))}
    missing = contract - reference
    assert not missing, f"the contract names endpoints docs/api.md does not: {sorted(missing)}"
    words = set(re.findall(r"`([a-z][a-z0-9_]+)`", CONTRACT.read_text(encoding="utf-8")))
    text = _reference()
    absent = sorted(w for w in words if f"`{w}`" not in text and w not in text)
    assert not absent, f"names of the contract missing from docs/api.md: {absent}"
