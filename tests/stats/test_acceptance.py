"""Tests of app.stats.acceptance against independent computations (quadrature, MVN CDF, MC)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy import integrate, special, stats

from app.stats.acceptance import (
    acceptance_curve,
    acceptance_given_table_offset,
    acceptance_probabilities,
    guardband_for_false_accept,
    p_accept_and_good_midpoint,
    table_sigma_from_platforms,
)

PROBABILITY_FIELDS = (
    "p_good",
    "p_bad",
    "p_accept",
    "p_accept_and_good",
    "p_accept_given_good",
    "p_accept_given_bad",
    "false_accept",
    "false_reject",
)


def quad_joint(sx: float, a: float, sy: float, b: float, mu: float = 0.0) -> float:
    """Eq 7.11 integrated over x with adaptive Gauss–Kronrod (scipy.integrate.quad)."""

    def integrand(x: float) -> float:
        density = math.exp(-0.5 * (x / sx) ** 2) / (sx * math.sqrt(2.0 * math.pi))
        return density * (special.ndtr((b - mu - x) / sy) - special.ndtr((-b - mu - x) / sy))

    # Break at the edges of the acceptance band and a few σy either side of them.
    edges = [e + d * sy for e in (b - mu, -b - mu) for d in (-8, -2, 0, 2, 8)]
    points = sorted(p for p in edges if -a < p < a)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        value, _ = integrate.quad(
            integrand, -a, a, points=points or None, epsabs=1e-15, epsrel=1e-13, limit=500
        )
    return value


def quad_joint_over_y(sx: float, a: float, sy: float, b: float) -> float:
    """The same probability integrated over the table error y instead (a second formulation)."""

    def integrand(y: float) -> float:
        lo = max(-a, -b - y) / sx
        hi = min(a, b - y) / sx
        inner = special.ndtr(hi) - special.ndtr(lo) if hi > lo else 0.0
        return math.exp(-0.5 * (y / sy) ** 2) / (sy * math.sqrt(2.0 * math.pi)) * inner

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        value, _ = integrate.quad(
            integrand,
            -(a + b),
            a + b,
            points=sorted(p for p in {a - b, b - a, 0.0, -8 * sy, 8 * sy} if abs(p) < a + b),
            epsabs=1e-15,
            epsrel=1e-13,
            limit=500,
        )
    return value


THESIS_CASES = [(8.5, a, 8.5 / math.sqrt(n)) for a in (17.0, 8.5) for n in (1, 4, 16, 64)]


@pytest.mark.parametrize(("sx", "a", "sy"), THESIS_CASES)
@pytest.mark.parametrize("g", [0.0, 2.0, 6.0])
def test_joint_matches_quadrature_tightly(sx: float, a: float, sy: float, g: float) -> None:
    r = acceptance_probabilities(sx, a, sy, g)
    assert r.p_accept_and_good == pytest.approx(quad_joint(sx, a, sy, a - g), abs=1e-13)
    assert r.p_accept_and_good == pytest.approx(quad_joint_over_y(sx, a, sy, a - g), abs=1e-13)


@settings(max_examples=150, deadline=None)
@given(
    sx=st.floats(0.1, 50.0),
    a_ratio=st.floats(0.01, 6.0),
    s_ratio=st.floats(0.001, 5.0),
    g_frac=st.floats(0.0, 0.95),
)
def test_joint_matches_quadrature_property(
    sx: float, a_ratio: float, s_ratio: float, g_frac: float
) -> None:
    a, sy = a_ratio * sx, s_ratio * sx
    b = a * (1.0 - g_frac)
    r = acceptance_probabilities(sx, a, sy, a - b)
    assert r.p_accept_and_good == pytest.approx(quad_joint(sx, a, sy, b), abs=1e-12)


@pytest.mark.parametrize(("sx", "a", "sy"), THESIS_CASES)
def test_joint_matches_multivariate_normal_cdf(sx: float, a: float, sy: float) -> None:
    sz2 = sx**2 + sy**2
    cov = [[sx**2, sx**2], [sx**2, sz2]]
    mvn = stats.multivariate_normal(mean=[0.0, 0.0], cov=cov)
    reference = mvn.cdf([a, a], lower_limit=[-a, -a])
    r = acceptance_probabilities(sx, a, sy)
    assert r.p_accept_and_good == pytest.approx(reference, abs=1e-6)


@pytest.mark.parametrize(("sx", "a", "sy", "g"), [(8.5, 17.0, 4.25, 0.0), (8.5, 8.5, 8.5, 1.5)])
def test_all_probabilities_against_monte_carlo(sx: float, a: float, sy: float, g: float) -> None:
    rng = np.random.default_rng(20240611)
    n = 400_000
    x = rng.normal(0.0, sx, n)
    z = x + rng.normal(0.0, sy, n)
    good = np.abs(x) <= a
    accept = np.abs(z) <= a - g
    r = acceptance_probabilities(sx, a, sy, g)
    estimates = {
        "p_good": (good.mean(), n),
        "p_accept": (accept.mean(), n),
        "p_accept_and_good": ((accept & good).mean(), n),
        "false_accept": ((accept & ~good).mean(), n),
        "false_reject": ((~accept & good).mean(), n),
        "p_accept_given_good": (accept[good].mean(), int(good.sum())),
        "p_accept_given_bad": (accept[~good].mean(), int((~good).sum())),
    }
    for name, (estimate, count) in estimates.items():
        p = getattr(r, name)
        se = math.sqrt(max(p * (1.0 - p), 1e-12) / count)
        assert abs(estimate - p) < 5.0 * se, name


def test_perfect_table() -> None:
    r = acceptance_probabilities(8.5, 17.0, 0.0)
    assert r.p_accept == r.p_good
    assert r.p_accept_and_good == r.p_good
    assert r.false_accept == 0.0
    assert r.false_reject == 0.0
    assert r.p_accept_given_good == 1.0
    assert r.p_accept_given_bad == 0.0
    assert r.total_sigma_arcmin == 8.5
    # With a guardband and a perfect table the good-but-rejected band is |x| in (a - g, a].
    r = acceptance_probabilities(8.5, 17.0, 0.0, 4.0)
    expected = math.erf(17 / 8.5 / math.sqrt(2)) - math.erf(13 / 8.5 / math.sqrt(2))
    assert r.false_reject == pytest.approx(expected, abs=1e-15)


@pytest.mark.parametrize("g", [17.0, 20.0, 1e6])
def test_guardband_at_or_beyond_the_limit_accepts_nothing(g: float) -> None:
    r = acceptance_probabilities(8.5, 17.0, 4.25, g)
    assert r.test_limit_arcmin == 0.0
    assert r.p_accept == r.p_accept_and_good == r.false_accept == 0.0
    assert r.p_accept_given_good == r.p_accept_given_bad == 0.0
    assert r.false_reject == r.p_good


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"platform_sigma_arcmin": 0.0}, "platform_sigma_arcmin"),
        ({"platform_sigma_arcmin": -1.0}, "platform_sigma_arcmin"),
        ({"platform_sigma_arcmin": math.nan}, "platform_sigma_arcmin"),
        ({"acceptance_limit_arcmin": 0.0}, "acceptance_limit_arcmin"),
        ({"acceptance_limit_arcmin": math.inf}, "acceptance_limit_arcmin"),
        ({"table_sigma_arcmin": -0.1}, "table_sigma_arcmin"),
        ({"table_sigma_arcmin": math.inf}, "table_sigma_arcmin"),
        ({"guardband_arcmin": -1.0}, "guardband_arcmin"),
        ({"guardband_arcmin": math.nan}, "guardband_arcmin"),
    ],
)
def test_invalid_inputs_name_the_field(kwargs: dict[str, float], name: str) -> None:
    args = {
        "platform_sigma_arcmin": 8.5,
        "acceptance_limit_arcmin": 17.0,
        "table_sigma_arcmin": 4.25,
        "guardband_arcmin": 0.0,
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        acceptance_probabilities(**args)


def test_bool_is_rejected() -> None:
    with pytest.raises(ValueError, match="platform_sigma_arcmin"):
        acceptance_probabilities(True, 17.0, 4.25)


# The ends of every range explicitly (Hypothesis also tries them, but not at every setting),
# so fewer drawn examples still reach the extreme ratios where the tail methods take over.
@settings(max_examples=100, deadline=None)
@given(
    sx=st.floats(1e-6, 1e6),
    a_ratio=st.floats(1e-8, 1e4),
    s_ratio=st.floats(0.0, 1e6),
    g_frac=st.floats(0.0, 1.5),
)
@example(sx=1e-6, a_ratio=1e-8, s_ratio=0.0, g_frac=0.0)
@example(sx=1e6, a_ratio=1e4, s_ratio=1e6, g_frac=1.5)
@example(sx=1.0, a_ratio=1e4, s_ratio=0.0, g_frac=1.0)
@example(sx=1.0, a_ratio=1e4, s_ratio=1e-3, g_frac=0.0)
@example(sx=1e6, a_ratio=1e-8, s_ratio=1e6, g_frac=0.5)
def test_identities_and_no_nans(sx: float, a_ratio: float, s_ratio: float, g_frac: float) -> None:
    a = a_ratio * sx
    r = acceptance_probabilities(sx, a, s_ratio * sx, g_frac * a)
    for name in PROBABILITY_FIELDS:
        value = getattr(r, name)
        assert math.isfinite(value), name
        assert 0.0 <= value <= 1.0, name
    assert r.p_accept_and_good <= min(r.p_good, r.p_accept) + 1e-15
    assert r.p_accept_and_good >= r.p_good + r.p_accept - 1.0 - 1e-15
    assert r.p_good + r.p_bad == pytest.approx(1.0, abs=1e-15)
    assert r.false_reject == pytest.approx(r.p_good - r.p_accept_and_good, abs=1e-15)


@settings(max_examples=100, deadline=None)
@given(
    a_ratio=st.floats(0.2, 4.0),
    s_ratio=st.floats(0.01, 3.0),
    g1=st.floats(0, 1),
    dg=st.floats(0, 1),
)
def test_acceptance_shrinks_with_the_guardband(
    a_ratio: float, s_ratio: float, g1: float, dg: float
) -> None:
    a = a_ratio
    r1 = acceptance_probabilities(1.0, a, s_ratio, g1 * a)
    r2 = acceptance_probabilities(1.0, a, s_ratio, min(g1 + dg, 1.0) * a)
    assert r2.p_accept <= r1.p_accept + 1e-15
    assert r2.false_accept <= r1.false_accept + 1e-15
    assert r2.false_reject >= r1.false_reject - 1e-15


def test_more_platforms_improve_discrimination() -> None:
    for a in (17.0, 8.5):
        results = [
            acceptance_probabilities(8.5, a, table_sigma_from_platforms(8.5, n))
            for n in (1, 4, 16, 64)
        ]
        given_good = [r.p_accept_given_good for r in results]
        given_bad = [r.p_accept_given_bad for r in results]
        assert given_good == sorted(given_good)
        assert given_bad == sorted(given_bad, reverse=True)


def tail_conditional_reference(sx: float, a: float, sy: float, b: float) -> float:
    """P(A | Ḡ) integrating over y, with each tail interval taken relative to Q(a/σx)."""
    h = a / sx
    log_q = float(special.log_ndtr(-h))

    def ratio_upper(lo: float, hi: float) -> float:
        # P(lo <= X/σx <= hi) / Q(h) for lo >= h
        if hi <= lo:
            return 0.0
        return math.exp(float(special.log_ndtr(-lo)) - log_q) - math.exp(
            float(special.log_ndtr(-hi)) - log_q
        )

    def integrand(y: float) -> float:
        upper = ratio_upper(h, (b - y) / sx)  # X > a and X + y <= b
        lower = ratio_upper(h, (b + y) / sx)  # X < -a and X + y >= -b, by symmetry
        density = math.exp(-0.5 * (y / sy) ** 2) / (sy * math.sqrt(2.0 * math.pi))
        return density * 0.5 * (upper + lower)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        value, _ = integrate.quad(
            integrand, -40 * sy, 40 * sy, points=[b - a, a - b], epsabs=0, epsrel=1e-12, limit=500
        )
    return value


@pytest.mark.parametrize(("a_ratio", "s_ratio"), [(5.0, 1.0), (6.0, 0.25), (8.0, 0.5), (12.0, 2.0)])
def test_rare_bad_platforms_conditional_is_accurate(a_ratio: float, s_ratio: float) -> None:
    r = acceptance_probabilities(1.0, a_ratio, s_ratio)
    reference = tail_conditional_reference(1.0, a_ratio, s_ratio, a_ratio)
    assert r.p_accept_given_bad == pytest.approx(reference, rel=1e-8)
    assert r.false_accept == pytest.approx(reference * r.p_bad, rel=1e-8)


def test_conditional_given_bad_is_continuous_across_the_method_switch() -> None:
    h_switch = math.sqrt(2.0) * float(special.erfcinv(1e-6))
    below = acceptance_probabilities(1.0, h_switch * (1 - 1e-9), 0.7)
    above = acceptance_probabilities(1.0, h_switch * (1 + 1e-9), 0.7)
    assert below.p_bad > 1e-6 > above.p_bad
    assert below.p_accept_given_bad == pytest.approx(above.p_accept_given_bad, rel=2e-7)


def test_tiny_acceptance_limit_conditional_given_good() -> None:
    # a -> 0: P(A | G) -> P(|Y| <= a) since X is pinned near 0.
    a = 1e-9
    r = acceptance_probabilities(1.0, a, 1.0)
    assert r.p_accept_given_good == pytest.approx(math.erf(a / math.sqrt(2)), rel=1e-6)


# ---------------------------------------------------------------------------- given an offset


@settings(max_examples=100, deadline=None)
@given(
    a_ratio=st.floats(0.05, 6.0),
    mu_ratio=st.floats(-4.0, 4.0),
    s_ratio=st.floats(0.001, 5.0),
    g_frac=st.floats(0.0, 0.9),
)
def test_offset_joint_matches_quadrature(
    a_ratio: float, mu_ratio: float, s_ratio: float, g_frac: float
) -> None:
    sx = 8.5
    a, mu, tau = a_ratio * sx, mu_ratio * sx, s_ratio * sx
    b = a * (1 - g_frac)
    r = acceptance_given_table_offset(sx, a, mu, tau, a - b)
    assert r.p_accept_and_good == pytest.approx(quad_joint(sx, a, tau, b, mu), abs=1e-12)
    expected_accept = special.ndtr((b - mu) / r.total_sigma_arcmin) - special.ndtr(
        (-b - mu) / r.total_sigma_arcmin
    )
    assert r.p_accept == pytest.approx(expected_accept, abs=1e-14)


def test_offset_zero_matches_average_over_tables() -> None:
    for sy in (0.5, 4.25, 8.5):
        r0 = acceptance_given_table_offset(8.5, 17.0, 0.0, sy, 1.0)
        r1 = acceptance_probabilities(8.5, 17.0, sy, 1.0)
        for name in PROBABILITY_FIELDS:
            assert getattr(r0, name) == pytest.approx(getattr(r1, name), abs=1e-14), name


def test_offset_sign_symmetry_and_exact_offset() -> None:
    plus = acceptance_given_table_offset(8.5, 17.0, 3.0, 2.0)
    minus = acceptance_given_table_offset(8.5, 17.0, -3.0, 2.0)
    for name in PROBABILITY_FIELDS:
        assert getattr(plus, name) == pytest.approx(getattr(minus, name), abs=1e-14)
    exact = acceptance_given_table_offset(8.5, 17.0, 3.0, 0.0)
    expected = special.ndtr(14.0 / 8.5) - special.ndtr(-17.0 / 8.5)
    assert exact.p_accept_and_good == pytest.approx(expected, abs=1e-15)
    assert exact.p_accept == pytest.approx(special.ndtr(14 / 8.5) - special.ndtr(-20 / 8.5))


def test_offset_monte_carlo() -> None:
    rng = np.random.default_rng(7)
    n = 400_000
    sx, a, mu, tau = 8.5, 17.0, 6.0, 2.5
    x = rng.normal(0.0, sx, n)
    z = x + rng.normal(mu, tau, n)
    good, accept = np.abs(x) <= a, np.abs(z) <= a
    r = acceptance_given_table_offset(sx, a, mu, tau)
    for name, estimate, count in (
        ("p_accept_given_good", accept[good].mean(), good.sum()),
        ("p_accept_given_bad", accept[~good].mean(), (~good).sum()),
        ("false_accept", (accept & ~good).mean(), n),
    ):
        p = getattr(r, name)
        assert abs(estimate - p) < 5 * math.sqrt(p * (1 - p) / count), name


@settings(max_examples=75, deadline=None)
@given(
    a_ratio=st.floats(1e-6, 1e3),
    mu_ratio=st.floats(-1e3, 1e3),
    s_ratio=st.floats(0.0, 1e3),
    g_frac=st.floats(0.0, 1.2),
)
@example(a_ratio=1e-6, mu_ratio=-1e3, s_ratio=0.0, g_frac=0.0)
@example(a_ratio=1e3, mu_ratio=1e3, s_ratio=1e3, g_frac=1.2)
@example(a_ratio=1e3, mu_ratio=0.0, s_ratio=0.0, g_frac=0.0)
@example(a_ratio=1e3, mu_ratio=1.0, s_ratio=1e-3, g_frac=0.0)
@example(a_ratio=1e-6, mu_ratio=0.0, s_ratio=1e3, g_frac=0.9)
def test_offset_no_nans(a_ratio: float, mu_ratio: float, s_ratio: float, g_frac: float) -> None:
    r = acceptance_given_table_offset(1.0, a_ratio, mu_ratio, s_ratio, g_frac * a_ratio)
    for name in PROBABILITY_FIELDS:
        value = getattr(r, name)
        assert math.isfinite(value) and 0.0 <= value <= 1.0, name


# ---------------------------------------------------------------------------- midpoint sum


def test_midpoint_sum_is_the_direct_sum_and_converges() -> None:
    sx, a, sy, dx = 8.5, 17.0, 4.25, 1.7
    n = round(2 * a / dx)
    total = 0.0
    for i in range(1, n + 1):
        x = -a + (i - 0.5) * dx
        kappa = x / sx
        inner = 0.5 * (
            math.erf((a - x) / sy / math.sqrt(2)) - math.erf((-a - x) / sy / math.sqrt(2))
        )
        total += math.exp(-kappa * kappa / 2) / math.sqrt(2 * math.pi) * inner * dx / sx
    assert p_accept_and_good_midpoint(sx, a, sy, dx) == pytest.approx(total, abs=1e-15)
    exact = acceptance_probabilities(sx, a, sy).p_accept_and_good
    errors = [abs(p_accept_and_good_midpoint(sx, a, sy, 2 * a / m) - exact) for m in (10, 20, 40)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < errors[1] / 3  # second-order convergence of the midpoint rule


def test_midpoint_perfect_table_and_validation() -> None:
    assert p_accept_and_good_midpoint(8.5, 17.0, 0.0, 1.0) == pytest.approx(
        math.erf(2 / math.sqrt(2)), abs=2e-3
    )
    assert p_accept_and_good_midpoint(8.5, 17.0, 4.25, 1.0, guardband_arcmin=17.0) == 0.0
    with pytest.raises(ValueError, match="dx_arcmin"):
        p_accept_and_good_midpoint(8.5, 17.0, 4.25, 0.0)


def test_table_sigma_from_platforms() -> None:
    assert [table_sigma_from_platforms(8.5, n) for n in (1, 4, 16, 64)] == [
        8.5,
        4.25,
        2.125,
        1.0625,
    ]
    with pytest.raises(ValueError, match="platforms_averaged"):
        table_sigma_from_platforms(8.5, 0)
    with pytest.raises(ValueError, match="platforms_averaged"):
        table_sigma_from_platforms(8.5, 2.5)  # type: ignore[arg-type]


# ---------------------------------------------------------------------------- guardband


@pytest.mark.parametrize("risk", ["joint", "given_bad"])
@pytest.mark.parametrize("target", [0.005, 0.001, 1e-5])
def test_guardband_root(risk: str, target: float) -> None:
    sx, a, sy = 8.5, 17.0, 4.25
    s = guardband_for_false_accept(sx, a, sy, target, risk=risk)  # type: ignore[arg-type]
    assert s.status == "solved"
    assert 0.0 < s.guardband_arcmin < a
    assert s.achieved <= target
    assert s.achieved == pytest.approx(target, rel=1e-6)
    just_less = acceptance_probabilities(sx, a, sy, s.guardband_arcmin * (1 - 1e-6))
    value = just_less.false_accept if risk == "joint" else just_less.p_accept_given_bad
    assert value > target
    assert s.acceptance.guardband_arcmin == s.guardband_arcmin


def test_guardband_statuses() -> None:
    zero = guardband_for_false_accept(8.5, 17.0, 4.25, 0.05)
    assert zero.status == "zero_suffices" and zero.guardband_arcmin == 0.0
    assert "No guardband needed" in zero.message
    capped = guardband_for_false_accept(8.5, 17.0, 8.5, 1e-6, max_guardband_arcmin=2.0)
    assert capped.status == "unattainable" and capped.guardband_arcmin == 2.0
    assert capped.achieved > 1e-6 and "not attainable" in capped.message
    perfect = guardband_for_false_accept(8.5, 17.0, 0.0, 1e-9)
    assert perfect.status == "zero_suffices"
    offset = guardband_for_false_accept(8.5, 17.0, 2.0, 0.005, table_offset_arcmin=4.0)
    assert offset.status == "solved" and offset.acceptance.table_offset_arcmin == 4.0


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"target_false_accept": 0.0}, "target_false_accept"),
        ({"target_false_accept": 1.0}, "target_false_accept"),
        ({"max_guardband_arcmin": 18.0}, "max_guardband_arcmin"),
        ({"max_guardband_arcmin": -1.0}, "max_guardband_arcmin"),
        ({"risk": "conditional"}, "risk"),
    ],
)
def test_guardband_invalid(kwargs: dict[str, object], name: str) -> None:
    args: dict[str, object] = {
        "platform_sigma_arcmin": 8.5,
        "acceptance_limit_arcmin": 17.0,
        "table_sigma_arcmin": 4.25,
        "target_false_accept": 0.01,
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        guardband_for_false_accept(**args)  # type: ignore[arg-type]


def test_acceptance_curve_points_match_quadrature() -> None:
    sx, a, g = 8.5, 17.0, 1.5
    counts = (1, 3, 16, 64)
    curve = acceptance_curve(sx, a, counts, g)
    assert curve.platforms_averaged == counts
    p_good = math.erf(a / sx / math.sqrt(2.0))
    for n, r in zip(counts, curve.results, strict=True):
        sy = sx / math.sqrt(n)
        assert r.table_sigma_arcmin == pytest.approx(sy, rel=1e-15)
        joint = quad_joint(sx, a, sy, a - g)
        assert r.p_accept_given_good == pytest.approx(joint / p_good, abs=1e-10)
    with pytest.raises(ValueError, match="platforms_averaged"):
        acceptance_curve(sx, a, ())
    with pytest.raises(ValueError, match="platforms_averaged"):
        acceptance_curve(sx, a, (0,))
