"""The procedures as the API lists them: their summaries and every step's declaration."""

from __future__ import annotations

from app.procedures.catalog import PROCEDURES
from app.procedures.spec import Measurement, Procedure, Step
from app.schemas.runs import (
    LimitsPublic,
    MeasurementSpecPublic,
    ProcedureDetail,
    ProcedurePublic,
    StepRef,
    StepSpecPublic,
)
from app.services.errors import Invalid, NotFound


def _procedure(name: str) -> Procedure:
    try:
        return PROCEDURES[name]
    except KeyError:
        raise Invalid(
            f"procedure: no procedure {name!r}; there are {', '.join(PROCEDURES)}",
            field="procedure",
        ) from None


def _summary(p: Procedure) -> ProcedurePublic:
    return ProcedurePublic(
        name=p.name,
        title=p.title,
        summary=p.summary,
        thesis=p.thesis,
        needs_platform=p.needs_platform,
        needs_validated_platform=p.needs_validated_platform,
        steps=[StepRef(key=s.key, title=s.title) for s in p.steps],
    )


def list_procedures() -> list[ProcedurePublic]:
    """Every procedure (API.md: ``GET /api/v1/procedures``), in the order a site uses them."""
    return [_summary(p) for p in PROCEDURES.values()]


def _measurement_spec(m: Measurement) -> MeasurementSpecPublic:
    lim = m.limits
    return MeasurementSpecPublic(
        name=m.name,
        label=m.label,
        unit=m.unit,
        kind=m.kind,
        entry_low=m.entry_low,
        entry_high=m.entry_high,
        limits=None
        if lim is None
        else LimitsPublic(
            low=lim.low,
            high=lim.high,
            marginal_low=lim.marginal_low,
            marginal_high=lim.marginal_high,
            source=lim.source,
        ),
        bench_action=None if m.reading is None else m.reading.action,
        bench_params=None if m.reading is None else dict(m.reading.params),
        help=m.help,
    )


def step_spec(s: Step) -> StepSpecPublic:
    """A step's declaration as the API shows it."""
    return StepSpecPublic(
        key=s.key,
        title=s.title,
        what=s.what,
        why=s.why,
        thesis=s.thesis,
        actions=list(s.actions),
        measurements=[_measurement_spec(m) for m in s.measurements],
        analysis=s.analysis,
        repeat_until_pass=s.repeat_until_pass,
        max_attempts=s.max_attempts,
        role=s.role,
        records=s.records,
        per_platform=s.per_platform,
    )


def procedure_detail(name: str) -> ProcedureDetail:
    """One procedure with every step's declaration (``GET /api/v1/procedures/{name}``).

    Raises
    ------
    NotFound
        No such procedure.
    """
    p = PROCEDURES.get(name)
    if p is None:
        raise NotFound(f"no procedure {name!r}; there are {', '.join(PROCEDURES)}")
    return ProcedureDetail(**_summary(p).model_dump(), step_details=[step_spec(s) for s in p.steps])
