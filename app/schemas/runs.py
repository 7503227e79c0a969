"""Request and response schemas of the procedures and their runs (API.md "Procedures").

A run's response carries every number its step page shows: each step's attempts with their
measurements (value, unit, limits, verdict, source), each decided attempt's analysis (figures,
advice, suggested bench actions), and the open attempt's live analysis once its measurements are
all in (``live``).
"""

from __future__ import annotations

from datetime import datetime
from typing import Any, ClassVar, Literal

from pydantic import Field

from app.schemas.base import MAX_ID, ApiModel, NonBlankLine, NonBlankText, RequestModel

__all__ = [
    "ActionCreate",
    "AnalysisPublic",
    "AttemptPublic",
    "DecisionCreate",
    "FigurePublic",
    "MeasurementCreate",
    "MeasurementPublic",
    "MeasurementSpecPublic",
    "ProcedureDetail",
    "ProcedurePublic",
    "RunAbort",
    "RunCorrectionCreate",
    "RunCreate",
    "RunGradePublic",
    "RunPublic",
    "RunsPublic",
    "SignoffCreate",
    "SignoffPublic",
    "StepPublic",
    "StepSpecPublic",
    "SuggestionPublic",
]

Verdict = Literal["pass", "marginal", "fail"]
RunStatus = Literal["in_progress", "completed", "signed", "aborted"]
ExpectedSequence = Field(
    default=None,
    ge=0,
    le=MAX_ID,
    description="the run's record count the client last saw: a write on a run that has moved "
    "on since is refused (409), so a second technician cannot overwrite the first",
)


# --- the procedures ---------------------------------------------------------------------------


class StepRef(ApiModel):
    key: str
    title: str


class ProcedurePublic(ApiModel):
    name: str
    title: str
    summary: str
    thesis: str
    needs_platform: bool
    needs_validated_platform: bool
    steps: list[StepRef]


class LimitsPublic(ApiModel):
    low: float | None
    high: float | None
    marginal_low: float | None
    marginal_high: float | None
    source: str


class MeasurementSpecPublic(ApiModel):
    name: str
    label: str
    unit: str
    kind: Literal["value", "series"]
    entry_low: float
    entry_high: float
    limits: LimitsPublic | None
    bench_action: str | None
    bench_params: dict[str, Any] | None
    help: str


class StepSpecPublic(ApiModel):
    key: str
    title: str
    what: str
    why: str
    thesis: str
    actions: list[str]
    measurements: list[MeasurementSpecPublic]
    analysis: str | None
    repeat_until_pass: bool
    max_attempts: int
    role: Literal["technician", "supervisor"]
    records: str | None
    per_platform: bool


class ProcedureDetail(ProcedurePublic):
    step_details: list[StepSpecPublic]


# --- runs -------------------------------------------------------------------------------------


class RunCreate(RequestModel):
    RULES: ClassVar[dict[str, str]] = {
        "procedure": "one of the names GET /api/v1/procedures lists",
        "platform_serial": "a unit on the bench's shelf, where the procedure needs one",
    }

    procedure: NonBlankLine = Field(min_length=1, max_length=64, description="a procedure's name")
    bench_id: int = Field(ge=1, le=MAX_ID, description="the bench (test station) it runs on")
    platform_serial: NonBlankLine | None = Field(
        default=None,
        min_length=1,
        max_length=64,
        description="the platform it works on, where the procedure needs one",
    )


class RunCorrectionCreate(RequestModel):
    reason: NonBlankText = Field(min_length=1, max_length=2000, description="why it is corrected")


class MeasurementCreate(RequestModel):
    step: NonBlankLine = Field(min_length=1, max_length=64, description="the current step's key")
    name: NonBlankLine = Field(min_length=1, max_length=64, description="the measurement's name")
    source: Literal["simulated", "entered"] = Field(
        description="simulated: take the reading on the bench now; entered: the value typed "
        "from a real instrument (give value, or series for a strip chart)"
    )
    value: float | None = Field(
        default=None,
        ge=-1e9,
        le=1e9,
        description="the typed value (entered only), within the measurement's entry range",
    )
    series: str | None = Field(
        default=None,
        max_length=200_000,
        description='a typed strip chart (entered, kind "series"): one "time_s, value" pair a line',
    )
    platform_serial: NonBlankLine | None = Field(
        default=None,
        min_length=1,
        max_length=64,
        description="for a per-platform step's entered value: the platform it was measured with",
    )
    expected_sequence: int | None = ExpectedSequence


