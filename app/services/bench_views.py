"""What the bench pages show, read in one place with bounded queries.

The bench page needs the technician's view of the bench, the newest rows of its log with their
count, one drift run's strip chart, each instrument's last reading and (for a supervisor) the
truth and its grade; the list page needs every bench with the platform mounted on it now. Each
comes from a fixed number of indexed queries however long the history (issue 7 §1), read in one
transaction that ends before anything is computed or rendered.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from sqlalchemy.orm import Session

from app.db import benches as store
from app.db import sites as site_store
from app.db.bench_models import BenchRecord
from app.db.models import Site
from app.db.session import end_read
from app.schemas.benches import BenchEventPublic, BenchPublic, BenchSummary
from app.services import analysis
from app.services import benches as bench_service
from app.services.grading import GradeRow, grade
from app.sim.datasheet import bench_data_sheet

__all__ = [
    "CHART_ACTIONS",
    "INSTRUMENT_ACTIONS",
    "PLATFORM_ACTIONS",
    "UNIT_INSTRUMENTS",
    "BenchListRow",
    "BenchPageData",
    "MountedPlatform",
    "MountedUnit",
    "bench_list",
    "bench_page_data",
]

#: Instrument → the action whose readings it displays.
INSTRUMENT_ACTIONS: Mapping[str, str] = {
    "dvm": "read_accelerometer",
    "synchros": "read_synchros",
    "spirit_level": "read_spirit_level",
    "compass": "read_compass",
    "control_transformer": "read_control_transformer",
    # the acceptance tests of thesis VII.A (analysed by app.services.analysis for the page)
    "accel_scale_factor_test": "accel_scale_factor_test",
    "synchro_null_test": "synchro_null_test",
    "synchro_linearity_test": "synchro_linearity_test",
    "gyro_drift_test": "gyro_drift_test",
}

#: The instruments that read the mounted unit: their readings belong to the unit mounted when
#: they were taken (the page names it, and marks a reading of a unit no longer mounted).
UNIT_INSTRUMENTS = (
    "dvm",
    "synchros",
    "control_transformer",
    "accel_scale_factor_test",
    "synchro_null_test",
    "synchro_linearity_test",
    "gyro_drift_test",
)

#: The actions whose readings carry a strip chart (``samples``): the drift run of VI.A.2 and
#: the gyro drift test of VII.A.3.
CHART_ACTIONS = ("drift_run", "gyro_drift_test")

#: The actions that mount or unmount a platform or change its mode; each one's readings carry
#: the platform's ``mode`` after it (``app.sim.bench``), and mount/unmount its model and serial.
PLATFORM_ACTIONS = ("mount_platform", "unmount_platform", "set_mode", "align", "navigate")


@dataclass(frozen=True)
class BenchPageData:
    """Everything the bench page shows, as read from the database."""

    record: BenchRecord
    public: BenchPublic
    site: Site | None
    recent_events: list[BenchEventPublic]
    """The newest events, newest first."""
    event_count: int
    drift_run: BenchEventPublic | None
    """The drift run asked for (by sequence) or the newest one."""
    instruments: dict[str, BenchEventPublic]
    """Instrument name → the event of its last reading."""
    truth: dict[str, Any] | None
    grade: list[GradeRow] | None
    acceptance: dict[str, Any] = field(default_factory=dict)
    """Each VII.A test's newest reading analysed (:func:`analysis.acceptance_results_of_readings`)."""
    data_sheet: dict[str, Any] = field(default_factory=dict)
    """The bench's data sheets (its table's and every platform model's, app.sim.datasheet)."""
    units: dict[int, MountedUnit] = field(default_factory=dict)
    """Event sequence → the unit mounted when it was taken, for the unit instruments' last
    readings and the charted run (:data:`UNIT_INSTRUMENTS`); absent: no unit was mounted."""


@dataclass(frozen=True)
class MountedUnit:
    """A unit as its mount event named it."""

    model: str | None
    serial: str | None
    mounted_at: int
    """The sequence of its mount event."""


