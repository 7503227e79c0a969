"""Benchmark: exact linear alignment response versus python-control and scipy.signal.

Problem: the coupled E/W level + gyrocompass loop (thesis Fig 13) with the API's default error
sources at 40° N, 5 h sampled at 10 Hz (180 001 samples), constant inputs and initial state.
All three solvers get the same state-space model. Reported: speed *ratios* measured in the same
run (best-of, and the median over interleaved rounds; no absolute time is a target) and the largest
difference relative to each state's range.

Run: ``.venv/bin/python benchmarks/bench_alignment_response.py`` (needs the ``bench`` extra,
python-control). Goals: ≥ 50× faster than ``control.forced_response``, agreement 1e-9.
"""

from __future__ import annotations

import math
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.physics.earth import earth_model
from app.physics.loops import (
    ErrorSources,
    design_loop_gains,
    east_west_gyrocompass_model,
    initial_states,
    loop_inputs,
)
from app.physics.response import alignment_response, constant_input_response

__all__ = ["main", "run"]

LATITUDE_DEG = 40.0
DURATION_S = 5 * 3600.0
SAMPLE_INTERVAL_S = 0.1


def _best(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    out = None
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _max_rel_diff(x: np.ndarray, ref: np.ndarray) -> float:
    span = np.max(np.abs(ref), axis=0)
    return float(np.max(np.max(np.abs(x - ref), axis=0) / span))


def run(rounds: int = 3, repeat_fast: int = 5) -> dict[str, float]:
    """Run the benchmark and return its figures (ratios, relative differences, sample count)."""
    import control
    from scipy import signal

    gains = design_loop_gains(earth_model("wgs84"))
    sources = ErrorSources.from_api_units()
    m = east_west_gyrocompass_model(LATITUDE_DEG, gains)
    u = loop_inputs(LATITUDE_DEG, sources, gains.earth).east_west
    x0 = initial_states(sources)[1]
    n = round(DURATION_S / SAMPLE_INTERVAL_S) + 1
    t = np.arange(n) * SAMPLE_INTERVAL_S
    u_t = np.tile(u[:, None], (1, n))
    c, d = np.eye(3), np.zeros((3, 3))
    sys = control.ss(m.a, m.b, c, d)

    # Interleaved rounds, so that load from other processes hits every solver alike; within a
    # round the fast solvers take their best of several runs.
    ours_t, full_t, ctrl_t, lsim_t = [], [], [], []
    ours = x_ctrl = x_lsim = np.empty(0)
    for _ in range(rounds):
        t_o, ours = _best(
            lambda: constant_input_response(m.a, m.b @ u, x0, SAMPLE_INTERVAL_S, n), repeat_fast
        )
        t_f, _ = _best(
            lambda: alignment_response(LATITUDE_DEG, sources, gains, DURATION_S, SAMPLE_INTERVAL_S),
            repeat_fast,
        )
        t_c, ctrl = _best(lambda: control.forced_response(sys, t, u_t, X0=x0), 1)
        t_l, lsim = _best(lambda: signal.lsim((m.a, m.b, c, d), u_t.T, t, X0=x0), 1)
        ours_t.append(t_o)
        full_t.append(t_f)
        ctrl_t.append(t_c)
        lsim_t.append(t_l)
        x_ctrl = np.asarray(ctrl.states).T
        x_lsim = np.asarray(lsim[2])

    def per_round(ref: list[float]) -> list[float]:
        return [r / o for r, o in zip(ref, ours_t, strict=True)]

    return {
        "samples": float(n),
        "ratio_forced_response_best": min(ctrl_t) / min(ours_t),
        "ratio_forced_response_median": statistics.median(per_round(ctrl_t)),
        "ratio_lsim_best": min(lsim_t) / min(ours_t),
        "ratio_lsim_median": statistics.median(per_round(lsim_t)),
        "ratio_forced_response_vs_full_alignment_response_median": statistics.median(
            [r / f for r, f in zip(ctrl_t, full_t, strict=True)]
        ),
        "max_rel_diff_vs_forced_response": _max_rel_diff(ours, x_ctrl),
        "max_rel_diff_vs_lsim": _max_rel_diff(ours, x_lsim),
    }


def main() -> None:
    """Print a short report."""
    r = run()
    print(f"E/W + gyrocompass loop, {int(r['samples'])} samples (5 h at 10 Hz), same model")
    print(
        f"  faster than control.forced_response: {r['ratio_forced_response_best']:.0f}x best-of, "
        f"{r['ratio_forced_response_median']:.0f}x median of rounds (goal >= 50x)"
    )
    print(
        f"  faster than scipy.signal.lsim:       {r['ratio_lsim_best']:.0f}x best-of, "
        f"{r['ratio_lsim_median']:.0f}x median of rounds"
    )
    print(
        "  full alignment_response (both loops, unit conversion) vs forced_response (one loop): "
        f"{r['ratio_forced_response_vs_full_alignment_response_median']:.0f}x median"
    )
    print(
        f"  max relative difference: {r['max_rel_diff_vs_forced_response']:.1e} vs forced_response, "
        f"{r['max_rel_diff_vs_lsim']:.1e} vs lsim (goal <= 1e-9)"
    )


if __name__ == "__main__":
    main()
