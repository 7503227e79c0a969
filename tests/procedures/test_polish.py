"""What a technician clicking through the whole installation found (issue 10's walk): the
mount/unmount actions where a step needs them, the platen's setting named as what it is, a
coherent drift-trim panel, the plots of the live statistics, the whole next action as a
suggestion, and the table's azimuth estimate a grader can read."""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np
import pytest

from app.physics.readiness import READY_FRACTION, gyrocompass_envelope, level_envelope
from app.procedures.catalog import PROCEDURES
from app.procedures.catalog._azimuth import READY_AFTER_S
from app.services.run_analyses import Context, StepAnalysis, analyse
from app.stats.averaging import half_interval_with_floor
from app.stats.drift import fit_drift

MOUNTING_STEPS = {
    ("accelerometer_bias_nulling", "manual_gimbals"),
    ("platform_validation", "manual_gimbals"),
    ("gyro_drift_trimming", "align"),
    ("table_azimuth_alignment", "realign"),
    ("multi_platform_averaging", "platform_difference"),
    ("platform_acceptance_tests", "mount"),
    ("running_average_realignment", "mount"),
}


def _finite_plot(p: dict[str, Any]) -> None:
    assert {"id", "title", "x_label", "y_label", "x", "series"} <= set(p)
    assert all(isinstance(v, float) and math.isfinite(v) for v in p["x"])
    for s in p["series"]:
        assert {"label", "values", "color", "dash"} <= set(s)
        assert len(s["values"]) == len(p["x"]), s["label"]
        assert all(isinstance(v, float) and math.isfinite(v) for v in s["values"])


def _plot(a: StepAnalysis, pid: str) -> dict[str, Any]:
    plots = {p["id"]: p for p in a.results["plots"]}
    for p in plots.values():
        _finite_plot(p)
    return plots[pid]


def _line(p: dict[str, Any], starts: str) -> list[float]:
    return next(s["values"] for s in p["series"] if s["label"].startswith(starts))


# -- 1. mount and unmount where a step needs them ----------------------------------------------


@pytest.mark.parametrize(("proc", "step"), sorted(MOUNTING_STEPS))
def test_a_mounting_step_offers_both(proc: str, step: str) -> None:
    actions = PROCEDURES[proc].step(step).actions
    assert {"mount_platform", "unmount_platform"} <= set(actions)


def test_every_mount_can_first_take_the_previous_unit_off() -> None:
    for p in PROCEDURES.values():
        for s in p.steps:
            if "mount_platform" in s.actions:
                assert "unmount_platform" in s.actions, (p.name, s.key)
                assert (p.name, s.key) in MOUNTING_STEPS, (p.name, s.key)


def test_every_platform_procedure_offers_a_mount_before_its_first_reading() -> None:
    for p in PROCEDURES.values():
        if not p.needs_platform and p.name not in ("running_average_realignment",):
            continue
        first = next(s for s in p.steps if s.actions and s.key != "review")
        assert "mount_platform" in first.actions, p.name


# -- 2. a reading is not an action in disguise --------------------------------------------------


def test_a_measurement_that_sets_the_platen_says_so() -> None:
    seen = 0
    for p in PROCEDURES.values():
        for s in p.steps:
            for m in s.measurements:
                if m.reading is not None and m.reading.action == "set_table":
                    seen += 1
                    az = m.reading.params["azimuth_deg"]
                    assert (
                        m.label == f"Set the platen to {az:g}° and record the rotation it reports"
                    )
                    assert "moves the table" in m.help
                    assert "set_table" in s.actions, (p.name, s.key)
                    assert "Set the platen" in s.what or "set the platen" in s.what
    assert seen >= 7


# -- 3. the drift trim panel --------------------------------------------------------------------


def _chart(slope_v_per_s: float, run_s: float = 1800.0, n: int = 1801) -> dict[str, Any]:
    rng = np.random.default_rng(4)
    t = np.linspace(0.0, run_s, n)
    v = 1e-3 + slope_v_per_s * t + 2e-6 * rng.standard_normal(n)
    return {"series": {"time_s": [float(x) for x in t], "volts": [float(x) for x in v]}}


def _drift(slope: float, run_s: float = 1800.0, analysis: str = "drift_trim") -> StepAnalysis:
    ctx = Context(
        step="north_drift", platform_model="LN-12", data={"north_chart": _chart(slope, run_s)}
    )
    return analyse(analysis, {"north_chart": 1801.0}, ctx)


