"""Seeded random streams of the simulated bench (DESIGN.md §2, "The bench is event-sourced").

The bench keeps **no random generator state** between actions. Every draw comes from a fresh
``numpy.random.default_rng`` whose seed sequence is built from the bench seed and a few
integers naming what is drawn, so a state is a pure function of (configuration, actions):

* a platform unit's hidden true errors: ``[seed, STREAM_UNIT, crc32(model:serial)]``;
* the per-run (turn-on) random parts of that unit: ``[seed, STREAM_RUN, crc32(...), run]``;
* the site's hidden truth (table placement, instrument errors): ``[seed, STREAM_SITE]``;
* the randomness of one action (noise, taps, mounting): ``[seed, STREAM_EVENT, sequence]``;
* the increments of a run's short-term drift process, one draw per clock advance of the run:
  ``[seed, STREAM_DRIFT, crc32(model:serial), run, draw]`` (the draw counter lives in the
  bench state, so the path is a pure function of the actions too).
* the bench's initial shelf of units (serials, which units carry a guaranteed fault):
  ``[seed, STREAM_SHELF]``.

Examples
--------
>>> a = unit_rng(7, "LN-12", "12-3714").normal()
>>> b = unit_rng(7, "LN-12", "12-3714").normal()
>>> a == b
True
"""

from __future__ import annotations

import zlib

import numpy as np

__all__ = [
    "STREAM_DRIFT",
    "STREAM_EVENT",
    "STREAM_RUN",
    "STREAM_SHELF",
    "STREAM_SITE",
    "STREAM_UNIT",
    "drift_rng",
    "event_rng",
    "run_rng",
    "shelf_rng",
    "site_rng",
    "stable_hash",
    "unit_rng",
]

STREAM_UNIT: int = 1
"""Stream id of a unit's fixed true errors."""
STREAM_RUN: int = 2
"""Stream id of a unit's per-run (turn-on to turn-on) random parts."""
STREAM_SITE: int = 3
"""Stream id of the site's hidden truth."""
STREAM_EVENT: int = 4
"""Stream id of one action's randomness."""
STREAM_DRIFT: int = 5
"""Stream id of the increments of a run's short-term drift process."""
STREAM_SHELF: int = 6
"""Stream id of the bench's initial shelf of units."""


def _seed_word(seed: int) -> int:
    """Map any Python int (possibly negative) to a non-negative seed word."""
    return int(seed) % (1 << 64)


def stable_hash(text: str) -> int:
    """Process-independent 32-bit hash of a string (``zlib.crc32`` of its UTF-8 bytes).

    Parameters
    ----------
    text : str
        The text, e.g. ``"LN-12:12-3714"``.

    Returns
    -------
    int
        Unsigned 32-bit hash (unlike :func:`hash`, identical in every process).

    Examples
    --------
    >>> stable_hash("abc")
    891568578
    """
    return zlib.crc32(text.encode("utf-8")) & 0xFFFFFFFF


def unit_rng(seed: int, model: str, serial: str) -> np.random.Generator:
    """Generator of a platform unit's fixed true errors (same seed + serial → same unit).

    Parameters
    ----------
    seed : int
        Bench seed.
    model : str
        Platform model name.
    serial : str
        Platform serial number.

    Returns
    -------
    numpy.random.Generator
        A fresh generator.
    """
    return np.random.default_rng([_seed_word(seed), STREAM_UNIT, stable_hash(f"{model}:{serial}")])


def run_rng(seed: int, model: str, serial: str, run_index: int) -> np.random.Generator:
    """Generator of a unit's random parts for one power-on run (short-term drift, bias).

    Parameters
    ----------
    seed : int
        Bench seed.
    model : str
        Platform model name.
    serial : str
        Platform serial number.
    run_index : int
        Number of the run (≥ 0), counted per bench and unit mount.

    Returns
    -------
    numpy.random.Generator
        A fresh generator.
    """
    return np.random.default_rng(
        [_seed_word(seed), STREAM_RUN, stable_hash(f"{model}:{serial}"), int(run_index)]
    )


def site_rng(seed: int) -> np.random.Generator:
    """Generator of the site's hidden truth (table installation, instrument errors).

    Parameters
    ----------
    seed : int
        Bench seed.

    Returns
    -------
    numpy.random.Generator
        A fresh generator.
    """
    return np.random.default_rng([_seed_word(seed), STREAM_SITE])


def event_rng(seed: int, sequence: int) -> np.random.Generator:
    """Generator of the randomness of the action with event number ``sequence``.

    Parameters
    ----------
    seed : int
        Bench seed.
    sequence : int
        Event sequence number (the lead's append-only event id, ≥ 0).

    Returns
    -------
    numpy.random.Generator
        A fresh generator.
    """
    return np.random.default_rng([_seed_word(seed), STREAM_EVENT, int(sequence) % (1 << 64)])


def drift_rng(seed: int, model: str, serial: str, run_index: int, draw: int) -> np.random.Generator:
    """Generator of one advance of a run's short-term drift process (its increments).

    Parameters
    ----------
    seed : int
        Bench seed.
    model : str
        Platform model name.
    serial : str
        Platform serial number.
    run_index : int
        Number of the power-on run (≥ 0).
    draw : int
        Number of the advance within the run (≥ 0; counted in the bench state).

    Returns
    -------
    numpy.random.Generator
        A fresh generator.

    Examples
    --------
    >>> a = drift_rng(7, "LN-12", "S", 1, 0).normal()
    >>> a == drift_rng(7, "LN-12", "S", 1, 0).normal() != drift_rng(7, "LN-12", "S", 1, 1).normal()
    True
    """
    return np.random.default_rng(
        [
            _seed_word(seed),
            STREAM_DRIFT,
            stable_hash(f"{model}:{serial}"),
            int(run_index),
            int(draw) % (1 << 64),
        ]
    )


def shelf_rng(seed: int) -> np.random.Generator:
    """Generator of the bench's initial shelf (serials, guaranteed faults; :mod:`app.sim.shelf`).

    Parameters
    ----------
    seed : int
        Bench seed.

    Returns
    -------
    numpy.random.Generator
        A fresh generator.
    """
    return np.random.default_rng([_seed_word(seed), STREAM_SHELF])
