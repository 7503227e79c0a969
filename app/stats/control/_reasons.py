"""The realignment rule's sentences, one source for the whole-series and the incremental forms.

Every mean says its sense (the results' sense: the table's 0° line east of the platforms'
north) and every recommendation which way to turn the table.
"""

from __future__ import annotations

from app.stats.averaging import MeanInterval

__all__ = [
    "count_reason",
    "due_reason",
    "empty_reason",
    "offset_reason",
    "shift_reason",
]


def _signed(value: float) -> str:
    """``+3.2′ east of north`` / ``−3.2′ west of north`` (a true minus sign): the results' sense,
    the table's 0° line east of the platforms' north."""
    text = f"{value:+.1f}′".replace("-", "−")
    if text in ("+0.0′", "−0.0′"):
        return "0.0′ (on north)"
    return f"{text} {'east' if value > 0 else 'west'} of north"


def _turn(mean: float) -> str:
    """What to do to the barrel for a mean misalignment: the turn that takes it out."""
    if abs(mean) < 0.05:
        return "the table is on north: no turn"
    way = (
        "west (counterclockwise seen from above)"
        if mean > 0
        else "east (clockwise seen from above)"
    )
    return f"turn the table {abs(mean):.1f}′ {way}"


def _mean_text(interval: MeanInterval) -> str:
    assert interval.mean is not None
    if interval.half_width is None:
        return f"mean {_signed(interval.mean)} (one result, no interval yet)"
    return (
        f"mean {_signed(interval.mean)} ± {interval.half_width:.1f}′ "
        f"({100 * interval.confidence:g} %)"
    )


def _plural(n: int) -> str:
    return f"{n} result" if n == 1 else f"{n} results"


def shift_reason(
    detector: str,
    direction: str | None,
    alarm_index: int,
    n: int,
    change_index: int,
    window: MeanInterval,
) -> str:
    """A detector fired: where, since when, and the turn that takes out the mean since then."""
    assert window.mean is not None
    word = "upward" if direction == "up" else "downward"
    return (
        f"Shift detected ({detector}, {word}) at result {alarm_index + 1} of {n} since the last "
        f"realignment; it probably began at result {change_index + 1}. "
        f"{_plural(window.n)} since then: {_mean_text(window)}. "
        f"Check the table and the platform mounting, then {_turn(window.mean)} "
        "to take out the mean since then."
    )


def empty_reason(due_after: int) -> str:
    """No result yet in the epoch."""
    return f"No results since the last realignment; readjustment due after {_plural(due_after)}."


def count_reason(n: int, interval: MeanInterval) -> str:
    """The count rule fell due (thesis VIII's 16)."""
    assert interval.mean is not None
    return (
        f"{_plural(n)} since the last realignment; {_mean_text(interval)}. "
        f"Readjust: {_turn(interval.mean)} to take out the mean; this starts a new epoch."
    )


def offset_reason(n: int, interval: MeanInterval, margin: float, tolerance: float) -> str:
    """The interval excludes zero by more than the tolerance."""
    assert interval.mean is not None
    return (
        f"{_plural(n)} since the last realignment; {_mean_text(interval)}: the "
        f"interval excludes zero by {margin:.1f}′, more than the {tolerance:g}′ "
        f"tolerance. Readjust: {_turn(interval.mean)} to take out the mean; this starts "
        "a new epoch."
    )


def due_reason(
    n: int, interval: MeanInterval, due_after: int, until_due: int, *, detecting: bool
) -> str:
    """Nothing to do yet: the mean and when the count rule falls due."""
    no_shift = "; no shift detected" if detecting else ""
    return (
        f"{_plural(n)} since the last realignment; {_mean_text(interval)}{no_shift}. "
        f"Readjustment due after {_plural(due_after)} ({until_due} more)."
    )