def test_a_30_min_trim_run_says_what_it_resolves_and_what_would_decide() -> None:
    a = _drift(0.0)
    r = a.results
    labels = [f.label for f in a.figures]
    assert "Run length the spec needs" not in labels
    k_u = r["coverage_factor"] * r["drift_std_error_deg_per_h"]
    assert k_u > r["limit_deg_per_h"]  # a 30-min run cannot decide beyond doubt
    assert r["resolvable_by_this_run"] is False
    interval = next(f for f in a.figures if f.label.startswith("Interval of the drift"))
    assert "wider than the ±0.02 °/h limit" in interval.text
    decide = next(f for f in a.figures if f.label == "Decided beyond doubt")
    assert decide.value is not None and decide.value == pytest.approx(r["decisive_run_s"] / 60)
    assert decide.text.startswith("no: a 30-min run resolves the drift only to ±0.04")
    assert f"a {r['decisive_run_s'] / 60:.0f}-min run" in decide.text
    assert "would decide it" in decide.text and decide.verdict is None
    assert "Trimming does not need it" in decide.note
    drift_fig = a.figures[0]
    assert "cannot show it beyond doubt" in drift_fig.note and "1σ" in drift_fig.note
    assert r["decided_beyond_doubt"] is False


# -- 3b. the estimate and "beyond doubt" are two answers ----------------------------------------


@pytest.mark.parametrize("analysis", ["drift_trim", "drift_check"])
def test_a_30_min_run_within_the_limit_passes_on_the_estimate(analysis: str) -> None:
    """Table II's 0.02 °/h is 1σ and a 30-min run's wander is about that: k u > limit, so no
    such run can be "beyond doubt" and the verdict follows the estimate (it was always
    marginal, even at −0.0002 °/h)."""
    a = _drift(0.0, analysis=analysis)
    assert abs(a.results["drift_deg_per_h"]) < 0.001
    assert a.verdict == "pass" and a.figures[0].verdict == "pass"
    assert a.results["verdict_judged"] == "pass"
    assert not a.suggestions
    assert "Within ±0.02 °/h by the estimate" in a.advice and "go on" in a.advice
    assert "Not decided beyond doubt" in a.advice and "would decide it beyond doubt" in a.advice
    decide = next(f for f in a.figures if f.label == "Decided beyond doubt")
    assert decide.text.startswith("no:")


def test_a_30_min_validation_run_beyond_the_limit_by_the_estimate_stays_marginal() -> None:
    a = _drift(-7.2e-7, analysis="drift_check")  # +0.030 °/h, interval ±0.043 °/h
    assert 0.02 < a.results["drift_deg_per_h"] < 0.04
    assert a.verdict == "marginal" and not a.suggestions
    assert "Beyond ±0.02 °/h by the estimate" in a.advice
    assert "(Gyro drift trimming)" in a.advice and "gyro_drift_trimming" not in a.advice
    trimmed = _drift(-7.2e-7)
    assert trimmed.verdict == "fail" and trimmed.suggestions


def test_a_run_long_enough_to_resolve_the_limit_keeps_the_beyond_doubt_rule() -> None:
    long_run = 8 * 3600.0
    zero = _drift(0.0, long_run)
    r = zero.results
    assert r["resolvable_by_this_run"] is True
    assert zero.verdict == "pass" and r["decided_beyond_doubt"] is True
    decide = next(f for f in zero.figures if f.label == "Decided beyond doubt")
    assert decide.text == "yes: the whole interval lies within ±0.02 °/h"
    # +0.015 °/h: within by the estimate, the interval (±0.013) straddles the limit → marginal
    near = _drift(-3.6e-7, long_run)
    assert 0.01 < near.results["drift_deg_per_h"] < 0.02
    assert near.verdict == "marginal"
    assert near.results["decided_beyond_doubt"] is False
    decide = next(f for f in near.figures if f.label == "Decided beyond doubt")
    assert decide.text.startswith("no: the interval straddles ±0.02 °/h")


def test_a_drift_beyond_the_limit_is_trimmed_on_the_estimate() -> None:
    a = _drift(-2e-6)  # north: a falling test point is a positive drift
    assert a.verdict == "fail"
    assert a.suggestions and a.suggestions[0].action == "adjust_drift_pot"
    assert "is beyond ±0.02 °/h" in a.advice


