"""Gyro drift trimming (VI.A.2) and platform validation (VI.A) as data.

Both procedures run on a platform mounted on the platen. Drift trimming aligns, navigates and
runs each gyro open loop with S1 at gyro bias (a strip chart, ``drift_run``), turning its
drift-trim pot until the fitted slope is within Table II's short-term drift; the east gyro is
run after the 90° slew that keeps the Earth rate out of it (6.1–6.2), the azimuth gyro from the
control transformer nulled at the end of alignment (Fig 18). Validation measures every bias and
drift the same way, turning nothing: a platform whose validation passed may align the table
(VI.B; :attr:`~app.procedures.spec.Procedure.needs_validated_platform`).
"""

from __future__ import annotations

from types import MappingProxyType

from app.physics.readiness import alignment_ready_after_s
from app.procedures.spec import BenchReading, Limits, Measurement, Procedure, Step
from app.sim.instruments import DVM
from app.sim.limits import SPEC_LIMITS

__all__ = [
    "ALIGN_S",
    "DRIFT_RUN_S",
    "GYRO_DRIFT_TRIMMING",
    "PLATFORM_VALIDATION",
    "READY_AFTER_S",
]

READY_AFTER_S: float = float(round(alignment_ready_after_s() + 0.5))
"""The designed alignment time after which the platform calls itself ready (≈ 1 h 56 min)."""

ALIGN_S: float = 2.0 * 3600.0
"""The alignment the step's bench control runs (at least :data:`READY_AFTER_S`)."""

DRIFT_RUN_S: float = 1800.0
"""The drift run the step's bench control records (30 min). Its slope carries the gyro's
short-term wander (Table II's 1σ process averaged over the run, about the level limit itself
for 30 min), so it finds the drift to turn the pot against but cannot show a level gyro within
Table II beyond doubt; the analysis says what the run resolves and which run would decide."""

_LEVEL = SPEC_LIMITS["gyro_drift_level_deg_per_h"]
_AZIMUTH = SPEC_LIMITS["gyro_drift_azimuth_deg_per_h"]


def _align_step(key: str, then: str, *, mount: bool = False) -> Step:
    """The align-then-navigate step; ``mount``: the procedure's first step, which offers
    taking off the unit on the platen and mounting this one."""
    return Step(
        key=key,
        title="Mount, align, then navigate" if mount else "Align, then navigate",
        what=(
            (
                "Unless this platform is on the platen already, take off the unit there "
                "(unmount it) and mount this one. "
                if mount
                else ""
            )
            + "Put the platform in align and let it level and gyrocompass until it shows ready "
            f"(at least {READY_AFTER_S / 60:.0f} min in align), then switch it to navigate. "
            f"{then}"
        ),
        why=(
            "The drift runs are made 'at the completion of alignment' with the system in "
            "navigate (VI.A.2 step 2): the loops have taken out the rough placement and the "
            "control transformer is nulled (Fig 18); the drift run then opens one loop with "
            "S1 at gyro bias."
        ),
        thesis="VI.A.2 steps 1–2, IV, 5.65–5.70",
        actions=(("unmount_platform", "mount_platform") if mount else ())
        + ("set_mode", "align", "wait", "navigate"),
        measurements=(
            Measurement(
                "time_in_align_s",
                "Time in align",
                "s",
                0.0,
                172800.0,
                limits=Limits(
                    low=READY_AFTER_S,
                    source="the designed alignment time: the 1° rough placement down to 1′",
                ),
                reading=BenchReading(
                    "align", "time_in_align_s", MappingProxyType({"duration_s": ALIGN_S})
                ),
                help="The platform's align timer (or a stopwatch started when align was "
                "switched on), in seconds.",
            ),
        ),
    )


def _chart(gyro: str, test_point: str) -> Measurement:
    return Measurement(
        f"{gyro}_chart",
        f"{gyro.capitalize()} gyro drift run: strip chart of the {test_point}",
        "V",
        -DVM.range_v,
        DVM.range_v,
        reading=BenchReading(
            "drift_run", "samples", MappingProxyType({"gyro": gyro, "duration_s": DRIFT_RUN_S})
        ),
        help=(
            "Read the chart at regular times (at least three points, more for a better slope): "
            "one 'time in s, volts' line each; the volts are the chart's deflection times its "
            "scale (0.2 mV/cm on the Sanborn 350, Fig 17)."
        ),
        kind="series",
    )


