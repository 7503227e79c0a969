"""Procedure runs (DESIGN §8): start a run, take and enter measurements, decide steps, work the
bench from a step, abort, sign off, grade — the use cases the API and the step pages share.

A run is stored as its records (:mod:`app.db.runs`) and rebuilt by
:func:`app.procedures.run.replay` on every read: it resumes exactly where it was after a
restart. A write reads the run, checks the new record against the rebuilt state
(:meth:`~app.procedures.run.RunState.check`), computes what it needs (a bench reading, the
step's analysis) with no transaction open, then inserts the record in one short write
transaction at sequence *n + 1*. Two technicians on one run race on that sequence's unique
constraint: the second gets :class:`~app.services.errors.Stale` (409), and with
``expected_sequence`` a write on a run that has moved on since the client read it is refused
before anything is done.

A step's decision runs its analysis (:mod:`app.services.run_analyses`) on the open attempt's
values, takes the worst of its verdict and the measurements' own limits, and goes on as the step
says (continue, repeat, stop). A step that ``records`` to the logbook writes the analysis's
logbook entries in the same transaction as the decision, through the logbook's storage, with
the same checks as the logbook's own services.

Sign-offs bind the signer (password entered again), the meaning (``performed``, then
``reviewed`` by a supervisor), the time and the SHA-256 of the run's canonical content; a signed
run takes no more records (its state is final), and a correction is a new run that names it.

The rooms: ``catalog`` (the procedures as listed), ``_state`` (a run loaded, its analysis
context, the one write every record goes through), ``views`` (a run and the listings),
``measuring`` (readings taken or typed), ``writes`` (start, correct, decide, a bench action,
abort, sign). Every use case is importable from here (``from app.services import runs as svc``).
"""

from __future__ import annotations

from app.services.runs._state import (
    validated_serials,
)
from app.services.runs.catalog import (
    list_procedures,
    procedure_detail,
    step_spec,
)
from app.services.runs.measuring import (
    take_bench_readings,
    take_measurement,
)
from app.services.runs.views import (
    RunStamp,
    get_run,
    list_runs,
    run_content_sha256,
    run_stamp_async,
    runs_writing,
)
from app.services.runs.writes import (
    abort_run,
    bench_action,
    correct_run,
    decide_step,
    sign_run,
    start_run,
)

__all__ = [
    "RunStamp",
    "abort_run",
    "bench_action",
    "correct_run",
    "decide_step",
    "get_run",
    "list_procedures",
    "list_runs",
    "procedure_detail",
    "run_content_sha256",
    "run_stamp_async",
    "runs_writing",
    "sign_run",
    "start_run",
    "step_spec",
    "take_bench_readings",
    "take_measurement",
    "validated_serials",
]
