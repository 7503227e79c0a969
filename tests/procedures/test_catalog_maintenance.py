"""The maintenance procedures (``app/procedures/catalog/_maintenance.py``) end to end on the
simulated bench through the run model, their analyses (``app/services/run_analyses/
acceptance.py`` and ``realignment.py``) answered by the services the API uses, against the bench's hidden truth and
independent computations (:mod:`app.stats` directly, as ``tests/sim/test_demo_shelf_faults.py``
does); and each with values typed as a technician would from a real instrument.

The bench is the demo's (one unit of each fault kind on the shelf), installed as a technician
would from readings only (spirit-level reversal and screws; four validated platforms'
azimuth pickoffs averaged, VI.D). A repaired unit arrives calibrated (its biases nulled and
drifts trimmed at repair: the validation of VI.A, without moving the table).
"""

from __future__ import annotations

import doctest
import math
from collections.abc import Callable, Mapping
from typing import Any

import pytest
from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import User
from app.physics.earth import earth_model
from app.procedures.catalog import PROCEDURES
from app.procedures.catalog._maintenance import ALIGN_S, LINEARITY_POINTS, SCALE_FACTOR_POSITIONS
from app.procedures.run import MeasurementTaken, RunState, StepDecided, replay
from app.procedures.spec import Step
from app.services import logbook as svc
from app.services.errors import Invalid
from app.services.run_analyses import Context, StepAnalysis, analyse
from app.services.run_analyses.acceptance import drift_wander_std_error_deg_per_h
from app.sim import BenchConfig
from app.sim.limits import ACCEPTANCE_TEST_LIMITS, FACILITY_SPEC
from app.sim.platform import PLATFORM_MODELS
from app.stats.acceptance import acceptance_given_table_offset, acceptance_probabilities
from app.stats.gauss_markov import slope_average_variance
from app.stats.platform_tests import (
    AccelReading,
    SynchroPoint,
    accel_scale_factor_test,
    gyro_drift_test,
    synchro_linearity_test,
    synchro_null_test,
)
from tests.conftest import bearer
from tests.sim.helpers import Driver
from tests.sim.test_demo_shelf_faults import (
    align_table_azimuth,
    demo_config,
    level_table,
    null_biases,
    trim_drifts,
)

LATITUDE = demo_config(1).latitude_deg
LIMITS = ACCEPTANCE_TEST_LIMITS
SYNCHRO_LIMITS = (LIMITS["synchro_azimuth_arcmin"].value, LIMITS["synchro_level_arcmin"].value)
TOLERANCE_ARCMIN = FACILITY_SPEC["table_azimuth_arcsec"].value / 60.0
SEED = 1
"""The demo bench's first fixed seed (``tests/sim/test_demo_shelf_faults.SEEDS``)."""


# -- the bench and the run, driven as the step pages would ----------------------------------------


def installed_bench(seed: int = SEED) -> tuple[Driver, list[str]]:
    """The demo bench with its table levelled and aligned on four validated platforms; returns
    the driver and those four serials (each now an accepted, calibrated unit)."""
    d = Driver(demo_config(seed))
    level_table(d)
    good = [u["serial"] for u in d.bench.truth()["shelf"] if not u["faults"]]
    installers = good[:4]
    align_table_azimuth(d, installers)
    return d, installers


def serial_with(d: Driver, fault: str) -> str:
    """The shelf's unit with ``fault`` (read from the truth: the test's choice of unit)."""
    return next(str(u["serial"]) for u in d.bench.truth()["shelf"] if fault in u["faults"])


def prepare_acceptance(d: Driver, key: str, serial: str) -> None:
    """What the technician does on the bench before an acceptance test's readings (its
    ``what``)."""
    if key == "mount":
        d("set_table", azimuth_deg=0.0, tilt_deg=0.0)
        d("mount_platform", model="LN-12", serial=serial)
    elif key == "gyrocompass_test":
        d("set_mode", mode="align")
        d("align", duration_s=ALIGN_S)
    elif key == "accel_scale_factor_test":
        d("set_mode", mode="caged")
    elif key == "synchro_null_test":
        d("set_table", azimuth_deg=0.0, tilt_deg=0.0)
        d("align", duration_s=ALIGN_S)
    elif key == "gyro_drift_north":
        d("set_table", azimuth_deg=0.0, tilt_deg=0.0)
        d("navigate")
    elif key == "gyro_drift_east":
        d("slew_azimuth", degrees=90)
    elif key == "gyro_drift_azimuth":
        d("slew_azimuth", degrees=-90)
    elif key == "release":
        d("set_table", azimuth_deg=0.0, tilt_deg=0.0)
        d("unmount_platform")


