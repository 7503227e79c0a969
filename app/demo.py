"""Demo data so a newcomer can start at once: a demo site and one user of each role.

The demo logins are fixed and printed at every ``surveyless serve --demo``; demo data is
refused in production mode.
"""

from __future__ import annotations

from dataclasses import dataclass

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.models import ReadoutDevice, Role, Site
from app.db.sites import create_site
from app.db.users import create_user, get_user_by_username

__all__ = ["DEMO_SITE_NAME", "DEMO_USERS", "DemoLogin", "seed_demo"]

DEMO_SITE_NAME = "Demo site — Rolla, Missouri"
DEMO_SITE_LATITUDE_DEG = 37.9514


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
    """Create whatever of the demo data is missing (idempotent); return the demo logins."""
    for login in DEMO_USERS:
        if get_user_by_username(session, login.username) is None:
            create_user(
                session,
                username=login.username,
                password=login.password,
                role=login.role,
                full_name=login.full_name,
                actor="demo",
            )
    if (
        session.execute(select(Site).where(Site.name == DEMO_SITE_NAME)).scalar_one_or_none()
        is None
    ):
        create_site(
            session,
            name=DEMO_SITE_NAME,
            latitude_deg=DEMO_SITE_LATITUDE_DEG,
            latitude_uncertainty_arcmin=1.0,
            readout_device=ReadoutDevice.synchro_bridge,
            platform_model="Demo inertial platform (Kearfott C70 instruments)",
            actor=get_user_by_username(session, "admin"),
        )
    session.commit()
    return list(DEMO_USERS)
