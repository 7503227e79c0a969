"""Normal maintenance: a repaired platform's acceptance tests (VII.A) and the table's
realignment by the logbook's running average (VIII).

The acceptance tests run in the order the platform's modes allow, not in VII.A's numbering:
the gyrocompass test (aligned), the accelerometer scale factor test (caged from that
alignment, VII.A.2: "initially aligned and then caged"), a re-alignment, the synchro null and
linearity tests (aligned at north, VII.A.4–5), then navigate for the gyro drift tests
(VII.A.3) — so one re-alignment serves all five.
"""

from __future__ import annotations

from types import MappingProxyType

from app.physics.defaults import ACCEPTANCE_LIMIT_ARCMIN, LEVEL_SIGMA_ARCMIN
from app.procedures.spec import BenchReading, Measurement, Procedure, Step
from app.sim.limits import ACCEPTANCE_TEST_LIMITS, FACILITY_SPEC

__all__ = [
    "ACCEPTANCE_TESTS",
    "ALIGN_S",
    "DRIFT_TEST_RUN_S",
    "LINEARITY_POINTS",
    "REALIGNMENT",
    "SCALE_FACTOR_POSITIONS",
]

ALIGN_S = 3 * 3600.0
"""Alignment time before reading the synchros (the loops settled, thesis IV–V, VI.B)."""
DRIFT_TEST_RUN_S = 3600.0
"""Length of each gyro drift test run, s: an hour, where the short-term drift's wander over the
run (Table II's process) is about 0.017 °/h for a level gyro (a 15-minute run's is 0.025)."""
SCALE_FACTOR_POSITIONS: tuple[tuple[float, float], ...] = tuple(
    (t, a) for t in (30.0, 60.0) for a in (0.0, 90.0, 180.0, 270.0)
)
"""(tilt, rotation) of the scale factor test, degrees (VII.A.2: 30° and 60°, 0/90/180/270°)."""
LINEARITY_POINTS: tuple[tuple[float, float], ...] = (
    (0.0, 90.0),
    (0.0, 180.0),
    (0.0, 270.0),
    (30.0, 0.0),
    (60.0, 45.0),
)
"""(tilt, rotation) of the synchro linearity test, degrees (VII.A.5: "various angles"): the
azimuth pickoff round the circle on the level table, each level pickoff at 30°, both at 60°."""

_SF = ACCEPTANCE_TEST_LIMITS["accel_scale_factor_g"]
_AZ = ACCEPTANCE_LIMIT_ARCMIN
_LEVEL = 2.0 * LEVEL_SIGMA_ARCMIN
_AXES = ("north", "east", "vertical")
_CHANNELS = (
    ("azimuth", "azimuth synchro", "case clockwise of the stable element", 10800.0),
    ("level_north_south", "north–south level synchro", "the case's east side down", 5400.0),
    ("level_east_west", "east–west level synchro", "the case's north side up", 5400.0),
)


def _synchro(
    prefix: str, label: str, action: str, params: dict[str, float], rng: dict[str, float]
) -> tuple[Measurement, ...]:
    """The three gimbal pickoff synchros of one reading (``read_synchros`` or a test action)."""
    return tuple(
        Measurement(
            f"{prefix}{channel}_arcmin",
            f"{label}: {what}",
            "′",
            -rng.get(channel, full),
            rng.get(channel, full),
            reading=BenchReading(action, f"{channel}_arcmin", MappingProxyType(dict(params))),
            help=f"The {what} on the site's readout device, arc minutes, positive: {sense}.",
        )
        for channel, what, sense, full in _CHANNELS
    )


def _deg(x: float) -> str:
    return f"{x:g}".replace(".", "p")


def _scale_factor_readings() -> tuple[Measurement, ...]:
    return tuple(
        Measurement(
            f"sf_t{_deg(t)}_a{_deg(a)}_{axis}_g",
            f"{axis.capitalize()} accelerometer at tilt {t:g}°, rotation {a:g}°",
            "g",
            -2.0,
            2.0,
            reading=BenchReading(
                "accel_scale_factor_test",
                f"{axis}_accel_g",
                MappingProxyType({"tilt_deg": t, "azimuth_deg": a}),
            ),
            help="The DVM at the accelerometer's test point over its nominal V/g (data sheet).",
        )
        for t, a in SCALE_FACTOR_POSITIONS
        for axis in _AXES
    )


