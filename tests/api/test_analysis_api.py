"""The analysis endpoints (API.md's five and the ones added since), checked against
independent computations."""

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
    # The characteristic polynomial has the triple root -alpha (5.68-5.70) and the level loop a
    # double root at -1/τ (5.65-5.67); the response's roots are those of the state matrices.
    roots = np.roots(
        [1, body["k_be"], w0**2 * body["k_re"], w0**2 * body["k_re"] * body["k_n"] * OMEGA_WGS84]
    )
    assert np.allclose(roots, -alpha, atol=1e-5 * alpha)
    assert body["gyrocompass_design_root_per_s"] == pytest.approx(-alpha, rel=1e-15)
    assert body["level_design_root_per_s"] == pytest.approx(-0.1, rel=1e-15)
    gyro = [complex(r["real_per_s"], r["imag_per_s"]) for r in body["gyrocompass_roots_per_s"]]
    level = [complex(r["real_per_s"], r["imag_per_s"]) for r in body["level_roots_per_s"]]
    assert len(gyro) == 3 and len(level) == 2
    assert all(abs(z + alpha) <= 1e-4 * alpha for z in gyro)
    assert all(abs(z + 0.1) <= 1e-6 for z in level)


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
        unit = key.removeprefix("terms_")
        terms = axis[key]
        assert axis[f"rss_{unit}"] == pytest.approx(math.sqrt(sum(v * v for v in terms.values())))
        assert axis[f"steady_state_{unit}"] == pytest.approx(sum(terms.values()), abs=1e-12)
        total = sum(v * v for v in terms.values())
        for name, value in terms.items():
            assert axis["variance_percent"][name] == pytest.approx(100 * value**2 / total)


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


