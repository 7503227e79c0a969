"""The shelf: stock drawn from the seed, additions as events, only shelf units mount."""

from __future__ import annotations

import json
import re

import pytest

from app.sim import ActionNotAllowed, Bench, BenchConfig, InvalidAction
from app.sim.shelf import initial_shelf
from tests.sim.helpers import Driver

CONFIG = BenchConfig(latitude_deg=40.0, seed=123)


def test_stock_is_a_function_of_the_configuration() -> None:
    a = Bench.new(CONFIG).shelf()
    assert a == Bench.new(CONFIG).shelf()
    assert a != Bench.new(BenchConfig(latitude_deg=40.0, seed=124)).shelf()
    serials = [u["serial"] for u in a]
    assert len(serials) == CONFIG.shelf_size == len(set(serials))
    assert serials == sorted(serials)
    assert all(re.fullmatch(r"12-\d{4}", s) for s in serials)
    assert {u["location"] for u in a} == {"shelf"} and {u["origin"] for u in a} == {"stock"}
    assert len(Bench.new(BenchConfig(latitude_deg=0.0, seed=1, shelf_size=3)).shelf()) == 3


def test_bad_shelf_configuration_is_refused() -> None:
    with pytest.raises(ValueError, match="shelf_size"):
        BenchConfig(latitude_deg=0.0, seed=1, shelf_size=-1)
    with pytest.raises(ValueError, match="one unit per fault kind"):
        BenchConfig(latitude_deg=0.0, seed=1, shelf_size=3, shelf_one_of_each_fault=True)
    with pytest.raises(ValueError, match="shelf_size"):
        initial_shelf(1, 10_000, one_of_each_fault=False)


def test_only_a_shelf_unit_mounts_and_the_error_names_the_shelf() -> None:
    b = Bench.new(CONFIG)
    serials = [u["serial"] for u in b.shelf()]
    with pytest.raises(InvalidAction) as info:
        b.apply("mount_platform", {"model": "LN-12", "serial": "SN-7"}, 1)
    assert info.value.field == "serial"
    assert all(s in info.value.message for s in serials)
    r = b.apply("mount_platform", {"model": "LN-12", "serial": serials[3]}, 1).readings
    assert r["serial"] == serials[3]
    where = {u["serial"]: u["location"] for u in b.shelf()}
    assert where[serials[3]] == "mounted" and list(where.values()).count("mounted") == 1
    with pytest.raises(ActionNotAllowed, match="already mounted on this bench"):
        b.apply("mount_platform", {"model": "LN-12", "serial": serials[3]}, 2)
    with pytest.raises(ActionNotAllowed, match="unmount_platform first"):
        b.apply("mount_platform", {"model": "LN-12", "serial": serials[4]}, 2)
    b.apply("adjust_bias_pot", {"axis": "east", "turns": 0.5}, 2)
    b.apply("unmount_platform", {}, 3)
    row = next(u for u in b.shelf() if u["serial"] == serials[3])
    assert row["location"] == "shelf" and row["bias_pot_turns"]["east"] == 0.5


def test_added_units_are_events_and_replay() -> None:
    d = Driver(CONFIG)
    r = d("add_shelf_unit", model="LN-12", serial="SN-7")
    assert r == {
        "model": "LN-12",
        "serial": "SN-7",
        "shelf_units": CONFIG.shelf_size + 1,
        "action_time_s": 0.0,
    }
    assert d.bench.public_state()["sim_time_s"] == 0.0
    with pytest.raises(ActionNotAllowed, match="already on this bench's shelf"):
        d("add_shelf_unit", model="LN-12", serial="SN-7")
    d.log.pop()  # the refused action stored nothing
    d("mount_platform", model="LN-12", serial="SN-7")
    d("set_mode", mode="manual")
    d("read_accelerometer", axis="north")
    first, replayed = Bench.new(CONFIG), Bench.new(CONFIG)
    once = [first.apply(a, p, s).readings for a, p, s in d.log]
    again = [replayed.apply(a, p, s).readings for a, p, s in d.log]
    assert json.dumps(once) == json.dumps(again)
    assert replayed.shelf() == d.bench.shelf()
    assert replayed.truth()["shelf"][-1] == {
        **d.bench.shelf()[-1],
        "faults": replayed.truth()["platform"]["faults"],
    }
    snap = json.loads(json.dumps(replayed.to_snapshot()))
    assert Bench.from_snapshot(CONFIG, snap).shelf() == replayed.shelf()


def test_the_same_serial_is_the_same_unit_on_the_shelf_or_added() -> None:
    """A serial's truth comes from the seed and serial, whether stocked or added."""
    stocked = Bench.new(CONFIG)
    serial = stocked.shelf()[0]["serial"]
    stocked.apply("mount_platform", {"model": "LN-12", "serial": serial}, 1)
    other = Bench.new(BenchConfig(latitude_deg=40.0, seed=123, shelf_size=0))
    other.apply("add_shelf_unit", {"model": "LN-12", "serial": serial}, 1)
    other.apply("mount_platform", {"model": "LN-12", "serial": serial}, 2)
    a, b = stocked.truth()["platform"], other.truth()["platform"]
    assert a["accel_bias_fixed_g"] == b["accel_bias_fixed_g"] and a["faults"] == b["faults"]
