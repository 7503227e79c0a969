"""The logbook's storage and use cases on SQLite and PostgreSQL: records are appended and
audited with exactly their canonical content; corrections and exclusions leave the running
average; a realignment starts an epoch; the SQL aggregates equal the stats of the values."""

from __future__ import annotations

import json

import numpy as np
import pytest
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.db import benches as bench_store
from app.db import logbook as store
from app.db.audit import canonical_json, verify_audit
from app.db.logbook_models import Exclusion, GyrocompassResult, Realignment
from app.db.models import AuditEntry, Role
from app.schemas.logbook import (
    ExclusionCreate,
    GyrocompassCorrectionCreate,
    GyrocompassResultCreate,
    LevelingAdjustment,
    RealignmentCreate,
    RunningAverageParams,
)
from app.services import logbook as svc
from app.services.errors import Conflict, Forbidden, Invalid, NotFound
from app.stats.averaging import mean_confidence_interval
from app.stats.control import realignment_recommendation


@pytest.fixture
def bench_id(db: Session) -> int:
    record = bench_store.insert_bench(
        db,
        name="Logbook bench",
        latitude_deg=40.0,
        seed=5,
        readout_device="synchro_bridge",
        earth_preset="wgs84",
        site_id=None,
        actor="sup",
        simulation_version=1,
    )
    db.commit()
    svc.clear_caches()
    return record.id


def _result(az: float, serial: str = "12-0001", **kw: object) -> GyrocompassResultCreate:
    return GyrocompassResultCreate(
        platform_serial=serial,
        platform_model="LN-12",
        azimuth_difference_arcmin=az,
        level_north_south_arcmin=kw.pop("ns", 1.0),  # type: ignore[arg-type]
        level_east_west_arcmin=kw.pop("ew", -1.0),  # type: ignore[arg-type]
        **kw,  # type: ignore[arg-type]
    )


def _audit_of(db: Session, entity: str, entity_id: int) -> dict[str, object]:
    """The newest audit entry of a record (an id may repeat after another test's cleanup)."""
    entry = db.execute(
        select(AuditEntry)
        .where(AuditEntry.entity == entity, AuditEntry.entity_id == str(entity_id))
        .order_by(AuditEntry.id.desc())
        .limit(1)
    ).scalar_one()
    return json.loads(entry.content)  # type: ignore[no-any-return]


def test_records_are_audited_with_their_canonical_content(db: Session, bench_id: int) -> None:
    r = svc.record_result(db, bench_id, _result(3.5), actor="tech")
    c = svc.correct_result(
        db,
        r.id,
        GyrocompassCorrectionCreate(
            azimuth_difference_arcmin=-3.5,
            level_north_south_arcmin=1.0,
            level_east_west_arcmin=-1.0,
            reason="sign read wrong",
        ),
        actor="tech",
        role=Role.technician,
    )
    x = svc.exclude_result(
        db, c.id, ExclusionCreate(reason="mount loose"), actor="sup", role=Role.supervisor
    )
    a = svc.record_realignment(
        db,
        bench_id,
        RealignmentCreate(azimuth_correction_arcmin=-1.0, platforms_averaged=1),
        actor="sup",
        role=Role.supervisor,
    )
    svc.record_adjustment(
        db, bench_id, LevelingAdjustment(kind="leveling", screw=1, turns=0.5), actor="tech"
    )
    db.expire_all()
    assert len(store.AUDITED) == 4
    for table, (model, canonical) in store.AUDITED.items():
        rows = list(db.execute(select(model).where(model.bench_id == bench_id)).scalars())
        assert rows, table
        for row in rows:
            stored = _audit_of(db, table, row.id)
            assert stored == json.loads(canonical_json(canonical(row))), table
    assert verify_audit(db).ok
    assert {r.id, c.id} == {
        row.id
        for row in db.execute(
            select(GyrocompassResult).where(GyrocompassResult.bench_id == bench_id)
        ).scalars()
    }
    assert db.get(Exclusion, x.id) is not None and db.get(Realignment, a.id) is not None
    assert a.epoch == 1 and a.platforms_averaged == 1


def test_verdict_uses_the_limits_given(db: Session, bench_id: int) -> None:
    assert svc.record_result(db, bench_id, _result(16.9), actor="t").accepted
    assert not svc.record_result(db, bench_id, _result(17.1), actor="t").accepted
    assert not svc.record_result(db, bench_id, _result(1.0, ns=12.5), actor="t").accepted
    tight = svc.record_result(db, bench_id, _result(9.0, azimuth_limit_arcmin=8.5), actor="t")
    assert not tight.accepted and tight.azimuth_limit_arcmin == 8.5


