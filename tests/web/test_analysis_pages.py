"""Analysis pages: full page, htmx fragment, validation, and the same numbers as the API.

Every number a page shows is marked ``data-value="endpoint:path"`` and every plotted series
names its ``source``; :func:`test_every_number_shown_is_the_apis` reads them all back and
compares each with the response of that endpoint for the same input, built here by hand.
"""

from __future__ import annotations

import json
import math
import re
from html.parser import HTMLParser
from typing import Any
from urllib.parse import urlencode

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


class _Marked(HTMLParser):
    """Collects (data-value key, shown text) pairs and the plot specs of a page."""

    def __init__(self) -> None:
        super().__init__()
        self.values: list[tuple[str, str]] = []
        self.plots: list[dict[str, Any]] = []
        self._key: str | None = None
        self._text: list[str] = []
        self._in_plot_json = False

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if a.get("data-value"):
            self._key, self._text = a["data-value"], []
        if tag == "script" and a.get("type") == "application/json":
            self._in_plot_json, self._text = True, []

    def handle_endtag(self, tag: str) -> None:
        if self._key is not None and tag == "span":
            self.values.append((self._key, "".join(self._text).strip()))
            self._key = None
        if self._in_plot_json and tag == "script":
            self.plots.append(json.loads("".join(self._text)))
            self._in_plot_json = False

    def handle_data(self, data: str) -> None:
        if self._key is not None or self._in_plot_json:
            self._text.append(data)


def _resolve(responses: dict[str, Any], inputs: dict[str, Any], ref: str) -> Any:
    endpoint, _, path = ref.partition(":")
    node = inputs if endpoint == "input" else responses[endpoint]
    for part in path.split("."):
        node = node[int(part)] if isinstance(node, list) else node[part]
    return node


_NUMBER = re.compile(r"^[+-]?\d+(?:\.(\d+))?(?:e([+-]?\d+))?$")


def _assert_shows(shown: str, value: float, key: str) -> None:
    """``shown`` is ``value`` rounded to the digits shown (a wrong value, unit or field fails)."""
    match = _NUMBER.match(shown)
    assert match, f"{key}: {shown!r} is not a number"
    decimals = len(match.group(1) or "")
    exponent = int(match.group(2) or 0)
    half_ulp = 0.5 * 10.0 ** (exponent - decimals)
    assert abs(float(shown) - value) <= half_ulp * (1 + 1e-9) + 1e-300, (key, shown, value)


#: slug → (form input, {endpoint: the API request the same input means}).
PAGE_CASES: dict[str, tuple[dict[str, str], dict[str, dict[str, Any]]]] = {
    "loop-gains": (
        {
            "level_time_constant_s": "12",
            "gyrocompass_time_constant_s": "600",
            "earth_preset": "bott1971",
        },
        {
            "loop-gains": {
                "level_time_constant_s": 12,
                "gyrocompass_time_constant_s": 600,
                "earth": {"preset": "bott1971"},
            }
        },
    ),
    "error-budget": (
        {"latitude_deg": "-35", "gyro_drift_east_deg_per_h": "0.03", "accel_bias_north_g": "2e-5"},
        {
            "error-budget": {
                "latitude_deg": -35,
                "gyro_drift_east_deg_per_h": 0.03,
                "accel_bias_north_g": 2e-5,
            },
            "readout-combination": {
                "latitude_deg": -35,
                "gyro_drift_east_deg_per_h": 0.03,
                "accel_bias_north_g": 2e-5,
            },
        },
    ),
    "alignment-response": (
        {
            "latitude_deg": "55",
            "duration_s": "5400",
            "sample_interval_s": "60",
            "initial_tilt_arcmin": "10",
        },
        {
            "alignment-response": {
                "latitude_deg": 55,
                "duration_s": 5400,
                "sample_interval_s": 60,
                "initial_tilt_arcmin": 10,
            }
        },
    ),
    "small-angle": (
        {"latitude_deg": "30", "duration_s": "3600", "initial_tilt_arcmin": "5"},
        {"small-angle": {"latitude_deg": 30, "duration_s": 3600, "initial_tilt_arcmin": 5}},
    ),
    "acceptance": (
        {
            "platforms_averaged": "16",
            "guardband_arcmin": "1",
            "target_false_accept": "0.002",
            "table_offset_arcmin": "2",
        },
        {
            "acceptance": {
                "platforms_averaged": 16,
                "guardband_arcmin": 1,
                "target_false_accept": 0.002,
                "table_offset_arcmin": 2,
            },
            "acceptance-curve": {"guardband_arcmin": 1},
        },
    ),
    "platforms-required": (
        {"platform_sigma_arcmin": "6", "half_interval_arcmin": "1", "confidence": "0.999"},
        {
            "platforms-required": {
                "platform_sigma_arcmin": 6,
                "half_interval_arcmin": 1,
                "confidence": 0.999,
            },
            "platforms-required-curve": {
                "platform_sigma_arcmin": 6,
                "confidences": [0.9, 0.95, 0.99, 0.999],
            },
        },
    ),
}