def take(
    d: Driver, state: RunState, step: Step, attempt: int
) -> tuple[dict[str, float], dict[str, Any]]:
    """Each declared measurement from its bench reading (the run service's way: the action
    performed with the declared parameters, the mounted platform's serial in ``data``)."""
    values: dict[str, float] = {}
    data: dict[str, Any] = {}
    serial = d.bench.truth()["platform"]
    for m in step.measurements:
        assert m.reading is not None, (step.key, m.name)
        sequence = d.sequence + 1
        value = float(d(m.reading.action, **dict(m.reading.params))[m.reading.key])
        m.check_entry(value)  # a simulated reading is within what a technician could type
        extra = {"platform_serial": serial["serial"]} if serial else {}
        state.apply(
            MeasurementTaken(step.key, attempt, m.name, value, "simulated", sequence, extra)
        )
        values[m.name] = value
        data[m.name] = extra
    return values, data


def decide(state: RunState, step: Step, attempt: int, analysis: StepAnalysis | None) -> str:
    verdict = state.attempt_verdict(None if analysis is None else analysis.verdict)
    results = {} if analysis is None else dict(analysis.results)
    state.apply(StepDecided(step.key, attempt, verdict, step.outcome(verdict, attempt), results))
    return str(verdict)


def run_procedure(
    name: str,
    d: Driver,
    serial: str | None,
    extra: Mapping[str, Any],
    prepare: Callable[[Driver, str], None] | None = None,
    on_step: Callable[[Driver, str, StepAnalysis], None] | None = None,
) -> tuple[RunState, dict[str, list[StepAnalysis]]]:
    """Drive a procedure through the run model: ``prepare(d, key)`` does what a step says
    before its readings, ``on_step(d, key, analysis)`` clicks the analysis's suggestions."""
    state = replay(PROCEDURES[name], [])
    analyses: dict[str, list[StepAnalysis]] = {}
    earlier: dict[str, Mapping[str, Any]] = {}
    while state.current is not None:
        step = state.current.step
        attempt = state.current_attempt
        assert attempt is not None
        if prepare is not None:
            prepare(d, step.key)
        values, data = take(d, state, step, attempt)
        analysis = None
        if step.analysis is not None:
            ctx = Context(
                step=step.key,
                platform_model="LN-12" if serial else None,
                platform_serial=serial,
                latitude_deg=LATITUDE,
                readout_device=d.config.readout_device,
                earlier=dict(earlier),
                data=data,
                extra=extra,
            )
            analysis = analyse(step.analysis, values, ctx)
            analyses.setdefault(step.key, []).append(analysis)
            earlier[step.key] = analysis.results
        decide(state, step, attempt, analysis)
        if on_step is not None and analysis is not None:
            on_step(d, step.key, analysis)
    return state, analyses


# -- independent computations of each test from the same readings ----------------------------------