def test_the_drift_run_plot_is_the_chart_and_its_fit() -> None:
    data = _chart(3e-7)
    a = _drift(3e-7)
    p = _plot(a, "north_drift_run")
    assert len(p["x"]) <= 400
    t = np.asarray(data["series"]["time_s"])
    v = np.asarray(data["series"]["volts"])
    slope, intercept = np.polyfit(t, v, 1)
    xs = np.asarray(p["x"]) * 60.0
    assert xs[0] == 0.0 and xs[-1] == pytest.approx(1800.0)
    idx = np.searchsorted(t, xs - 1e-9)
    assert _line(p, "chart samples") == pytest.approx(list(v[idx] * 1e3))
    assert _line(p, "fitted line") == pytest.approx(list((intercept + slope * xs) * 1e3), rel=1e-9)
    fit = fit_drift(t, v, scale_v_per_rad=-1.0)
    assert fit.slope_v_per_s == pytest.approx(slope)


# -- 4b. the gyrocompass settling plot and 5. the whole next action -------------------------------


def test_the_settling_plot_is_the_physics_convergence() -> None:
    t = 7200.0
    a = analyse("gyrocompass_settling", {"time_in_align_s": t}, Context(step="realign"))
    p = _plot(a, "gyrocompass_settling")
    x_s = np.asarray(p["x"]) * 60.0
    assert _line(p, "azimuth") == pytest.approx([gyrocompass_envelope(x / 900.0) for x in x_s])
    assert _line(p, "level") == pytest.approx([level_envelope(x / 10.0) for x in x_s])
    assert set(_line(p, "ready fraction")) == {READY_FRACTION}
    ready = _line(p, "ready indication")
    first = ready.index(1.0)
    assert x_s[first] == pytest.approx(READY_AFTER_S) and x_s[first - 1] < READY_AFTER_S
    assert a.results["convergence"]["azimuth_fraction"] == _line(p, "azimuth")


def test_navigating_early_suggests_the_alignment_left() -> None:
    a = analyse("gyrocompass_settling", {"time_in_align_s": 3000.0}, Context(step="realign"))
    assert a.verdict == "fail"
    (s,) = a.suggestions
    assert s.action == "align" and s.params["duration_s"] == math.ceil(READY_AFTER_S - 3000.0)
    assert f"{READY_AFTER_S:.0f} s" in s.label and s.label[0].lower() + s.label[1:] in a.advice


# -- 4a, 5, 6: the averaging ---------------------------------------------------------------------

VALIDATED = ["A1", "A2", "A3", "A4", "A5"]


def _avg_values(delta: float, time_s: float = 7200.0) -> dict[str, float]:
    return {
        "time_in_align_s": time_s,
        "platen_azimuth_deg": 0.0,
        "azimuth_arcmin": delta,
        "level_north_south_arcmin": 0.5,
        "level_east_west_arcmin": -0.5,
    }


def _average(deltas: list[float]) -> tuple[list[StepAnalysis], Context]:
    previous: list[dict[str, Any]] = []
    previous_values: list[dict[str, float]] = []
    out: list[StepAnalysis] = []
    ctx = Context(step="platform_difference")
    for serial, d in zip(VALIDATED, deltas, strict=False):
        ctx = Context(
            step="platform_difference",
            platform_model="LN-12",
            previous=list(previous),
            previous_values=list(previous_values),
            data={"azimuth_arcmin": {"platform_serial": serial}},
            extra={"validated_serials": VALIDATED},
        )
        a = analyse("platform_averaging", _avg_values(d), ctx)
        out.append(a)
        previous.append(dict(a.results))
        previous_values.append(_avg_values(d))
    return out, ctx