def _linearity_readings() -> tuple[Measurement, ...]:
    out: list[Measurement] = []
    for t, a in LINEARITY_POINTS:
        out.extend(
            _synchro(
                f"lin_t{_deg(t)}_a{_deg(a)}_",
                f"Table at tilt {t:g}°, rotation {a:g}°",
                "synchro_linearity_test",
                {"tilt_deg": t, "azimuth_deg": a},
                {"azimuth": 21600.0},
            )
        )
    return tuple(out)


def _drift_step(gyro: str) -> Step:
    slew = {
        "north": "Switch the aligned platform to navigate (table level at 0°).",
        "east": (
            "Slew the navigating platform 90° in azimuth (the east gyro's axis onto the "
            "meridian, gyrocompass input removed)."
        ),
        "azimuth": "Slew the platform back (−90°).",
    }[gyro]
    actions = {
        "north": ("set_table", "navigate"),
        "east": ("slew_azimuth", "navigate"),
        "azimuth": ("slew_azimuth", "navigate"),
    }[gyro]
    hours = DRIFT_TEST_RUN_S / 3600.0
    return Step(
        key=f"gyro_drift_{gyro}",
        title=f"Gyro drift test: {gyro} gyro",
        what=(
            f"{slew} Read the azimuth synchro, record a {hours:g} h drift run of the {gyro} "
            "gyro (S1 to gyro bias) and read the azimuth synchro again. The app removes the "
            "Earth rate the platform's heading lets in and judges the drift against Table II "
            "at ±2 standard uncertainties."
        ),
        why=(
            '"The heading of the inertial platform must be compared to the rotary tilt table '
            'to assure that a component of earth rate is not identified as gyro drift": on the '
            "level table the heading east of nominal is the platen rotation less the slew less "
            "the azimuth pickoff. A run's slope also wanders with Table II's short-term drift; "
            "a verdict that cannot be given beyond doubt is marginal, with the run that would "
            "decide it."
        ),
        thesis="VII.A.3, VI.A.2, eqs 6.1–6.2; Table II",
        actions=(*actions, "read_synchros", "gyro_drift_test"),
        measurements=(
            Measurement(
                f"{gyro}_heading_start_arcmin",
                "Azimuth synchro before the run",
                "′",
                -10800.0,
                10800.0,
                reading=BenchReading("read_synchros", "azimuth_arcmin"),
                help="The azimuth pickoff, arc minutes, the case clockwise of the stable element.",
            ),
            Measurement(
                f"{gyro}_drift_deg_per_h",
                f"{gyro.capitalize()} gyro drift rate off the chart",
                "°/h",
                -10.0,
                10.0,
                reading=BenchReading(
                    "gyro_drift_test",
                    "drift_estimate_deg_per_h",
                    MappingProxyType({"gyro": gyro, "duration_s": DRIFT_TEST_RUN_S}),
                ),
                help=(
                    f"The {hours:g} h chart's slope converted with the system scale factors "
                    "(VI.A.2 step 4), °/h in the gyro's own sense."
                ),
            ),
            Measurement(
                f"{gyro}_heading_end_arcmin",
                "Azimuth synchro after the run",
                "′",
                -10800.0,
                10800.0,
                reading=BenchReading("read_synchros", "azimuth_arcmin"),
                help="The azimuth pickoff again at the end of the run.",
            ),
        ),
        analysis="gyro_drift_test",
    )


