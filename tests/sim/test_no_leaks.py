"""No message or reading of the bench carries a hidden value (issue 8, "Hidden truth stays hidden").

One script of technician actions — valid ones, invalid ones (422) and ones not allowed now
(409), among them the rough alignment 25° off that used to answer "… is 25° off …" — runs on
benches of several seeds, whose hidden truths differ. Between them:

* whether each action is allowed, and every error message, is the same on every bench: what a
  technician is told can depend on what they did, never on a hidden value;
* no message carries a number that is one of its bench's true values formatted as a message
  would (degrees, arc minutes or seconds, at 0 to 3 decimals);
* no reading, and nothing in the technician's view of the bench, equals a true value: a reading
  is an instrument's consequence of the truth, never the truth itself.

At five checkpoints (nothing mounted, caged, aligning, navigating, manual) every action of
:data:`app.sim.ACTIONS` — those added later too — is also tried on a copy of the bench, with no
parameters and with a valid set, so its messages are checked as well.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from app.sim import ACTIONS, ActionNotAllowed, Bench, BenchConfig, InvalidAction, actions_table
from app.sim.actions import ActionSpec

SEEDS = (101, 202, 303, 404)
SERIAL = "LK-7"

#: (action, params); "probe" marks a checkpoint where every action is tried on a copy.
SCRIPT: list[tuple[str, dict[str, Any]]] = [
    # The benches' shelves start empty (their stock's serials come from the seed): the unit is
    # put on each shelf by the same supervisor event, so every bench offers the same serial.
    ("add_shelf_unit", {"model": "LN-12", "serial": SERIAL}),
    ("probe", {}),
    ("align", {"duration_s": 60}),
    ("read_synchros", {}),
    ("teleport", {}),
    ("read_compass", {}),
    ("read_spirit_level", {"azimuth_deg": 0}),
    ("read_spirit_level", {"azimuth_deg": 180}),
    ("set_table", {}),
    ("set_table", {"tilt_deg": 120}),
    ("align", {"duration_s": -5}),
    ("mount_platform", {"model": "LN-12", "serial": SERIAL}),
    ("mount_platform", {"model": "LN-12", "serial": SERIAL}),
    ("probe", {}),
    ("read_accelerometer", {"axis": "north", "orientation": "down"}),
    ("read_accelerometer", {"axis": "vertical"}),
    ("read_synchros", {}),
    ("navigate", {}),
    ("read_control_transformer", {}),
    ("set_table", {"tilt_deg": 30}),
    ("set_mode", {"mode": "align"}),
    ("set_table", {"tilt_deg": 0}),
    ("rotate_barrel", {"degrees": 25}),  # rough alignment 25° off: the platform still aligns
    ("set_mode", {"mode": "align"}),
    ("align", {"duration_s": 900}),
    ("probe", {}),
    ("read_synchros", {}),
    ("read_accelerometer", {"axis": "east"}),
    ("drift_run", {"gyro": "north", "duration_s": 60}),
    ("read_control_transformer", {}),
    ("navigate", {}),
    ("probe", {}),
    ("slew_azimuth", {"degrees": 45}),
    ("slew_azimuth", {"degrees": 90}),
    ("drift_run", {"gyro": "north", "duration_s": 60}),
    ("drift_run", {"gyro": "east", "duration_s": 120}),
    ("set_mode", {"mode": "align"}),
    ("slew_azimuth", {"degrees": -90}),
    ("drift_run", {"gyro": "azimuth", "duration_s": 120}),
    ("adjust_drift_pot", {"gyro": "north", "turns": 40}),
    ("adjust_bias_pot", {"axis": "east", "turns": -3}),
    ("set_mode", {"mode": "caged"}),
    ("rotate_barrel", {"degrees": -25}),
    ("set_mode", {"mode": "align"}),
    ("align", {"duration_s": 3600}),
    ("read_synchros", {}),
    ("set_mode", {"mode": "manual"}),
    ("probe", {}),
    ("read_accelerometer", {"axis": "east", "orientation": "down"}),
    ("read_synchros", {}),
    ("turn_leveling_screw", {"screw": 2, "turns": 500}),
    ("set_mode", {"mode": "align"}),
    ("align", {"duration_s": 600}),
    ("read_synchros", {}),
    ("unmount_platform", {}),
    ("read_spirit_level", {"azimuth_deg": 90}),
    ("tap_barrel", {"direction": "cw"}),
    ("read_compass", {}),
    ("unmount_platform", {}),
]


def _probe_params(spec: ActionSpec) -> dict[str, Any]:
    """A valid parameter set of any action: small numbers, the first choice."""
    out: dict[str, Any] = {}
    for p in spec.params:
        if p.kind == "number":
            lo = p.minimum if p.minimum is not None else -math.inf
            hi = p.maximum if p.maximum is not None else math.inf
            out[p.name] = min(hi, max(lo, 1.0))
        elif p.kind == "choice":
            out[p.name] = p.choices[0]
        else:
            out[p.name] = SERIAL
    return out


def _outcome(bench: Bench, action: str, params: dict[str, Any], seq: int) -> tuple[str, Any]:
    try:
        return "ok", bench.apply(action, params, seq).readings
    except InvalidAction as exc:
        return "invalid", exc.message
    except ActionNotAllowed as exc:
        return "not allowed", exc.message


def _run(seed: int) -> tuple[list[tuple[str, str, Any]], list[dict[str, Any]], list[Any]]:
    """(step label, outcome kind, message or readings) of every step, the truths, the views."""
    config = BenchConfig(latitude_deg=38.9, seed=seed, shelf_size=0)
    bench = Bench.new(config)
    seq = 0
    steps: list[tuple[str, str, Any]] = []
    truths = [bench.truth()]
    views = [bench.public_state()]
    for i, (action, params) in enumerate(SCRIPT):
        if action == "probe":
            for name, spec in ACTIONS.items():
                for p in ({}, _probe_params(spec)):
                    copy = Bench.from_snapshot(config, bench.to_snapshot())
                    kind, out = _outcome(copy, name, p, seq + 1)
                    steps.append((f"{i} probe {name} {p}", kind, out))
                    truths.append(copy.truth())
            continue
        kind, out = _outcome(bench, action, params, seq + 1)
        if kind == "ok":
            seq += 1
        steps.append((f"{i} {action} {params}", kind, out))
        truths.append(bench.truth())
        views.append(bench.public_state())
    return steps, truths, views


#: The module on one pytest-xdist worker, so its fixture (a simulation of every seed) is
#: computed once, not on each worker that runs one of its tests.
pytestmark = pytest.mark.xdist_group("no_leaks_runs")


@pytest.fixture(scope="module")
def runs() -> dict[int, tuple[list[tuple[str, str, Any]], list[dict[str, Any]], list[Any]]]:
    return {seed: _run(seed) for seed in SEEDS}


def _numbers(value: Any) -> Iterator[float]:
    """Every number in a JSON-like value (bools, None and strings skipped)."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return
    if isinstance(value, int | float):
        yield float(value)
    elif isinstance(value, dict):
        for v in value.values():
            yield from _numbers(v)
    elif isinstance(value, list | tuple):
        for v in value:
            yield from _numbers(v)


