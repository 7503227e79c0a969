"""A stored bench replays to the same readings unless SIMULATION_VERSION was bumped."""

from __future__ import annotations

import json

import pytest

from app.sim import (
    ACTIONS,
    SIMULATION_VERSION,
    BenchError,
    UnsupportedSimulationVersion,
    check_simulation_version,
)
from tests.sim.make_fixture import FIXTURE, replay, sha256

REGENERATE = "python -m tests.sim.make_fixture"


def _fixture() -> dict:
    return json.loads(FIXTURE.read_text(encoding="utf-8"))


def test_fixture_bench_covers_every_action() -> None:
    fixture = _fixture()
    assert {e["action"] for e in fixture["events"]} == set(ACTIONS)
    assert [e["sequence"] for e in fixture["events"]] == list(range(1, len(fixture["events"]) + 1))


def test_fixture_bench_replays_to_the_stored_readings() -> None:
    fixture = _fixture()
    if fixture["simulation_version"] != SIMULATION_VERSION:
        pytest.fail(
            f"the fixture was made by simulation version {fixture['simulation_version']}, the "
            f"simulation is version {SIMULATION_VERSION}: regenerate the fixture ({REGENERATE})"
        )
    check_simulation_version(fixture["simulation_version"])
    records = replay(fixture["config"], fixture["events"])
    if sha256(records) != fixture["readings_sha256"]:
        first = next(
            (
                f"event {rec['sequence']} ({rec['action']})"
                for rec, digest in zip(records, fixture["event_readings_sha256"], strict=True)
                if sha256(rec) != digest
            ),
            "?",
        )
        pytest.fail(
            "the simulation's replay changed: bump SIMULATION_VERSION and regenerate the "
            f"fixture ({REGENERATE}); first changed reading: {first}"
        )


def test_a_bench_of_another_version_says_it_cannot_be_replayed() -> None:
    check_simulation_version(SIMULATION_VERSION)
    for other in (0, SIMULATION_VERSION + 1):
        with pytest.raises(UnsupportedSimulationVersion) as info:
            check_simulation_version(other)
        assert info.value.message == (
            f"this bench was created by simulation version {other}; this server runs "
            f"version {SIMULATION_VERSION} and cannot replay it"
        )
        assert isinstance(info.value, BenchError) and info.value.version == other
    with pytest.raises(UnsupportedSimulationVersion):
        check_simulation_version(True)  # type: ignore[arg-type]
    with pytest.raises(UnsupportedSimulationVersion):
        check_simulation_version(float(SIMULATION_VERSION))  # type: ignore[arg-type]
