"""Shared helpers of the simulation tests: a bench driver and the validation procedure."""

from __future__ import annotations

from typing import Any

from app.physics.units import DEG_PER_H_RAD_S
from app.sim import Bench, BenchConfig
from app.sim.platform import GYRO_AXES, PLATFORM_MODELS

__all__ = ["Driver", "in_spec_serial", "shelf_serial", "validate_platform"]


class Driver:
    """Apply actions with consecutive sequence numbers and keep the log."""

    def __init__(self, config: BenchConfig) -> None:
        self.bench = Bench.new(config)
        self.config = config
        self.log: list[tuple[str, dict[str, Any], int]] = []
        self.sequence = 0

    def __call__(self, action: str, **params: Any) -> dict[str, Any]:
        self.sequence += 1
        self.log.append((action, params, self.sequence))
        return self.bench.apply(action, params, self.sequence).readings


def shelf_serial(bench: Bench, index: int = 0) -> str:
    """The serial of the ``index``-th unit on the bench's shelf (as a technician sees it)."""
    return str(bench.shelf()[index]["serial"])


def in_spec_serial(bench: Bench, index: int = 0) -> str:
    """The serial of the ``index``-th unit on the shelf that has no fault (read from the
    truth: the tests of in-spec physics, e.g. σ_x, need units that meet their spec)."""
    good = [u["serial"] for u in bench.truth()["shelf"] if not u["faults"]]
    return str(good[index])


def validate_platform(
    d: Driver, serial: str, *, drift_s: float = 600.0, iterations: int = 2
) -> None:
    """Thesis VI.A: rough azimuth by compass, bias nulling by ±1 g reversal, drift trimming.

    Ends with the platform navigating after the trims, in the run it was trimmed in. Each
    trim turns the pot against the estimated drift in the pot's stated sense (the data
    sheet: a positive turn raises the chart slope, :attr:`PlatformSpec.drift_pot_sense`).
    """
    spec = PLATFORM_MODELS["LN-12"]
    per_turn = spec.drift_pot_rad_s_per_turn / DEG_PER_H_RAD_S
    heading = d("read_compass")["heading_deg"]
    d("rotate_barrel", degrees=-((heading + 180.0) % 360.0 - 180.0))
    d("mount_platform", model="LN-12", serial=serial)
    d("set_mode", mode="manual")
    for _ in range(iterations):
        for axis in ("north", "east", "vertical"):
            up = d("read_accelerometer", axis=axis, orientation="up")["accel_g"]
            down = d("read_accelerometer", axis=axis, orientation="down")["accel_g"]
            d("adjust_bias_pot", axis=axis, turns=-((up + down) / 2.0) / 1e-5)  # sense +1
    d("align", duration_s=3 * 3600.0)
    d("navigate")
    for gyro, slew in (("north", False), ("east", True), ("azimuth", False)):
        if slew:
            d("slew_azimuth", degrees=90)
        for _ in range(iterations):
            est = d("drift_run", gyro=gyro, duration_s=drift_s)["drift_estimate_deg_per_h"]
            sense = spec.drift_pot_sense[GYRO_AXES.index(gyro)]
            d("adjust_drift_pot", gyro=gyro, turns=-sense * est / per_turn)
        if slew:
            d("slew_azimuth", degrees=-90)