class DecisionCreate(RequestModel):
    step: NonBlankLine = Field(min_length=1, max_length=64, description="the current step's key")
    expected_sequence: int | None = ExpectedSequence


class ActionCreate(RequestModel):
    action: NonBlankLine = Field(min_length=1, max_length=64, description="a bench action")
    params: dict[str, Any] = Field(default_factory=dict, description="its parameters")
    expected_sequence: int | None = ExpectedSequence


class RunAbort(RequestModel):
    reason: NonBlankText = Field(min_length=1, max_length=2000, description="why it is aborted")
    expected_sequence: int | None = ExpectedSequence


class SignoffCreate(RequestModel):
    meaning: Literal["performed", "reviewed"] = Field(
        description="performed (the technician who did it) or reviewed (a supervisor)"
    )
    password: str = Field(
        min_length=1, max_length=1024, description="the signer's password, entered again"
    )


class FigurePublic(ApiModel):
    label: str
    value: float | None
    unit: str
    text: str
    low: float | None
    high: float | None
    verdict: Verdict | None
    note: str


class SuggestionPublic(ApiModel):
    action: str
    params: dict[str, Any]
    label: str


class AnalysisPublic(ApiModel):
    verdict: Verdict | None
    figures: list[FigurePublic]
    advice: str
    suggestions: list[SuggestionPublic]
    results: dict[str, Any]


class MeasurementPublic(ApiModel):
    name: str
    label: str
    kind: Literal["value", "series"] = Field(
        description='"series": a strip chart, whose value is its number of samples'
    )
    value: float
    unit: str
    low: float | None
    high: float | None
    verdict: Verdict | None
    source: Literal["simulated", "entered"]
    bench_sequence: int | None
    platform_serial: str | None
    sequence: int
    recorded_at: datetime
    recorded_by: str


class AttemptPublic(ApiModel):
    number: int
    measurements: list[MeasurementPublic]
    verdict: Verdict | None
    outcome: Literal["continue", "repeat", "stop"] | None
    analysis: AnalysisPublic | None
    decided_at: datetime | None
    decided_by: str | None


class StepPublic(ApiModel):
    key: str
    title: str
    status: Literal["pending", "in_progress", "done", "stopped"]
    verdict: Verdict | None
    measurements: list[MeasurementPublic]
    attempts: list[AttemptPublic]


class SignoffPublic(ApiModel):
    id: int
    run_id: int
    meaning: Literal["performed", "reviewed"]
    signer: str
    signer_name: str
    signer_role: str
    content_sha256: str
    records: int
    signed_at: datetime


class LogbookLinkPublic(ApiModel):
    kind: str
    record_id: int
    sequence: int


class RunPublic(ApiModel):
    id: int
    procedure: str
    title: str
    bench_id: int
    platform_serial: str | None
    platform_model: str | None
    status: RunStatus
    current_step: str | None
    current_attempt: int | None
    verdict: Literal["pass", "fail"] | None
    sequence: int
    steps: list[StepPublic]
    live: AnalysisPublic | None = Field(
        description="the current attempt's analysis with the values taken so far (null until "
        "every measurement of the step is in)"
    )
    suggestions: list[SuggestionPublic] = Field(
        default_factory=list,
        description="what the last decision asks to be done before the current attempt's "
        "readings (a failed attempt's adjustment, or the turn the step just finished computed): "
        "bench actions with their parameters, each allowed at POST …/actions",
    )
    next: str = Field(description="the next thing to do, in words")
    abort_reason: str | None
    signoffs: list[SignoffPublic]
    content_sha256: str
    logbook: list[LogbookLinkPublic]
    corrects_id: int | None
    corrected_by: int | None
    reason: str
    started_at: datetime
    started_by: str


class RunSummaryPublic(ApiModel):
    id: int
    procedure: str
    title: str
    bench_id: int
    platform_serial: str | None
    status: RunStatus
    verdict: Literal["pass", "fail"] | None
    current_step: str | None
    sequence: int
    started_at: datetime
    started_by: str
    updated_at: datetime


class RunsPublic(ApiModel):
    data: list[RunSummaryPublic]
    next_cursor: str | None


class GradeItemPublic(ApiModel):
    item: str
    measured: str
    truth: str
    error: str
    verdict_shown: str | None
    verdict_true: str | None
    agrees: bool | None


class RunGradePublic(ApiModel):
    run_id: int
    grade: Literal["A", "B", "C", "F", "incomplete"]
    score: float | None
    summary: str
    items: list[GradeItemPublic]