def test_running_average_matches_the_values(db: Session, bench_id: int) -> None:
    rng = np.random.default_rng(3)
    values = rng.normal(2.0, 8.5, 12).round(2).tolist()
    ids = [svc.record_result(db, bench_id, _result(v), actor="t").id for v in values]
    # one excluded, one corrected (the correction takes its place)
    svc.exclude_result(
        db, ids[3], ExclusionCreate(reason="bumped"), actor="s", role=Role.supervisor
    )
    svc.correct_result(
        db,
        ids[5],
        GyrocompassCorrectionCreate(
            azimuth_difference_arcmin=0.25,
            level_north_south_arcmin=0.0,
            level_east_west_arcmin=0.0,
            reason="typo",
        ),
        actor="t",
        role=Role.technician,
    )
    expected = [v for i, v in enumerate(values) if i != 3]
    expected[4] = 0.25
    params = RunningAverageParams()
    ra = svc.running_average(db, bench_id, params)
    mi = mean_confidence_interval(expected)
    assert ra.n == len(expected) == 11
    assert ra.mean_arcmin == pytest.approx(mi.mean)
    assert ra.std_arcmin == pytest.approx(mi.std)
    assert ra.ci95_half_width_arcmin == pytest.approx(mi.half_width)
    rec = realignment_recommendation(expected, 8.5, 16)
    assert ra.shift_detector.cusum_upper_sigma == pytest.approx(rec.cusum.upper_sigma[-1])  # type: ignore[union-attr]
    assert ra.reason.startswith("11 results since the last realignment")
    assert ra.floor.ci95_half_width_with_floor_arcmin is not None
    assert ra.floor.ci95_half_width_with_floor_arcmin >= ra.floor.floor_half_width_arcmin
    assert [v for _, v in store.epoch_values(db, bench_id, 0)] == pytest.approx(expected)
    # new results are fed to the cached detector state: same as a fresh computation
    more = rng.normal(25.0, 8.5, 6).round(2).tolist()
    for v in more:
        svc.record_result(db, bench_id, _result(v), actor="t")
    warm = svc.running_average(db, bench_id, params)
    svc.clear_caches()
    cold = svc.running_average(db, bench_id, params)
    assert warm == cold
    assert cold.realignment_recommended and cold.trigger in ("shift", "count")


def test_realignment_starts_an_epoch(db: Session, bench_id: int) -> None:
    for v in (5.0, 6.0, 4.0):
        svc.record_result(db, bench_id, _result(v), actor="t")
    before = svc.running_average(db, bench_id, RunningAverageParams())
    assert before.n == 3 and before.epoch == 0
    svc.record_realignment(
        db,
        bench_id,
        RealignmentCreate(azimuth_correction_arcmin=5.0, platforms_averaged=3),
        actor="s",
        role=Role.supervisor,
    )
    after = svc.running_average(db, bench_id, RunningAverageParams())
    assert after.n == 0 and after.epoch == 1 and after.mean_arcmin is None
    assert not after.realignment_recommended
    assert after.acceptance.platforms_averaged == 3
    assert after.since is not None and before.since is not None and after.since >= before.since
    svc.record_result(db, bench_id, _result(-1.0), actor="t")
    assert svc.running_average(db, bench_id, RunningAverageParams()).n == 1
    # the earlier epoch's results are still there, unchanged
    assert (
        db.scalar(
            select(func.count())
            .select_from(GyrocompassResult)
            .where(GyrocompassResult.bench_id == bench_id)
        )
        == 4
    )


def test_offset_rule(db: Session, bench_id: int) -> None:
    for v in (6.0, 5.0, 6.5, 5.5, 6.0):
        svc.record_result(db, bench_id, _result(v), actor="t")
    ra = svc.running_average(db, bench_id, RunningAverageParams(offset_tolerance_arcmin=1.0))
    assert ra.realignment_recommended and ra.trigger == "offset" and "tolerance" in ra.reason
    loose = svc.running_average(db, bench_id, RunningAverageParams(offset_tolerance_arcmin=30.0))
    assert not loose.realignment_recommended


def test_who_may_do_what(db: Session, bench_id: int) -> None:
    r = svc.record_result(db, bench_id, _result(1.0), actor="alice")
    body = GyrocompassCorrectionCreate(
        azimuth_difference_arcmin=2.0,
        level_north_south_arcmin=0,
        level_east_west_arcmin=0,
        reason="x",
    )
    with pytest.raises(Forbidden):
        svc.correct_result(db, r.id, body, actor="bob", role=Role.technician)
    with pytest.raises(Forbidden):
        svc.exclude_result(
            db, r.id, ExclusionCreate(reason="x"), actor="alice", role=Role.technician
        )
    with pytest.raises(Forbidden):
        svc.record_realignment(
            db,
            bench_id,
            RealignmentCreate(azimuth_correction_arcmin=1.0),
            actor="alice",
            role=Role.technician,
        )
    c = svc.correct_result(db, r.id, body, actor="carol", role=Role.supervisor)
    with pytest.raises(Conflict, match=f"corrected by result {c.id}"):
        svc.correct_result(db, r.id, body, actor="alice", role=Role.technician)
    with pytest.raises(Conflict):
        svc.exclude_result(db, r.id, ExclusionCreate(reason="x"), actor="s", role=Role.supervisor)
    svc.exclude_result(db, c.id, ExclusionCreate(reason="x"), actor="s", role=Role.supervisor)
    with pytest.raises(Conflict, match="already excluded"):
        svc.exclude_result(db, c.id, ExclusionCreate(reason="y"), actor="s", role=Role.supervisor)
    with pytest.raises(NotFound):
        svc.record_result(db, 987654, _result(1.0), actor="t")
    with pytest.raises(NotFound):
        svc.running_average(db, 987654, RunningAverageParams())