def expected_verdicts(values: Mapping[str, Mapping[str, float]]) -> dict[str, str]:
    """Each test's verdict from the run's readings by the stats functions directly."""
    out: dict[str, str] = {}
    g = values.get("gyrocompass_test")
    if g is not None:
        ok = abs(g["azimuth_arcmin"]) <= 17.0 and all(
            abs(g[k]) <= 12.0 for k in ("level_north_south_arcmin", "level_east_west_arcmin")
        )
        out["gyrocompass_test"] = "pass" if ok else "fail"
    s = values.get("accel_scale_factor_test")
    if s is not None:
        readings = [
            AccelReading(axis, t, a, s[f"sf_t{t:g}_a{a:g}_{axis}_g"])
            for t, a in SCALE_FACTOR_POSITIONS
            for axis in ("north", "east", "vertical")
        ]
        out["accel_scale_factor_test"] = accel_scale_factor_test(
            readings, LIMITS["accel_scale_factor_g"].value
        ).verdict
    n = values.get("synchro_null_test")
    if n is not None:
        out["synchro_null_test"] = synchro_null_test(
            n["null_azimuth_arcmin"],
            n["null_level_north_south_arcmin"],
            n["null_level_east_west_arcmin"],
            *SYNCHRO_LIMITS,
        ).verdict
    lin = values.get("synchro_linearity_test")
    if lin is not None:
        points = [
            SynchroPoint(
                t,
                a,
                lin[f"lin_t{t:g}_a{a:g}_azimuth_arcmin"],
                lin[f"lin_t{t:g}_a{a:g}_level_north_south_arcmin"],
                lin[f"lin_t{t:g}_a{a:g}_level_east_west_arcmin"],
            )
            for t, a in LINEARITY_POINTS
        ]
        out["synchro_linearity_test"] = synchro_linearity_test(points, *SYNCHRO_LIMITS).verdict
    for gyro in ("north", "east", "azimuth"):
        v = values.get(f"gyro_drift_{gyro}")
        if v is None:
            continue
        key = "gyro_drift_azimuth_deg_per_h" if gyro == "azimuth" else "gyro_drift_level_deg_per_h"
        r = gyro_drift_test(
            gyro,
            v[f"{gyro}_drift_deg_per_h"],
            0.0,
            90.0 if gyro == "east" else 0.0,
            0.0,
            v[f"{gyro}_heading_start_arcmin"],
            v[f"{gyro}_heading_end_arcmin"],
            LATITUDE,
            LIMITS[key].value,
            LIMITS["drift_test_heading_sigma_arcmin"].value,
            earth_model().earth_rate_rad_s,
            wander_std_error_deg_per_h=drift_wander_std_error_deg_per_h("LN-12", gyro, 3600.0),
            table_tilt_deg=0.0,
        )
        out[f"gyro_drift_{gyro}"] = {"inconclusive": "marginal"}.get(r.verdict, r.verdict)
    return out


def step_values(state: RunState) -> dict[str, dict[str, float]]:
    """Each step's last attempt's values."""
    out = {}
    for p in state.steps:
        if p.attempts:
            out[p.step.key] = {m.name: m.value for m in p.attempts[-1].values.values()}
    return out


# -- the procedures as declared -----------------------------------------------------------------


def test_declared_in_installation_order_with_logbook_records() -> None:
    names = list(PROCEDURES)
    assert names.index("platform_acceptance_tests") < names.index("running_average_realignment")
    acc = PROCEDURES["platform_acceptance_tests"]
    assert acc.needs_platform and not acc.needs_validated_platform
    assert acc.step("gyrocompass_test").records == "gyrocompass_result"
    assert [s.key for s in acc.steps if s.analysis] == [
        "gyrocompass_test",
        "accel_scale_factor_test",
        "synchro_null_test",
        "synchro_linearity_test",
        "gyro_drift_north",
        "gyro_drift_east",
        "gyro_drift_azimuth",
    ]
    assert len(acc.step("accel_scale_factor_test").measurements) == 24  # 8 positions × 3 axes
    re = PROCEDURES["running_average_realignment"]
    record = re.step("record")
    assert record.records == "realignment" and record.role == "supervisor"
    assert not re.needs_platform


def test_the_drift_wander_is_the_data_sheets_process() -> None:
    """√(slope-average variance) of Table II's process for the run length, in °/h (1 °/h =
    π/180/3600 rad/s), and the bench's own figure for the same run."""
    spec = PLATFORM_MODELS["LN-12"]
    sigma, tau = spec.gyro_short_term_sigma_rad_s[0], spec.short_term_drift_correlation_time_s
    got = drift_wander_std_error_deg_per_h("LN-12", "north", 3600.0)
    assert got == pytest.approx(
        math.sqrt(slope_average_variance(sigma, tau, 3600.0)) / 4.84813681109536e-6
    )
    d = Driver(BenchConfig(latitude_deg=40.0, seed=2))
    serial = next(u["serial"] for u in d.bench.truth()["shelf"] if not u["faults"])
    d("mount_platform", model="LN-12", serial=serial)
    d("align", duration_s=ALIGN_S)
    d("navigate")
    r = d("gyro_drift_test", gyro="north", duration_s=3600.0)
    assert got == pytest.approx(r["drift_wander_std_error_deg_per_h"], rel=1e-12)


