"""A procedure run's state, rebuilt from its records (like a bench from its events, DESIGN §8).

A run is stored as an ordered list of records: a measurement taken in a step's attempt (with
its source: the simulated bench's reading or a value typed from a real instrument), the
decision that closes an attempt (the verdict its measurements and analysis gave, and how the
step goes on), or the run's abortion. :func:`replay` rebuilds the state from them and
:meth:`RunState.check` says whether a new record may follow — the service stores a record only
after that check, so a stored run always replays.

How a run moves: a step's attempt collects its declared measurements (a measurement taken
again in the same attempt replaces the earlier one: the newest reading counts, both are kept
in the records); the decision judges the attempt and says CONTINUE (next step; the run
completes after the last), REPEAT (a new attempt of the same step, "iterate until within
spec") or STOP (the run ends failed). The outcome is not chosen freely: it is the step's
(:meth:`app.procedures.spec.Step.outcome`) for the verdict.

Examples
--------
>>> from app.procedures.spec import Limits, Measurement, Procedure, Step
>>> m = Measurement("x", "X", "", -10.0, 10.0, limits=Limits.symmetric(1.0))
>>> p = Procedure("p", "P", "s", "VI", (Step("a", "A", "do", "why", "VI", measurements=(m,),
...     repeat_until_pass=True),))
>>> state = replay(p, [MeasurementTaken("a", 1, "x", 3.0, "entered"),
...                    StepDecided("a", 1, "fail", "repeat"),
...                    MeasurementTaken("a", 2, "x", 0.2, "entered"),
...                    StepDecided("a", 2, "pass", "continue")])
>>> state.status, state.verdict, state.steps[0].attempts[-1].number
('completed', 'pass', 2)
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal

from app.procedures.spec import Outcome, Procedure, Step, Verdict, worst

__all__ = [
    "Attempt",
    "MeasurementTaken",
    "RunAborted",
    "RunError",
    "RunRecord",
    "RunState",
    "Source",
    "StepDecided",
    "StepProgress",
    "measurement_verdicts",
    "replay",
]

Source = Literal["simulated", "entered"]
RunStatus = Literal["in_progress", "completed", "aborted"]


class RunError(ValueError):
    """A record that cannot follow the run's records (the message says why and what can)."""


@dataclass(frozen=True)
class MeasurementTaken:
    """A measurement of a step's attempt.

    Parameters
    ----------
    step : str
        The step's key.
    attempt : int
        The attempt (1-based).
    name : str
        The declared measurement's name.
    value : float
        Its value, in the declared unit.
    source : {"simulated", "entered"}
        The simulated bench's reading, or typed from a real instrument.
    bench_sequence : int or None
        For a simulated reading, the bench event it came from.
    data : mapping or None
        What goes with the value: a series' samples, or the context of the reading (e.g. the
        serial of the platform it was taken with).
    """

    step: str
    attempt: int
    name: str
    value: float
    source: Source
    bench_sequence: int | None = None
    data: Mapping[str, Any] | None = None


@dataclass(frozen=True)
class StepDecided:
    """The decision that closes a step's attempt.

    Parameters
    ----------
    step : str
        The step's key.
    attempt : int
        The attempt closed.
    verdict : {"pass", "marginal", "fail"} or None
        What the attempt's measurements and analysis gave (None: nothing to judge).
    outcome : {"continue", "repeat", "stop"}
        How the step goes on (must be the step's outcome for the verdict).
    results : mapping
        What the analysis computed (values and their verdicts), kept with the decision so a
        report shows what was decided on.
    """

    step: str
    attempt: int
    verdict: Verdict | None
    outcome: Outcome
    results: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))


@dataclass(frozen=True)
class RunAborted:
    """The run abandoned (with a reason)."""

    reason: str


RunRecord = MeasurementTaken | StepDecided | RunAborted


@dataclass
class Attempt:
    """One attempt of a step: its measurements (newest per name) and its decision."""

    number: int
    values: dict[str, MeasurementTaken] = field(default_factory=dict)
    decision: StepDecided | None = None


@dataclass
class StepProgress:
    """A step's attempts so far."""

    step: Step
    attempts: list[Attempt] = field(default_factory=list)

    @property
    def verdict(self) -> Verdict | None:
        """The last decided attempt's verdict (None before any decision)."""
        decided = [a.decision for a in self.attempts if a.decision is not None]
        return decided[-1].verdict if decided else None

    @property
    def status(self) -> Literal["pending", "in_progress", "done", "stopped"]:
        """Where the step stands."""
        if not self.attempts:
            return "pending"
        last = self.attempts[-1].decision
        if last is None or last.outcome == "repeat":
            return "in_progress"
        return "done" if last.outcome == "continue" else "stopped"


def measurement_verdicts(step: Step, attempt: Attempt) -> dict[str, Verdict]:
    """The verdicts of the attempt's measurements that declare limits.

    Parameters
    ----------
    step : Step
        The step (its declarations).
    attempt : Attempt
        The attempt's values.

    Returns
    -------
    dict
        Measurement name → verdict, for those with limits and a value.

    Examples
    --------
    >>> from app.procedures.spec import Limits, Measurement
    >>> s = Step("a", "A", "do", "why", "VI", measurements=(
    ...     Measurement("x", "X", "", -9.0, 9.0, limits=Limits.symmetric(1.0)),))
    >>> measurement_verdicts(s, Attempt(1, {"x": MeasurementTaken("a", 1, "x", 2.0, "entered")}))
    {'x': 'fail'}
    """
    out: dict[str, Verdict] = {}
    for m in step.measurements:
        taken = attempt.values.get(m.name)
        if m.limits is not None and taken is not None:
            out[m.name] = m.limits.verdict(taken.value)
    return out


