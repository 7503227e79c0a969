"""Demo data so a newcomer can start at once: a demo site, one user of each role, and a demo
bench at the site with a shelf of repaired units to install the table with and then maintain.

The demo bench's shelf holds :data:`DEMO_SHELF_SIZE` units and is stocked with
``shelf_one_of_each_fault`` (:mod:`app.sim.shelf`): by construction at least one unit has each
fault kind of :mod:`app.sim.faults`, so every acceptance test of VII.A fails on some unit of
the demo shelf whatever the bench's seed; the other units are drawn at the model's rates.

The demo logins are fixed and printed at every ``surveyless serve --demo``; demo data is
refused in production mode.
"""

from __future__ import annotations

from dataclasses import dataclass

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.audit import append_record
from app.db.bench_models import BenchRecord
from app.db.benches import insert_bench
from app.db.models import ReadoutDevice, Role, Site
from app.db.session import end_read, writing
from app.db.sites import insert_site
from app.db.users import get_user_by_username
from app.services.accounts import add_user
from app.services.benches import draw_seed
from app.sim import SIMULATION_VERSION

__all__ = ["DEMO_SITE_NAME", "DEMO_USERS", "DemoLogin", "seed_demo"]

DEMO_SITE_NAME = "Demo site — Rolla, Missouri"
DEMO_SITE_LATITUDE_DEG = 37.9514
DEMO_BENCH_NAME = "Demo bench 1"
#: Units on the demo bench's shelf: four to install the table (VI.D), the rest for maintenance
#: (one of each fault kind among them, by construction).
DEMO_SHELF_SIZE = 16


@dataclass(frozen=True)
class DemoLogin:
    username: str
    password: str
    role: Role
    full_name: str


DEMO_USERS = (
    DemoLogin("admin", "admin-demo-pass", Role.admin, "Demo Administrator"),
    DemoLogin("supervisor", "supervisor-demo-pass", Role.supervisor, "Demo Supervisor"),
    DemoLogin("technician", "technician-demo-pass", Role.technician, "Demo Technician"),
)


def seed_demo(session: Session) -> list[DemoLogin]:
    """Create whatever of the demo data is missing (idempotent); return the demo logins.

    The users through the accounts service (their passwords hashed outside any transaction);
    the site and bench (with its shelf) in one write transaction (the demo's fixed values need no
    validation). The demo bench's seed is drawn from the secure random source when the bench is
    made (a constant seed would let anyone rebuild its hidden truth from the open simulation),
    and kept: seeding again finds the bench and changes nothing. A demo bench stored by another
    simulation version, which this server cannot replay, is renamed aside and a new one made.
    """
    for login in DEMO_USERS:
        exists = get_user_by_username(session, login.username) is not None
        end_read(session)
        if not exists:
            add_user(
                session,
                username=login.username,
                password=login.password,
                role=login.role,
                full_name=login.full_name,
                actor="demo",
            )
    with writing(session):
        _seed(session)
    return list(DEMO_USERS)


def _seed(session: Session) -> None:
    if (
        session.execute(select(Site).where(Site.name == DEMO_SITE_NAME)).scalar_one_or_none()
        is None
    ):
        insert_site(
            session,
            name=DEMO_SITE_NAME,
            latitude_deg=DEMO_SITE_LATITUDE_DEG,
            latitude_uncertainty_arcmin=1.0,
            readout_device=ReadoutDevice.synchro_bridge,
            platform_model="Demo inertial platform (Kearfott C70 instruments)",
            actor=get_user_by_username(session, "admin"),
        )
    site = session.execute(select(Site).where(Site.name == DEMO_SITE_NAME)).scalar_one()
    bench = session.execute(
        select(BenchRecord).where(BenchRecord.name == DEMO_BENCH_NAME)
    ).scalar_one_or_none()
    if bench is not None and bench.simulation_version != SIMULATION_VERSION:
        old_name = f"{DEMO_BENCH_NAME} (simulation version {bench.simulation_version})"
        bench.name = old_name
        session.flush()
        # renamed because it was stored by another simulation version
        append_record(session, actor="demo", action="bench.rename", entity="benches", record=bench)
        bench = None
    if bench is None:
        bench = insert_bench(
            session,
            name=DEMO_BENCH_NAME,
            latitude_deg=site.latitude_deg,
            seed=draw_seed(),  # never a constant: a technician could rebuild the truth
            readout_device=site.readout_device.value,
            earth_preset="wgs84",
            site_id=site.id,
            actor="demo",
            simulation_version=SIMULATION_VERSION,
            shelf_size=DEMO_SHELF_SIZE,
            shelf_one_of_each_fault=True,
        )
