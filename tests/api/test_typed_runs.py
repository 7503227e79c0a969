"""Every procedure with typed values only (DESIGN §8: a shop with real hardware uses the same
procedures), through the API the pages use: the installation on one bench — site set-up, a
platform nulled, trimmed and validated (four of them for the averaging), the table leveled,
aligned in azimuth and averaged — then the acceptance tests (the running-average realignment is
the one left to tests/browser/test_realignment_run.py
with its logbook of measured results).

The simulated bench stands in for the real instruments: each reading is taken by doing the
measurement's bench action from the run (``POST /runs/{id}/actions``, as a technician operates
the instrument) and then *typed* (``source: "entered"``, a strip chart as "time, value" lines).
Every measurement of every run is checked to be an entered one; each installation run ends
passed, the acceptance tests with a verdict and their gyrocompass result in the logbook.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest
from fastapi.testclient import TestClient
from sqlalchemy.orm import Session

from app.db.models import User
from app.procedures.catalog import PROCEDURES
from tests.conftest import bearer

SEED = 12  # the walkthrough's bench: four in-spec units on the shelf


class Typist:
    """Drives one run by the API, typing every reading off the bench's instruments."""

    def __init__(self, client: TestClient, headers: dict[str, str], bench_id: int) -> None:
        self.client, self.headers, self.bench_id = client, headers, bench_id
        self.run: dict[str, Any] = {}

    def _post(self, path: str, body: dict[str, Any], ok: tuple[int, ...] = (200, 201)) -> Any:
        r = self.client.post(f"/api/v1{path}", json=body, headers=self.headers)
        assert r.status_code in ok, (path, body, r.text)
        return r.json()

    def start(self, procedure: str, serial: str | None = None) -> None:
        body: dict[str, Any] = {"procedure": procedure, "bench_id": self.bench_id}
        if serial is not None:
            body["platform_serial"] = serial
        self.run = self._post("/runs", body)

    @property
    def step(self) -> str | None:
        return self.run["current_step"]

    def act(self, action: str, **params: Any) -> dict[str, Any]:
        out = self._post(f"/runs/{self.run['id']}/actions", {"action": action, "params": params})
        self.run = out["run"]
        return dict(out["readings"])

    def type_readings(self, typed: dict[str, float] | None = None) -> None:
        """Each missing measurement: read off the instrument (its bench action), then typed."""
        spec = PROCEDURES[self.run["procedure"]].step(str(self.step))
        taken = {m["name"] for m in self._open_measurements()}
        seen: dict[tuple[str, str], dict[str, Any]] = {}  # one performance per distinct action
        for m in spec.measurements:
            if m.name in taken:
                continue
            body: dict[str, Any] = {"step": spec.key, "name": m.name, "source": "entered"}
            if typed and m.name in typed:
                body["value"] = typed[m.name]
            else:
                assert m.reading is not None, f"{m.name} has no instrument: give it in typed"
                key = (m.reading.action, repr(sorted(m.reading.params.items())))
                if key not in seen:
                    seen.clear()  # another action may change what an earlier one read
                    seen[key] = self.act(m.reading.action, **dict(m.reading.params))
                reading = seen[key][m.reading.key]
                if m.kind == "series":
                    values = next(
                        v for k, v in reading.items() if k != "time_s" and isinstance(v, list)
                    )
                    body["series"] = "\n".join(
                        f"{t!r}, {v!r}" for t, v in zip(reading["time_s"], values, strict=True)
                    )
                else:
                    body["value"] = float(reading)
            if spec.per_platform:
                body["platform_serial"] = self.mounted
            self.run = self._post(f"/runs/{self.run['id']}/measurements", body)

    def _open_measurements(self) -> list[dict[str, Any]]:
        step = next(s for s in self.run["steps"] if s["key"] == self.step)
        last = step["attempts"][-1] if step["attempts"] else None
        return list(last["measurements"]) if last and last["outcome"] is None else []

    mounted: str | None = None

    def decide(self) -> str | None:
        key = self.step
        self.run = self._post(
            f"/runs/{self.run['id']}/decisions",
            {"step": key, "expected_sequence": self.run["sequence"]},
        )
        step = next(s for s in self.run["steps"] if s["key"] == key)
        return step["attempts"][-1]["verdict"]

    def do_step(
        self,
        before: Callable[[Typist, int], None] | None = None,
        typed: dict[str, float] | None = None,
        after: Callable[[Typist, int], None] | None = None,
        max_attempts: int = 30,
    ) -> None:
        key = self.step
        for attempt in range(1, max_attempts + 1):
            for s in self.run["suggestions"]:  # what the last decision asked for first
                if s["action"] == "mount_platform":
                    self.mounted = str(s["params"]["serial"])
                self.act(s["action"], **s["params"])
            if before is not None:
                before(self, attempt)
            self.type_readings(typed)
            if after is not None:
                after(self, attempt)
            self.decide()
            if self.step != key:
                return
        raise AssertionError(f"step {key} still repeating after {max_attempts} attempts")

    def finish(self, expect: str = "pass") -> None:
        while self.step is not None:
            self.do_step()
        stopped = [
            (s["key"], (s["attempts"][-1]["analysis"] or {}).get("advice"))
            for s in self.run["steps"]
            if s["status"] == "stopped"
        ]
        assert self.run["status"] == "completed" and self.run["verdict"] == expect, stopped
        for step in self.run["steps"]:
            for attempt in step["attempts"]:
                assert {m["source"] for m in attempt["measurements"]} <= {"entered"}, step["key"]


