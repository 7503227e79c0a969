"""The five analysis endpoints of API.md, checked against independent computations."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import integrate, stats
from sqlalchemy.orm import Session

from app.db.models import User
from tests.conftest import bearer

OMEGA_WGS84 = 7.292115e-5


@pytest.fixture
def auth(db: Session, technician: User) -> dict[str, str]:
    return bearer(db, technician)


def test_loop_gains_defaults(client: TestClient, auth: dict[str, str]) -> None:
    body = client.post("/api/v1/analysis/loop-gains", headers=auth).json()
    w0 = math.sqrt(9.80665 / 6_371_000.0)
    assert body["schuler_frequency_rad_s"] == pytest.approx(w0, rel=1e-12)
    assert body["schuler_period_min"] == pytest.approx(2 * math.pi / w0 / 60, rel=1e-12)
    assert body["k_rn"] == pytest.approx((1 / 10) ** 2 / w0**2, rel=1e-12)
    assert body["k_bn"] == pytest.approx(2 * w0 * math.sqrt(body["k_rn"]), rel=1e-12)
    alpha = 1 / 900
    assert body["k_be"] == pytest.approx(3 * alpha, rel=1e-12)
    assert body["k_re"] == pytest.approx(3 * alpha**2 / w0**2, rel=1e-12)
    assert body["k_n"] == pytest.approx(alpha**3 / (w0**2 * body["k_re"] * OMEGA_WGS84), rel=1e-12)
    # The characteristic polynomial has the triple root -alpha (5.68-5.70).
    roots = np.roots(
        [1, body["k_be"], w0**2 * body["k_re"], w0**2 * body["k_re"] * body["k_n"] * OMEGA_WGS84]
    )
    assert np.allclose(roots, -alpha, atol=1e-5 * alpha)


def test_loop_gains_bott1971_and_override(client: TestClient, auth: dict[str, str]) -> None:
    body = client.post(
        "/api/v1/analysis/loop-gains", json={"earth": {"preset": "bott1971"}}, headers=auth
    ).json()
    assert body["schuler_frequency_rad_s"] == pytest.approx(1.204e-3, rel=1e-12)
    assert body["k_rn"] == pytest.approx(0.01 / 1.204e-3**2, rel=1e-12)
    override = client.post(
        "/api/v1/analysis/loop-gains",
        json={"earth": {"preset": "wgs84", "earth_rate_rad_s": 7.0e-5}},
        headers=auth,
    ).json()
    assert override["earth"]["earth_rate_rad_s"] == 7.0e-5
    assert override["k_n"] == pytest.approx((1 / 900) / (3 * 7.0e-5), rel=1e-12)  # α/(3Ω)


def test_error_budget_terms(client: TestClient, auth: dict[str, str]) -> None:
    request = {"latitude_deg": -35.0, "gyro_drift_east_deg_per_h": 0.03}
    body = client.post("/api/v1/analysis/error-budget", json=request, headers=auth).json()
    ns, ew, az = body["level_north_south"], body["level_east_west"], body["azimuth"]
    assert {"accel_bias", "gyro_drift", "latitude_error"} <= set(ns["terms_arcsec"])
    assert {"accel_bias", "azimuth_gyro_drift", "latitude_error"} <= set(ew["terms_arcsec"])
    assert {"east_gyro_drift", "azimuth_gyro_drift", "latitude_error"} <= set(az["terms_arcmin"])
    arcsec = math.pi / 180 / 3600
    assert ns["terms_arcsec"]["accel_bias"] == pytest.approx(1e-5 / arcsec, rel=1e-9)
    eps_e = 0.03 * math.pi / 180 / 3600
    psi = -eps_e / (OMEGA_WGS84 * math.cos(math.radians(-35.0)))  # eq 5.57
    assert az["terms_arcmin"]["east_gyro_drift"] == pytest.approx(psi / (arcsec * 60), rel=1e-9)
    for axis, key in ((ns, "terms_arcsec"), (ew, "terms_arcsec"), (az, "terms_arcmin")):
        rss_key = "rss_arcsec" if key == "terms_arcsec" else "rss_arcmin"
        assert axis[rss_key] >= max(abs(v) for v in axis[key].values())


def test_alignment_response_shape_and_end(client: TestClient, auth: dict[str, str]) -> None:
    request = {"latitude_deg": 40.0, "duration_s": 20000, "sample_interval_s": 10}
    body = client.post("/api/v1/analysis/alignment-response", json=request, headers=auth).json()
    n = len(body["time_s"])
    assert n == 2001
    assert body["time_s"][0] == 0 and body["time_s"][-1] == 20000
    for key in ("level_north_south_arcsec", "level_east_west_arcsec", "azimuth_arcmin"):
        assert len(body[key]) == n
    steady = body["steady_state"]
    assert body["azimuth_arcmin"][-1] == pytest.approx(
        sum(steady["azimuth"]["terms_arcmin"].values()),
        abs=1e-3,
    )
    assert body["azimuth_arcmin"][0] == pytest.approx(60.0, rel=1e-9)  # ψ0 = 1°


def test_alignment_response_sample_limit(client: TestClient, auth: dict[str, str]) -> None:
    request = {"latitude_deg": 40.0, "duration_s": 300000, "sample_interval_s": 1}
    r = client.post("/api/v1/analysis/alignment-response", json=request, headers=auth)
    assert r.status_code == 422
    assert "sample_interval_s" in r.json()["message"]
    assert "200000" in r.json()["message"]


def _p_accept_and_good(sx: float, a: float, sy: float) -> float:
    """Eq 7.9 by direct adaptive quadrature over x."""

    def inner(x: float) -> float:
        return stats.norm.pdf(x, scale=sx) * (
            stats.norm.cdf((a - x) / sy) - stats.norm.cdf((-a - x) / sy)
        )

    value, _ = integrate.quad(inner, -a, a, epsabs=1e-13, epsrel=1e-12)
    return float(value)


def test_acceptance_matches_quadrature(client: TestClient, auth: dict[str, str]) -> None:
    body = client.post(
        "/api/v1/analysis/acceptance",
        json={
            "platform_sigma_arcmin": 8.5,
            "acceptance_limit_arcmin": 8.5,
            "platforms_averaged": 64,
        },
        headers=auth,
    ).json()
    sy = 8.5 / 8
    assert body["table_sigma_arcmin"] == pytest.approx(sy)
    assert body["total_sigma_arcmin"] == pytest.approx(math.hypot(8.5, sy))
    joint = _p_accept_and_good(8.5, 8.5, sy)
    assert body["p_accept_and_good"] == pytest.approx(joint, abs=1e-9)
    assert body["p_accept_and_good"] <= body["p_accept"]  # Table IV's 64-row cannot hold
    assert body["p_good"] == pytest.approx(2 * stats.norm.cdf(1) - 1, abs=1e-12)
    assert body["false_accept"] == pytest.approx(body["p_accept"] - joint, abs=1e-9)
    assert body["false_reject"] == pytest.approx(body["p_good"] - joint, abs=1e-9)


def test_acceptance_options(client: TestClient, auth: dict[str, str]) -> None:
    body = client.post(
        "/api/v1/analysis/acceptance",
        json={"table_sigma_arcmin": 4.25, "target_false_accept": 0.005, "table_offset_arcmin": 3},
        headers=auth,
    ).json()
    assert body["platforms_averaged"] is None
    guard = body["recommended_guardband"]
    assert guard["status"] in {"solved", "zero_suffices", "unattainable"}
    if guard["status"] == "solved":
        assert guard["achieved"] == pytest.approx(0.005, rel=1e-4)
    assert body["given_table_offset"]["p_good"] == pytest.approx(body["p_good"])
    both = client.post(
        "/api/v1/analysis/acceptance",
        json={"table_sigma_arcmin": 4.25, "platforms_averaged": 4},
        headers=auth,
    )
    assert both.status_code == 422
    assert "not both" in both.json()["message"]


def test_platforms_required(client: TestClient, auth: dict[str, str]) -> None:
    body = client.post(
        "/api/v1/analysis/platforms-required",
        json={"platform_sigma_arcmin": 8.5, "half_interval_arcmin": 8.5, "confidence": 0.95},
        headers=auth,
    ).json()
    c = stats.norm.ppf(0.975)
    assert body["c"] == pytest.approx(c, rel=1e-12)
    assert body["platforms_exact"] == pytest.approx(c**2, rel=1e-12)
    assert body["platforms"] == math.ceil(c**2) == 4


@pytest.mark.parametrize(
    ("path", "payload", "field", "text"),
    [
        ("error-budget", {"latitude_deg": 86}, "latitude_deg", "less than or equal to 85"),
        ("error-budget", {}, "latitude_deg", "Field required"),
        ("error-budget", {"latitude_deg": 10, "colour": 1}, "colour", "Extra inputs"),
        (
            "acceptance",
            {"platforms_averaged": 0},
            "platforms_averaged",
            "greater than or equal to 1",
        ),
        ("platforms-required", {"confidence": 1.0}, "confidence", "0 < confidence ≤ 0.999999"),
        ("loop-gains", {"earth": {"preset": "mars"}}, "earth.preset", "'wgs84' or 'bott1971'"),
        ("alignment-response", {"latitude_deg": 1, "model": "x"}, "model", "'linear'"),
    ],
)
def test_validation_names_field_and_range(
    client: TestClient, auth: dict[str, str], path: str, payload: dict, field: str, text: str
) -> None:
    r = client.post(f"/api/v1/analysis/{path}", json=payload, headers=auth)
    assert r.status_code == 422, r.text
    message = r.json()["message"]
    assert field in message and text in message, message


@pytest.mark.parametrize(
    ("path", "payload", "field"),
    [
        ("loop-gains", {"level_time_constant_s": 1e-300}, "level_time_constant_s"),
        ("loop-gains", {"gyrocompass_time_constant_s": 1e-300}, "gyrocompass_time_constant_s"),
        ("loop-gains", {"earth": {"earth_rate_rad_s": 5e-324}}, "earth.earth_rate_rad_s"),
        ("loop-gains", {"earth": {"gravity_m_s2": 5e-324}}, "earth.gravity_m_s2"),
        (
            "alignment-response",
            {"latitude_deg": 1, "sample_interval_s": 5e-324},
            "sample_interval_s",
        ),
        (
            "alignment-response",
            {"latitude_deg": 1, "duration_s": 100, "sample_interval_s": 0.0005},
            "sample_interval_s",
        ),
        (
            "alignment-response",
            {"latitude_deg": 1, "duration_s": 10, "sample_interval_s": 20},
            "sample_interval_s",
        ),
        (
            "alignment-response",
            {
                "latitude_deg": 1,
                "model": "nonlinear",
                "duration_s": 864000,
                "sample_interval_s": 50,
            },
            "duration_s",
        ),
        (
            "alignment-response",
            {"latitude_deg": 1, "model": "nonlinear", "duration_s": 3600, "sample_interval_s": 0.1},
            "sample_interval_s",
        ),
        ("acceptance", {"acceptance_limit_arcmin": 5e-324}, "acceptance_limit_arcmin"),
        ("acceptance", {"platform_sigma_arcmin": 5e-324}, "platform_sigma_arcmin"),
        ("acceptance", {"guardband_arcmin": 20}, "guardband_arcmin"),
        ("acceptance", {"table_offset_sigma_arcmin": 1}, "table_offset_sigma_arcmin"),
        ("platforms-required", {"half_interval_arcmin": 1e-300}, "half_interval_arcmin"),
        ("platforms-required", {"confidence": 0.9999999999999999}, "confidence"),
        ("error-budget", {"latitude_deg": True}, "latitude_deg"),
        ("error-budget", {"latitude_deg": "38"}, "latitude_deg"),
        ("acceptance", {"platforms_averaged": True}, "platforms_averaged"),
        ("acceptance", {"platforms_averaged": 4.5}, "platforms_averaged"),
    ],
)
def test_extreme_or_mistyped_inputs_get_422(
    client: TestClient, auth: dict[str, str], path: str, payload: dict, field: str
) -> None:
    r = client.post(f"/api/v1/analysis/{path}", json=payload, headers=auth)
    assert r.status_code == 422, r.text
    message = r.json()["message"]
    assert message.startswith(field + ":") or f"; {field}:" in message, message
    assert len(message) < 400


def test_body_errors_are_explained(client: TestClient, auth: dict[str, str]) -> None:
    broken = client.post(
        "/api/v1/analysis/acceptance",
        content=b'{"platform_sigma_arcmin": 8.5,,}',
        headers={**auth, "content-type": "application/json"},
    )
    assert broken.status_code == 422
    assert broken.json()["message"].startswith("body: not valid JSON")
    plain = client.post(
        "/api/v1/analysis/error-budget",
        content=b'{"latitude_deg": 10}',
        headers={**auth, "content-type": "text/plain"},
    )
    assert plain.status_code == 422
    assert "Content-Type: application/json" in plain.json()["message"]


def test_non_finite_numbers_rejected(client: TestClient, auth: dict[str, str]) -> None:
    for literal in ("NaN", "Infinity", "-Infinity"):
        r = client.post(
            "/api/v1/analysis/error-budget",
            content=f'{{"latitude_deg": 10, "accel_bias_north_g": {literal}}}',
            headers={**auth, "content-type": "application/json"},
        )
        assert r.status_code == 422
        assert "accel_bias_north_g" in r.json()["message"]


_json_values = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**20), max_value=10**20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
    st.lists(st.integers(), max_size=2),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
)
_FIELDS = [
    "latitude_deg",
    "accel_bias_north_g",
    "gyro_drift_east_deg_per_h",
    "initial_azimuth_error_deg",
    "level_time_constant_s",
    "gyrocompass_time_constant_s",
    "duration_s",
    "sample_interval_s",
    "model",
    "earth",
    "platform_sigma_arcmin",
    "acceptance_limit_arcmin",
    "platforms_averaged",
    "table_sigma_arcmin",
    "guardband_arcmin",
    "half_interval_arcmin",
    "confidence",
    "initial_tilt_arcmin",
    "target_false_accept",
    "table_offset_arcmin",
    "junk",
]


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    path=st.sampled_from(
        ["loop-gains", "error-budget", "alignment-response", "acceptance", "platforms-required"]
    ),
    payload=st.dictionaries(st.sampled_from(_FIELDS), _json_values, max_size=6),
)
def test_no_input_gives_500(
    client: TestClient, auth: dict[str, str], path: str, payload: dict
) -> None:
    if path == "alignment-response":
        payload.setdefault("sample_interval_s", 50.0)
    r = client.post(
        f"/api/v1/analysis/{path}",
        content=json.dumps(payload),  # NaN and Infinity go out as JSON literals
        headers={**auth, "content-type": "application/json"},
    )
    assert r.status_code in (200, 422), (payload, r.status_code, r.text[:300])
