"""Pieces the acceptance tests of :mod:`app.stats.platform_tests` share (private).

The pass/fail verdict type and its helpers, the arc-minute wrap the synchro and drift tests
apply to azimuths, and the validation of a choice among names and of a non-empty sequence of
readings (each test's messages name the argument as the caller passed it).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Literal

__all__ = ["Verdict", "all_pass", "check_choice", "require_nonempty", "to_verdict", "wrap_arcmin"]

Verdict = Literal["pass", "fail"]


def to_verdict(ok: bool) -> Verdict:
    """``"pass"`` if ``ok`` else ``"fail"``."""
    return "pass" if ok else "fail"


def all_pass(verdicts: Iterable[str]) -> Verdict:
    """``"pass"`` when every one of ``verdicts`` is ``"pass"`` (also when there are none)."""
    return to_verdict(all(v == "pass" for v in verdicts))


def wrap_arcmin(x: float) -> float:
    """Wrap an angle in arc minutes to [−10800′, 10800′)."""
    return (x + 10800.0) % 21600.0 - 10800.0


def check_choice(name: str, value: str, choices: Sequence[str]) -> str:
    """``value`` if it is one of ``choices``, else ValueError naming ``name`` and the choices."""
    if value not in choices:
        allowed = ", ".join(repr(c) for c in choices)
        raise ValueError(f"{name} must be one of {allowed}, got {value!r}")
    return value


def require_nonempty(name: str, items: Sequence[object], what: str) -> None:
    """ValueError ``"<name> must hold at least one <what>"`` when ``items`` is empty."""
    if len(items) == 0:
        raise ValueError(f"{name} must hold at least one {what}")