def test_history_listing_and_cursor(db: Session, bench_id: int) -> None:
    ids = [
        svc.record_result(db, bench_id, _result(float(i), serial=f"S-{i % 2}"), actor="t").id
        for i in range(7)
    ]
    body = GyrocompassCorrectionCreate(
        azimuth_difference_arcmin=9.0,
        level_north_south_arcmin=0,
        level_east_west_arcmin=0,
        reason="re-read",
    )
    c1 = svc.correct_result(db, ids[2], body, actor="t", role=Role.technician)
    c2 = svc.correct_result(db, c1.id, body, actor="t", role=Role.technician)
    hist = svc.result_history(db, ids[2])
    assert [h.id for h in hist.history] == [ids[2], c1.id, c2.id]
    assert hist.current.id == c2.id and hist.history[0].superseded_by == c1.id
    assert svc.result_history(db, c2.id) == hist
    filters = store.ResultFilters(bench_id=bench_id)
    page1 = svc.list_results(db, svc.ResultQuery(filters=filters, limit=3))
    assert page1.count == 3 and page1.next_cursor is not None
    seen = [r.id for r in page1.data]
    cursor = page1.next_cursor
    while cursor:
        page = svc.list_results(db, svc.ResultQuery(filters=filters, cursor=cursor, limit=3))
        seen += [r.id for r in page.data]
        cursor = page.next_cursor
    # current records only: the corrected original and the first correction are not listed
    assert seen == [i for i in ids if i != ids[2]] + [c2.id]
    serial = svc.list_results(db, svc.ResultQuery(filters=store.ResultFilters(serial="S-1")))
    assert {r.platform_serial for r in serial.data} == {"S-1"} and serial.count == 3
    every = svc.list_results(
        db,
        svc.ResultQuery(
            filters=store.ResultFilters(bench_id=bench_id, current_only=False), limit=100
        ),
    )
    assert every.count == 9
    with pytest.raises(Invalid) as bad:
        svc.list_results(db, svc.ResultQuery(filters=filters, cursor="not-a-cursor"))
    assert bad.value.field == "cursor"
    with pytest.raises(Invalid):
        svc.list_results(db, svc.ResultQuery(filters=filters, limit=0))


def test_the_running_average_is_computed_once_per_stamp(db: Session, bench_id: int) -> None:
    """The answer is kept under the bench's audited stamp (the audit chain's head and the
    bench's row): the same object while nothing is written; a new answer after a result, an
    exclusion, or any other audited write; never a stale one."""
    params = RunningAverageParams()
    first_id = svc.record_result(db, bench_id, _result(4.0), actor="t").id
    a = svc.running_average(db, bench_id, params)
    assert svc.running_average(db, bench_id, params) is a
    assert a.n == 1 and a.mean_arcmin == pytest.approx(4.0)

    svc.record_result(db, bench_id, _result(-2.0), actor="t")
    b = svc.running_average(db, bench_id, params)
    assert b is not a and b.n == 2 and b.mean_arcmin == pytest.approx(1.0)

    svc.exclude_result(
        db, first_id, ExclusionCreate(reason="bumped"), actor="s", role=Role.supervisor
    )
    c = svc.running_average(db, bench_id, params)
    assert c.n == 1 and c.mean_arcmin == pytest.approx(-2.0)

    # another bench's record moves the audit head: computed again, the same numbers
    other = bench_store.insert_bench(
        db,
        name="Other bench",
        latitude_deg=41.0,
        seed=6,
        readout_device="synchro_bridge",
        earth_preset="wgs84",
        site_id=None,
        actor="sup",
        simulation_version=1,
    )
    svc.record_result(db, other.id, _result(9.0), actor="t")
    d = svc.running_average(db, bench_id, params)
    assert d is not c and d == c
    # other parameters are another answer
    e = svc.running_average(db, bench_id, RunningAverageParams(realign_every=4))
    assert e is not d and e.realign_every == 4
    with pytest.raises(NotFound):
        svc.running_average(db, 10**9, params)