# -- the acceptance tests of a good and a faulty platform ----------------------------------------


def calibrate(d: Driver, serial: str) -> None:
    """The repair shop's calibration (VI.A): biases nulled by reversal, then each drift trimmed
    on hour-long runs (a 10-minute run's wander, 0.03 °/h, would leave the trim beyond Table
    II's 0.02 °/h as often as not); the table is not moved."""
    d("mount_platform", model="LN-12", serial=serial)
    d("set_mode", mode="manual")
    null_biases(d)
    d("align", duration_s=ALIGN_S)
    d("navigate")
    trim_drifts(d, iterations=3, run_s=3600.0)
    d("unmount_platform")


def _acceptance(d: Driver, serial: str, extra: Mapping[str, Any]) -> tuple[RunState, Any]:
    calibrate(d, serial)
    out = run_procedure(
        "platform_acceptance_tests",
        d,
        serial,
        extra,
        prepare=lambda d, key: prepare_acceptance(d, key, serial),
    )
    if d.bench.truth()["platform"]:  # a stopped run leaves it mounted
        d("set_table", azimuth_deg=0.0, tilt_deg=0.0)
        d("unmount_platform")
    return out


def test_a_good_platform_passes_every_acceptance_test() -> None:
    d, installers = installed_bench()
    # an in-spec unit that was not one of the installation's four (the first such, seed 1)
    serial = next(
        str(u["serial"])
        for u in d.bench.truth()["shelf"]
        if not u["faults"] and u["serial"] not in installers
    )
    assert not next(u for u in d.bench.truth()["shelf"] if u["serial"] == serial)["faults"]
    state, analyses = _acceptance(d, serial, {})
    assert state.status == "completed" and state.verdict == "pass", {
        k: [a.verdict for a in v] for k, v in analyses.items()
    }
    got = {k: v[-1].verdict for k, v in analyses.items()}
    assert got == expected_verdicts(step_values(state))
    g = analyses["gyrocompass_test"][-1]
    (entry,) = g.logbook
    assert entry["platform_serial"] == serial and entry["platform_model"] == "LN-12"
    assert (
        entry["azimuth_difference_arcmin"]
        == step_values(state)["gyrocompass_test"]["azimuth_arcmin"]
    )
    assert entry["azimuth_limit_arcmin"] == 17.0 and entry["level_limit_arcmin"] == 12.0
    # P(A|G), P(A|Ḡ) with no record: the initial four-platform alignment, σy = 8.5/√4
    risks = acceptance_probabilities(8.5, 17.0, 8.5 / 2.0)
    figures = {f.label: f for f in g.figures}
    assert figures["P(A|G): a good platform accepted on this table"].value == pytest.approx(
        risks.p_accept_given_good
    )
    assert figures["P(A|Ḡ): a bad platform accepted on this table"].value == pytest.approx(
        risks.p_accept_given_bad
    )
    # the truth: the table is on north within the installation's interval, so an in-spec
    # platform's difference angle is its own error plus the table's
    assert abs(d.bench.truth()["table_azimuth_misalignment_arcmin"]) < 8.5


def test_a_scale_factor_fault_fails_the_scale_factor_test() -> None:
    d, _ = installed_bench()
    serial = serial_with(d, "scale_factor")
    state, analyses = _acceptance(d, serial, {})
    assert state.status == "completed" and state.verdict == "fail"
    stopped = [p.step.key for p in state.steps if p.status == "stopped"]
    assert stopped == ["accel_scale_factor_test"]
    assert analyses["gyrocompass_test"][-1].verdict == "pass"
    sf = analyses["accel_scale_factor_test"][-1]
    assert sf.verdict == expected_verdicts(step_values(state))["accel_scale_factor_test"]
    # the truth: the axis whose scale factor error is beyond 0.0003 is the one that failed
    unit = d.bench._rig.unit_of("LN-12", serial)
    bad_axes = {
        axis
        for axis, e in zip(
            ("north", "east", "vertical"), unit.accel_scale_factor_error, strict=True
        )
        if abs(e) > LIMITS["accel_scale_factor_g"].value
    }
    failed = {a["axis"] for a in sf.results["axes"] if a["verdict"] == "fail"}
    assert failed == bad_axes and failed
    assert "Reject the platform" in sf.advice


