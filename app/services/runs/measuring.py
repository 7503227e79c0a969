"""Taking a step's measurements: read on the simulated bench (one at a time, or every missing one
with each distinct action done once) or typed from a real instrument (a value, or a strip chart
as "time, value" lines)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, cast

from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from app.db import runs as store
from app.db.session import end_read, writing
from app.db.users import Principal
from app.procedures.run import (
    MeasurementTaken,
)
from app.procedures.spec import Measurement
from app.schemas.runs import (
    MeasurementCreate,
    RunPublic,
)
from app.services import benches as bench_svc
from app.services.errors import Invalid, NotAllowedNow, Stale
from app.services.runs._state import (
    _check,
    _check_fresh,
    _finite,
    _insert,
    _load,
    _values,
)
from app.services.runs.views import (
    get_run,
)


def _parse_series(text: str, m: Measurement) -> dict[str, list[float]]:
    times: list[float] = []
    values: list[float] = []
    for number, line in enumerate(text.strip().splitlines(), start=1):
        if not line.strip():
            continue
        parts = [p for p in line.replace(";", ",").replace("\t", ",").split(",") if p.strip()]
        if len(parts) == 1:
            parts = line.split()
        try:
            t, v = (float(p) for p in parts)
        except ValueError:
            raise Invalid(
                f'series: line {number} is not "time_s, value" ({line.strip()[:40]!r})',
                field="series",
            ) from None
        if not (math.isfinite(t) and math.isfinite(v)):
            raise Invalid(f"series: line {number} has a number that is not finite", field="series")
        try:
            m.check_entry(v)
        except ValueError as exc:
            raise Invalid(f"series: line {number}: {exc}", field="series") from None
        if times and t <= times[-1]:
            raise Invalid(
                f"series: line {number}: times must increase ({t:g} s after {times[-1]:g} s)",
                field="series",
            )
        times.append(t)
        values.append(v)
    if len(times) < 3:
        raise Invalid("series: at least three “time_s, value” lines", field="series")
    out = {"time_s": times, "values": values}
    if m.reading is not None and m.reading.key:
        out[_series_value_key(m)] = values
    return out


def _series_value_key(m: Measurement) -> str:
    return "volts" if m.unit.strip() == "V" else "values"


def _series_from_reading(reading: Any) -> dict[str, Any]:
    if not isinstance(reading, Mapping):
        raise Invalid("the bench's reading is not a series")
    out = {k: (list(v) if isinstance(v, list | tuple) else v) for k, v in reading.items()}
    if "values" not in out:
        key = next((k for k, v in out.items() if k != "time_s" and isinstance(v, list)), None)
        if key is not None:
            out["values"] = out[key]
    return out


def _mounted_serial(bench: Any) -> str | None:
    platform = bench.public_state().get("platform") if bench is not None else None
    return None if not platform else platform.get("serial")


def take_measurement(
    session: Session, run_id: int, body: MeasurementCreate, *, actor: Principal
) -> RunPublic:
    """Record a measurement of the current step: read on the simulated bench, or typed.

    ``source="simulated"`` performs the measurement's bench action with its parameters and
    takes the reading (the bench event's sequence is kept with it); ``"entered"`` checks the
    typed value (or series) against the instrument's range.

    Raises
    ------
    NotFound
        No such run.
    Invalid
        Not the current step, no such measurement, a value outside its entry range, a
        simulated reading of a measurement the bench cannot give.
    NotAllowedNow
        The run has ended, or the bench is not in the state the reading needs.
    Stale
        ``expected_sequence`` stale, or another writer got there first.
    """
    loaded = _load(session, run_id)
    end_read(session)
    _check_fresh(loaded, body.expected_sequence)
    attempt = loaded.state.current_attempt or 0
    probe = MeasurementTaken(body.step, attempt, body.name, 0.0, body.source)
    _check(loaded, probe)
    step = loaded.procedure.step(body.step)
    m = step.measurement(body.name)
    data: dict[str, Any] = {}
    bench_sequence: int | None = None
    if body.source == "simulated":
        if m.reading is None:
            raise Invalid(
                f'source: {m.label} is not read on the simulated bench; type it (source "entered")',
                field="source",
            )
        applied = bench_svc.act(
            session,
            loaded.run.bench_id,
            action=m.reading.action,
            params=dict(m.reading.params),
            actor=actor.username,
            role=actor.role,
        )
        end_read(session)
        bench_sequence = applied.event.sequence
        value, data = _bench_value(m, applied)
    else:
        if m.kind == "series":
            if body.series is None:
                raise Invalid(
                    f'series: {m.label} is a strip chart: give "time_s, value" lines',
                    field="series",
                )
            data["series"] = _parse_series(body.series, m)
            value = float(len(data["series"]["time_s"]))
        else:
            if body.value is None:
                raise Invalid(
                    f"value: type {m.label} ({m.entry_low:g} to {m.entry_high:g} {m.unit})",
                    field="value",
                )
            try:
                value = m.check_entry(body.value)
            except ValueError as exc:
                raise Invalid(f"value: {exc}", field="value") from None
        if body.platform_serial is not None:
            data["platform_serial"] = body.platform_serial
        elif step.per_platform:
            raise Invalid(
                "platform_serial: each value of this step is one platform's: name its serial",
                field="platform_serial",
            )
    payload_data = _finite(data) if data else None
    record = MeasurementTaken(
        body.step, attempt, body.name, value, body.source, bench_sequence, payload_data
    )
    _insert(
        session,
        loaded,
        record,
        actor=actor.username,
        kind="measurement",
        step=body.step,
        attempt=attempt,
        name=body.name,
        value=value,
        source=body.source,
        bench_sequence=bench_sequence,
        payload={"data": payload_data} if payload_data else {},
    )
    return get_run(session, run_id)


def take_bench_readings(
    session: Session, run_id: int, step_key: str, *, expected_sequence: int | None, actor: Principal
) -> RunPublic:
    """Take every bench measurement of the current step still missing in its attempt, each
    distinct bench action done once (a scale factor position gives all its accelerometers from
    one performance), in the declared order (a table setting before the readings it affects).

    Raises
    ------
    As :func:`take_measurement`; ``Invalid`` when the step has nothing left to read on the
    bench.
    """
    loaded = _load(session, run_id)
    end_read(session)
    _check_fresh(loaded, expected_sequence)
    progress = loaded.state.current
    if progress is None:
        raise NotAllowedNow(f"run {run_id} is {loaded.state.status.replace('_', ' ')}")
    step = progress.step
    if step_key != step.key:
        raise Invalid(f"step: the run is on step {step.key!r}, not {step_key!r}", field="step")
    have = _values(loaded)
    todo = [m for m in step.measurements if m.reading is not None and m.name not in have]
    if not todo:
        raise Invalid(
            "step: every bench reading of this step is in; read one again with its own button",
            field="step",
        )
    attempt = loaded.state.current_attempt or 1
    taken: list[tuple[MeasurementTaken, dict[str, Any]]] = []
    done: dict[tuple[str, str], Any] = {}
    for m in todo:
        assert m.reading is not None
        key = (m.reading.action, store.dumps(dict(m.reading.params)))
        applied = done.get(key)
        if applied is None:
            applied = done[key] = bench_svc.act(
                session,
                loaded.run.bench_id,
                action=m.reading.action,
                params=dict(m.reading.params),
                actor=actor.username,
                role=actor.role,
            )
            end_read(session)
            # a later action may change what an earlier one read: read it again after it
            done = {k: v for k, v in done.items() if k == key}
        value, data = _bench_value(m, applied)
        record = MeasurementTaken(
            step.key, attempt, m.name, value, "simulated", applied.event.sequence, data or None
        )
        loaded.state.check(record)
        taken.append((record, data))
    sequence = loaded.sequence
    try:
        with writing(session):
            for record, data in taken:
                sequence += 1
                loaded.state.apply(record)
                store.insert_record(
                    session,
                    run_id=loaded.run.id,
                    sequence=sequence,
                    status_after=loaded.state.status,
                    verdict_after=loaded.state.verdict,
                    recorded_by=actor.username,
                    kind="measurement",
                    step=step.key,
                    attempt=attempt,
                    name=record.name,
                    value=record.value,
                    source="simulated",
                    bench_sequence=record.bench_sequence,
                    payload={"data": data} if data else {},
                )
    except IntegrityError:
        raise Stale(
            f"run {run_id} moved on while this was being recorded (another technician on the "
            "same run): nothing of yours was stored; reload the run and go on from where it is",
            current=sequence,
        ) from None
    return get_run(session, run_id)


def _bench_value(m: Measurement, applied: Any) -> tuple[float, dict[str, Any]]:
    """A measurement's value (and data) from a bench action's readings."""
    assert m.reading is not None
    data: dict[str, Any] = {}
    reading = applied.readings.get(m.reading.key)
    if m.kind == "series":
        data["series"] = _series_from_reading(reading)
        value = float(len(data["series"].get("values") or []))
    else:
        if not isinstance(reading, int | float) or isinstance(reading, bool):
            raise Invalid(f"the bench gave no number for {m.label}")
        value = float(reading)
    serial = _mounted_serial(applied.bench)
    if serial is not None:
        data["platform_serial"] = serial
    return value, cast(dict[str, Any], _finite(data))
