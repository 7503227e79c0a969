"""What a procedure step computes from its measurements (DESIGN §8): one function per analysis.

A step names its analysis (:attr:`app.procedures.spec.Step.analysis`); the run service calls
:func:`analyse` with the open attempt's values and a :class:`Context` (the run's platform, the
site, what earlier attempts and steps concluded) and stores what comes back with the step's
decision. Every number is computed by the same service functions the API's ``/analysis/…``
endpoints answer with (:mod:`app.services.installation`), so a page shows nothing the API
cannot return: ``GET /api/v1/runs/{id}`` carries each attempt's :class:`StepAnalysis` as JSON.

An analysis returns

- ``verdict``: pass, marginal or fail (None: nothing to judge); the step's declarations
  (:meth:`app.procedures.spec.Step.outcome`) turn it into continue, repeat or stop;
- ``figures``: the values the technician reads, each with its unit, limit, verdict and, for an
  angle, its sign and sense in words ("+0.53′ east of north");
- ``advice``: the next thing to do, in one or two sentences;
- ``suggestions``: bench actions with their parameters (e.g. the pot turn), which the step page
  offers as one-click buttons on the simulated bench and as instructions at a real one;
- ``results``: the full computation (the service's response model, dumped), kept for the report;
- ``logbook``: for a step that ``records`` to the logbook, the record's fields as the logbook's
  request bodies name them (``GyrocompassResultCreate``, ``RealignmentCreate``, a
  ``LevelingAdjustment``/``BarrelAdjustment``); the run service writes them with the decision.

Adding an analysis: write ``def name(values, ctx) -> StepAnalysis`` in a module of this package
and register it with ``@register("name")``; import the module below.

Examples
--------
>>> {'bias_reversal', 'table_leveling'} <= set(ANALYSES)
True
>>> a = analyse("bias_reversal", {"north_up_g": 1.00004, "north_down_g": -0.99996},
...             Context(step="null_north", platform_model="LN-12"))
>>> a.verdict, a.figures[0].label
('fail', 'Bias A_B = (up + down)/2')
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

from pydantic import ValidationError

from app.services.errors import Invalid

__all__ = [
    "ANALYSES",
    "Context",
    "Figure",
    "StepAnalysis",
    "Suggestion",
    "analyse",
    "register",
]

Verdict = Literal["pass", "marginal", "fail"]


@dataclass(frozen=True)
class Figure:
    """One number the technician reads, with what judges it.

    Parameters
    ----------
    label : str
        What it is ("Bias A_B = (up + down)/2").
    value : float or None
        Its value in ``unit`` (None: not computable from these readings).
    unit : str
        The unit as shown (″, ′, g, °/h, …).
    text : str
        The value as the technician reads it, with sign and sense ("+0.53′ east of north").
    low, high : float or None
        Its acceptance limits (None: open or none).
    verdict : {"pass", "marginal", "fail"} or None
        Its verdict against the limits (None: informative only).
    note : str
        One line more (the limit's source, the resolution, …).
    """

    label: str
    value: float | None
    unit: str
    text: str
    low: float | None = None
    high: float | None = None
    verdict: Verdict | None = None
    note: str = ""


@dataclass(frozen=True)
class Suggestion:
    """A bench action the analysis recommends, with its parameters.

    Parameters
    ----------
    action : str
        The bench action (``app.sim.ACTIONS``).
    params : mapping
        Its parameters, valid for the action.
    label : str
        What it does in words ("Turn the north bias pot +1.32 turns (clockwise)").
    """

    action: str
    params: Mapping[str, Any]
    label: str


@dataclass(frozen=True)
class StepAnalysis:
    """What an analysis concluded from an attempt's measurements (see the module's text)."""

    verdict: Verdict | None
    figures: tuple[Figure, ...] = ()
    advice: str = ""
    suggestions: tuple[Suggestion, ...] = ()
    results: Mapping[str, Any] = field(default_factory=dict)
    logbook: tuple[Mapping[str, Any], ...] = ()


@dataclass(frozen=True)
class Context:
    """What an analysis may know besides the attempt's values.

    Parameters
    ----------
    step : str
        The step's key.
    platform_model : str or None
        The run's platform model (None: the procedure names no platform).
    platform_serial : str or None
        The run's platform.
    table_model : str
        The bench's tilt-table model.
    latitude_deg : float
        The site's latitude.
    latitude_uncertainty_arcmin : float
        Its uncertainty.
    readout_device : str
        The site's azimuth readout device.
    previous : sequence of mapping
        The ``results`` of this step's earlier decided attempts in this run, oldest first
        (e.g. the sign of the last pot turn, or the platforms averaged so far).
    previous_values : sequence of mapping
        The measurement values (name → value) of those attempts, oldest first.
    earlier : mapping
        Earlier steps' last decided ``results``, by step key.
    data : mapping
        The open attempt's measurements' ``data`` (series samples, serials), by name.
    extra : mapping
        What the run service looked up for this procedure (e.g. the bench's running average,
        the platforms validated on the bench), by name.
    """

    step: str
    platform_model: str | None = None
    platform_serial: str | None = None
    table_model: str = "PI-2"
    latitude_deg: float = 40.0
    latitude_uncertainty_arcmin: float = 1.0
    readout_device: str = "synchro"
    previous: Sequence[Mapping[str, Any]] = ()
    previous_values: Sequence[Mapping[str, float]] = ()
    earlier: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    data: Mapping[str, Any] = field(default_factory=dict)
    extra: Mapping[str, Any] = field(default_factory=dict)


AnalysisFn = Callable[[Mapping[str, float], Context], StepAnalysis]
ANALYSES: dict[str, AnalysisFn] = {}
"""Every analysis by name (filled by :func:`register`)."""


def register(name: str) -> Callable[[AnalysisFn], AnalysisFn]:
    """Register an analysis under ``name`` (a decorator).

    Parameters
    ----------
    name : str
        The name steps give as ``analysis``.

    Returns
    -------
    callable
        The decorator.
    """

    def wrap(fn: AnalysisFn) -> AnalysisFn:
        if name in ANALYSES:
            raise ValueError(f"analysis {name!r} registered twice")
        ANALYSES[name] = fn
        return fn

    return wrap


def analyse(name: str, values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """Run the analysis ``name`` on an attempt's values.

    Parameters
    ----------
    name : str
        A registered analysis.
    values : mapping
        Measurement name → value of the open attempt.
    ctx : Context
        What else it may know.

    Returns
    -------
    StepAnalysis

    Raises
    ------
    Invalid
        The values cannot be analysed (the message says which and why).
    """
    try:
        fn = ANALYSES[name]
    except KeyError:
        raise KeyError(f"no analysis {name!r}; there are {', '.join(sorted(ANALYSES))}") from None
    try:
        return fn(values, ctx)
    except ValidationError as exc:  # a reading outside what the analysis accepts
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first.get("loc", ()))
        raise Invalid(f"{where}: {first.get('msg', 'not accepted')}", field=where) from None
    except ValueError as exc:
        raise Invalid(str(exc)) from None


from app.services.run_analyses import acceptance as _acceptance  # noqa: E402,F401
from app.services.run_analyses import alignment as _alignment  # noqa: E402,F401
from app.services.run_analyses import averaging as _averaging  # noqa: E402,F401
from app.services.run_analyses import installation as _installation  # noqa: E402,F401
from app.services.run_analyses import platform as _platform  # noqa: E402,F401
from app.services.run_analyses import realignment as _realignment  # noqa: E402,F401
from app.services.run_analyses import site as _site  # noqa: E402,F401