# -- the logbook's statistics, and the realignment, through the API's logbook -------------------


def _bench_in_logbook(client: TestClient, headers: dict[str, str]) -> int:
    svc.clear_caches()
    config = demo_config(SEED)
    body = {
        "name": "Maintenance bench",
        "latitude_deg": config.latitude_deg,
        "seed": SEED,
        "readout_device": config.readout_device,
        "shelf_size": config.shelf_size,
        "shelf_one_of_each_fault": True,
    }
    r = client.post("/api/v1/benches", json=body, headers=headers)
    assert r.status_code == 201, r.text
    return int(r.json()["id"])


def _running_average(client: TestClient, bench_id: int, headers: dict[str, str]) -> Any:
    r = client.get(f"/api/v1/benches/{bench_id}/running-average", headers=headers)
    assert r.status_code == 200, r.text
    return r.json()


def prepare_realignment(d: Driver, key: str, serial: str) -> None:
    if key == "mount":
        d("set_table", azimuth_deg=0.0, tilt_deg=0.0)
        d("mount_platform", model="LN-12", serial=serial)
        d("set_mode", mode="align")
        d("align", duration_s=ALIGN_S)


def click_suggestions(d: Driver, key: str, analysis: StepAnalysis) -> None:
    """The step page's buttons: the first suggested turn or tap (one tap, then read again)."""
    if key in ("turn", "on_north") and analysis.suggestions:
        s = analysis.suggestions[0]
        d(s.action, **dict(s.params))


def test_realignment_by_the_logbooks_running_average(
    client: TestClient, db: Session, supervisor: User
) -> None:
    """The table knocked off north since its installation; the acceptance tests of the shelf's
    in-spec units record their gyrocompass results (as the run service writes a step's
    ``logbook``); the logbook recommends a realignment; the run turns the barrel by the mean and
    the true table error lands within the mean's 95 % interval (with the floor)."""
    sup = bearer(db, supervisor)
    bench_id = _bench_in_logbook(client, sup)
    d, installers = installed_bench()
    d("rotate_barrel", degrees=0.2)  # knocked about 12′ east of north, recorded nowhere
    knocked = d.bench.truth()["table_azimuth_misalignment_arcmin"]
    assert knocked > 6.0
    in_spec = [str(u["serial"]) for u in d.bench.truth()["shelf"] if not u["faults"]]
    last = None
    for serial in in_spec:
        ra = _running_average(client, bench_id, sup)
        state, analyses = _acceptance(d, serial, {"running_average": ra})
        g = analyses["gyrocompass_test"][-1]
        (entry,) = g.logbook
        r = client.post(
            f"/api/v1/benches/{bench_id}/gyrocompass-results",
            json={**entry, "source": "simulated"},
            headers=sup,
        )
        assert r.status_code == 201, r.text
        assert r.json()["accepted"] is (g.verdict == "pass")
        last = (ra, g)
    # the gyrocompass step's P(A|G), P(A|Ḡ) are the logbook's for this table (one computation)
    assert last is not None
    ra, g = last
    figures = {f.label: f for f in g.figures}
    acc = ra["acceptance"]
    assert figures["P(A|G): a good platform accepted on this table"].value == pytest.approx(
        acc["p_accept_given_good"], rel=1e-12
    )
    assert figures["P(A|Ḡ): a bad platform accepted on this table"].value == pytest.approx(
        acc["p_accept_given_bad"], rel=1e-12
    )
    given = figures["P(A|G), P(A|Ḡ) given the table's estimated offset"]
    assert given.value == pytest.approx(acc["given_offset_p_accept_given_good"], rel=1e-12)
    independent = acceptance_given_table_offset(
        8.5, 17.0, ra["mean_arcmin"], 8.5 / math.sqrt(ra["n"])
    )
    assert given.value == pytest.approx(independent.p_accept_given_good, rel=1e-9)

    ra = _running_average(client, bench_id, sup)
    assert ra["realignment_recommended"] is True and ra["n"] == len(in_spec), ra["reason"]
    true_before = d.bench.truth()["table_azimuth_misalignment_arcmin"]
    state, analyses = run_procedure(
        "running_average_realignment",
        d,
        None,
        {"running_average": ra},
        prepare=lambda d, key: prepare_realignment(d, key, installers[0]),
        on_step=click_suggestions,
    )
    assert state.status == "completed" and state.verdict == "pass"
    true_after = d.bench.truth()["table_azimuth_misalignment_arcmin"]
    m = ra["readjust_by_arcmin"]
    assert analyses["review"][-1].results["correction_arcmin"] == m
    # the barrel turned by −m (the synchro's tolerance; the stable element held north)
    assert true_before - true_after == pytest.approx(m, abs=TOLERANCE_ARCMIN + 0.1)
    # the true table error now within the stated interval of the mean, with the fixed floor
    stated = ra["floor"]["ci95_half_width_with_floor_arcmin"]
    assert abs(true_after) <= stated
    # the supervisor's record: RealignmentCreate's fields, which start a new epoch
    (entry,) = analyses["record"][-1].logbook
    assert entry["azimuth_correction_arcmin"] == m
    assert entry["platforms_averaged"] == len(in_spec)
    r = client.post(f"/api/v1/benches/{bench_id}/realignments", json=entry, headers=sup)
    assert r.status_code == 201, r.text
    after = _running_average(client, bench_id, sup)
    assert after["epoch"] == ra["epoch"] + 1 and after["n"] == 0
    assert after["acceptance"]["platforms_averaged"] == len(in_spec)
    d("unmount_platform")