ACCEPTANCE_TESTS = Procedure(
    name="platform_acceptance_tests",
    title="Platform acceptance tests",
    summary=(
        "A repaired platform's acceptance tests on the aligned tilt table (VII.A): the "
        f"gyrocompass test (azimuth ±{_AZ:g}′, level ±{_LEVEL:g}′), recorded in the logbook with "
        "the acceptance statistics of this table now; the accelerometer scale factor test "
        f"(±{_SF.value:g} g at 30° and 60° tilt, four rotations); the synchro null and linearity "
        "tests; the gyro drift test of each gyro. A failed test rejects the platform."
    ),
    thesis="VII.A, VII.B",
    needs_platform=True,
    steps=(
        Step(
            key="mount",
            title="Mount the repaired platform",
            what=(
                "Set the platen to 0° rotation and 0° tilt on the levelled, aligned table. Take "
                "off any unit still on the platen (unmount it) and mount the repaired platform (its biases nulled and drifts trimmed at repair) and "
                "power it, caged."
            ),
            why=(
                "Every test compares the platform with the table: the table's own level (by "
                "spirit level, VIII) and azimuth (the logbook's epoch) are the reference, so the "
                "platform starts from the table's zero."
            ),
            thesis="VII.A, VI.E",
            actions=("set_table", "unmount_platform", "mount_platform"),
        ),
        Step(
            key="gyrocompass_test",
            title="Gyrocompass test",
            what=(
                f"Align the platform ({ALIGN_S / 3600.0:g} h: level and gyrocompass) and read "
                "the three gimbal pickoff synchros. The azimuth reading is the difference angle "
                f"(the table's 0° line east of the platform's north): accepted within ±{_AZ:g}′, "
                f"with both levels within ±{_LEVEL:g}′. The result goes into the bench's logbook."
            ),
            why=(
                "An in-spec platform aligns to 8.5′ 1σ in azimuth and 6′ in level (6.3–6.4); the "
                "2σ interval accepts it. The table's own azimuth error σy widens what is seen: "
                "P(A|G) and P(A|Ḡ) (7.1–7.11) say how often this table accepts a good and a bad "
                "platform now."
            ),
            thesis="VII.A.1, VII.B, eqs 6.3–6.4, 7.1–7.11; Table III",
            actions=("set_mode", "align", "read_synchros"),
            measurements=_synchro("", "Aligned platform", "read_synchros", {}, {}),
            analysis="gyrocompass_test",
            records="gyrocompass_result",
        ),
        Step(
            key="accel_scale_factor_test",
            title="Accelerometer scale factor test",
            what=(
                "Cage the aligned platform to its case. At tilt 30°, then 60°, set the platen "
                "to rotations 0°, 90°, 180° and 270° and read the three accelerometers. Each "
                f"reading must lie within ±{_SF.value:g} g of the gravity component the tilt "
                "puts on it (at 30°, 0°: north −0.5 g, vertical 0.866 g)."
            ),
            why=(
                "Table I allows 0.03 % a year of scale factor variation: 0.0003 g of the largest "
                "input, 1 g. The rotations pitch each level accelerometer down and up (opposite "
                "senses), the two tilts give two inputs, so the scale factor error separates "
                "from the bias. The table's level must be known to 1.2′ for this (VII.A.2)."
            ),
            thesis="VII.A.2; Table I",
            actions=("set_mode", "accel_scale_factor_test", "set_table"),
            measurements=_scale_factor_readings(),
            analysis="accel_scale_factor_test",
        ),
        Step(
            key="synchro_null_test",
            title="Synchro null test",
            what=(
                f"Set the platen back to 0° tilt and 0° rotation and re-align the platform "
                f"({ALIGN_S / 3600.0:g} h). Read each gimbal pickoff synchro: at the table's zero "
                f"each must be within the gyrocompass test's limits (±{_AZ:g}′ azimuth, "
                f"±{_LEVEL:g}′ level)."
            ),
            why=(
                "The synchros' electrical nulls: with the table at zero azimuth and level the "
                "gimbal angles are zero, so what the pickoffs read is their null error (plus the "
                "platform's alignment). \"The acceptance criteria is the same as for the "
                'gyrocompass test."'
            ),
            thesis="VII.A.4",
            actions=("set_table", "set_mode", "align", "synchro_null_test"),
            measurements=_synchro(
                "null_", "Table at zero", "synchro_null_test", {}, {"azimuth": 21600.0}
            ),
            analysis="synchro_null_test",
        ),
        Step(
            key="synchro_linearity_test",
            title="Synchro linearity test",
            what=(
                "With the platform still aligned, set the table to each listed tilt and "
                "rotation and read the three pickoff synchros. The app compares them with the "
                "gimbal angles the table's setting gives (gyrocompass test limits)."
            ),
            why=(
                '"The rotary tilt table is adjusted to various angles and the external readout '
                'of tilt table and inertial platform should agree." A pickoff whose error grows '
                "with the angle passes the null test and fails this one."
            ),
            thesis="VII.A.5",
            actions=("synchro_linearity_test", "set_table"),
            measurements=_linearity_readings(),
            analysis="synchro_linearity_test",
        ),
        _drift_step("north"),
        _drift_step("east"),
        _drift_step("azimuth"),
        Step(
            key="release",
            title="Release the platform",
            what="Set the platen to 0° rotation and tilt, shut the platform down and remove it.",
            why="The table is left at its zero for the next platform.",
            thesis="VII.A",
            actions=("set_table", "unmount_platform"),
        ),
    ),
)


