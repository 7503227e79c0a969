"""The simulation's version: which rules a stored bench's events were applied under.

A bench is replayed from its events (DESIGN.md §2), so a change to the simulation that changes
what an event produces (a new draw, another formula, a moved screw) changes every stored bench's
readings. :data:`SIMULATION_VERSION` numbers the rules; storage records it with each bench and
asks :func:`check_simulation_version` before replaying one. This server runs only the current
rules: a bench from another version cannot be replayed here and says so.

The fixture test (``tests/sim/test_fixture.py``) fails when the replay of a stored fixture
bench changes without a bump of :data:`SIMULATION_VERSION`.

Examples
--------
>>> check_simulation_version(SIMULATION_VERSION)
>>> try:
...     check_simulation_version(SIMULATION_VERSION + 1)
... except UnsupportedSimulationVersion as e:
...     print(e.message)
this bench was created by simulation version 3; this server runs version 2 and cannot replay it
"""

from __future__ import annotations

from app.sim.actions import BenchError

__all__ = ["SIMULATION_VERSION", "UnsupportedSimulationVersion", "check_simulation_version"]

SIMULATION_VERSION: int = 2
"""Version of the simulation's rules. Bump it whenever a change alters the replay of stored
events (then regenerate the fixture: ``python -m tests.sim.make_fixture``)."""


class UnsupportedSimulationVersion(BenchError):
    """A stored bench was created by another simulation version, which this server cannot replay.

    Parameters
    ----------
    version : int
        The bench's simulation version.
    """

    def __init__(self, version: int) -> None:
        super().__init__(
            f"this bench was created by simulation version {version}; this server runs "
            f"version {SIMULATION_VERSION} and cannot replay it"
        )
        self.version = version


def check_simulation_version(version: int) -> None:
    """Check that a stored bench's simulation version can be replayed by this server.

    Parameters
    ----------
    version : int
        The version recorded with the bench.

    Raises
    ------
    UnsupportedSimulationVersion
        Unless ``version`` is :data:`SIMULATION_VERSION` (a bool or non-integer never is).
    """
    if isinstance(version, bool) or not isinstance(version, int) or version != SIMULATION_VERSION:
        raise UnsupportedSimulationVersion(version)