def bench_page_data(
    session: Session,
    bench_id: int,
    *,
    log_rows: int,
    drift_run_sequence: int | None = None,
    with_truth: bool = False,
    refresh: bool = False,
) -> BenchPageData:
    """Read what the bench page shows (``with_truth`` only for a supervisor's page).

    Raises
    ------
    NotFound
        No such bench.
    """
    record = bench_service.get_bench(session, bench_id, refresh=refresh)
    recent = store.recent_events(session, record.id, log_rows)
    count = store.count_events(session, record.id)
    drift_run = store.last_event(session, record.id, CHART_ACTIONS, sequence=drift_run_sequence)
    newest = store.latest_events_of(session, record.id, INSTRUMENT_ACTIONS.values())
    # the unit each reading was taken on: the newest mount before it (one indexed query each,
    # at most one per unit instrument and the chart)
    unit_sequences = {
        newest[INSTRUMENT_ACTIONS[n]].sequence
        for n in UNIT_INSTRUMENTS
        if INSTRUMENT_ACTIONS[n] in newest
    }
    if drift_run is not None:
        unit_sequences.add(drift_run.sequence)
    units: dict[int, MountedUnit] = {}
    for seq in sorted(unit_sequences):
        mount = store.last_event(session, record.id, "mount_platform", before=seq)
        if mount is not None:
            params: Mapping[str, Any] = json.loads(mount.params)
            units[seq] = MountedUnit(params.get("model"), params.get("serial"), mount.sequence)
    site = site_store.get_site(session, record.site_id) if record.site_id else None
    public = bench_service.bench_public(session, record)  # ends the read transaction
    truth = bench_service.truth(session, record) if with_truth else None
    end_read(session)
    instruments = {
        name: bench_service.event_public(newest[action])
        for name, action in INSTRUMENT_ACTIONS.items()
        if action in newest
    }
    return BenchPageData(
        record=record,
        public=public,
        site=site,
        recent_events=[bench_service.event_public(e) for e in recent],
        event_count=count,
        drift_run=bench_service.event_public(drift_run) if drift_run else None,
        instruments=instruments,
        truth=truth,
        grade=grade(truth) if truth is not None else None,
        acceptance=analysis.acceptance_results_of_readings(
            {
                a: instruments[a].readings
                for a in analysis.ACCEPTANCE_TEST_ACTIONS
                if a in instruments
            },
            record.latitude_deg,
            record.earth_preset,
        ),
        data_sheet=bench_data_sheet(store.bench_config(record).table_model),
        units=units,
    )


@dataclass(frozen=True)
class MountedPlatform:
    model: str | None
    serial: str | None
    mode: str | None


@dataclass(frozen=True)
class BenchListRow:
    bench: BenchSummary
    platform: MountedPlatform | None


def bench_list(session: Session) -> list[BenchListRow]:
    """Every bench with the platform mounted on it now.

    The platform comes from each bench's newest mount/unmount event and newest mode-changing
    event, in one query over all benches, instead of rebuilding each bench's state: the list
    costs the same however many benches and events exist.
    """
    records = store.list_benches(session)
    newest_by_bench = store.latest_events_by_bench(session, PLATFORM_ACTIONS)
    end_read(session)
    mounted: dict[int, MountedPlatform] = {}
    for bench_id, newest in newest_by_bench.items():
        mount, unmount = newest.get("mount_platform"), newest.get("unmount_platform")
        if mount is None or (unmount is not None and unmount.sequence > mount.sequence):
            continue
        last = max(newest.values(), key=lambda e: e.sequence)
        params: Mapping[str, Any] = json.loads(mount.params)
        mounted[bench_id] = MountedPlatform(
            model=params.get("model"),
            serial=params.get("serial"),
            mode=json.loads(last.readings).get("mode"),
        )
    return [
        BenchListRow(bench=bench_service.summary(r), platform=mounted.get(r.id)) for r in records
    ]