def _slew_step(key: str, degrees: int) -> Step:
    there = degrees > 0
    return Step(
        key=key,
        title="Slew 90° for the east gyro" if there else "Slew back to north",
        what=(
            "Slew the navigating platform 90° in azimuth with the gyrocompass (azimuth gyro) "
            "input removed, so the east gyro's input axis lies on the meridian."
            if there
            else "Slew the platform back −90° so the north gyro's axis is on north again "
            "(the azimuth gyro is run at north, Fig 18)."
        ),
        why=(
            "At north, a heading error ψ lets ψ Ω cos φ of Earth rate into the east gyro (6.2), "
            "two orders more than into the north gyro (ψ²/2 Ω cos φ, 6.1); slewed 90°, the east "
            "gyro is run 'as if it were a north/south gyro' and sees only the second-order term."
            if there
            else "The slewed heading is kept only for the east gyro's run."
        ),
        thesis="VI.A.2.b, eqs 6.1–6.2, 5.1–5.2",
        actions=("slew_azimuth",),
        measurements=(
            Measurement(
                "slewed_deg",
                "Platform heading from north after the slew",
                "°",
                -180.0,
                180.0,
                limits=Limits(low=89.0, high=91.0, source="VI.A.2.b: slewed 90°")
                if there
                else Limits(low=-1.0, high=1.0, source="back at north"),
                reading=BenchReading(
                    "slew_azimuth", "slewed_deg", MappingProxyType({"degrees": degrees})
                ),
                help="The slew the platform's azimuth command reports, degrees from north.",
            ),
        ),
        analysis="east_slew" if there else None,
    )


def _drift_step(gyro: str, *, trim: bool) -> Step:
    test_point = {
        "north": "east accelerometer test point (N/S loop opened)",
        "east": "north accelerometer test point (slewed: the world N/S loop opened)",
        "azimuth": "control transformer output",
    }[gyro]
    limit = _AZIMUTH if gyro == "azimuth" else _LEVEL
    measurements: tuple[Measurement, ...] = (_chart(gyro, test_point),)
    # navigate: a drift run needs the platform navigating; offered here too, so a platform
    # left in align after the previous step is not a dead end
    actions: tuple[str, ...] = ("navigate", "drift_run") + (("adjust_drift_pot",) if trim else ())
    if gyro == "azimuth":
        measurements = (
            Measurement(
                "ct_null_v",
                "Control transformer output before the run (nulled at the end of alignment)",
                "V",
                -DVM.range_v,
                DVM.range_v,
                reading=BenchReading("read_control_transformer", "volts"),
                help="The DVM across the control transformer's output before S1 goes to gyro bias.",
            ),
            *measurements,
        )
        actions = ("read_control_transformer", "align", *actions)
    verb = (
        "turn its drift-trim pot as the app says and record again, until the fitted drift is "
        "within "
        if trim
        else "nothing is turned: the app judges the fitted drift against "
    )
    return Step(
        key=f"{gyro}_drift",
        title=f"{gyro.capitalize()} gyro drift" + (" trim" if trim else ""),
        what=(
            f"Record a {DRIFT_RUN_S / 60:.0f}-minute drift run of the {gyro} gyro (S1 to gyro "
            f"bias, strip chart of the {test_point}). The app fits the slope with its standard "
            f"error and converts it with the system scale factor; {verb}"
            f"±{limit.value:g} °/h ({limit.source}, a 1σ figure). The app also shows what "
            "the run resolves: its slope carries the gyro's short-term wander, which no trim "
            "removes, so a short run judges by the estimate and a longer run (its length "
            "shown) would decide beyond doubt."
        ),
        why=(
            "The drifting gyro tilts the opened loop (θ̇ = ε), so the test point ramps; the "
            "slope over the system scale factor is the drift (VI.A.2 step 4). The slope "
            "averages the gyro's short-term wander over the run, so the run's length sets how "
            "well the drift is known."
            + (
                " The control transformer, nulled at the end of alignment, gives the azimuth "
                "angle the drift turns through (Fig 18): re-align if it is no longer near null."
                if gyro == "azimuth"
                else ""
            )
        ),
        thesis="VI.A.2"
        + {"north": ".a, Figs 16–17", "east": ".b", "azimuth": ".c, Fig 18"}[gyro]
        + ", Table II",
        actions=actions,
        measurements=measurements,
        analysis="drift_trim" if trim else "drift_check",
        repeat_until_pass=trim,
        max_attempts=8 if trim else 1,
    )


