"""Simulated inertial platform: a spec sheet of statistics and the units drawn from it.

Following the *pyins* split (DESIGN.md §7), :class:`PlatformSpec` holds the statistics of a
platform model and :meth:`PlatformSpec.draw` returns one unit's hidden true errors
(:class:`PlatformUnit`); :meth:`PlatformSpec.draw_run` returns the random parts that change
from one power-on run to the next (:class:`RunErrors`).

Spec values (thesis tables and text, SI inside)
-----------------------------------------------
The Table I and II values come from :data:`app.sim.limits.TABLE_I` and
:data:`~app.sim.limits.TABLE_II` (the limits the supervisor's grade uses too).

Accelerometers, Kearfott C70 2401 005 (Table I)
    scale factor 4.9475 mA/g, per-unit error σ 1e-4 (Table I's "scale factor variation
    0.03 % per year" taken as the 3σ bound of a repaired, calibrated unit; beyond it is the
    ``scale_factor`` fault, :mod:`app.sim.faults`); threshold 2e-7 g; fixed bias σ 1e-5 g before nulling (Table I "zero
    stability 0.00001 g"); turn-on to turn-on bias repeatability σ 1e-6 g (my choice: one
    tenth of the zero stability, so nulling is worth doing); output noise σ 1e-7 g. The output
    current drives a 1 kΩ load resistor at the test point (Fig 14), 4.9475 V/g.
Bias potentiometers
    1e-5 g per turn nominal, ±5 turns from centre, per-unit gain error σ 10 %, backlash
    0.05 turn: computing the turns from one reversal does not null the bias exactly, so the
    technician iterates (thesis VI.A.1). A positive turn raises the accelerometer's
    test-point output.
Gyros, Kearfott C70 2516 010 (Table II)
    untrimmed fixed drift σ 0.1 °/h per gyro (Table II allows up to 1 °/h fixed torque
    untrimmed and a 0.5 °/h shift spread; a repaired platform is assumed roughly trimmed);
    input-axis misalignment σ 10″ per angle (thesis V.D: "may deviate as much as ten arc
    seconds"); torquer scale factor error σ 1e-3 (Table II torquer linearity 0.25 % of
    maximum), which makes a 90° slew err by ≈ 5′.
Short-term drift (Table II and its footnote)
    a first-order Gauss–Markov process per gyro, running while the loops run
    (:mod:`app.stats.gauss_markov`). Table II's figures (0.02 °/h level, 0.03 °/h azimuth) are
    what its footnote's measurement reads: the standard deviation of 5 consecutive 12-minute
    drift readings over about an hour. That fixes one combination of the process's σ and
    correlation time T; :func:`app.stats.gauss_markov.footnote_process` takes the
    least-variance process that reads them, T ≈ 9.6 min and σ ≈ 1.49 × the figure
    (0.030 °/h level, 0.045 °/h azimuth). At each turn-on (a run's start) the process starts
    from its stationary distribution, independently of the last run: Table II gives no
    separate turn-on repeatability, and the thesis's "shut down and re-aligned" (VI.B)
    presupposes that a re-turn-on does not spoil the trim. With T of minutes, a trim made
    hours before the final alignment has aged to the stationary spread whether or not the
    platform was shut down in between.
Drift-trim potentiometers
    0.1 °/h per turn nominal, ±5 turns, gain error σ 10 %, backlash 0.02 turn. A positive
    turn raises the slope of the gyro's drift-run strip chart (Figs 16–18): the north gyro's
    pot is wired to *lower* its drift (the east accelerometer reads −g θ_N), the east and
    azimuth gyros' to raise theirs (:attr:`PlatformSpec.drift_pot_sense`).
Gyro pickoff synchros
    error 6′ (1σ) at every angle (thesis VI.C, ref 8): a per-unit offset (σ √18′) plus first
    and second harmonics of the gimbal angle (σ 3′ each), so σ² = 18 + 9 + 9 = 36 arcmin².
Control transformer (azimuth gyro drift test, Fig 18)
    gradient 1 V per degree.
Serials
    ``12-`` and four digits (the thesis's LN-12 unit ``12-3714`` is this format); a bench's
    shelf draws its units' serials in this format (:mod:`app.sim.shelf`).
Faults of repaired units (:mod:`app.sim.faults`)
    each fault kind is present with its rate (:attr:`PlatformSpec.fault_rates`, this
    simulation's choice: the thesis gives no failure rate), independently; a faulty quantity
    is drawn beyond its criterion by a factor from the spec's range, a healthy one from its
    spec distribution conditioned on meeting the criterion. In-spec fraction Π (1 − rate).

Examples
--------
>>> import numpy as np
>>> unit = PLATFORM_MODELS["LN-12"].draw(np.random.default_rng(1), "LN-12", "12-3714")
>>> unit.serial, len(unit.accel_bias_m_s2)
('12-3714', 3)
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from app.physics.readout import PICKOFF_SYNCHRO_ERROR_ARCMIN
from app.physics.units import (
    ARCMIN_RAD,
    ARCSEC_RAD,
    DEG_PER_H_RAD_S,
    DEG_RAD,
    STANDARD_GRAVITY_M_S2,
)
from app.sim.faults import (
    FAULT_KINDS,
    bias_pot_reach_m_s2,
    drift_pot_reach_rad_s,
    pickoff_null_error_rad,
)
from app.sim.limits import ACCEPTANCE_TEST_LIMITS, TABLE_I, TABLE_II
from app.stats.gauss_markov import footnote_process

__all__ = [
    "ACCEL_AXES",
    "GYRO_AXES",
    "PICKOFF_CHANNELS",
    "PLATFORM_MODELS",
    "PlatformSpec",
    "PlatformUnit",
    "RunErrors",
    "backlash_update",
    "pickoff_error_rad",
]

ACCEL_AXES: tuple[str, ...] = ("north", "east", "vertical")
"""Accelerometer axes, in the order of every 3-vector of accelerometer quantities."""
GYRO_AXES: tuple[str, ...] = ("north", "east", "azimuth")
"""Gyro axes, in the order of every 3-vector of gyro quantities."""
PICKOFF_CHANNELS: tuple[str, ...] = ("azimuth", "level_north_south", "level_east_west")
"""Gimbal pickoff synchro channels."""

_G = STANDARD_GRAVITY_M_S2
_SHORT_TERM_LEVEL, _SHORT_TERM_CORRELATION_S = footnote_process(
    TABLE_II["short_term_drift_level_deg_per_h"].value
)
_SHORT_TERM_AZIMUTH, _ = footnote_process(TABLE_II["short_term_drift_azimuth_deg_per_h"].value)


@dataclass(frozen=True)
class PlatformSpec:
    """Statistics of one platform model (a spec sheet); see the module docstring.

    Parameters
    ----------
    model : str
        Model name.
    accel_scale_factor_a_per_m_s2 : float
        Nominal accelerometer scale factor, A per m/s² (4.9475 mA/g, Table I).
    accel_scale_factor_error_sigma : float
        1σ relative scale factor error of a unit.
    accel_threshold_m_s2 : float
        Accelerometer threshold (input resolution), m/s² (2e-7 g).
    accel_bias_sigma_m_s2 : float
        1σ fixed bias before nulling, m/s².
    accel_bias_run_sigma_m_s2 : float
        1σ turn-on to turn-on bias change, m/s².
    accel_noise_sigma_m_s2 : float
        1σ output noise of one reading, m/s².
    load_resistor_ohm : float
        Test-point load resistor, Ω.
    bias_pot_m_s2_per_turn : float
        Nominal bias potentiometer sensitivity (magnitude), m/s² per turn.
    bias_pot_sense : tuple of int
        Sign of the bias change per positive turn of each (north, east, vertical) pot.
    bias_pot_raises : tuple of str
        The reading a positive turn of each bias pot raises (what the technician sees).
    drift_pot_rad_s_per_turn : float
        Nominal drift-trim potentiometer sensitivity (magnitude), rad/s per turn.
    drift_pot_sense : tuple of int
        Sign of the gyro drift change per positive turn of each (north, east, azimuth) pot,
        chosen so that a positive turn raises the reading in :attr:`drift_pot_raises`.
    drift_pot_raises : tuple of str
        The reading a positive turn of each drift-trim pot raises.
    pot_gain_error_sigma : float
        1σ relative gain error of each potentiometer of a unit.
    pot_range_turns : float
        Each potentiometer moves ± this many turns from centre.
    bias_pot_backlash_turns : float
        Backlash of the bias potentiometers, turns.
    drift_pot_backlash_turns : float
        Backlash of the drift-trim potentiometers, turns.
    gyro_fixed_drift_sigma_rad_s : tuple of float
        1σ untrimmed fixed drift (north, east, azimuth), rad/s.
    gyro_short_term_sigma_rad_s : tuple of float
        Stationary σ of the short-term drift process of a healthy unit's (north, east,
        azimuth) gyros, rad/s, derived from Table II's footnote (module docstring).
    short_term_drift_correlation_time_s : float
        Correlation time T of the short-term drift process, s (the same footnote derivation).
    gyro_misalignment_sigma_rad : float
        1σ of each gyro input-axis misalignment angle, rad.
    torquer_scale_factor_error_sigma : float
        1σ relative error of the azimuth torquer scale factor (slew error).
    pickoff_offset_sigma_rad : float
        1σ per-unit offset of each pickoff synchro, rad.
    pickoff_harmonic_sigma_rad : float
        1σ of each sine/cosine coefficient of the first and second harmonics of a pickoff
        synchro error, rad (each harmonic then contributes this σ at every angle).
    control_transformer_v_per_rad : float
        Control-transformer gradient, V/rad.
    serial_format : str
        The model's serial format (``str.format`` of one integer), e.g. ``"12-{:04d}"``.
    serial_number_range : tuple of int
        Smallest and largest number of a serial.
    fault_rates : tuple of (str, float)
        Probability that a repaired unit has each fault kind (:data:`app.sim.faults.FAULT_KINDS`),
        independently.
    scale_factor_limit : float
        Largest accepted relative accelerometer scale factor error (±0.0003 g at 1 g, VII.A.2).
    synchro_null_tolerance_rad : tuple of float
        Largest accepted pickoff synchro error at its null per channel (:data:`PICKOFF_CHANNELS`),
        rad: the synchro null test's limits (VII.A.4: the gyrocompass test's ±17′ in azimuth,
        ±12′ in level, :data:`app.sim.limits.ACCEPTANCE_TEST_LIMITS`).
    pot_fault_excess_range : tuple of float
        A ``bias_beyond_pot`` / ``drift_beyond_pot`` fault: |bias| or |drift| = this factor ×
        the pot's reach, drawn uniformly.
    scale_factor_fault_range : tuple of float
        A ``scale_factor`` fault: |error| = this factor × :attr:`scale_factor_limit`.
    synchro_null_fault_range : tuple of float
        A ``synchro_null`` fault: |null error| = this factor × :attr:`synchro_null_tolerance_rad`.
    unstable_gyro_factor_range : tuple of float
        An ``unstable_gyro`` fault: that gyro's short-term drift σ = this factor × the spec's.

    Examples
    --------
    >>> round(PLATFORM_MODELS["LN-12"].accel_volts_per_g, 4)
    4.9475
    """

    model: str
    accel_scale_factor_a_per_m_s2: float = TABLE_I["scale_factor_ma_per_g"].value / 1000 / _G
    accel_scale_factor_error_sigma: float = TABLE_I["scale_factor_variation_per_year"].value / 3
    accel_threshold_m_s2: float = TABLE_I["threshold_g"].value * _G
    accel_bias_sigma_m_s2: float = TABLE_I["zero_stability_g"].value * _G
    accel_bias_run_sigma_m_s2: float = 1e-6 * _G
    accel_noise_sigma_m_s2: float = 1e-7 * _G
    load_resistor_ohm: float = 1000.0
    bias_pot_m_s2_per_turn: float = 1e-5 * _G
    bias_pot_sense: tuple[int, int, int] = (1, 1, 1)
    bias_pot_raises: tuple[str, str, str] = (
        "north accelerometer test-point output (read_accelerometer)",
        "east accelerometer test-point output (read_accelerometer)",
        "vertical accelerometer test-point output (read_accelerometer)",
    )
    drift_pot_rad_s_per_turn: float = 0.1 * DEG_PER_H_RAD_S
    # A positive drift raises the opened loop's angle: the east accelerometer reads −g θ_N
    # (north gyro run), the north accelerometer +g θ_E or, slewed, −g θ_N of a world loop
    # driven by −ε_E (east gyro run), the control transformer +ψ (azimuth gyro run).
    drift_pot_sense: tuple[int, int, int] = (-1, 1, 1)
    drift_pot_raises: tuple[str, str, str] = (
        "strip-chart slope of the north gyro drift run (east accelerometer test point)",
        "strip-chart slope of the east gyro drift run (north accelerometer test point)",
        "strip-chart slope of the azimuth gyro drift run (control transformer)",
    )
    pot_gain_error_sigma: float = 0.10
    pot_range_turns: float = 5.0
    bias_pot_backlash_turns: float = 0.05
    drift_pot_backlash_turns: float = 0.02
    gyro_fixed_drift_sigma_rad_s: tuple[float, float, float] = (
        0.1 * DEG_PER_H_RAD_S,
        0.1 * DEG_PER_H_RAD_S,
        0.1 * DEG_PER_H_RAD_S,
    )
    # Stationary σ of the short-term drift process, derived from Table II's footnote
    # (app.stats.gauss_markov.footnote_process): 1.49 × the Table II figures.
    gyro_short_term_sigma_rad_s: tuple[float, float, float] = (
        _SHORT_TERM_LEVEL * DEG_PER_H_RAD_S,
        _SHORT_TERM_LEVEL * DEG_PER_H_RAD_S,
        _SHORT_TERM_AZIMUTH * DEG_PER_H_RAD_S,
    )
    short_term_drift_correlation_time_s: float = _SHORT_TERM_CORRELATION_S
    gyro_misalignment_sigma_rad: float = 10.0 * ARCSEC_RAD
    torquer_scale_factor_error_sigma: float = 1e-3
    # 6′ at every angle: offset² + 2 harmonic² = 18 + 2 × 9 arcmin² (module docstring)
    pickoff_offset_sigma_rad: float = math.sqrt(PICKOFF_SYNCHRO_ERROR_ARCMIN**2 / 2) * ARCMIN_RAD
    pickoff_harmonic_sigma_rad: float = PICKOFF_SYNCHRO_ERROR_ARCMIN / 2 * ARCMIN_RAD
    control_transformer_v_per_rad: float = 1.0 / DEG_RAD
    serial_format: str = "12-{:04d}"
    serial_number_range: tuple[int, int] = (1000, 9999)
    # This simulation's choice (the thesis gives no failure rate of repaired units): a few per
    # cent per kind, so that about one unit in six fails an acceptance test or a validation
    # step (docs/thesis-vs-computed.md, "Faults of repaired units").
    fault_rates: tuple[tuple[str, float], ...] = (
        ("bias_beyond_pot", 0.03),
        ("drift_beyond_pot", 0.04),
        ("synchro_null", 0.03),
        ("scale_factor", 0.04),
        ("unstable_gyro", 0.05),
    )
    # the scale factor test's ±0.0003 g per g of input (its largest input is 1 g)
    scale_factor_limit: float = ACCEPTANCE_TEST_LIMITS["accel_scale_factor_g"].value / 1.0
    synchro_null_tolerance_rad: tuple[float, float, float] = (
        ACCEPTANCE_TEST_LIMITS["synchro_azimuth_arcmin"].value * ARCMIN_RAD,
        ACCEPTANCE_TEST_LIMITS["synchro_level_arcmin"].value * ARCMIN_RAD,
        ACCEPTANCE_TEST_LIMITS["synchro_level_arcmin"].value * ARCMIN_RAD,
    )
    pot_fault_excess_range: tuple[float, float] = (1.3, 3.0)
    scale_factor_fault_range: tuple[float, float] = (2.5, 5.0)
    synchro_null_fault_range: tuple[float, float] = (1.3, 2.5)
    unstable_gyro_factor_range: tuple[float, float] = (3.0, 6.0)

    def __post_init__(self) -> None:
        kinds = tuple(k for k, _ in self.fault_rates)
        if kinds != tuple(FAULT_KINDS):
            raise ValueError(
                f"fault_rates must give every fault kind in order: {tuple(FAULT_KINDS)}"
            )
        if not all(0.0 <= r < 1.0 for _, r in self.fault_rates):
            raise ValueError("each fault rate must be in [0, 1)")

    def serial(self, number: int) -> str:
        """The serial of unit ``number`` in the model's format.

        Parameters
        ----------
        number : int
            Within :attr:`serial_number_range`.

        Returns
        -------
        str
            E.g. ``"12-3714"``.
        """
        return self.serial_format.format(number)

    @property
    def accel_volts_per_g(self) -> float:
        """Nominal test-point output, V per g (scale factor × load resistor)."""
        return self.accel_scale_factor_a_per_m_s2 * _G * self.load_resistor_ohm

    @property
    def accel_volts_per_m_s2(self) -> float:
        """Nominal test-point output, V per m/s²."""
        return self.accel_scale_factor_a_per_m_s2 * self.load_resistor_ohm

    @property
    def pickoff_sigma_rad(self) -> float:
        """1σ pickoff synchro error at any angle, rad (offset and harmonics combined)."""
        return math.sqrt(self.pickoff_offset_sigma_rad**2 + 2 * self.pickoff_harmonic_sigma_rad**2)

    def potentiometers(self) -> list[dict[str, object]]:
        """The potentiometers as a maintenance manual lists them (one row per pot).

        Each row: ``pot`` (``"bias"`` or ``"drift"``), ``axis``, ``raises`` (the reading a
        positive turn raises), ``sense`` (sign of the bias or drift change per positive
        turn), ``per_turn`` and ``per_turn_unit`` (nominal change of the error source),
        ``reading_per_turn`` and ``reading_unit`` (nominal change of that reading: test-point
        volts, or chart volts per second), ``backlash_turns``, ``range_turns`` (± from
        centre) and ``gain_error_sigma``.

        Returns
        -------
        list of dict
            Three bias pots, then three drift-trim pots.

        Examples
        --------
        >>> rows = PLATFORM_MODELS["LN-12"].potentiometers()
        >>> [(r["axis"], r["sense"]) for r in rows if r["pot"] == "drift"]
        [('north', -1), ('east', 1), ('azimuth', 1)]
        >>> all(r["reading_per_turn"] > 0 for r in rows)
        True
        """
        rows: list[dict[str, object]] = []
        for i, axis in enumerate(ACCEL_AXES):
            rows.append(
                {
                    "pot": "bias",
                    "axis": axis,
                    "raises": self.bias_pot_raises[i],
                    "sense": self.bias_pot_sense[i],
                    "per_turn": self.bias_pot_m_s2_per_turn / _G,
                    "per_turn_unit": "g",
                    "reading_per_turn": self.bias_pot_m_s2_per_turn * self.accel_volts_per_m_s2,
                    "reading_unit": "V",
                    "backlash_turns": self.bias_pot_backlash_turns,
                    "range_turns": self.pot_range_turns,
                    "gain_error_sigma": self.pot_gain_error_sigma,
                }
            )
        level_v_per_rad = self.accel_volts_per_m_s2 * _G  # test point per radian of tilt
        for i, axis in enumerate(GYRO_AXES):
            k = self.control_transformer_v_per_rad if axis == "azimuth" else level_v_per_rad
            rows.append(
                {
                    "pot": "drift",
                    "axis": axis,
                    "raises": self.drift_pot_raises[i],
                    "sense": self.drift_pot_sense[i],
                    "per_turn": self.drift_pot_rad_s_per_turn / DEG_PER_H_RAD_S,
                    "per_turn_unit": "deg/h",
                    "reading_per_turn": k * self.drift_pot_rad_s_per_turn,
                    "reading_unit": "V/s",
                    "backlash_turns": self.drift_pot_backlash_turns,
                    "range_turns": self.pot_range_turns,
                    "gain_error_sigma": self.pot_gain_error_sigma,
                }
            )
        return rows

    def draw(
        self,
        rng: np.random.Generator,
        model: str,
        serial: str,
        faults: Iterable[str] | None = None,
    ) -> PlatformUnit:
        """Draw one unit's fixed true errors and its faults (:mod:`app.sim.faults`).

        Parameters
        ----------
        rng : numpy.random.Generator
            Source of the draws (see :func:`app.sim.rng.unit_rng`).
        model : str
            Model name recorded in the unit.
        serial : str
            Serial number recorded in the unit.
        faults : iterable of str, optional
            The unit's faults, given (a shelf that guarantees one unit of each kind,
            :mod:`app.sim.shelf`); default: each kind drawn with its rate.

        Returns
        -------
        PlatformUnit
            The unit's hidden true errors.

        Raises
        ------
        ValueError
            For an unknown fault kind.
        """
        n = rng.standard_normal
        bias = n(3) * self.accel_bias_sigma_m_s2
        scale = n(3) * self.accel_scale_factor_error_sigma
        bias_gain = 1.0 + n(3) * self.pot_gain_error_sigma
        drift = n(3) * np.asarray(self.gyro_fixed_drift_sigma_rad_s)
        drift_gain = 1.0 + n(3) * self.pot_gain_error_sigma
        misalignment = n((3, 2)) * self.gyro_misalignment_sigma_rad
        torquer = float(n() * self.torquer_scale_factor_error_sigma)

        def pickoff_channel() -> list[float]:
            return [
                float(n() * self.pickoff_offset_sigma_rad),
                *(float(x) for x in n(4) * self.pickoff_harmonic_sigma_rad),
            ]

        pickoff = [pickoff_channel() for _ in PICKOFF_CHANNELS]
        short_term = np.asarray(self.gyro_short_term_sigma_rad_s, dtype=float)
        if faults is None:
            present = {k for k, rate in self.fault_rates if rng.random() < rate}
        else:
            present = set(faults)
            unknown = present - set(FAULT_KINDS)
            if unknown:
                raise ValueError(
                    f"unknown fault kind {sorted(unknown)}; allowed: {', '.join(FAULT_KINDS)}"
                )

        def faulty_index(factor_range: tuple[float, float]) -> tuple[int, float]:
            """The axis, gyro or channel at fault and its signed excess factor."""
            i = int(rng.integers(3))
            sign = 1.0 if rng.random() < 0.5 else -1.0
            return i, sign * float(rng.uniform(*factor_range))

        # Each kind: the faulty quantity beyond its criterion, the healthy ones redrawn from
        # their spec distribution until they meet it (conditioning; rarely needed).
        bad = -1
        if "bias_beyond_pot" in present:
            bad, k = faulty_index(self.pot_fault_excess_range)
            bias[bad] = k * bias_pot_reach_m_s2(self, bias_gain[bad])
        for i in range(3):
            while i != bad and abs(bias[i]) > bias_pot_reach_m_s2(self, bias_gain[i]):
                bias[i] = n() * self.accel_bias_sigma_m_s2
        bad = -1
        if "drift_beyond_pot" in present:
            bad, k = faulty_index(self.pot_fault_excess_range)
            drift[bad] = k * drift_pot_reach_rad_s(self, drift_gain[bad])
        for i in range(3):
            while i != bad and abs(drift[i]) > drift_pot_reach_rad_s(self, drift_gain[i]):
                drift[i] = n() * self.gyro_fixed_drift_sigma_rad_s[i]
        bad = -1
        tol = self.synchro_null_tolerance_rad
        if "synchro_null" in present:
            bad, k = faulty_index(self.synchro_null_fault_range)
            c = pickoff[bad]
            c[0] = k * tol[bad] - (c[2] + c[4])  # the error at null, c0 + c1 + c2, is k × tol
        for i in range(3):
            while i != bad and abs(pickoff_null_error_rad(tuple(pickoff[i]))) > tol[i]:
                pickoff[i] = pickoff_channel()
        bad = -1
        if "scale_factor" in present:
            bad, k = faulty_index(self.scale_factor_fault_range)
            scale[bad] = k * self.scale_factor_limit
        for i in range(3):
            while i != bad and abs(scale[i]) > self.scale_factor_limit:
                scale[i] = n() * self.accel_scale_factor_error_sigma
        if "unstable_gyro" in present:
            bad, k = faulty_index(self.unstable_gyro_factor_range)
            short_term[bad] *= abs(k)
        return PlatformUnit(
            model=model,
            serial=serial,
            accel_bias_m_s2=tuple(float(x) for x in bias),
            accel_scale_factor_error=tuple(float(x) for x in scale),
            bias_pot_gain=tuple(float(x) for x in bias_gain),
            gyro_fixed_drift_rad_s=tuple(float(x) for x in drift),
            drift_pot_gain=tuple(float(x) for x in drift_gain),
            gyro_misalignment_rad=tuple((float(a), float(b)) for a, b in misalignment),
            torquer_scale_factor_error=torquer,
            pickoff_coefficients_rad=tuple(tuple(c) for c in pickoff),
            short_term_drift_sigma_rad_s=(
                float(short_term[0]),
                float(short_term[1]),
                float(short_term[2]),
            ),
            faults=tuple(k for k in FAULT_KINDS if k in present),
        )

    def draw_run(self, rng: np.random.Generator, unit: PlatformUnit | None = None) -> RunErrors:
        """Draw the random parts of one power-on run.

        Parameters
        ----------
        rng : numpy.random.Generator
            Source of the draws (see :func:`app.sim.rng.run_rng`).
        unit : PlatformUnit, optional
            The unit whose short-term drift σ applies (default: the spec's healthy unit).

        Returns
        -------
        RunErrors
            Bias change for the run and the short-term drift at turn-on (drawn from the
            process's stationary distribution).
        """
        n = rng.standard_normal
        sigma = (
            unit.short_term_drift_sigma_rad_s
            if unit is not None
            else self.gyro_short_term_sigma_rad_s
        )
        return RunErrors(
            accel_bias_m_s2=tuple(float(x) for x in n(3) * self.accel_bias_run_sigma_m_s2),
            gyro_drift_rad_s=tuple(float(x) for x in n(3) * np.asarray(sigma)),
        )


@dataclass(frozen=True)
class PlatformUnit:
    """One platform unit's hidden fixed true errors (drawn by :meth:`PlatformSpec.draw`).

    Parameters
    ----------
    model : str
        Model name.
    serial : str
        Serial number.
    accel_bias_m_s2 : tuple of float
        Fixed bias of the (north, east, vertical) accelerometers with the pots centred, m/s².
    accel_scale_factor_error : tuple of float
        Relative scale factor error of each accelerometer.
    bias_pot_gain : tuple of float
        Actual / nominal sensitivity of each bias potentiometer.
    gyro_fixed_drift_rad_s : tuple of float
        Fixed drift of the (north, east, azimuth) gyros with the pots centred, rad/s.
    drift_pot_gain : tuple of float
        Actual / nominal sensitivity of each drift-trim potentiometer.
    gyro_misalignment_rad : tuple of tuple of float
        Input-axis misalignments, rad: north gyro (λ_a about down, λ_e about east), east gyro
        (λ_a about down, λ_n about north), azimuth gyro (λ_e about east, λ_n about north), in
        the senses of thesis 5.5–5.10 (:mod:`app.physics.loops`).
    torquer_scale_factor_error : float
        Relative error of the azimuth slew (torquer scale factor).
    short_term_drift_sigma_rad_s : tuple of float
        Stationary σ of the (north, east, azimuth) gyros' short-term drift process, rad/s
        (the spec's for a healthy unit; larger for a gyro whose drift is unstable).
    pickoff_coefficients_rad : tuple of tuple of float
        Per channel (:data:`PICKOFF_CHANNELS`) ``(c0, s1, c1, s2, c2)``: error(θ) =
        c0 + s1 sin θ + c1 cos θ + s2 sin 2θ + c2 cos 2θ, rad.
    faults : tuple of str
        The unit's faults (:data:`app.sim.faults.FAULT_KINDS`; empty: in spec). Hidden truth.
    """

    model: str
    serial: str
    accel_bias_m_s2: tuple[float, ...]
    accel_scale_factor_error: tuple[float, ...]
    bias_pot_gain: tuple[float, ...]
    gyro_fixed_drift_rad_s: tuple[float, ...]
    drift_pot_gain: tuple[float, ...]
    gyro_misalignment_rad: tuple[tuple[float, float], ...]
    torquer_scale_factor_error: float
    short_term_drift_sigma_rad_s: tuple[float, float, float]
    pickoff_coefficients_rad: tuple[tuple[float, ...], ...] = field(repr=False)
    faults: tuple[str, ...]


@dataclass(frozen=True)
class RunErrors:
    """Random parts of one power-on run (drawn by :meth:`PlatformSpec.draw_run`).

    Parameters
    ----------
    accel_bias_m_s2 : tuple of float
        Turn-on bias change of each accelerometer, m/s².
    gyro_drift_rad_s : tuple of float
        Short-term drift of each gyro at turn-on, rad/s: the initial state of the run's
        Gauss–Markov process (Table II), which then evolves (:mod:`app.sim.bench.rig`).
    """

    accel_bias_m_s2: tuple[float, ...]
    gyro_drift_rad_s: tuple[float, ...]


def pickoff_error_rad(coefficients: tuple[float, ...], angle_rad: float) -> float:
    """Error of a pickoff synchro at a gimbal angle.

    Parameters
    ----------
    coefficients : tuple of float
        ``(c0, s1, c1, s2, c2)`` of the channel.
    angle_rad : float
        Gimbal angle, rad.

    Returns
    -------
    float
        The synchro's angle error, rad.

    Examples
    --------
    >>> pickoff_error_rad((1e-3, 0.0, 0.0, 0.0, 0.0), 0.7)
    0.001
    """
    c0, s1, c1, s2, c2 = coefficients
    return (
        c0
        + s1 * math.sin(angle_rad)
        + c1 * math.cos(angle_rad)
        + s2 * math.sin(2 * angle_rad)
        + c2 * math.cos(2 * angle_rad)
    )


def backlash_update(effective_turns: float, knob_turns: float, backlash_turns: float) -> float:
    """New wiper position of a potentiometer with backlash after the knob moved.

    The wiper lags the knob by up to half the backlash on either side; reversing the
    direction first takes up the play (a classic play operator).

    Parameters
    ----------
    effective_turns : float
        Wiper position before the move, turns.
    knob_turns : float
        Knob position after the move, turns.
    backlash_turns : float
        Total play, turns.

    Returns
    -------
    float
        Wiper position after the move, turns.

    Examples
    --------
    >>> backlash_update(0.0, 1.0, 0.1)
    0.95
    >>> backlash_update(0.95, 0.97, 0.1)  # reversal within the play: no change
    0.95
    """
    half = 0.5 * backlash_turns
    if knob_turns > effective_turns + half:
        return knob_turns - half
    if knob_turns < effective_turns - half:
        return knob_turns + half
    return effective_turns


PLATFORM_MODELS: dict[str, PlatformSpec] = {"LN-12": PlatformSpec(model="LN-12")}
"""Platform models a bench can mount (Litton LN-12, thesis Fig 17, with the Kearfott
instruments of Tables I–II)."""
