"""The table's azimuth by validated platforms: one platform's alignment (VI.B–C) and the
average of several (VI.D–E, Figs 19–20).

Sign convention throughout: the difference angle δ is the table's 0° line east of north as the
aligned platform sees it (δ = azimuth synchro − platen rotation, :mod:`app.stats.barrel`);
δ > 0 means the 0° line points east of north and the barrel must turn counter-clockwise (seen
from above) by δ.
"""

from __future__ import annotations

import math
from types import MappingProxyType

from app.physics.readiness import alignment_ready_after_s
from app.procedures.spec import BenchReading, Limits, Measurement, Procedure, Step
from app.sim.limits import ACCEPTANCE_TEST_LIMITS, FACILITY_SPEC

__all__ = ["MULTI_PLATFORM_AVERAGING", "READY_AFTER_S", "TABLE_AZIMUTH_ALIGNMENT"]

READY_AFTER_S: float = float(math.ceil(alignment_ready_after_s()))
"""Alignment time after which the designed loops have settled (the platform's ready
indication, :mod:`app.physics.readiness`: 6978 s ≈ 1 h 56 min with τ = 10 s and 900 s)."""

_TOL_ARCSEC = FACILITY_SPEC["table_azimuth_arcsec"]
_LEVEL = ACCEPTANCE_TEST_LIMITS["synchro_level_arcmin"]
_CIRCLE = (0, 90, 180, 270)


def _time_in_align() -> Measurement:
    return Measurement(
        "time_in_align_s",
        "Time in align when switched to navigate",
        "s",
        0.0,
        172800.0,
        limits=Limits(low=READY_AFTER_S, source="the platform's ready indication (IV, V.D)"),
        reading=BenchReading("navigate", "time_in_align_s"),
        help="The platform's alignment clock (or the ready lamp's time) when navigate is selected.",
    )


def _platen(azimuth: int, name: str = "platen_azimuth_deg") -> Measurement:
    """The platen's rotation, as the table reports it when set (``set_table``'s reading).

    The bench has no reading that reports the platen's rotation and leaves it where it is
    (``read_synchros`` gives the pickoffs only), so this measurement *sets* the platen and
    records what it reports: its label and help say so plainly.
    """
    return Measurement(
        name,
        f"Set the platen to {azimuth}° and record the rotation it reports",
        "°",
        -360.0,
        360.0,
        reading=BenchReading(
            "set_table", "azimuth_deg", MappingProxyType({"azimuth_deg": float(azimuth)})
        ),
        help=(
            f"This sets the platen to {azimuth}° (it moves the table) and records the rotation "
            "the table reports: no bench reading gives the rotation without setting it. At a "
            "real table, set the rotation scale (vernier, 5″, clockwise from above) to "
            f"{azimuth}° and type what it shows."
        ),
    )


def _synchros(suffix: str = "") -> tuple[Measurement, ...]:
    return (
        Measurement(
            f"azimuth{suffix}_arcmin",
            "Azimuth synchro (the case clockwise of the stable element)",
            "′",
            -10800.0,
            10800.0,
            reading=BenchReading("read_synchros", "azimuth_arcmin"),
            help="The azimuth pickoff synchro on the site's readout device, arc minutes "
            "(±180°), positive when the case is turned clockwise of the stable element.",
        ),
        Measurement(
            f"level_north_south{suffix}_arcmin",
            "Level synchro N/S (positive: the case's east side down)",
            "′",
            -600.0,
            600.0,
            reading=BenchReading("read_synchros", "level_north_south_arcmin"),
            help="The north/south gimbal pickoff synchro, arc minutes.",
        ),
        Measurement(
            f"level_east_west{suffix}_arcmin",
            "Level synchro E/W (positive: the case's north side up)",
            "′",
            -600.0,
            600.0,
            reading=BenchReading("read_synchros", "level_east_west_arcmin"),
            help="The east/west gimbal pickoff synchro, arc minutes.",
        ),
    )


def _azimuth_reading() -> Measurement:
    return _synchros()[0]


_LEVEL_LIMITS = Limits.symmetric(
    _LEVEL.value, source="gyrocompass test level ±2 × 6′ (6.3, VII.A.1)"
)