def test_the_averaging_plots_come_from_the_same_computation() -> None:
    deltas = [4.0, -6.0, 10.0]
    runs, _ = _average(deltas)
    a = runs[-1]
    r = a.results
    fig19 = _plot(a, "figure_19")
    assert fig19["x"] == [float(x) for x in r["figure_19"]["platforms"]]
    assert fig19["log_x"] is True
    assert set(_line(fig19, "target")) == {r["target_half_interval_arcmin"]}
    assert set(_line(fig19, "now: n = 3")) == {r["half_interval_with_floor_arcmin"]}
    floor = half_interval_with_floor(
        r["sigma_random_arcmin"], r["sigma_fixed_arcmin"], r["figure_19"]["platforms"], 0.95
    )
    assert _line(fig19, "with the site's fixed floor") == pytest.approx(
        [float(x) for x in floor.half_interval_arcmin]
    )
    ns = np.asarray(fig19["x"])
    assert _line(fig19, "cσx/√n at 95 %") == pytest.approx(
        list(1.959964 * r["sigma_arcmin"] / np.sqrt(ns)), rel=1e-6
    )
    running = _plot(a, "running_mean")
    assert running["x"] == [1.0, 2.0, 3.0]
    means = list(np.cumsum(deltas) / np.arange(1, 4))
    assert _line(running, "mean") == pytest.approx(means)
    assert _line(running, "each platform") == deltas
    halves = [
        float(
            half_interval_with_floor(
                r["sigma_random_arcmin"], r["sigma_fixed_arcmin"], i, 0.95
            ).half_interval_arcmin[0]
        )
        for i in (1, 2, 3)
    ]
    assert _line(running, "mean + half") == pytest.approx(
        [m + h for m, h in zip(means, halves, strict=True)]
    )
    assert _line(running, "mean − half") == pytest.approx(
        [m - h for m, h in zip(means, halves, strict=True)]
    )
    assert r["table_azimuth_estimate_arcmin"] == pytest.approx(np.mean(deltas))
    assert r["table_azimuth_half_interval_arcmin"] == r["half_interval_with_floor_arcmin"]
    interval = next(f for f in a.figures if f.label.startswith("Interval of the mean"))
    assert "the table's true azimuth error lies within" in interval.text and "95 %" in interval.text


def test_a_failed_averaging_attempt_suggests_the_whole_next_action() -> None:
    runs, _ = _average([4.0])
    a = runs[0]
    assert a.verdict == "fail" and a.results["platforms_still_needed"]
    actions = [(s.action, dict(s.params)) for s in a.suggestions]
    assert actions == [
        ("unmount_platform", {}),
        ("mount_platform", {"model": "LN-12", "serial": "A2"}),
        ("align", {"duration_s": READY_AFTER_S}),
    ]
    assert f"at least {READY_AFTER_S:.0f} s in align" in a.suggestions[-1].label
    assert all(s.label in a.advice for s in a.suggestions)
    early = analyse(
        "platform_averaging",
        _avg_values(4.0, time_s=6000.0),
        Context(
            step="platform_difference",
            data={"azimuth_arcmin": {"platform_serial": "A1"}},
            extra={"validated_serials": VALIDATED},
        ),
    )
    (s,) = early.suggestions
    assert s.action == "align" and s.params["duration_s"] == math.ceil(READY_AFTER_S - 6000.0)
    assert s.label in early.advice


def test_the_correction_and_the_alignment_state_the_tables_estimate() -> None:
    runs, _ = _average([4.0, -6.0, 10.0, 2.0, 5.0])
    avg = dict(runs[-1].results)
    assert avg["reached"]
    mean, ref = avg["mean_arcmin"], avg["differences_arcmin"][-1]
    now = ref - mean + 0.01
    a = analyse(
        "averaging_correction",
        {"platen_azimuth_deg": 0.0, "azimuth_arcmin": now},
        Context(
            step="apply_correction",
            earlier={"platform_difference": avg},
            data={"azimuth_arcmin": {"platform_serial": "A5"}},
        ),
    )
    assert a.results["table_azimuth_estimate_arcmin"] == pytest.approx(0.01)
    assert a.results["table_azimuth_half_interval_arcmin"] == avg["half_interval_with_floor_arcmin"]
    one = analyse(
        "alignment_result",
        {
            "platen_azimuth_deg": 0.0,
            "azimuth_arcmin": 0.05,
            "level_north_south_arcmin": 0.0,
            "level_east_west_arcmin": 0.0,
        },
        Context(step="record_alignment", platform_serial="A1"),
    )
    assert one.results["table_azimuth_estimate_arcmin"] == pytest.approx(0.05)
    assert one.results["table_azimuth_half_interval_arcmin"] == one.results["half_interval_arcmin"]


