"""Deny by default: every route but the public ones refuses an anonymous caller."""

from __future__ import annotations

import re

from fastapi import FastAPI
from fastapi.routing import iter_route_contexts
from fastapi.testclient import TestClient
from starlette.routing import Mount

from app.db.models import User

PUBLIC = {"/health", "/health/ready", "/login", "/setup", "/favicon.ico"}


def _concrete(path: str) -> str:
    return re.sub(r"\{[^}]+\}", "1", path)


def test_every_route_requires_auth(app: FastAPI, client: TestClient, technician: User) -> None:
    checked = 0
    for route in iter_route_contexts(app.routes):
        if isinstance(route.original_route, Mount):
            assert route.path == "/static"
            continue
        path = route.path or ""
        if path in PUBLIC:
            continue
        for method in sorted((route.methods or set()) - {"HEAD", "OPTIONS"}):
            response = client.request(method, _concrete(path))
            checked += 1
            if path.startswith("/api/") or path == "/openapi.json":
                assert response.status_code == 401, (method, path, response.status_code)
                assert response.headers.get("www-authenticate") == "Bearer"
            elif method == "GET":
                assert response.status_code == 303, (method, path, response.status_code)
                assert response.headers["location"].startswith("/login")
            else:
                # A state-changing page request without a session fails CSRF or login.
                assert response.status_code in (303, 403), (method, path, response.status_code)
                if response.status_code == 303:
                    assert response.headers["location"].startswith("/login")
    assert checked > 10


def test_public_routes_answer(client: TestClient, technician: User) -> None:
    assert client.get("/health").json() == {"status": "ok"}
    assert client.get("/login").status_code == 200
    assert client.get("/setup").status_code == 303  # closed once a user exists
    assert client.get("/static/vendor/htmx/htmx.min.js").status_code == 200


def test_htmx_request_gets_hx_redirect(client: TestClient) -> None:
    response = client.get("/analysis", headers={"HX-Request": "true"})
    assert response.headers["HX-Redirect"].startswith("/login")


def test_security_headers(client: TestClient) -> None:
    response = client.get("/login")
    csp = response.headers["content-security-policy"]
    assert "script-src 'self';" in csp and "default-src 'self'" in csp
    assert response.headers["x-content-type-options"] == "nosniff"
    assert response.headers["x-frame-options"] == "DENY"
