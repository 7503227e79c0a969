"""Benchmark: one full acceptance risk set versus a plain quadrature of eq 7.11.

Run with ``python benchmarks/bench_acceptance.py``. The goal is ≤ 100 µs in-process for
:func:`app.stats.acceptance.acceptance_probabilities` (P(G), P(A), P(A, G), both conditionals,
false accept and reject). Absolute times depend on the machine, so the report also gives the
time as a ratio to a baseline measured in the same run: ``scipy.integrate.quad`` of eq 7.11
alone (P(A, G) only). Each timing repeats a batch several times; best and median are shown.
Takes a few seconds.
"""

from __future__ import annotations

import math
import statistics
import sys
import timeit
from pathlib import Path
from typing import Any

from scipy import integrate, special

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.stats.acceptance import (
    acceptance_given_table_offset,
    acceptance_probabilities,
    table_sigma_from_platforms,
)

__all__ = ["main", "run"]

CASES = [(8.5, a, table_sigma_from_platforms(8.5, n)) for a in (17.0, 8.5) for n in (1, 4, 16, 64)]
GOAL_S = 100e-6


def quad_joint(sx: float, a: float, sy: float) -> float:
    """Baseline: eq 7.11 by adaptive quadrature with default tolerances."""

    def integrand(x: float) -> float:
        inner = special.ndtr((a - x) / sy) - special.ndtr((-a - x) / sy)
        return math.exp(-0.5 * (x / sx) ** 2) / (sx * math.sqrt(2.0 * math.pi)) * inner

    return integrate.quad(integrand, -a, a)[0]


def _time_per_call(func: Any, number: int, repeat: int) -> tuple[float, float]:
    times = timeit.repeat(func, number=number, repeat=repeat)
    per_call = [t / number for t in times]
    return min(per_call), statistics.median(per_call)


def run(repeat: int = 7) -> dict[str, Any]:
    """Time the library and the baseline; return the figures.

    Parameters
    ----------
    repeat : int, optional
        Batches per timing (best and median over them), default 7.

    Returns
    -------
    dict
        ``library_best_s``, ``library_median_s``, ``offset_best_s``, ``baseline_best_s``,
        ``baseline_median_s``, ``ratio_best`` (library / baseline), ``ratio_median``,
        ``goal_s``, ``meets_goal``, ``max_abs_difference`` (library vs baseline P(A, G)).

    Examples
    --------
    >>> figures = run(repeat=1)  # doctest: +SKIP
    """

    def library() -> None:
        for sx, a, sy in CASES:
            acceptance_probabilities(sx, a, sy)

    def offset() -> None:
        for sx, a, sy in CASES:
            acceptance_given_table_offset(sx, a, 2.0, sy)

    def baseline() -> None:
        for sx, a, sy in CASES:
            quad_joint(sx, a, sy)

    library()
    baseline()
    lib_best, lib_median = _time_per_call(library, 300, repeat)
    off_best, _ = _time_per_call(offset, 200, repeat)
    base_best, base_median = _time_per_call(baseline, 100, repeat)
    n = len(CASES)
    difference = max(
        abs(acceptance_probabilities(sx, a, sy).p_accept_and_good - quad_joint(sx, a, sy))
        for sx, a, sy in CASES
    )
    return {
        "library_best_s": lib_best / n,
        "library_median_s": lib_median / n,
        "offset_best_s": off_best / n,
        "baseline_best_s": base_best / n,
        "baseline_median_s": base_median / n,
        "ratio_best": lib_best / base_best,
        "ratio_median": lib_median / base_median,
        "goal_s": GOAL_S,
        "meets_goal": lib_median / n <= GOAL_S,
        "max_abs_difference": difference,
    }


def main() -> None:
    """Print a short report of :func:`run`."""
    r = run()
    us = 1e6
    print("acceptance risk set (8 thesis cases, per case)")
    print(
        f"  library  acceptance_probabilities : best {r['library_best_s'] * us:7.1f} µs, "
        f"median {r['library_median_s'] * us:7.1f} µs   (goal ≤ {r['goal_s'] * us:.0f} µs: "
        f"{'met' if r['meets_goal'] else 'NOT met'})"
    )
    print(f"  library  acceptance_given_table_offset: best {r['offset_best_s'] * us:7.1f} µs")
    print(
        f"  baseline quad of eq 7.11 (P(A,G) only): best {r['baseline_best_s'] * us:7.1f} µs, "
        f"median {r['baseline_median_s'] * us:7.1f} µs"
    )
    print(f"  ratio library/baseline: best {r['ratio_best']:.3f}, median {r['ratio_median']:.3f}")
    print(f"  max |P(A,G) library − quad| = {r['max_abs_difference']:.1e}")


if __name__ == "__main__":
    main()