def test_the_realignment_states_the_tables_estimate() -> None:
    review = {
        "recommended": True,
        "correction_arcmin": 6.0,
        "platforms_averaged": 16,
        "ci95_half_width_arcmin": 4.1,
        "ci95_half_width_with_floor_arcmin": 4.4,
    }
    turn = {"target_arcmin": 14.0, "before_arcmin": 20.0, "correction_arcmin": 6.0}
    values = {
        "now_azimuth_arcmin": 14.02,
        "now_level_north_south_arcmin": 0.0,
        "now_level_east_west_arcmin": 0.0,
    }
    ctx = Context(step="on_north", earlier={"review": review, "turn": turn})
    check = analyse("realignment_check", values, ctx)
    assert check.results["table_azimuth_estimate_arcmin"] == pytest.approx(0.02)
    assert check.results["table_azimuth_half_interval_arcmin"] == 4.4
    rec = analyse(
        "realignment_record",
        {},
        Context(step="record", earlier={"review": review, "on_north": dict(check.results)}),
    )
    assert rec.results["table_azimuth_estimate_arcmin"] == pytest.approx(0.02)
    assert rec.results["table_azimuth_half_interval_arcmin"] == 4.4


# -- 4. what the screenshot review left open ------------------------------------------------------


def _all_texts(a: StepAnalysis) -> list[str]:
    return [a.advice, *(f.text for f in a.figures), *(f.note for f in a.figures)] + [
        s.label for s in a.suggestions
    ]


def test_the_synchro_linearity_panel_writes_large_angles_in_degrees_and_minutes() -> None:
    from app.services.run_analyses.acceptance import LINEARITY_POINTS, _deg

    values = {
        f"lin_t{_deg(t)}_a{_deg(a)}_{c}_arcmin": 0.0
        for t, a in LINEARITY_POINTS
        for c in ("azimuth", "level_north_south", "level_east_west")
    }
    a = analyse("synchro_linearity_test", values, Context(step="synchro_linearity"))
    assert a.verdict == "fail"
    texts = " ".join(f.text for f in a.figures)
    assert "°" in texts
    for f in a.figures:
        assert f.value is not None and f.value >= 60.0
        assert "°" in f.text, f.text  # "largest |error| 90° 0.00′", not "5400.00′"
        minutes = [float(m) for m in re.findall(r"([\d.]+)′", f.text)]
        assert all(m < 60.0 for m in minutes), f.text
    assert "over 1 points" not in texts


def test_texts_name_procedures_by_their_titles_and_count_properly() -> None:
    readings = {
        f"level_{ch}_{az}_arcmin": 30.0
        for ch in ("north_south", "east_west")
        for az in (0, 90, 180, 270)
    }
    a = analyse("level_circle", readings, Context(step="level_circle"))
    assert a.verdict == "fail"
    assert "(Table leveling by spirit level)" in a.advice
    for text in _all_texts(a):
        assert not re.search(r"\b[a-z]+_[a-z_]+\b", text), text  # no code names
        assert "(s)" not in text, text
    # minutes to two decimals everywhere: the level synchros read +30.00′, not +30.0′
    assert all(re.search(r"\d\.\d′", f.text) is None for f in a.figures), [
        f.text for f in a.figures
    ]


def test_no_figure_or_advice_is_written_in_scientific_notation() -> None:
    a = _drift(-1e-9)  # a drift of about 0.00004 °/h: fixed notation, four decimals
    for text in _all_texts(a):
        assert not re.search(r"\d[eE][-+]?\d", text), text
    assert re.search(r"[−+]0\.0000 °/h", a.figures[0].text), a.figures[0].text
    # °/h always to four decimals on the panel (u, k u, wander, per-turn); the limit as Table II
    # prints it
    for text in _all_texts(a):
        for m in re.findall(r"(\d+\.\d+) °/h", text.replace("±0.02 °/h", "")):
            assert len(m.split(".")[1]) == 4, text


def test_several_failures_are_named_in_one_sentence_with_a_plural_verb() -> None:
    from app.services.run_analyses.acceptance import LINEARITY_POINTS, _deg

    values = {
        f"lin_t{_deg(t)}_a{_deg(a)}_{c}_arcmin": 0.0
        for t, a in LINEARITY_POINTS
        for c in ("azimuth", "level_north_south", "level_east_west")
    }
    a = analyse("synchro_linearity_test", values, Context(step="synchro_linearity"))
    assert a.advice.startswith(
        "The azimuth synchro, north–south level synchro and east–west level synchro disagree "
        "with the table beyond their limits."
    ), a.advice
    null = analyse(
        "synchro_null_test",
        {
            "null_azimuth_arcmin": -75.0,
            "null_level_north_south_arcmin": 1.5,
            "null_level_east_west_arcmin": -0.3,
        },
        Context(step="synchro_null"),
    )
    assert null.advice.startswith("The azimuth synchro null is outside its limit."), null.advice
    assert null.figures[0].text.startswith("−1° 15.00′ (case clockwise")
