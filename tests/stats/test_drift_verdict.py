"""The gyro drift test's verdict is as certain as its runs are (finding 1e).

Independent computation: the short-term drift is simulated here as the Gauss–Markov process of
the data sheet by its own exact AR(1) recursion (not :func:`app.stats.gauss_markov.gauss_markov_step`),
integrated into the chart's angle and fitted by least squares (``numpy.polyfit``), as a drift
run does. The fraction of in-spec gyros (the worst case: the long-run drift at the limit) that
the verdict fails must be the false-fail probability the analysis claims; the tolerance is
4 standard errors of the Monte Carlo's binomial count (seeded).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from app.stats.gauss_markov import (
    footnote_process,
    run_length_for_resolution,
    slope_average_variance,
)
from app.stats.platform_tests import COVERAGE_FACTOR, gyro_drift_test

LIMIT = 0.02  # Table II, level gyros, °/h
SIGMA, CORR_S = footnote_process(LIMIT)  # the data sheet's process (°/h, s)
RUN_S, STEP_S, RUNS = 900.0, 3.0, 8000


def _run_slopes(seed: int) -> np.ndarray:
    """Least-squares chart slopes (°/h) of RUNS independent runs of the process."""
    rng = np.random.default_rng(seed)
    n = int(RUN_S / STEP_S) + 1
    phi = math.exp(-STEP_S / CORR_S)
    z = rng.standard_normal((RUNS, n))
    z[:, 0] *= SIGMA  # stationary start
    z[:, 1:] *= SIGMA * math.sqrt(1.0 - phi * phi)
    m = signal.lfilter([1.0], [1.0, -phi], z, axis=1)  # m_k = φ m_{k−1} + e_k
    # the angle drifted: trapezoid integral of the rate (error O((h/T)²), h/T ≈ 0.005)
    theta = np.concatenate(
        [np.zeros((RUNS, 1)), np.cumsum(0.5 * (m[:, 1:] + m[:, :-1]) * STEP_S, axis=1)], axis=1
    )
    t = np.arange(n) * STEP_S
    return np.polyfit(t, theta.T, 1)[0]


def _judge(drift: float, wander: float, **kw: float) -> object:
    return gyro_drift_test(
        "north", drift, 0.0, 0.0, 0.0, 0.0, None, 40.0, LIMIT, 0.0,
        wander_std_error_deg_per_h=wander, table_tilt_deg=0.0, **kw,
    )  # fmt: skip


def test_the_wander_std_error_is_the_spread_of_simulated_run_slopes() -> None:
    b = _run_slopes(seed=101)
    wander = math.sqrt(slope_average_variance(SIGMA, CORR_S, RUN_S))
    # the sample variance's relative standard error is √(2/(N−1)); 4 of them
    assert float(np.var(b, ddof=1)) / wander**2 == pytest.approx(1.0, abs=4 * math.sqrt(2 / RUNS))
    assert wander > LIMIT / 2  # a 15-minute run's wander is as large as half the limit or more


def test_false_fail_rate_of_an_in_spec_gyro_is_what_the_analysis_claims() -> None:
    b = _run_slopes(seed=102)
    wander = math.sqrt(slope_average_variance(SIGMA, CORR_S, RUN_S))
    claimed = _judge(LIMIT, wander).false_fail_probability  # type: ignore[attr-defined]
    verdicts = [_judge(LIMIT + float(x), wander).verdict for x in b]  # type: ignore[attr-defined]
    failed = verdicts.count("fail") / RUNS
    se = math.sqrt(claimed * (1 - claimed) / RUNS)
    assert failed == pytest.approx(claimed, abs=4 * se)
    # the gyrocompass test's ±2σ: Φ(−2) and a little of the far side
    assert 0.5 * math.erfc(COVERAGE_FACTOR / math.sqrt(2)) <= claimed < 0.025
    # and a single short run cannot pass anything: its 2u exceeds the limit
    assert "pass" not in verdicts and verdicts.count("inconclusive") > 0.9 * RUNS


def test_the_old_verdict_without_the_wander_fails_half_the_gyros_at_the_limit() -> None:
    """What the finding saw: judged on the chart's standard error alone (u ≈ 0), about half the
    in-spec gyros at the limit fail one run, far beyond the claimed rate."""
    b = _run_slopes(seed=103)
    naive = sum(_judge(LIMIT + float(x), 0.0).verdict == "fail" for x in b) / RUNS  # type: ignore[attr-defined]
    claimed = _judge(LIMIT, math.sqrt(slope_average_variance(SIGMA, CORR_S, RUN_S)))
    assert naive > 10 * claimed.false_fail_probability  # type: ignore[attr-defined]


def test_an_inconclusive_run_says_how_long_a_run_would_decide_it() -> None:
    wander = math.sqrt(slope_average_variance(SIGMA, CORR_S, RUN_S))
    r = _judge(0.005, wander, short_term_sigma_deg_per_h=SIGMA, correlation_time_s=CORR_S)
    assert r.verdict == "inconclusive"  # type: ignore[attr-defined]
    run = r.run_length_to_resolve_s  # type: ignore[attr-defined]
    assert run is not None and run > RUN_S
    assert f"about {run / 60:.0f} min" in r.note  # type: ignore[attr-defined]
    # a run of that length, with the same estimate, passes
    longer = math.sqrt(slope_average_variance(SIGMA, CORR_S, run * 1.001))
    assert _judge(0.005, longer).verdict == "pass"  # type: ignore[attr-defined]
    shorter = math.sqrt(slope_average_variance(SIGMA, CORR_S, run * 0.99))
    assert _judge(0.005, shorter).verdict == "inconclusive"  # type: ignore[attr-defined]
    assert run == pytest.approx(
        run_length_for_resolution(SIGMA, CORR_S, (LIMIT - 0.005) / COVERAGE_FACTOR), rel=1e-9
    )
    # far beyond the limit, the run decides it: a fail
    assert _judge(0.08, wander).verdict == "fail"  # type: ignore[attr-defined]