# -- entered values: a shop with real instruments -------------------------------------------------


def _entered(name: str, serial: str | None, typed: Mapping[str, Mapping[str, float]], extra: Any):
    """Run a procedure with typed values only (each within its entry range)."""
    proc = PROCEDURES[name]
    state = replay(proc, [])
    analyses: dict[str, StepAnalysis] = {}
    earlier: dict[str, Mapping[str, Any]] = {}
    while state.current is not None:
        step = state.current.step
        attempt = state.current_attempt
        assert attempt is not None
        values = {m.name: m.check_entry(typed[step.key][m.name]) for m in step.measurements}
        for n, v in values.items():
            state.apply(MeasurementTaken(step.key, attempt, n, v, "entered"))
        analysis = None
        if step.analysis is not None:
            ctx = Context(
                step=step.key,
                platform_model="LN-12" if serial else None,
                platform_serial=serial,
                latitude_deg=LATITUDE,
                earlier=dict(earlier),
                extra=extra,
            )
            analysis = analyse(step.analysis, values, ctx)
            analyses[step.key] = analysis
            earlier[step.key] = analysis.results
        decide(state, step, attempt, analysis)
    return state, analyses


def _typed_acceptance() -> dict[str, dict[str, float]]:
    """What a technician copies from the DVM and the synchro readout of a good unit."""
    sf: dict[str, float] = {}
    pitched = {
        0.0: ("north", -1.0),
        90.0: ("east", 1.0),
        180.0: ("north", 1.0),
        270.0: ("east", -1.0),
    }
    for t, a in SCALE_FACTOR_POSITIONS:
        axis, sense = pitched[a]
        other = "east" if axis == "north" else "north"
        sf[f"sf_t{t:g}_a{a:g}_{axis}_g"] = round(sense * math.sin(math.radians(t)) + 4e-5, 5)
        sf[f"sf_t{t:g}_a{a:g}_{other}_g"] = 0.00003
        sf[f"sf_t{t:g}_a{a:g}_vertical_g"] = round(math.cos(math.radians(t)) - 2e-5, 5)
    lin: dict[str, float] = {}
    from app.stats.platform_tests.geometry import expected_gimbal_angles_deg

    for t, a in LINEARITY_POINTS:
        az, ns, ew = expected_gimbal_angles_deg(t, a)
        for ch, v, off in (
            ("azimuth", az, 3.5),
            ("level_north_south", ns, -2.0),
            ("level_east_west", ew, 1.5),
        ):
            x = round(v * 60.0 + off, 1)
            lin[f"lin_t{t:g}_a{a:g}_{ch}_arcmin"] = (x + 10800.0) % 21600.0 - 10800.0
    return {
        "gyrocompass_test": {
            "azimuth_arcmin": 6.4,
            "level_north_south_arcmin": -2.1,
            "level_east_west_arcmin": 3.0,
        },
        "accel_scale_factor_test": sf,
        "synchro_null_test": {
            "null_azimuth_arcmin": 3.2,
            "null_level_north_south_arcmin": -1.5,
            "null_level_east_west_arcmin": 0.8,
        },
        "synchro_linearity_test": lin,
        "gyro_drift_north": {
            "north_heading_start_arcmin": 6.3,
            "north_drift_deg_per_h": 0.004,
            "north_heading_end_arcmin": 6.5,
        },
        "gyro_drift_east": {
            "east_heading_start_arcmin": -5393.5,
            "east_drift_deg_per_h": -0.006,
            "east_heading_end_arcmin": -5393.2,
        },
        "gyro_drift_azimuth": {
            "azimuth_heading_start_arcmin": 6.6,
            "azimuth_drift_deg_per_h": 0.011,
            "azimuth_heading_end_arcmin": 6.9,
        },
        "mount": {},
        "release": {},
    }


