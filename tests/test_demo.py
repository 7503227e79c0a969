"""The demo data: idempotent, and a demo bench stored by another simulation version (which the
server cannot replay) is renamed aside and made anew, so `make run` always opens a usable bench."""

from __future__ import annotations

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.bench_models import BenchRecord
from app.db.models import User
from app.demo import DEMO_BENCH_NAME, DEMO_SHELF_SIZE, DEMO_USERS, seed_demo
from app.services import benches as bench_service
from app.sim import SIMULATION_VERSION
from app.sim.faults import FAULT_KINDS


def _benches(db: Session) -> list[BenchRecord]:
    return list(db.execute(select(BenchRecord).order_by(BenchRecord.id)).scalars())


def test_seed_is_idempotent(db: Session) -> None:
    seed_demo(db)
    seed_demo(db)
    benches = _benches(db)
    assert [b.name for b in benches] == [DEMO_BENCH_NAME]
    assert benches[0].simulation_version == SIMULATION_VERSION
    users = {u.username for u in db.execute(select(User)).scalars()}
    assert users == {login.username for login in DEMO_USERS}
    view = bench_service.bench_public(db, benches[0])
    assert len(view.shelf) == DEMO_SHELF_SIZE >= 12
    assert view.platforms_on_hand == []  # none mounted yet


def test_the_demo_shelf_has_a_unit_with_each_fault(db: Session) -> None:
    """By construction (shelf_one_of_each_fault), whatever the demo bench's seed."""
    seed_demo(db)
    shelf = bench_service.truth(db, _benches(db)[0])["shelf"]
    for kind in FAULT_KINDS:
        assert any(kind in u["faults"] for u in shelf), kind
    in_spec = [u for u in shelf if not u["faults"]]
    assert len(in_spec) >= 4  # enough to install the table (VI.D)


def test_a_demo_bench_of_another_simulation_version_is_made_anew(db: Session) -> None:
    seed_demo(db)
    old = _benches(db)[0]
    old.simulation_version = 0  # as migration 0003 marks a bench stored before versions
    db.commit()
    seed_demo(db)
    benches = _benches(db)
    assert [b.name for b in benches] == [
        f"{DEMO_BENCH_NAME} (simulation version 0)",
        DEMO_BENCH_NAME,
    ]
    assert benches[1].simulation_version == SIMULATION_VERSION
    bench_service.bench_public(db, benches[1])  # the new one can be replayed


def test_the_demo_bench_seed_is_drawn_not_constant_and_kept(db: Session) -> None:
    """A constant demo seed would let anyone rebuild the demo bench's truth offline."""
    seed_demo(db)
    first = _benches(db)[0]
    seed = first.seed
    seed_demo(db)  # idempotent: the same bench, the same seed
    assert [(b.id, b.seed) for b in _benches(db)] == [(first.id, seed)]
    first.simulation_version = 0  # made anew: a fresh draw
    db.commit()
    seed_demo(db)
    old, new = _benches(db)
    assert old.seed == seed and new.seed != seed
    assert len(str(new.seed)) >= 12  # shorter only once in 10⁸ draws of 63 bits