GYRO_DRIFT_TRIMMING = Procedure(
    name="gyro_drift_trimming",
    title="Gyro drift trimming",
    summary=(
        "Align, navigate and run each gyro open loop on the strip chart; turn its drift-trim "
        f"pot until the drift is within ±{_LEVEL.value:g} °/h (level gyros) and "
        f"±{_AZIMUTH.value:g} °/h (azimuth gyro), Table II. The east gyro is run slewed 90° "
        "(6.1–6.2), the azimuth gyro from the control transformer (Fig 18)."
    ),
    thesis="VI.A.2",
    needs_platform=True,
    steps=(
        _align_step(
            "align",
            "The accelerometer biases should be nulled first (Accelerometer bias nulling).",
            mount=True,
        ),
        _drift_step("north", trim=True),
        _slew_step("slew_east", 90),
        _drift_step("east", trim=True),
        _slew_step("slew_north", -90),
        _drift_step("azimuth", trim=True),
    ),
)


def _bias_pair(axis: str) -> tuple[Measurement, ...]:
    return (
        Measurement(
            f"{axis}_up_g",
            f"{axis.capitalize()} accelerometer, axis up (g cos β + A_B)",
            "g",
            0.0,
            2.0,
            reading=BenchReading(
                "read_accelerometer",
                "accel_g",
                MappingProxyType({"axis": axis, "orientation": "up"}),
            ),
            help="The DVM at the accelerometer's test point over the unit's V/g (data sheet).",
        ),
        Measurement(
            f"{axis}_down_g",
            f"{axis.capitalize()} accelerometer, turned over (−g cos β + A_B)",
            "g",
            -2.0,
            0.0,
            reading=BenchReading(
                "read_accelerometer",
                "accel_g",
                MappingProxyType({"axis": axis, "orientation": "down"}),
            ),
            help="The same test point with the gimbals turned to reverse gravity on the axis.",
        ),
    )


_BIAS = SPEC_LIMITS["accel_bias_g"]

PLATFORM_VALIDATION = Procedure(
    name="platform_validation",
    title="Platform validation",
    summary=(
        "Measure every accelerometer bias by ±1 g reversal and every gyro drift by a drift run, "
        f"turning nothing, each against its limit (±{_BIAS.value:g} g, Table I; "
        f"±{_LEVEL.value:g} °/h level and ±{_AZIMUTH.value:g} °/h azimuth, Table II). A passed "
        "run validates the platform: only a validated platform may align the table (VI.B)."
    ),
    thesis="VI.A",
    needs_platform=True,
    steps=(
        Step(
            key="manual_gimbals",
            title="Manual gimbals",
            what=(
                "Take off any unit still on the platen (unmount it), mount the platform (after "
                "its bias nulling and drift trimming) and put it in manual mode, the DVM at the "
                "accelerometer test points."
            ),
            why=(
                "The biases are read by ±1 g reversal with the gimbals turned by hand (VI.A.1); "
                "the gyros are off meanwhile."
            ),
            thesis="VI.A.1, Fig 14",
            actions=("unmount_platform", "mount_platform", "set_mode"),
        ),
        Step(
            key="accelerometer_biases",
            title="Accelerometer biases",
            what=(
                "Read each accelerometer axis up and turned over. The app gives each A_B = "
                "(up + down)/2 against Table I's zero stability; nothing is adjusted."
            ),
            why=(
                "Up reads g cos β + A_B, turned over −g cos β + A_B: half the sum is the bias, "
                "whatever β (VI.A.1, Fig 15). Bias is one of the two major causes of alignment "
                "error (VI.A)."
            ),
            thesis="VI.A.1, Figs 14–15, Table I",
            actions=("read_accelerometer",),
            measurements=tuple(m for a in ("north", "east", "vertical") for m in _bias_pair(a)),
            analysis="bias_check",
        ),
        _align_step("align", "The gyros are then run one after the other, nothing turned."),
        _drift_step("north", trim=False),
        _slew_step("slew_east", 90),
        _drift_step("east", trim=False),
        _slew_step("slew_north", -90),
        _drift_step("azimuth", trim=False),
    ),
)