_TOLERANCE = FACILITY_SPEC["table_azimuth_arcsec"]

REALIGNMENT = Procedure(
    name="running_average_realignment",
    title="Realignment by the running average",
    summary=(
        "When the logbook recommends it, turn the table's barrel against the running mean of "
        "the gyrocompass results since the last realignment, watching an installed platform's "
        f"azimuth synchro until it has moved by the mean within "
        f"{_TOLERANCE.value:g}″, and record the realignment: a new epoch begins."
    ),
    thesis="VIII, VI.B–D",
    steps=(
        Step(
            key="review",
            title="Review the running average",
            what=(
                "Read the logbook's running average since the last realignment: the mean "
                "difference angle, its 95 % interval and whether a realignment is due."
            ),
            why=(
                "Each accepted platform's gyrocompass result is one more estimate of the "
                "table's azimuth error: \"after 16 more inertial platforms have been tested the "
                "rotary tilt table could be readjusted according to the average azimuth "
                'misalignment" (VIII), or sooner when the interval already excludes zero.'
            ),
            thesis="VIII; VI.D, eqs 6.5–6.6",
            analysis="realignment_review",
        ),
        Step(
            key="mount",
            title="Align an installed platform",
            what=(
                "Take off any unit still on the platen (unmount it), mount an accepted platform "
                "at platen 0° rotation and tilt and align it "
                f"({ALIGN_S / 3600.0:g} h). Its azimuth synchro will show the barrel's turn."
            ),
            why=(
                '"The procedure for correcting the rotary tilt table azimuth would be as '
                "described in Chapter VI, using the readout from an installed inertial platform "
                'to indicate the difference angle" (VIII).'
            ),
            thesis="VIII, VI.B",
            actions=("set_table", "unmount_platform", "mount_platform", "set_mode", "align"),
        ),
        Step(
            key="turn",
            title="Turn the barrel by the mean",
            what=(
                "Read the azimuth synchro, then turn the barrel against the running mean "
                "(a positive mean — the table east of north — is turned back counter-clockwise)."
            ),
            why=(
                "The platform's stable element stays on north while the barrel turns the case "
                "under it, so the synchro moves by exactly the barrel's turn: the target reading "
                "is the first one less the mean."
            ),
            thesis="VI.B, VIII",
            actions=("read_synchros", "rotate_barrel", "tap_barrel"),
            measurements=(
                Measurement(
                    "azimuth_before_arcmin",
                    "Azimuth synchro before the turn",
                    "′",
                    -10800.0,
                    10800.0,
                    reading=BenchReading("read_synchros", "azimuth_arcmin"),
                    help="The azimuth pickoff, the case clockwise of the stable element, ′.",
                ),
            ),
            analysis="realignment_turn",
        ),
        Step(
            key="on_north",
            title="Confirm the table is on north",
            what=(
                "Read the synchros again. The app compares the azimuth reading with the target; "
                "tap the barrel as it says and read again until it is within the tolerance."
            ),
            why=(
                "A hand turn of the barrel errs by about 1 % plus 3′ and a lead-hammer tap "
                "moves it 0.3′–1.5′ (VI.B); only the platform's reading shows where it went."
            ),
            thesis="VI.B–D, VIII",
            actions=("read_synchros", "tap_barrel", "rotate_barrel"),
            measurements=_synchro("now_", "After the turn", "read_synchros", {}, {}),
            analysis="realignment_check",
            repeat_until_pass=True,
            max_attempts=25,
        ),
        Step(
            key="record",
            title="Record the realignment",
            what=(
                "A supervisor records the realignment: the correction (the running mean) and "
                "the platforms it averaged. The logbook starts a new epoch."
            ),
            why=(
                "After the correction the table is known to σx/√n (n the platforms averaged), "
                "so the acceptance statistics improve; results before it no longer enter the "
                "running average (DESIGN §9: a supervisor's act)."
            ),
            thesis="VIII; VII.B, Table V",
            actions=("unmount_platform",),
            analysis="realignment_record",
            role="supervisor",
            records="realignment",
        ),
    ),
)