def test_acceptance_tests_with_entered_values() -> None:
    typed = _typed_acceptance()
    state, analyses = _entered("platform_acceptance_tests", "12-0042", typed, {})
    assert state.status == "completed" and state.verdict == "pass"
    verdicts = {k: a.verdict for k, a in analyses.items()}
    assert verdicts == expected_verdicts(typed)
    assert verdicts["gyrocompass_test"] == "pass" and verdicts["accel_scale_factor_test"] == "pass"
    # an hour's run cannot show 0.004 °/h within 0.02 °/h beyond doubt (2u = 0.034 °/h)
    assert verdicts["gyro_drift_north"] == "marginal"
    (entry,) = analyses["gyrocompass_test"].logbook
    assert entry == {
        "platform_serial": "12-0042",
        "platform_model": "LN-12",
        "azimuth_difference_arcmin": 6.4,
        "level_north_south_arcmin": -2.1,
        "level_east_west_arcmin": 3.0,
        "azimuth_limit_arcmin": 17.0,
        "level_limit_arcmin": 12.0,
    }
    figures = {f.label: f for f in analyses["gyrocompass_test"].figures}
    assert (
        figures["Difference angle (azimuth synchro)"].text == "+6.40′ east of the platform's north"
    )


def test_a_failed_gyrocompass_test_stops_and_is_still_recorded() -> None:
    typed = _typed_acceptance()
    typed["gyrocompass_test"]["azimuth_arcmin"] = -18.5
    state, analyses = _entered("platform_acceptance_tests", "12-0042", typed, {})
    assert state.verdict == "fail" and [
        p.step.key for p in state.steps if p.status == "stopped"
    ] == ["gyrocompass_test"]
    g = analyses["gyrocompass_test"]
    assert g.logbook[0]["azimuth_difference_arcmin"] == -18.5  # the logbook keeps rejections
    assert "Reject the platform" in g.advice


RECORD = {
    "bench_id": 1,
    "epoch": 0,
    "n": 16,
    "mean_arcmin": 4.8,
    "std_arcmin": 8.1,
    "ci95_half_width_arcmin": 4.32,
    "realignment_recommended": True,
    "reason": "16 results since the last realignment: the count rule (thesis VIII).",
    "trigger": "count",
    "readjust_by_arcmin": 4.8,
    "floor": {"ci95_half_width_with_floor_arcmin": 4.6},
    "shift_detector": {"change_index": None},
    "acceptance": {
        "acceptance_limit_arcmin": 17.0,
        "platform_sigma_arcmin": 8.5,
        "platforms_averaged": 4,
        "table_sigma_arcmin": 4.25,
        "table_sigma_source": "σx/√4: the initial alignment averaged 4 platforms",
    },
}
"""The shape of ``GET /running-average`` the realignment reads (the fields it uses)."""