def _circle_measurements() -> tuple[Measurement, ...]:
    out: list[Measurement] = []
    for a in _CIRCLE:
        out.append(_platen(a, f"platen_{a}_deg"))
        out.append(
            Measurement(
                f"level_north_south_{a}_arcmin",
                f"Level synchro N/S at platen {a}°",
                "′",
                -600.0,
                600.0,
                limits=_LEVEL_LIMITS,
                reading=BenchReading("read_synchros", "level_north_south_arcmin"),
                help="Read after setting the platen to this rotation.",
            )
        )
        out.append(
            Measurement(
                f"level_east_west_{a}_arcmin",
                f"Level synchro E/W at platen {a}°",
                "′",
                -600.0,
                600.0,
                limits=_LEVEL_LIMITS,
                reading=BenchReading("read_synchros", "level_east_west_arcmin"),
                help="Read after setting the platen to this rotation.",
            )
        )
    return tuple(out)


_REALIGN_WHY = (
    'VI.B: the validated platform is "shut down and re-aligned to minimize the errors which '
    'build up as a function of time", then switched to navigate, a coordinate reference with '
    "the accuracy of chapter V. The gyrocompass loop's transient from the rough alignment "
    "decays as e^(−x)(1 + x + x²/2), x = t/900 s (4.5, 5.68–5.70): the ready indication "
    f"comes after {READY_AFTER_S:.0f} s (1° of rough azimuth down to 1′)."
)

_SIGN = (
    "Sign convention: δ = azimuth synchro − platen rotation is the table's 0° line east of "
    "north (positive east); the barrel turns by −δ (counter-clockwise from above for δ > 0)."
)

TABLE_AZIMUTH_ALIGNMENT = Procedure(
    name="table_azimuth_alignment",
    title="Table azimuth alignment with a validated platform",
    summary=(
        "With a validated platform, shut down and re-align, navigate, and turn the barrel (then "
        "tap it) until the platform's azimuth synchro shows the table's 0° line on north within "
        f"±{_TOL_ARCSEC.value:g}″ ({_TOL_ARCSEC.source}); check the level synchros through a "
        "full circle; record the platform's final difference angle as a gyrocompass result."
    ),
    thesis="VI.B–C",
    needs_platform=True,
    needs_validated_platform=True,
    steps=(
        Step(
            key="realign",
            title="Shut down and re-align",
            what=(
                "Mount the validated platform (take off any other unit on the platen first) and "
                "set the platen to 0° rotation and 0° tilt (the table roughly on north by "
                "compass); cage the platform (shut down), then "
                f"align for at least {READY_AFTER_S:.0f} s until the ready indication, and "
                "switch to navigate."
            ),
            why=_REALIGN_WHY,
            thesis="VI.B, IV, V.D (5.65–5.70)",
            actions=(
                "unmount_platform",
                "mount_platform",
                "set_table",
                "set_mode",
                "align",
                "navigate",
            ),
            measurements=(_time_in_align(),),
            analysis="gyrocompass_settling",
            repeat_until_pass=True,
            max_attempts=5,
        ),
        Step(
            key="turn_onto_north",
            title="Turn the barrel onto north",
            what=(
                "Set the platen to 0° and read the synchros. The app gives δ, the table's 0° "
                "line east of north, and the barrel's turn (by hand while large) or the lead-"
                "hammer taps; do it and read again until δ is within tolerance. " + _SIGN
            ),
            why=(
                "VI.B: the whole table assembly is rotated on its barrel until the platform's "
                "readout shows the table's 0° azimuth on north; the finer adjustment is by "
                "tapping the barrel's edge. A hand turn errs by about 1 % plus 3′, a tap moves "
                "0.3′–1.5′, so the app turns by hand above 9′ and taps below."
            ),
            thesis="VI.B",
            actions=("set_table", "read_synchros", "rotate_barrel", "tap_barrel"),
            measurements=(_platen(0), _azimuth_reading()),
            analysis="barrel_alignment",
            repeat_until_pass=True,
            max_attempts=30,
        ),
        Step(
            key="level_circle",
            title="Level through a full circle",
            what=(
                "Set the platen to 0°, 90°, 180° and 270° in turn and at each read the level "
                "synchros (set the platen first, then read). They should stay at null within "
                f"±{_LEVEL.value:g}′."
            ),
            why=(
                'VI.B: "the gyro pickoff synchro outputs should remain at null as the inertial '
                'platform is rotated through a complete circle." The pickoffs are good to '
                "about 6′ (6.3), so this is a check for a gross tilt or a bad pickoff, not "
                "a leveling: the spirit level leveled the table far better (VIII)."
            ),
            thesis="VI.B, VI.C (6.3), VIII",
            actions=("set_table", "read_synchros"),
            measurements=_circle_measurements(),
            analysis="level_circle",
        ),
        Step(
            key="record_alignment",
            title="Confirm north and record",
            what=(
                "Set the platen back to 0° and read the synchros. If δ has left the tolerance, "
                "turn or tap as the app says and read again; when on north, the platform's "
                "difference angle and levels go into the logbook as a gyrocompass result."
            ),
            why=(
                "VI.B: azimuth and level may need readjusting several times. The final δ is "
                "this platform's difference angle against the table as it now stands, "
                "δ = m + e (m the table's residual misalignment, e the platform's alignment "
                "error, σx = 8.5′, 6.4): one of the n platforms of VI.D (n = 4 counts this one), "
                "and the first result of the running average (VIII)."
            ),
            thesis="VI.B–D, VIII",
            actions=("set_table", "read_synchros", "rotate_barrel", "tap_barrel"),
            measurements=(_platen(0), *_synchros()),
            analysis="alignment_result",
            repeat_until_pass=True,
            max_attempts=30,
            records="gyrocompass_result",
        ),
    ),
)


