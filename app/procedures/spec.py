"""What a procedure is, as data (DESIGN §8): steps, the measurements they declare, their verdicts.

A procedure is an ordered list of :class:`Step`. A step says what to do and why (with the
thesis reference), offers bench actions, declares the measurements it takes — each once, with
its name, unit, limits and a *marginal* band inside them (OpenHTF's
``Measurement('x').in_range(5, 17, marginal_minimum=9, marginal_maximum=11)``) — names the
analysis that computes from them (an ``app.stats`` function, through :mod:`app.procedures.analyses`),
and how it goes on: CONTINUE, REPEAT ("until within spec") or STOP. Verdicts follow from the
declarations, never from step code (:meth:`Limits.verdict`, :func:`worst`).

A measurement has a source: the simulated bench (an action's reading, :class:`BenchReading`)
or the technician typing what a real instrument shows (within :attr:`Measurement.entry_low`
… :attr:`Measurement.entry_high`, the instrument's range). The same step serves both.

Examples
--------
>>> lim = Limits(low=-1e-5, high=1e-5, marginal_low=-0.8e-5, marginal_high=0.8e-5)
>>> lim.verdict(0.2e-5), lim.verdict(0.9e-5), lim.verdict(1.2e-5)
('pass', 'marginal', 'fail')
>>> worst(["pass", "marginal"]), worst([])
('marginal', None)
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal

__all__ = [
    "OUTCOMES",
    "VERDICTS",
    "BenchReading",
    "Limits",
    "Measurement",
    "Outcome",
    "Procedure",
    "Step",
    "Verdict",
    "worst",
]

Verdict = Literal["pass", "marginal", "fail"]
VERDICTS: tuple[Verdict, ...] = ("pass", "marginal", "fail")
"""From best to worst."""

Outcome = Literal["continue", "repeat", "stop"]
OUTCOMES: tuple[Outcome, ...] = ("continue", "repeat", "stop")


def worst(verdicts: Iterable[Verdict | None]) -> Verdict | None:
    """The worst of some verdicts (None when there are none to judge).

    Parameters
    ----------
    verdicts : iterable of {"pass", "marginal", "fail", None}
        Verdicts; None (nothing judged) is skipped.

    Returns
    -------
    {"pass", "marginal", "fail"} or None

    Examples
    --------
    >>> worst(["pass", None, "fail", "marginal"])
    'fail'
    """
    seen = [VERDICTS.index(v) for v in verdicts if v is not None]
    return VERDICTS[max(seen)] if seen else None


@dataclass(frozen=True)
class Limits:
    """A value's acceptance: within ``[low, high]`` (either may be open), and a marginal band.

    ``marginal_low``/``marginal_high`` lie inside the limits: a value within the limits but
    outside the band is *marginal* (within spec, close to its edge; our guardband, DESIGN §4).

    Parameters
    ----------
    low : float or None
        Lowest accepted value (None: no lower limit).
    high : float or None
        Highest accepted value (None: no upper limit).
    marginal_low : float or None
        Below this (and at least ``low``) the verdict is marginal.
    marginal_high : float or None
        Above this (and at most ``high``) the verdict is marginal.
    source : str
        Where the limits come from (thesis table or section).

    Raises
    ------
    ValueError
        Limits out of order, or a marginal bound outside the limits.
    """

    low: float | None = None
    high: float | None = None
    marginal_low: float | None = None
    marginal_high: float | None = None
    source: str = ""

    def __post_init__(self) -> None:
        lo = -math.inf if self.low is None else self.low
        hi = math.inf if self.high is None else self.high
        if not lo <= hi:
            raise ValueError(f"limits out of order: low {self.low} > high {self.high}")
        for name in ("marginal_low", "marginal_high"):
            value = getattr(self, name)
            if value is not None and not lo <= value <= hi:
                raise ValueError(
                    f"{name} {value} lies outside the limits [{self.low}, {self.high}]"
                )

    @classmethod
    def symmetric(cls, limit: float, *, marginal: float | None = None, source: str = "") -> Limits:
        """``±limit``, with an optional ``±marginal`` band inside it.

        Parameters
        ----------
        limit : float
            The ± limit (> 0).
        marginal : float, optional
            The ± band inside it beyond which a value is marginal.
        source : str
            Where the limit comes from.

        Returns
        -------
        Limits

        Examples
        --------
        >>> Limits.symmetric(17.0).verdict(-17.5)
        'fail'
        """
        if not limit > 0:
            raise ValueError("limit must be positive")
        return cls(
            low=-limit,
            high=limit,
            marginal_low=None if marginal is None else -marginal,
            marginal_high=marginal,
            source=source,
        )

    def verdict(self, value: float) -> Verdict:
        """Pass, marginal or fail for ``value`` (a non-finite value fails).

        Parameters
        ----------
        value : float
            The value judged.

        Returns
        -------
        {"pass", "marginal", "fail"}

        Examples
        --------
        >>> Limits(low=0.0).verdict(-0.1)
        'fail'
        """
        if not math.isfinite(value):
            return "fail"
        if (self.low is not None and value < self.low) or (
            self.high is not None and value > self.high
        ):
            return "fail"
        if (self.marginal_low is not None and value < self.marginal_low) or (
            self.marginal_high is not None and value > self.marginal_high
        ):
            return "marginal"
        return "pass"


@dataclass(frozen=True)
class BenchReading:
    """Where the simulated bench gives a measurement: one reading of one action.

    Parameters
    ----------
    action : str
        The bench action (``app.sim.ACTIONS``).
    key : str
        The reading's key in the action's readings.
    params : mapping
        The action's parameters that identify this reading (e.g. ``{"axis": "north",
        "orientation": "up"}``); the step's control sends them.
    """

    action: str
    key: str
    params: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))


@dataclass(frozen=True)
class Measurement:
    """One measurement a step takes, declared once.

    Parameters
    ----------
    name : str
        Identifier (``snake_case`` with its unit, as the API's fields).
    label : str
        What the technician reads ("North accelerometer, axis up").
    unit : str
        Unit as shown.
    entry_low : float
        Lowest value a technician may type (the instrument's range); outside it is refused.
    entry_high : float
        Highest value a technician may type.
    limits : Limits or None
        Its acceptance, when the raw value itself is judged (None: the analysis judges).
    reading : BenchReading or None
        Where the simulated bench gives it (None: typed in only).
    help : str
        How to read it on a real instrument.
    kind : {"value", "series"}
        One number, or a record of samples (a strip chart: ``{"time_s": [...], <key>: [...]}``;
        each sample within the entry range). A series' recorded value is its number of
        samples and the samples travel with it (:attr:`app.procedures.run.MeasurementTaken.data`);
        the step's analysis fits them (instruments give readings, not conclusions).
    """

    name: str
    label: str
    unit: str
    entry_low: float
    entry_high: float
    limits: Limits | None = None
    reading: BenchReading | None = None
    help: str = ""
    kind: Literal["value", "series"] = "value"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.entry_low) and math.isfinite(self.entry_high)):
            raise ValueError(f"{self.name}: the entry range must be finite")
        if not self.entry_low < self.entry_high:
            raise ValueError(f"{self.name}: entry_low must be below entry_high")

    def check_entry(self, value: float) -> float:
        """``value`` if a technician may type it for this measurement.

        Parameters
        ----------
        value : float
            The typed value.

        Returns
        -------
        float

        Raises
        ------
        ValueError
            Naming the measurement and its allowed range.

        Examples
        --------
        >>> m = Measurement("tilt_arcsec", "Tilt", "″", -600.0, 600.0)
        >>> m.check_entry(12.5)
        12.5
        """
        if not (math.isfinite(value) and self.entry_low <= value <= self.entry_high):
            raise ValueError(
                f"{self.name}: must be a number from {self.entry_low:g} to "
                f"{self.entry_high:g} {self.unit}".rstrip()
            )
        return float(value)


@dataclass(frozen=True)
class Step:
    """One step of a procedure.

    Parameters
    ----------
    key : str
        Identifier within the procedure (the API's ``steps[].key``).
    title : str
        Short title for the progress rail.
    what : str
        What to do, in the technician's words.
    why : str
        Why, with the thesis's reasoning.
    thesis : str
        The thesis reference (section, equations, figures).
    actions : tuple of str
        The bench actions this step offers (its controls).
    measurements : tuple of Measurement
        What it records.
    analysis : str or None
        The analysis (:data:`app.procedures.analyses.ANALYSES`) computed from the measurements.
    repeat_until_pass : bool
        A failed verdict repeats the step ("iterate until within spec") rather than stopping.
    max_attempts : int
        Attempts before a repeated failure stops the run.
    role : {"technician", "supervisor"}
        Who may decide the step (a realignment of the table is a supervisor's, DESIGN §9).
    records : {"gyrocompass_result", "realignment", "adjustment"} or None
        What the step's decision writes to the logbook, in the same transaction (the analysis
        gives the record's fields: :attr:`app.services.run_analyses.StepAnalysis.logbook`).
    per_platform : bool
        Each attempt is one platform's (e.g. averaging several platforms' difference angles):
        the run service stores the platform's serial in each measurement's ``data`` — the one
        mounted on the bench for a simulated reading, the one the technician names for an
        entered value.
    """

    key: str
    title: str
    what: str
    why: str
    thesis: str
    actions: tuple[str, ...] = ()
    measurements: tuple[Measurement, ...] = ()
    analysis: str | None = None
    repeat_until_pass: bool = False
    max_attempts: int = 10
    role: Literal["technician", "supervisor"] = "technician"
    records: Literal["gyrocompass_result", "realignment", "adjustment"] | None = None
    per_platform: bool = False

    def __post_init__(self) -> None:
        names = [m.name for m in self.measurements]
        if len(set(names)) != len(names):
            raise ValueError(f"step {self.key}: a measurement is declared twice")
        if self.max_attempts < 1:
            raise ValueError(f"step {self.key}: max_attempts must be at least 1")

    def measurement(self, name: str) -> Measurement:
        """The declared measurement ``name``.

        Parameters
        ----------
        name : str
            Its name.

        Returns
        -------
        Measurement

        Raises
        ------
        KeyError
            When the step declares no such measurement (the message lists those it does).

        Examples
        --------
        >>> s = Step("k", "T", "do", "why", "VI", measurements=(
        ...     Measurement("a_g", "A", "g", -2.0, 2.0),))
        >>> s.measurement("a_g").unit
        'g'
        """
        for m in self.measurements:
            if m.name == name:
                return m
        raise KeyError(
            f"step {self.key} takes no measurement {name!r}; it takes "
            + (", ".join(m.name for m in self.measurements) or "none")
        )

    def outcome(self, verdict: Verdict | None, attempt: int) -> Outcome:
        """How the step goes on after an attempt with ``verdict`` (1-based ``attempt``).

        Parameters
        ----------
        verdict : {"pass", "marginal", "fail"} or None
            The attempt's verdict (None: nothing judged, e.g. an instruction-only step).
        attempt : int
            Which attempt it was.

        Returns
        -------
        {"continue", "repeat", "stop"}

        Examples
        --------
        >>> s = Step("k", "T", "do", "why", "VI", repeat_until_pass=True, max_attempts=3)
        >>> s.outcome("fail", 1), s.outcome("fail", 3), s.outcome("marginal", 1)
        ('repeat', 'stop', 'continue')
        """
        if verdict != "fail":
            return "continue"
        if self.repeat_until_pass and attempt < self.max_attempts:
            return "repeat"
        return "stop"


@dataclass(frozen=True)
class Procedure:
    """An ordered list of steps (the API's ``{"name", "title", "steps": [{"key", "title"}]}``).

    Parameters
    ----------
    name : str
        Identifier (``../shared/API.md``'s names).
    title : str
        Title.
    summary : str
        What it achieves, one paragraph.
    thesis : str
        The thesis chapter it follows.
    steps : tuple of Step
        In order.
    needs_platform : bool
        Whether a run names the platform (by serial) it works on.
    needs_validated_platform : bool
        The run's platform must have passed ``platform_validation`` on the bench first (VI.B:
        only a validated platform may align the table); the run service refuses to start
        otherwise.

    Raises
    ------
    ValueError
        No steps, or two steps with one key.
    """

    name: str
    title: str
    summary: str
    thesis: str
    steps: tuple[Step, ...]
    needs_platform: bool = False
    needs_validated_platform: bool = False

    def __post_init__(self) -> None:
        if not self.steps:
            raise ValueError(f"procedure {self.name} has no steps")
        keys = [s.key for s in self.steps]
        if len(set(keys)) != len(keys):
            raise ValueError(f"procedure {self.name}: two steps share a key")

    def step(self, key: str) -> Step:
        """The step ``key``.

        Parameters
        ----------
        key : str
            Its key.

        Returns
        -------
        Step

        Raises
        ------
        KeyError
            No such step (the message lists the procedure's).

        Examples
        --------
        >>> p = Procedure("p", "P", "s", "VI", (Step("a", "A", "do", "why", "VI"),))
        >>> p.step("a").title
        'A'
        """
        for s in self.steps:
            if s.key == key:
                return s
        raise KeyError(
            f"procedure {self.name} has no step {key!r}; its steps are "
            + ", ".join(s.key for s in self.steps)
        )

    def index(self, key: str) -> int:
        """The 0-based position of step ``key``.

        Parameters
        ----------
        key : str
            Its key.

        Returns
        -------
        int

        Examples
        --------
        >>> p = Procedure("p", "P", "s", "VI", (Step("a", "A", "do", "why", "VI"),))
        >>> p.index("a")
        0
        """
        return self.steps.index(self.step(key))