def test_every_page_has_a_case() -> None:
    assert set(PAGE_CASES) == set(CALCULATORS)


@pytest.mark.parametrize("slug", list(PAGE_CASES))
def test_every_number_shown_is_the_apis(
    client: TestClient, db: Session, technician: User, slug: str
) -> None:
    form, requests = PAGE_CASES[slug]
    auth = bearer(db, technician)
    responses = {}
    for endpoint, body in requests.items():
        r = client.post(f"/api/v1/analysis/{endpoint}", json=body, headers=auth)
        assert r.status_code == 200, r.text
        responses[endpoint] = r.json()
    login(client, "tech")
    page = client.get(f"/analysis/{slug}?{urlencode(form)}")
    assert page.status_code == 200 and "Not computed" not in page.text
    token = csrf_from(page.text)
    fragment = client.post(
        f"/analysis/{slug}", data=form, headers={"HX-Request": "true", "X-CSRF-Token": token}
    )
    assert fragment.status_code == 200 and "<html" not in fragment.text
    for html in (page.text, fragment.text):
        parsed = _Marked()
        parsed.feed(html)
        assert len(parsed.values) >= 3, parsed.values
        refs = [key for key, _ in parsed.values] + [
            ref
            for p in parsed.plots
            for ref in (p["x_source"], *(x["source"] for x in p["series"]))
        ]
        seen = {ref.partition(":")[0] for ref in refs} - {"input"}
        assert seen == set(requests), (seen, set(requests))  # every endpoint is shown
        for key, shown in parsed.values:
            value = _resolve(responses, {}, key)
            assert isinstance(value, int | float) and not isinstance(value, bool), key
            _assert_shows(shown, float(value), key)
        for plot in parsed.plots:
            assert plot["x"] == _resolve(responses, {}, plot["x_source"]), plot["id"]
            for series in plot["series"]:
                expected = _resolve(
                    responses,
                    {k: float(v) for k, v in form.items() if k != "earth_preset"},
                    series["source"],
                )
                if series.get("repeat"):
                    assert set(series["values"]) == {expected}, series["label"]
                else:
                    assert series["values"] == expected, series["label"]
                assert len(series["values"]) == len(plot["x"])
    # Plots: the pages with curves draw them, from the curve endpoints.
    expected_plots = {"alignment-response": 3, "acceptance": 1, "platforms-required": 1}
    parsed = _Marked()
    parsed.feed(page.text)
    assert len(parsed.plots) == expected_plots.get(slug, 0)


def test_number_check_catches_a_wrong_number() -> None:
    """The comparison above fails on a value off by more than its rounding, or a lost sign."""
    _assert_shows("6898.4", 6898.42, "k")
    _assert_shows("+1.2e-08", 1.24e-8, "k")
    for shown, value in (("6898.4", 6898.5), ("-5.968", 5.968), ("0.9575", 0.9577)):
        with pytest.raises(AssertionError):
            _assert_shows(shown, value, "k")
    assert math.isclose(_resolve({"e": {"a": [1, {"b": 2.5}]}}, {}, "e:a.1.b"), 2.5)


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