@dataclass
class RunState:
    """A run rebuilt from its records.

    Attributes
    ----------
    procedure : Procedure
        What is run.
    steps : list of StepProgress
        Each step's attempts, in the procedure's order.
    status : {"in_progress", "completed", "aborted"}
        Where the run stands (a stopped step ends it ``completed`` with verdict ``fail``).
    records : int
        How many records it was rebuilt from.
    abort_reason : str or None
        Why it was aborted.
    """

    procedure: Procedure
    steps: list[StepProgress]
    status: RunStatus = "in_progress"
    records: int = 0
    abort_reason: str | None = None

    @property
    def current(self) -> StepProgress | None:
        """The step to work on now (None when the run has ended)."""
        if self.status != "in_progress":
            return None
        for progress in self.steps:
            if progress.status in ("pending", "in_progress"):
                return progress
        return None

    @property
    def current_attempt(self) -> int | None:
        """The attempt number the current step is on (None when the run has ended)."""
        progress = self.current
        if progress is None:
            return None
        last = progress.attempts[-1] if progress.attempts else None
        if last is None:
            return 1
        return last.number if last.decision is None else last.number + 1

    @property
    def verdict(self) -> Literal["pass", "fail"] | None:
        """``pass`` when every step ended passed or marginal, ``fail`` when one stopped the run,
        None while in progress or aborted (a marginal step is within spec: it passes, and the
        step shows it)."""
        if self.status != "completed":
            return None
        if any(p.status == "stopped" for p in self.steps):
            return "fail"
        return "pass"

    def check(self, record: RunRecord) -> None:
        """Raise :class:`RunError` unless ``record`` may follow the run's records.

        Parameters
        ----------
        record : MeasurementTaken or StepDecided or RunAborted
            The record to add.

        Raises
        ------
        RunError
            The run has ended; the record is for another step or attempt than the current
            one; the measurement is not declared; the outcome is not the step's for the
            verdict; or the abort has no reason.
        """
        if self.status != "in_progress":
            raise RunError(f"the run is {self.status.replace('_', ' ')}: nothing more is recorded")
        if isinstance(record, RunAborted):
            if not record.reason.strip():
                raise RunError("reason: say why the run is aborted")
            return
        progress = self.current
        assert progress is not None  # in progress always has a current step
        step = progress.step
        if record.step != step.key:
            raise RunError(f"step: the run is on step {step.key!r}, not {record.step!r}")
        if record.attempt != self.current_attempt:
            raise RunError(
                f"attempt: step {step.key!r} is on attempt {self.current_attempt}, "
                f"not {record.attempt}"
            )
        if isinstance(record, MeasurementTaken):
            try:
                step.measurement(record.name)
            except KeyError as exc:
                raise RunError(str(exc.args[0])) from None
            return
        expected = step.outcome(record.verdict, record.attempt)
        if record.outcome != expected:
            raise RunError(
                f"outcome: a {record.verdict or 'unjudged'} attempt {record.attempt} of step "
                f"{step.key!r} goes on with {expected!r}, not {record.outcome!r}"
            )
        missing = [m.name for m in step.measurements if m.name not in self._open_values()]
        if missing:
            raise RunError(
                f"step {step.key!r} still needs {', '.join(missing)} before it can be decided"
            )

    def _open_values(self) -> dict[str, MeasurementTaken]:
        progress = self.current
        if progress is None or not progress.attempts or progress.attempts[-1].decision:
            return {}
        return progress.attempts[-1].values

    def apply(self, record: RunRecord) -> None:
        """Add ``record`` (after :meth:`check`).

        Parameters
        ----------
        record : MeasurementTaken or StepDecided or RunAborted
            The record.

        Raises
        ------
        RunError
            As :meth:`check`.
        """
        self.check(record)
        self.records += 1
        if isinstance(record, RunAborted):
            self.status = "aborted"
            self.abort_reason = record.reason
            return
        progress = self.current
        assert progress is not None
        if not progress.attempts or progress.attempts[-1].decision is not None:
            progress.attempts.append(Attempt(number=record.attempt))
        attempt = progress.attempts[-1]
        if isinstance(record, MeasurementTaken):
            attempt.values[record.name] = record
            return
        attempt.decision = record
        if record.outcome == "stop" or self.current is None:
            self.status = "completed"

    def attempt_verdict(self, analysis_verdict: Verdict | None = None) -> Verdict | None:
        """The open attempt's verdict: the worst of its measurements' and ``analysis_verdict``.

        Parameters
        ----------
        analysis_verdict : {"pass", "marginal", "fail"} or None
            What the step's analysis concluded (None: no analysis).

        Returns
        -------
        {"pass", "marginal", "fail"} or None
        """
        progress = self.current
        if progress is None or not progress.attempts or progress.attempts[-1].decision:
            return analysis_verdict
        own = measurement_verdicts(progress.step, progress.attempts[-1]).values()
        return worst([*own, analysis_verdict])


def replay(procedure: Procedure, records: Iterable[RunRecord]) -> RunState:
    """Rebuild a run's state from its records, in order.

    Parameters
    ----------
    procedure : Procedure
        The run's procedure.
    records : iterable of MeasurementTaken, StepDecided or RunAborted
        Its records, oldest first.

    Returns
    -------
    RunState

    Raises
    ------
    RunError
        When a record could not have been stored after the ones before it.

    Examples
    --------
    >>> from app.procedures.spec import Procedure, Step
    >>> p = Procedure("p", "P", "s", "VI", (Step("a", "A", "do", "why", "VI"),))
    >>> replay(p, []).current.step.key
    'a'
    """
    state = RunState(procedure=procedure, steps=[StepProgress(s) for s in procedure.steps])
    for record in records:
        state.apply(record)
    return state
