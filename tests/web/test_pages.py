"""Every area's page renders for a logged-in user; the site form validates and stores."""

from __future__ import annotations

import re

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.audit import verify_audit
from app.db.models import ReadoutDevice, Site, User
from app.db.sites import insert_site
from app.web.templating import NAV
from tests.conftest import csrf_from, login


@pytest.mark.parametrize("path", [p for p, _ in NAV] + ["/account", "/docs"])
def test_area_pages_render(client: TestClient, technician: User, path: str) -> None:
    login(client, "tech")
    response = client.get(path)
    assert response.status_code == 200, response.text
    assert path == "/docs" or response.headers["vary"] == "HX-Request"
    assert "https://" not in response.text and "http://" not in response.text
    # nothing loads from a CDN: no src/href names one (a random CSRF token may contain "cdn")
    assert not re.search(r"""(?:src|href)\s*=\s*["'][^"']*cdn""", response.text, re.IGNORECASE)


def test_dashboard_empty_state_says_what_to_do(client: TestClient, supervisor: User) -> None:
    login(client, "super")
    text = client.get("/").text
    assert "Start here: set up your site" in text
    assert 'href="/sites"' in text


def test_htmx_gets_fragment_only(client: TestClient, technician: User) -> None:
    login(client, "tech")
    full = client.get("/sites")
    fragment = client.get("/sites", headers={"HX-Request": "true"})
    assert "<html" in full.text
    assert "<html" not in fragment.text
    assert "Known sites" in fragment.text


def test_create_site(client: TestClient, supervisor: User, db: Session) -> None:
    login(client, "super")
    page = client.get("/sites")
    data = {
        "name": "Van 3",
        "latitude_deg": "40.0",
        "latitude_uncertainty_arcmin": "1",
        "readout_device": "angle_indicator",
        "csrf_token": csrf_from(page.text),
    }
    assert client.post("/sites", data=data).status_code == 303
    site = db.execute(select(Site).where(Site.name == "Van 3")).scalar_one()
    assert site.latitude_deg == 40.0
    assert verify_audit(db).ok
    again = client.post("/sites", data=data)
    assert again.status_code == 422
    assert "already exists" in again.text


@pytest.mark.parametrize(
    ("latitude", "message"),
    [("86", "Must be from -85 to 85"), ("north", "Enter a number"), ("nan", "Must be from")],
)
def test_site_latitude_validation(
    client: TestClient, supervisor: User, db: Session, latitude: str, message: str
) -> None:
    login(client, "super")
    page = client.get("/sites")
    response = client.post(
        "/sites",
        data={"name": "Pole", "latitude_deg": latitude, "csrf_token": csrf_from(page.text)},
    )
    assert response.status_code == 422
    assert message in response.text
    assert db.execute(select(Site).where(Site.name == "Pole")).scalar_one_or_none() is None


def test_tokens_page_issues_and_revokes(client: TestClient, technician: User) -> None:
    login(client, "tech")
    page = client.get("/account")
    created = client.post(
        "/account/tokens", data={"label": "exporter", "csrf_token": csrf_from(page.text)}
    )
    assert created.status_code == 200
    import re

    token = re.search(r'<code class="token">([^<]+)</code>', created.text)
    assert token
    headers = {"Authorization": f"Bearer {token.group(1)}"}
    assert client.get("/api/v1/me", headers=headers).json()["username"] == "tech"
    token_id = re.search(r"/account/tokens/(\d+)/revoke", created.text)
    assert token_id
    client.post(
        f"/account/tokens/{token_id.group(1)}/revoke", data={"csrf_token": csrf_from(page.text)}
    )
    assert client.get("/api/v1/me", headers=headers).status_code == 401


def test_tokens_page_issues_read_only_tokens(client: TestClient, technician: User) -> None:
    import re

    login(client, "tech")
    page = client.get("/account")
    assert 'name="read_only"' in page.text
    created = client.post(
        "/account/tokens",
        data={"label": "reader", "read_only": "1", "csrf_token": csrf_from(page.text)},
    )
    token = re.search(r'<code class="token">([^<]+)</code>', created.text)
    assert token
    headers = {"Authorization": f"Bearer {token.group(1)}"}
    assert client.get("/api/v1/me", headers=headers).status_code == 200
    assert client.post("/api/v1/me/tokens", json={}, headers=headers).status_code == 403
    listed = client.get("/account").text
    assert "read-only" in listed and "UTC" in listed  # its access and its last use


def test_dashboard_lists_benches(client: TestClient, technician: User, db: Session) -> None:
    from app.schemas.benches import BenchCreate
    from app.services import benches as svc

    insert_site(db, name="Van 9", latitude_deg=40.0, readout_device=ReadoutDevice.synchro_bridge)
    bench = svc.create_bench(
        db, BenchCreate(name="Bench on van 9", latitude_deg=40.0, seed=1), actor="tech"
    )
    login(client, "tech")
    text = client.get("/").text
    assert f'href="/benches/{bench.id}"' in text
    assert "Bench on van 9" in text
    assert "0 actions so far" in text


def test_a_missing_field_fails_loudly_when_printed() -> None:
    """A renamed field must not render as nothing (the dashboard once showed "— actions so
    far" after BenchRecord.last_sequence became BenchSummary.sequence)."""
    import jinja2

    from app.web.templating import templates

    env = templates.env
    assert env.from_string("{% if x.missing %}yes{% else %}no{% endif %}").render(x={}) == "no"
    with pytest.raises(jinja2.UndefinedError):
        env.from_string("{{ x.missing }}").render(x={})


def test_sites_form_offers_each_readout_device(
    client: TestClient, supervisor: User, db: Session
) -> None:
    login(client, "super")
    page = client.get("/sites").text
    assert '<option value="synchro_bridge"' in page and '<option value="angle_indicator"' in page
