"""Benchmark: closed-form steady-state error budget, in-process time.

``error_budget`` (thesis 5.18–5.64 closed forms) is timed against a baseline measured in the
same run: the same steady state obtained from the state-space models (build both loops, their
inputs, and two linear solves). The goal is ≤ 1 ms per budget; the report gives the per-call
time as a ratio to the baseline and, for information only, the absolute figure of this machine.

Run: ``.venv/bin/python benchmarks/bench_error_budget.py``.
"""

from __future__ import annotations

import statistics
import sys
import timeit
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.physics.budget import error_budget
from app.physics.earth import earth_model
from app.physics.loops import (
    ErrorSources,
    design_loop_gains,
    east_west_gyrocompass_model,
    loop_inputs,
    north_south_level_model,
    steady_state,
)

__all__ = ["main", "run"]

LATITUDE_DEG = 40.0


def run(number: int = 2000, repeat: int = 7) -> dict[str, float]:
    """Run the benchmark; returns per-call seconds and the ratio to the baseline."""
    gains = design_loop_gains(earth_model("wgs84"))
    sources = ErrorSources.from_api_units()

    def budget() -> object:
        return error_budget(LATITUDE_DEG, sources, gains)

    def baseline() -> object:
        u = loop_inputs(LATITUDE_DEG, sources, gains.earth)
        return (
            steady_state(north_south_level_model(gains), u.north_south),
            steady_state(east_west_gyrocompass_model(LATITUDE_DEG, gains), u.east_west),
        )

    def with_design() -> object:
        g = design_loop_gains(earth_model("wgs84"), 10.0, 900.0)
        return error_budget(LATITUDE_DEG, ErrorSources.from_api_units(), g)

    b = [t / number for t in timeit.repeat(budget, number=number, repeat=repeat)]
    s = [t / number for t in timeit.repeat(baseline, number=number, repeat=repeat)]
    w = [t / number for t in timeit.repeat(with_design, number=number, repeat=repeat)]
    return {
        "budget_s_best": min(b),
        "budget_s_median": statistics.median(b),
        "baseline_state_space_s_median": statistics.median(s),
        "ratio_budget_to_state_space_median": statistics.median(b) / statistics.median(s),
        "request_like_s_median": statistics.median(w),
    }


def main() -> None:
    """Print a short report."""
    r = run()
    print("error_budget at 40 deg, API defaults")
    print(
        f"  closed form / state-space solve time: {r['ratio_budget_to_state_space_median']:.2f} "
        "(median of repeats, same run)"
    )
    print(
        f"  per call on this machine: {r['budget_s_median'] * 1e6:.1f} us median "
        f"(goal <= 1000 us); with gain design and source conversion: "
        f"{r['request_like_s_median'] * 1e6:.1f} us"
    )


if __name__ == "__main__":
    main()