MULTI_PLATFORM_AVERAGING = Procedure(
    name="multi_platform_averaging",
    title="Averaging the difference angles of several validated platforms",
    summary=(
        "Align further validated platforms on the table, one after another, and average their "
        "difference angles until the mean locates the table's azimuth misalignment within the "
        "chosen interval at the chosen confidence (eq 6.5, with the site's fixed floor, VI.E); "
        "then turn the table by the mean and record the realignment."
    ),
    thesis="VI.D–E, Figs 19–20",
    steps=(
        Step(
            key="prepare",
            title="The table as aligned",
            what=(
                "The table is leveled (spirit level) and aligned on north with one validated "
                "platform (Table azimuth alignment with a validated platform). Keep the platen "
                "at 0° rotation, 0° tilt."
            ),
            why=(
                "VI.D: the alignment improves by averaging the alignments of several platforms "
                "whose errors are independent: the mean's interval is c σ/√n (6.5)."
            ),
            thesis="VI.D",
        ),
        Step(
            key="platform_difference",
            title="One more platform's difference angle",
            what=(
                "Mount the next validated platform (the first may be the one that aligned the "
                "table, still mounted), align it until ready, navigate, set the platen to 0° "
                "and read the synchros. The app adds its δ to the average and says how many "
                "platforms are still needed; then unmount it and mount the next. " + _SIGN
            ),
            why=(
                "VI.D: n = (cσ/k)² platforms put the table's misalignment within ±k of the mean "
                "with confidence γ (6.5; 4 platforms for ±8.5′ at 95 %, 6.6). VI.E: the "
                "latitude error and the readout device are fixed at a site and do not average "
                "out: the interval never drops below c σ_fixed."
            ),
            thesis="VI.D–E, eqs 6.5–6.6, Figs 19–20",
            actions=(
                "unmount_platform",
                "mount_platform",
                "set_mode",
                "align",
                "navigate",
                "set_table",
                "read_synchros",
            ),
            measurements=(_time_in_align(), _platen(0), *_synchros()),
            analysis="platform_averaging",
            repeat_until_pass=True,
            max_attempts=64,
            per_platform=True,
        ),
        Step(
            key="apply_correction",
            title="Turn the table by the mean and record the realignment",
            what=(
                "With the last averaged platform still mounted and navigating, set the platen "
                "to 0° and read its azimuth synchro; turn or tap the barrel as the app says "
                "until that platform shows its own δ minus the mean, then record the "
                "realignment (a supervisor's decision)."
            ),
            why=(
                "VI.D, VIII: the mean is the best estimate of the table's residual misalignment; "
                "turning the barrel by −mean removes it, using an installed platform's readout "
                "to indicate the difference angle during the correction. The running average "
                "starts a new epoch after it."
            ),
            thesis="VI.D, VIII",
            actions=("set_table", "read_synchros", "rotate_barrel", "tap_barrel"),
            measurements=(_platen(0), _azimuth_reading()),
            analysis="averaging_correction",
            repeat_until_pass=True,
            max_attempts=30,
            role="supervisor",
            records="realignment",
        ),
    ),
)