def test_realignment_with_entered_values() -> None:
    typed = {
        "turn": {"azimuth_before_arcmin": 2.3},
        "on_north": {
            "now_azimuth_arcmin": -2.3,  # 2.3 − 4.8 = −2.5 aimed at, 0.2′ from it
            "now_level_north_south_arcmin": 1.1,
            "now_level_east_west_arcmin": -0.6,
        },
        "review": {},
        "mount": {},
        "record": {},
    }
    state, analyses = _entered(
        "running_average_realignment", None, typed, {"running_average": RECORD}
    )
    assert state.status == "completed" and state.verdict == "pass"
    turn = analyses["turn"]
    assert turn.results["target_arcmin"] == pytest.approx(2.3 - 4.8)
    (s,) = turn.suggestions  # 4.8′ is below a hand turn's worth (9′): taps, counter-clockwise
    assert s.action == "tap_barrel" and s.params["direction"] == "ccw"
    assert analyses["on_north"].results["residual_arcmin"] == pytest.approx(0.2)
    assert analyses["record"].logbook == (
        {
            "azimuth_correction_arcmin": 4.8,
            "platforms_averaged": 16,
            "note": analyses["record"].logbook[0]["note"],
        },
    )
    sy = next(f for f in analyses["record"].figures if f.label.startswith("Table σy"))
    assert sy.value == pytest.approx(8.5 / 4.0)


def test_realignment_not_due_stops_at_the_review() -> None:
    record = {**RECORD, "realignment_recommended": False, "trigger": "none", "n": 5}
    record["reason"] = "Not due: 5 of 16 results; the interval includes zero."
    state, analyses = _entered(
        "running_average_realignment", None, {"review": {}}, {"running_average": record}
    )
    assert state.verdict == "fail" and state.steps[0].status == "stopped"
    assert "this run ends without a realignment" in analyses["review"].advice


def test_a_large_mean_is_turned_by_hand_against_its_sign() -> None:
    """Sign convention: a mean east of north (+) turns the barrel counter-clockwise (−)."""
    record = {**RECORD, "mean_arcmin": 12.6, "readjust_by_arcmin": 12.6}
    ctx = Context(
        step="turn",
        earlier={
            "review": {"recommended": True, "correction_arcmin": 12.6, "platforms_averaged": 16}
        },
        extra={"running_average": record},
    )
    a = analyse("realignment_turn", {"azimuth_before_arcmin": 0.0}, ctx)
    (s,) = a.suggestions
    assert s.action == "rotate_barrel" and s.params["degrees"] == pytest.approx(
        -12.6 / 60.0, abs=1e-4
    )
    assert "counter-clockwise" in s.label


def test_a_shift_corrects_by_the_mean_since_the_shift() -> None:
    """After a shift alarm the correction is the mean since the change, and it averages only
    those results (``shift_detector.change_index`` on)."""
    record = {
        **RECORD,
        "trigger": "shift",
        "readjust_by_arcmin": 9.5,
        "shift_detector": {"change_index": 10},
    }
    a = analyse("realignment_review", {}, Context(step="review", extra={"running_average": record}))
    assert a.verdict == "pass"
    assert a.results["correction_arcmin"] == 9.5 and a.results["platforms_averaged"] == 6


def test_the_gyrocompass_test_refuses_another_platforms_readings() -> None:
    values = {"azimuth_arcmin": 1.0, "level_north_south_arcmin": 0.0, "level_east_west_arcmin": 0.0}
    data = {name: {"platform_serial": "12-9999"} for name in values}
    ctx = Context(step="gyrocompass_test", platform_serial="12-0042", data=data)
    with pytest.raises(Invalid, match="mount the run's platform"):
        analyse("gyrocompass_test", values, ctx)


def test_the_analyses_module_is_documented_and_its_examples_run() -> None:
    import app.services.run_analyses.acceptance as module

    assert module.__doc__ and "running_average" in module.__doc__
    result = doctest.testmod(module)
    assert result.failed == 0 and result.attempted > 0