def _true_values(truths: list[dict[str, Any]]) -> set[float]:
    """The hidden floats (integers there count runs and are no secret)."""
    out = set()
    for truth in truths:
        for v in _numbers(truth):
            if v != 0.0 and not float(v).is_integer():
                out.add(v)
    return out


SCALES = (1.0, 60.0, 1 / 60.0, 3600.0, 1 / 3600.0)  # the unit as stored, and deg ↔ ′ ↔ ″


def _formatted(values: set[float]) -> set[str]:
    """Each true value as a message would print it: 0 to 3 decimals, in its unit or the next."""
    out = set()
    for v in values:
        for scale in SCALES:
            x = abs(v * scale)
            for decimals in range(4):
                text = f"{x:.{decimals}f}"
                significant = text.replace(".", "").lstrip("0")
                if len(significant) >= 2 and (decimals > 0 or x >= 10):
                    out.add(text)
    return out


def _inputs() -> set[str]:
    """What a message may repeat: numbers the technician typed (the script's and the probes'
    parameters) and the published action catalogue (ranges, choices, model names)."""
    catalogue = actions_table()
    out = set(TOKEN.findall(SERIAL)) | set(TOKEN.findall(json.dumps(catalogue)))
    params = [p for _a, p in SCRIPT] + [_probe_params(spec) for spec in ACTIONS.values()]
    for v in _numbers([params, catalogue]):
        out |= {f"{abs(v):g}", str(abs(v))}
    return out


TOKEN = re.compile(r"\d+(?:\.\d+)?")


def test_the_script_reaches_every_kind_of_outcome(runs: dict[int, Any]) -> None:
    steps = runs[SEEDS[0]][0]
    kinds = {kind for _, kind, _ in steps}
    assert kinds == {"ok", "invalid", "not allowed"}
    by_label = {label: kind for label, kind, _ in steps}
    # the rough alignment 25° off is not refused: the platform aligns from where it is
    assert by_label["23 set_mode {'mode': 'align'}"] == "ok"
    assert by_label["24 align {'duration_s': 900}"] == "ok"


def test_what_is_allowed_and_every_message_are_the_same_on_every_bench(
    runs: dict[int, Any],
) -> None:
    reference = runs[SEEDS[0]][0]
    for seed in SEEDS[1:]:
        steps = runs[seed][0]
        assert [s[:2] for s in steps] == [s[:2] for s in reference], seed
        for (label, kind, out), (_, _, ref) in zip(steps, reference, strict=True):
            if kind != "ok":
                assert out == ref, (seed, label)


def test_no_message_carries_a_formatted_true_value(runs: dict[int, Any]) -> None:
    typed = _inputs()
    for seed, (steps, truths, _views) in runs.items():
        hidden = _formatted(_true_values(truths)) - typed
        for label, kind, out in steps:
            if kind == "ok":
                continue
            found = set(TOKEN.findall(out)) & hidden
            assert not found, (seed, label, out, found)


def test_no_reading_or_view_is_a_true_value(runs: dict[int, Any]) -> None:
    for seed, (steps, truths, views) in runs.items():
        hidden = np.array(sorted(_true_values(truths)))
        scaled = np.sort(np.concatenate([hidden * scale for scale in SCALES]))
        readings = [out for _, kind, out in steps if kind == "ok"] + views
        values = np.array([v for v in _numbers(readings) if v != 0.0])
        # the nearest true value on either side: |value − true| ≤ 1e-9 |true| is the same
        # number, not an instrument's consequence of it
        i = np.searchsorted(scaled, values)
        lo, hi = scaled[np.clip(i - 1, 0, scaled.size - 1)], scaled[np.clip(i, 0, scaled.size - 1)]
        same = (np.abs(values - lo) <= 1e-9 * np.abs(lo)) | (
            np.abs(values - hi) <= 1e-9 * np.abs(hi)
        )
        assert not same.any(), (seed, values[same][:5])
