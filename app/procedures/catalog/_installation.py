"""Accelerometer bias nulling (VI.A.1) and table leveling by spirit level (II, VIII)."""

from __future__ import annotations

from types import MappingProxyType

from app.procedures.spec import BenchReading, Measurement, Procedure, Step
from app.sim.instruments import SPIRIT_LEVEL
from app.sim.limits import FACILITY_SPEC, SPEC_LIMITS

__all__ = ["BIAS_NULLING", "TABLE_LEVELING"]

_BIAS = SPEC_LIMITS["accel_bias_g"]
_LEVEL = FACILITY_SPEC["table_leveling_target_arcsec"]
_VIAL_RANGE = SPIRIT_LEVEL.range_div


def _pair(axis: str) -> tuple[Measurement, Measurement]:
    """The ±1 g pair of one accelerometer (VI.A.1, Fig 15)."""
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


def _null_step(axis: str) -> Step:
    return Step(
        key=f"null_{axis}",
        title=f"Null the {axis} accelerometer",
        what=(
            f"With the other two accelerometers reading zero, read the {axis} accelerometer with "
            "its axis up, then turn the gimbals to put it down and read it again. The app gives "
            "A_B = (up + down)/2 and the bias potentiometer turn that nulls it; turn the pot and "
            "read the pair again until the bias is within the limit."
        ),
        why=(
            "Up, the axis reads g cos β + A_B; turned over, −g cos β + A_B: the sum of the pair "
            'is 2 A_B, "twice the amount of correction required for the accelerometer bias '
            'potentiometer", and gravity cancels whatever β the other biases leave. The '
            "table need not be aligned: it only rotates the platform."
        ),
        thesis="VI.A.1, Figs 14–15; Table I",
        actions=("read_accelerometer", "adjust_bias_pot"),
        measurements=_pair(axis),
        analysis="bias_reversal",
        repeat_until_pass=True,
        max_attempts=8,
    )


BIAS_NULLING = Procedure(
    name="accelerometer_bias_nulling",
    title="Accelerometer bias nulling",
    summary=(
        "Null each accelerometer's bias by ±1 g reversal with the gimbals worked by hand, "
        f"until every bias is within {_BIAS.value:g} g ({_BIAS.source})."
    ),
    thesis="VI.A.1",
    needs_platform=True,
    steps=(
        Step(
            key="manual_gimbals",
            title="Manual gimbals",
            what=(
                "Take off any unit still on the platen (unmount it), mount the platform on the "
                "platen and put it in manual mode: the gyros are disabled and the leveling and "
                "gyrocompass loops opened at each accelerometer's output, with the DVM at its "
                "test point."
            ),
            why=(
                "The bias is measured by comparing the output at +1 g with the output at −1 g, "
                "which needs the gimbals turned by hand; with the gyros running the loops would "
                "hold the platform level instead."
            ),
            thesis="VI.A.1, Fig 14",
            actions=("unmount_platform", "mount_platform", "set_mode"),
        ),
        _null_step("north"),
        _null_step("east"),
        _null_step("vertical"),
    ),
)


def _level_reading(azimuth: int) -> Measurement:
    return Measurement(
        f"level_{azimuth}_div",
        f"Spirit level at platen azimuth {azimuth}°",
        "div",
        -_VIAL_RANGE,
        _VIAL_RANGE,
        reading=BenchReading(
            "read_spirit_level", "divisions", MappingProxyType({"azimuth_deg": float(azimuth)})
        ),
        help="Bubble divisions along the platen's 0° line, positive when its far end is high.",
    )


TABLE_LEVELING = Procedure(
    name="table_leveling",
    title="Table leveling by spirit level",
    summary=(
        "Level the tilt table with the spirit level by reversal at 0/180° and 90/270°, turning "
        f"the leveling screws until it is level to {_LEVEL.value:.1f}″ ({_LEVEL.source})."
    ),
    thesis="II, VIII",
    steps=(
        Step(
            key="clear_platen",
            title="Clear the platen",
            what=(
                "Take any platform off the platen and set the tilt to 0°: the spirit level sits "
                "on the adapter plate along the platen's 0° line."
            ),
            why=(
                "The level reads the platen's own tilt; the leveling screws under the leveling "
                "plate take it out. The platform's pickoffs cannot level to this accuracy: the "
                "scale factor test needs the level known to 1.2′ (VII.A.2), the level loop "
                "leaves about 6′ (eq 6.3)."
            ),
            thesis="II, VII.A.2, VIII",
            actions=("unmount_platform", "set_table"),
        ),
        Step(
            key="level",
            title="Read, turn the screws, repeat",
            what=(
                "Read the level at platen azimuths 0°, 90°, 180° and 270°. The app gives the "
                "tilt (the vial's own zero cancels by reversal) and the turn of each leveling "
                "screw; turn them and read again until the tilt is within the limit."
            ),
            why=(
                "A reading is the rise along the 0° line over the level's 5″ division plus the "
                "vial's unknown zero; turning the platen 180° reverses the rise and keeps the "
                "zero, so half the difference of a pair is the rise alone."
            ),
            thesis="II, VIII",
            actions=("read_spirit_level", "turn_leveling_screw"),
            measurements=tuple(_level_reading(a) for a in (0, 90, 180, 270)),
            analysis="table_leveling",
            repeat_until_pass=True,
            max_attempts=8,
        ),
    ),
)
