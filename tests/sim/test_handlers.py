"""Every action spec is bound to exactly one handler, in the module its subsystem names."""

from __future__ import annotations

import dataclasses

import pytest

from app.sim import ACTIONS
from app.sim.bench.handlers import BOUND, SUBSYSTEMS, bind_handlers


def test_every_spec_has_its_handler_in_its_subsystem_module() -> None:
    assert set(BOUND) == set(ACTIONS)
    for name, bound in BOUND.items():
        assert bound.spec is ACTIONS[name]
        assert bound.handler.__module__ == f"app.sim.bench.{bound.spec.subsystem}"
        assert bound.handler.__name__ == name
    handled = [name for handlers in SUBSYSTEMS.values() for name in handlers]
    assert sorted(handled) == sorted(ACTIONS)


def test_a_spec_without_handler_or_a_handler_without_spec_is_refused() -> None:
    extra = dataclasses.replace(ACTIONS["tap_barrel"], name="hammer_harder")
    with pytest.raises(RuntimeError, match="'hammer_harder' names subsystem 'table'"):
        bind_handlers({**ACTIONS, "hammer_harder": extra}, SUBSYSTEMS)
    moved = dataclasses.replace(ACTIONS["tap_barrel"], subsystem="instruments")
    with pytest.raises(RuntimeError, match="'tap_barrel' names subsystem 'instruments'"):
        bind_handlers({**ACTIONS, "tap_barrel": moved}, SUBSYSTEMS)
    fewer = {k: v for k, v in ACTIONS.items() if k != "read_compass"}
    with pytest.raises(RuntimeError, match=r"instruments\.read_compass has no action spec"):
        bind_handlers(fewer, SUBSYSTEMS)
