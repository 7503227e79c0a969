"""A bench's shelf: the repaired units on hand, the only ones ``mount_platform`` accepts.

Event-sourced like the rest of the bench (DESIGN.md §2):

* the *stock*, the units on the shelf when the bench is created, is a pure function of the
  bench's configuration: :attr:`~app.sim.bench.state.BenchConfig.shelf_size` serials in the
  model's format (:meth:`~app.sim.platform.PlatformSpec.serial`), drawn without repetition from
  the seed's shelf stream (:func:`app.sim.rng.shelf_rng`), listed in serial order;
* units a supervisor adds later are bench events (the ``add_shelf_unit`` action), so a replay
  of the events rebuilds the same shelf.

Each unit's hidden truth is drawn from the seed and its serial as before
(:func:`app.sim.rng.unit_rng`), its faults at the model's rates
(:mod:`app.sim.faults`). A bench configured with
:attr:`~app.sim.bench.state.BenchConfig.shelf_one_of_each_fault` (the demo bench) instead
gives one stock unit each fault kind by construction: distinct units, chosen by the shelf
stream, each with exactly that one fault; the other units are drawn at the rates. So "every
acceptance test of VII.A fails on at least one unit of the demo shelf" holds for any seed.
Which unit has which fault stays hidden: the technician sees serials and where each unit is.

Examples
--------
>>> shelf = initial_shelf(7, 4, one_of_each_fault=False)
>>> [u.serial[:3] for u in shelf], {u.origin for u in shelf}
(['12-', '12-', '12-', '12-'], {'stock'})
>>> guaranteed = initial_shelf(7, 12, one_of_each_fault=True)
>>> sorted(u.faults[0] for u in guaranteed if u.faults)
['bias_beyond_pot', 'drift_beyond_pot', 'scale_factor', 'synchro_null', 'unstable_gyro']
"""

from __future__ import annotations

from dataclasses import dataclass

from app.sim.faults import FAULT_KINDS
from app.sim.platform import PLATFORM_MODELS
from app.sim.rng import shelf_rng

__all__ = [
    "DEFAULT_SHELF_SIZE",
    "MAX_SHELF_SIZE",
    "SHELF_MODEL",
    "ShelfUnit",
    "initial_shelf",
]

DEFAULT_SHELF_SIZE: int = 12
"""Units on a new bench's shelf: four to install the table (VI.D) and eight for maintenance."""
MAX_SHELF_SIZE: int = 200
"""Largest initial shelf."""
SHELF_MODEL: str = next(iter(PLATFORM_MODELS))
"""Model of the stock units (the one platform model simulated, LN-12)."""


@dataclass(frozen=True)
class ShelfUnit:
    """One unit on a bench's shelf.

    Parameters
    ----------
    model : str
        Platform model.
    serial : str
        Serial number.
    origin : {"stock", "added"}
        On the shelf since the bench was created, or added by a supervisor (an event).
    faults : tuple of str or None
        Hidden: the faults this unit is guaranteed to have (a ``shelf_one_of_each_fault``
        stock unit); None: drawn at the model's rates.
    """

    model: str
    serial: str
    origin: str
    faults: tuple[str, ...] | None = None


def initial_shelf(
    seed: int, size: int, *, one_of_each_fault: bool, model: str = SHELF_MODEL
) -> tuple[ShelfUnit, ...]:
    """The stock of a bench's shelf (see the module docstring).

    Parameters
    ----------
    seed : int
        Bench seed.
    size : int
        Number of units (0 … :data:`MAX_SHELF_SIZE`).
    one_of_each_fault : bool
        Give one distinct unit each fault kind (needs ``size`` ≥ the number of kinds).
    model : str, optional
        Platform model of the units.

    Returns
    -------
    tuple of ShelfUnit
        The units, in serial order.

    Raises
    ------
    ValueError
        For an impossible size.
    """
    if not 0 <= size <= MAX_SHELF_SIZE:
        raise ValueError(f"shelf_size must be in [0, {MAX_SHELF_SIZE}], got {size}")
    if one_of_each_fault and size < len(FAULT_KINDS):
        raise ValueError(
            f"shelf_size must be at least {len(FAULT_KINDS)} (one unit per fault kind) "
            f"with shelf_one_of_each_fault, got {size}"
        )
    spec = PLATFORM_MODELS[model]
    rng = shelf_rng(seed)
    lo, hi = spec.serial_number_range
    numbers = sorted(int(x) + lo for x in rng.choice(hi - lo + 1, size=size, replace=False))
    guaranteed: dict[int, tuple[str, ...]] = {}
    if one_of_each_fault:
        for position, kind in zip(rng.permutation(size), FAULT_KINDS, strict=False):
            guaranteed[int(position)] = (kind,)
    return tuple(
        ShelfUnit(model=model, serial=spec.serial(n), origin="stock", faults=guaranteed.get(i))
        for i, n in enumerate(numbers)
    )
