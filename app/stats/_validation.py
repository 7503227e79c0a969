"""Input checks shared by the statistics modules (private).

Every public function of :mod:`app.stats` validates its arguments with these helpers so that
an invalid input always raises :class:`ValueError` with a message naming the argument and its
allowed range, which the interface layer turns into a 422 response.
"""

from __future__ import annotations

import math

__all__ = [
    "check_finite",
    "check_int_at_least",
    "check_nonnegative",
    "check_open_unit",
    "check_positive",
]


def _as_float(name: str, value: float) -> float:
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a real number, got a bool")
    try:
        result = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a real number, got {value!r}") from exc
    return result


def check_finite(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise ValueError if it is not a finite number."""
    result = _as_float(name, value)
    if not math.isfinite(result):
        raise ValueError(f"{name} must be finite, got {result!r}")
    return result


def check_positive(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise ValueError unless 0 < value < inf."""
    result = check_finite(name, value)
    if result <= 0.0:
        raise ValueError(f"{name} must be > 0, got {result!r}")
    return result


def check_nonnegative(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise ValueError unless 0 <= value < inf."""
    result = check_finite(name, value)
    if result < 0.0:
        raise ValueError(f"{name} must be >= 0, got {result!r}")
    return result


def check_open_unit(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise ValueError unless 0 < value < 1."""
    result = check_finite(name, value)
    if not 0.0 < result < 1.0:
        raise ValueError(f"{name} must satisfy 0 < {name} < 1, got {result!r}")
    return result


def check_int_at_least(name: str, value: int, minimum: int) -> int:
    """Return ``value`` as an int, or raise ValueError unless it is an integer >= minimum."""
    if isinstance(value, bool):
        raise ValueError(f"{name} must be an integer >= {minimum}, got a bool")
    try:
        as_float = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}") from exc
    if not math.isfinite(as_float) or as_float != math.floor(as_float):
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    result = int(as_float)
    if result < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {result}")
    return result