def _p_accept_and_good(sx: float, a: float, sy: float, b: float | None = None) -> float:
    """Eq 7.9 by direct adaptive quadrature over x (accepting when |z| ≤ b, default a)."""
    b = a if b is None else b

    def inner(x: float) -> float:
        return stats.norm.pdf(x, scale=sx) * (
            stats.norm.cdf((b - x) / sy) - stats.norm.cdf((-b - x) / sy)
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
    # Without a guardband the false-accept risk P(A) − P(A,G) is above the target (so the
    # status must be "solved"); at the returned guardband it meets it, and 0.01′ less does not.
    sx, a, sy = 8.5, 17.0, 4.25
    sz = math.hypot(sx, sy)

    def false_accept(g: float) -> float:
        p_accept = 2 * stats.norm.cdf((a - g) / sz) - 1
        return p_accept - _p_accept_and_good(sx, a, sy, a - g)

    assert false_accept(0.0) > 0.005
    assert guard["status"] == "solved"
    g = guard["guardband_arcmin"]
    assert 0 < g < a
    assert false_accept(g) == pytest.approx(0.005, rel=1e-6)
    assert false_accept(g - 0.01) > 0.005
    assert guard["achieved"] == pytest.approx(false_accept(g), rel=1e-6)
    loose = client.post(
        "/api/v1/analysis/acceptance",
        json={"table_sigma_arcmin": 4.25, "target_false_accept": 0.05},
        headers=auth,
    ).json()["recommended_guardband"]
    assert false_accept(0.0) <= 0.05
    assert loose["status"] == "zero_suffices" and loose["guardband_arcmin"] == 0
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


def test_alignment_response_samples(client: TestClient, auth: dict[str, str]) -> None:
    request = {"latitude_deg": 10.0, "duration_s": 100, "sample_interval_s": 30}
    body = client.post("/api/v1/analysis/alignment-response", json=request, headers=auth).json()
    assert body["time_s"] == [0, 30, 60, 90, 100]
    assert body["samples"] == 5


def test_readout_combination_is_thesis_6_3_6_4(client: TestClient, auth: dict[str, str]) -> None:
    """The RSS of platform, pickoff synchro (6′), device and mounting, per device."""
    request = {"latitude_deg": 40.0, "earth": {"preset": "bott1971"}}
    budget = client.post("/api/v1/analysis/error-budget", json=request, headers=auth).json()
    body = client.post(
        "/api/v1/analysis/readout-combination",
        json={**request, "mounting_repeatability_arcsec": 0},
        headers=auth,
    ).json()
    devices = {d["readout_device"]: d for d in body["devices"]}
    assert list(devices) == ["synchro_bridge", "angle_indicator"]
    platform = budget["azimuth"]["rss_arcmin"]
    for device, error in (("synchro_bridge", 10 / 60), ("angle_indicator", 6.0)):
        d = devices[device]
        assert d["readout_device_arcmin"] == pytest.approx(error)
        assert d["azimuth"]["total_arcmin"] == pytest.approx(
            math.sqrt(platform**2 + 6.0**2 + error**2), rel=1e-12
        )
        latitude = abs(budget["azimuth"]["terms_arcmin"]["latitude_error"])
        assert d["azimuth"]["fixed_floor_arcmin"] == pytest.approx(math.hypot(latitude, error))
        level = max(
            math.sqrt((budget[axis]["rss_arcsec"] / 60) ** 2 + 6.0**2 + error**2)
            for axis in ("level_north_south", "level_east_west")
        )
        assert d["level_arcmin"] == pytest.approx(level, rel=1e-12)
    assert devices["synchro_bridge"]["azimuth"]["total_arcmin"] == pytest.approx(8.5, abs=0.1)
    assert devices["angle_indicator"]["azimuth"]["total_arcmin"] == pytest.approx(10.4, abs=0.1)
    one = client.post(
        "/api/v1/analysis/readout-combination",
        json={"latitude_deg": 0, "readout_devices": ["angle_indicator"]},
        headers=auth,
    ).json()
    assert [d["readout_device"] for d in one["devices"]] == ["angle_indicator"]
    assert one["devices"][0]["azimuth"]["mounting_arcmin"] == pytest.approx(20 / 60)


def test_small_angle_linear_rows_follow_the_closed_form(
    client: TestClient, auth: dict[str, str]
) -> None:
    """With ψ₀ the only error, linear ψ(T) = ψ₀ e^(−αT)(1 + αT + (αT)²/2) (inverse of 4.6)."""
    zero = {
        "accel_bias_north_g": 0,
        "accel_bias_east_g": 0,
        "gyro_drift_north_deg_per_h": 0,
        "gyro_drift_east_deg_per_h": 0,
        "gyro_drift_azimuth_deg_per_h": 0,
        "latitude_error_arcmin": 0,
        "gyro_misalignment_arcsec": 0,
    }
    request = {
        "latitude_deg": 40.0,
        **zero,
        "initial_azimuth_errors_deg": [0.5, 2.0],
        "duration_s": 2700,
        "sample_interval_s": 30,
    }
    body = client.post("/api/v1/analysis/small-angle", json=request, headers=auth).json()
    assert body["duration_min"] == 45 and body["settle_tolerance_arcmin"] == 1
    at = 2700 / 900
    for row, psi0 in zip(body["rows"], (0.5, 2.0), strict=True):
        assert row["initial_azimuth_deg"] == psi0
        expected = psi0 * 60 * math.exp(-at) * (1 + at + at**2 / 2)
        assert row["linear_final"]["azimuth_arcmin"] == pytest.approx(expected, rel=1e-9)
        # A rough alignment this small: the nonlinear model agrees closely.
        assert row["nonlinear_final"]["azimuth_arcmin"] == pytest.approx(expected, rel=0.05)
        diff = row["nonlinear_final"]["azimuth_arcmin"] - row["linear_final"]["azimuth_arcmin"]
        assert row["final_difference"]["azimuth_arcmin"] == pytest.approx(diff, abs=1e-12)
        assert row["small_angle_holds"] == (row["max_azimuth_difference_arcmin"] <= 1)
        for model in ("linear", "nonlinear"):
            s, m = row[f"settling_time_{model}_s"], row[f"settling_time_{model}_min"]
            assert (s is None and m is None) or m == pytest.approx(s / 60)


def test_acceptance_curve_points_equal_acceptance(client: TestClient, auth: dict[str, str]) -> None:
    request = {
        "platform_sigma_arcmin": 8.5,
        "acceptance_limit_arcmin": 8.5,
        "guardband_arcmin": 0.5,
    }
    curve = client.post(
        "/api/v1/analysis/acceptance-curve",
        json={**request, "platforms_averaged": [1, 4, 64]},
        headers=auth,
    ).json()
    assert curve["platforms_averaged"] == [1, 4, 64]
    for i, n in enumerate((1, 4, 64)):
        assert curve["table_sigma_arcmin"][i] == pytest.approx(8.5 / math.sqrt(n))
        joint = _p_accept_and_good(8.5, 8.5, 8.5 / math.sqrt(n), 8.0)
        assert curve["p_accept_and_good"][i] == pytest.approx(joint, abs=1e-9)
        assert curve["p_accept_given_good"][i] == pytest.approx(joint / curve["p_good"], abs=1e-9)
        point = client.post(
            "/api/v1/analysis/acceptance", json={**request, "platforms_averaged": n}, headers=auth
        ).json()
        for key in ("p_accept", "p_accept_given_good", "p_accept_given_bad", "false_accept"):
            assert curve[key][i] == point[key]
    default = client.post("/api/v1/analysis/acceptance-curve", headers=auth).json()
    assert default["platforms_averaged"][0] == 1 and default["platforms_averaged"][-1] == 64


def test_platforms_required_curve_is_c_sigma_over_root_n(
    client: TestClient, auth: dict[str, str]
) -> None:
    body = client.post(
        "/api/v1/analysis/platforms-required-curve",
        json={"platform_sigma_arcmin": 6.0, "confidences": [0.9, 0.999], "max_platforms": 10},
        headers=auth,
    ).json()
    assert body["platforms"] == list(range(1, 11))
    for curve, gamma in zip(body["curves"], (0.9, 0.999), strict=True):
        c = stats.norm.ppf((1 + gamma) / 2)
        assert curve["confidence"] == gamma and curve["c"] == pytest.approx(c, rel=1e-12)
        expected = [c * 6.0 / math.sqrt(n) for n in range(1, 11)]
        assert curve["half_interval_arcmin"] == pytest.approx(expected, rel=1e-12)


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
        ("small-angle", {"latitude_deg": 1, "duration_s": 30000}, "duration_s", "21600"),
        ("small-angle", {"latitude_deg": 86}, "latitude_deg", "less than or equal to 85"),
        (
            "small-angle",
            {"latitude_deg": 1, "initial_azimuth_errors_deg": [50]},
            "initial_azimuth_errors_deg",
            "less than or equal to 45",
        ),
        (
            "readout-combination",
            {"latitude_deg": 1, "readout_devices": ["x"]},
            "readout_devices",
            "'synchro_bridge'",
        ),
        (
            "readout-combination",
            {"latitude_deg": 1, "readout_devices": ["synchro_bridge", "synchro_bridge"]},
            "readout_devices",
            "once",
        ),
        (
            "acceptance-curve",
            {"platforms_averaged": [0]},
            "platforms_averaged",
            "greater than or equal to 1",
        ),
        (
            "acceptance-curve",
            {"guardband_arcmin": 20},
            "guardband_arcmin",
            "less than acceptance_limit",
        ),
        (
            "platforms-required-curve",
            {"confidences": [1.0]},
            "confidences",
            "less than or equal to 0.999999",
        ),
        (
            "platforms-required-curve",
            {"max_platforms": 0},
            "max_platforms",
            "1 ≤ max_platforms ≤ 10000",
        ),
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
        [
            "loop-gains",
            "error-budget",
            "alignment-response",
            "acceptance",
            "platforms-required",
            "readout-combination",
            "acceptance-curve",
            "platforms-required-curve",
        ]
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
