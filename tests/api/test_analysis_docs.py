"""docs/api.md's Analysis section: every analysis endpoint documented, every example runs."""

from __future__ import annotations

import json
import pathlib
import re

import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import User
from tests.conftest import bearer

DOC = pathlib.Path(__file__).resolve().parents[2] / "docs" / "api.md"


def _analysis_section() -> str:
    text = DOC.read_text(encoding="utf-8")
    start = text.index("## Analysis")
    end = text.find("\n## ", start + 1)
    return text[start:] if end < 0 else text[start:end]


def _examples() -> list[tuple[str, dict]]:
    found = re.findall(
        r"curl -s -X POST http://127\.0\.0\.1:8000(/api/v1/analysis/[a-z-]+) \\\n.*\\\n\s+-d '([^']*)'",
        _analysis_section(),
    )
    return [(path, json.loads(body)) for path, body in found]


def test_every_analysis_endpoint_is_documented_with_an_example(app: FastAPI) -> None:
    paths = {p for p in app.openapi()["paths"] if "/analysis/" in p}
    assert len(paths) >= 9
    section = _analysis_section()
    for path in paths:
        assert f"### `POST {path}`" in section, path
    assert {p for p, _ in _examples()} == paths


@pytest.mark.parametrize(("path", "body"), _examples(), ids=[p for p, _ in _examples()])
def test_examples_run(
    client: TestClient, db: Session, technician: User, path: str, body: dict
) -> None:
    r = client.post(path, json=body, headers=bearer(db, technician))
    assert r.status_code == 200, r.text


def test_documented_range_message(client: TestClient, db: Session, technician: User) -> None:
    r = client.post(
        "/api/v1/analysis/error-budget",
        json={"latitude_deg": 86},
        headers=bearer(db, technician),
    )
    assert r.status_code == 422
    assert r.json()["message"] in _analysis_section()
