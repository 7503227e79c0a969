"""Ids in paths are 1 to 2³¹ − 1 (every id column is a 32-bit integer): beyond, a 422 naming the
parameter and its range on both databases, never PostgreSQL's "integer out of range" as a 500
(issue 11); ids inside the range that name nothing are 404s."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import User
from app.schemas.base import MAX_ID
from tests.conftest import bearer, login

API_GETS = [
    "/api/v1/benches/{id}",
    "/api/v1/benches/{id}/events",
    "/api/v1/benches/{id}/shelf",
    "/api/v1/benches/{id}/data-sheet",
    "/api/v1/benches/{id}/truth",
    "/api/v1/benches/{id}/gyrocompass-results",
    "/api/v1/benches/{id}/running-average",
    "/api/v1/benches/{id}/realignments",
    "/api/v1/gyrocompass-results/{id}",
    "/api/v1/gyrocompass-results/{id}/history",
]
PAGES = [
    "/benches/{id}",
    "/benches/{id}/events.csv",
    "/logbook/benches/{id}",
    "/logbook/results/{id}",
]


@pytest.mark.parametrize("path", API_GETS)
@pytest.mark.parametrize("bad", [MAX_ID + 1, 99_999_999_999, 0, -5])
def test_api_ids_out_of_range_are_422s(
    client: TestClient, db: Session, supervisor: User, path: str, bad: int
) -> None:
    response = client.get(path.format(id=bad), headers=bearer(db, supervisor))
    assert response.status_code == 422, response.text
    name = "result_id" if "gyrocompass-results/" in path else "bench_id"
    assert name in response.text  # names the parameter
    bound = str(MAX_ID) if bad > MAX_ID else "greater than or equal to 1"
    assert bound in response.text  # and its range


@pytest.mark.parametrize("path", API_GETS)
def test_api_ids_that_name_nothing_are_404s(
    client: TestClient, db: Session, supervisor: User, path: str
) -> None:
    response = client.get(path.format(id=MAX_ID), headers=bearer(db, supervisor))
    assert response.status_code == 404, response.text


def test_token_ids_out_of_range(client: TestClient, db: Session, supervisor: User) -> None:
    auth = bearer(db, supervisor)
    assert client.delete(f"/api/v1/me/tokens/{MAX_ID + 1}", headers=auth).status_code == 422
    assert client.delete(f"/api/v1/me/tokens/{MAX_ID}", headers=auth).status_code == 404


@pytest.mark.parametrize("path", PAGES)
def test_page_ids_out_of_range_are_not_500s(
    client: TestClient, supervisor: User, path: str
) -> None:
    login(client, supervisor.username)
    for bad, expected in ((MAX_ID + 1, 422), (MAX_ID, 404)):
        response = client.get(path.format(id=bad))
        assert response.status_code == expected, (path, bad, response.status_code)
