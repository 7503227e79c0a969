"""Analysis pages: full page, htmx fragment, validation, and the same numbers as the API."""

from __future__ import annotations

import re

import pytest
from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import User
from app.web.analysis import CALCULATORS
from tests.conftest import bearer, csrf_from, login


@pytest.mark.parametrize("slug", list(CALCULATORS))
def test_page_renders_with_result(client: TestClient, technician: User, slug: str) -> None:
    login(client, "tech")
    page = client.get(f"/analysis/{slug}")
    assert page.status_code == 200
    assert 'id="result"' in page.text
    assert "Not computed" not in page.text
    assert page.headers["vary"] == "HX-Request"


def test_index_lists_calculators(client: TestClient, technician: User) -> None:
    login(client, "tech")
    text = client.get("/analysis").text
    for slug in CALCULATORS:
        assert f'href="/analysis/{slug}"' in text


def test_fragment_matches_api(client: TestClient, db: Session, technician: User) -> None:
    login(client, "tech")
    token = csrf_from(client.get("/analysis/platforms-required").text)
    fragment = client.post(
        "/analysis/platforms-required",
        data={"platform_sigma_arcmin": "6", "half_interval_arcmin": "1", "confidence": "0.999"},
        headers={"HX-Request": "true", "X-CSRF-Token": token},
    )
    assert fragment.status_code == 200
    assert "<html" not in fragment.text
    api = client.post(
        "/api/v1/analysis/platforms-required",
        json={"platform_sigma_arcmin": 6, "half_interval_arcmin": 1, "confidence": 0.999},
        headers=bearer(db, technician),
    ).json()
    shown = re.search(r"<h2>(\d+) platforms</h2>", fragment.text)
    assert shown and int(shown.group(1)) == api["platforms"]
    assert f"{api['platforms_exact']:.3f}" in fragment.text


def test_fragment_names_bad_field(client: TestClient, technician: User) -> None:
    login(client, "tech")
    token = csrf_from(client.get("/analysis/error-budget").text)
    r = client.post(
        "/analysis/error-budget",
        data={"latitude_deg": "89"},
        headers={"HX-Request": "true", "X-CSRF-Token": token},
    )
    assert r.status_code == 422
    assert "latitude_deg" in r.text and "less than or equal to 85" in r.text


def test_unknown_calculator(client: TestClient, technician: User) -> None:
    login(client, "tech")
    assert client.get("/analysis/astrology").status_code == 404


def test_post_needs_csrf(client: TestClient, technician: User) -> None:
    login(client, "tech")
    r = client.post("/analysis/loop-gains", data={"level_time_constant_s": "5"})
    assert r.status_code == 403


def test_fragment_tiny_and_text_values(client: TestClient, technician: User) -> None:
    login(client, "tech")
    token = csrf_from(client.get("/analysis/loop-gains").text)
    headers = {"HX-Request": "true", "X-CSRF-Token": token}
    tiny = client.post(
        "/analysis/loop-gains", data={"level_time_constant_s": "1e-300"}, headers=headers
    )
    assert tiny.status_code == 422
    assert "allowed: 0.1 ≤ level_time_constant_s ≤ 3600" in tiny.text
    text = client.post(
        "/analysis/loop-gains", data={"level_time_constant_s": "ten"}, headers=headers
    )
    assert text.status_code == 422
    assert "Enter a number" in text.text
    guard = client.post(
        "/analysis/acceptance",
        data={"guardband_arcmin": "20", "acceptance_limit_arcmin": "17"},
        headers={**headers, "X-CSRF-Token": token},
    )
    assert guard.status_code == 422
    assert "must be less than acceptance_limit_arcmin" in guard.text