@pytest.fixture
def sup(db: Session, supervisor: User) -> dict[str, str]:
    return bearer(db, supervisor)


def test_the_installation_and_maintenance_with_typed_values_only(
    client: TestClient, sup: dict[str, str]
) -> None:
    bench = client.post(
        "/api/v1/benches",
        json={"name": "Typed bench", "latitude_deg": 40.0, "seed": SEED},
        headers=sup,
    )
    assert bench.status_code == 201, bench.text
    bench_id = bench.json()["id"]
    shelf = client.get(f"/api/v1/benches/{bench_id}/shelf", headers=sup).json()["data"]
    serials = [u["serial"] for u in shelf if not u.get("faults")][:4]
    assert len(serials) == 4
    t = Typist(client, sup, bench_id)

    t.start("site_setup")
    t.do_step(typed={"latitude_deg": 40.0, "latitude_uncertainty_arcmin": 0.5})
    t.do_step(
        before=lambda x, a: a == 1 and x.act("set_table", azimuth_deg=0, tilt_deg=0),
        typed={"magnetic_declination_deg": 0.0},
    )
    t.finish()

    for serial in serials:
        t.start("accelerometer_bias_nulling", serial)
        if t.mounted is not None:
            t.act("unmount_platform")
        t.act("mount_platform", model="LN-12", serial=serial)
        t.mounted = serial
        t.act("set_mode", mode="manual")
        t.decide()
        t.finish()
        t.start("gyro_drift_trimming", serial)
        t.do_step(after=lambda x, a: x.act("navigate"))
        t.finish()
        t.start("platform_validation", serial)
        t.act("set_mode", mode="manual")
        t.decide()
        t.do_step()
        t.do_step(after=lambda x, a: x.act("navigate"))
        t.finish()

    t.start("table_leveling")
    t.act("unmount_platform")
    t.mounted = None
    t.act("set_table", azimuth_deg=0, tilt_deg=0)
    t.decide()
    t.finish()

    t.start("table_azimuth_alignment", serials[0])
    t.act("mount_platform", model="LN-12", serial=serials[0])
    t.mounted = serials[0]

    def realign(x: Typist, attempt: int) -> None:
        x.act("set_table", azimuth_deg=0, tilt_deg=0)
        x.act("set_mode", mode="caged")
        x.act("align", duration_s=7200)

    t.do_step(before=realign)
    t.finish()

    t.start("multi_platform_averaging")
    t.decide()  # prepare
    t.do_step(before=lambda x, a: a > 1 and x.act("align", duration_s=7200), max_attempts=8)
    t.finish()

    t.start("platform_acceptance_tests", serials[1])
    t.act("unmount_platform")
    t.act("set_table", azimuth_deg=0, tilt_deg=0)
    t.act("mount_platform", model="LN-12", serial=serials[1])
    t.mounted = serials[1]
    t.decide()
    hooks: dict[str, list[tuple[str, dict[str, Any]]]] = {
        "gyrocompass_test": [("set_mode", {"mode": "align"}), ("align", {"duration_s": 10800})],
        "accel_scale_factor_test": [("set_mode", {"mode": "caged"})],
        "synchro_null_test": [
            ("set_table", {"azimuth_deg": 0, "tilt_deg": 0}),
            ("set_mode", {"mode": "align"}),
            ("align", {"duration_s": 10800}),
        ],
        "gyro_drift_north": [("set_table", {"azimuth_deg": 0, "tilt_deg": 0}), ("navigate", {})],
        "gyro_drift_east": [("slew_azimuth", {"degrees": 90})],
        "gyro_drift_azimuth": [("slew_azimuth", {"degrees": -90})],
        "release": [("set_table", {"azimuth_deg": 0, "tilt_deg": 0}), ("unmount_platform", {})],
    }
    while t.step is not None:
        key = str(t.step)
        t.do_step(
            before=lambda x, a, key=key: (
                [x.act(n, **p) for n, p in hooks.get(key, [])] if a == 1 else None
            )
        )
    # a verdict from typed values alone; on this table (aligned by four platforms to ±8′, not
    # by a survey) the synchro null test may fail a good unit: the table's own error is in it
    assert t.run["status"] == "completed" and t.run["verdict"] in ("pass", "fail")
    sources = {
        m["source"] for s in t.run["steps"] for a in s["attempts"] for m in a["measurements"]
    }
    assert sources == {"entered"}
    assert t.run["logbook"] and t.run["logbook"][0]["kind"] == "gyrocompass_result"
