"""Accelerometer bias from a ±1 g reversal (the turn that nulls it: :mod:`app.stats.potentiometer`).

Thesis VI.A.1 (Figs 14–15): with the gimbals worked by hand until two accelerometers read
zero, the third stands β off vertical and reads ``g cos β + A_B``; turned over, it reads
``−g cos β + A_B``. The sum of the pair is ``2 A_B``, "twice the amount of correction required
for the accelerometer bias potentiometer", and the difference is ``2 g cos β``. The correction
turns the pot "in a direction to reduce the difference in magnitude of the two voltages to
zero".

These functions analyse readings, wherever they come from (the simulated bench's
``read_accelerometer`` or a technician typing what a real DVM shows): they take the two
readings in g (the test-point volts over the unit's nominal V/g, which cancels in the sum) and
the data sheet's figures for the potentiometer.

Examples
--------
>>> est = bias_from_reversal(1.000023, -0.999977)
>>> round(est.bias_g * 1e6, 3), round(est.gravity_component_g, 6)
(23.0, 1.0)

The potentiometer turn that nulls it: :func:`app.stats.potentiometer.pot_turns_to_null`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["BiasEstimate", "bias_from_reversal"]


@dataclass(frozen=True)
class BiasEstimate:
    """One accelerometer's bias from its up and down readings.

    Attributes
    ----------
    bias_g : float
        ``A_B = (up + down) / 2``, g.
    gravity_component_g : float
        ``g cos β = (up − down) / 2``, g (about 1: it says the axis was vertical, and that the
        two readings are a real up/down pair).
    misalignment_arcmin : float
        β, the axis's angle off vertical implied by ``g cos β`` (0 when the component reads 1 g
        or more), arc minutes: the other two accelerometers' biases (VI.A.1, Fig 15).
    resolution_g : float or None
        Half the reading resolution: the bias is the half-sum of two readings each rounded to
        that resolution, so it is known to ± this much from the rounding alone (None when no
        resolution is given).
    """

    bias_g: float
    gravity_component_g: float
    misalignment_arcmin: float
    resolution_g: float | None


def bias_from_reversal(
    up_g: float,
    down_g: float,
    *,
    reading_resolution_g: float | None = None,
    gravity_g: float = 1.0,
) -> BiasEstimate:
    """The bias of a vertically held accelerometer from its ±1 g pair (thesis VI.A.1).

    Parameters
    ----------
    up_g : float
        The reading with the axis up (sensing ``+g cos β + A_B``), g; positive.
    down_g : float
        The reading with the axis turned over (``−g cos β + A_B``), g; negative.
    reading_resolution_g : float, optional
        The readings' least significant digit, g (the DVM's volts digit over the unit's V/g).
    gravity_g : float
        What the full gravity vector reads, g (1 for readings scaled to the site's g).

    Returns
    -------
    BiasEstimate

    Raises
    ------
    ValueError
        When a reading is not finite, the pair is not of opposite sign (not a reversal), or
        ``reading_resolution_g`` / ``gravity_g`` is not positive.

    Examples
    --------
    >>> est = bias_from_reversal(1.00002, -0.99998, reading_resolution_g=2e-6)
    >>> round(est.bias_g * 1e6, 6), est.resolution_g
    (20.0, 1e-06)
    """
    for name, value in (("up_g", up_g), ("down_g", down_g)):
        if not math.isfinite(value):
            raise ValueError(f"{name} must be a finite number of g")
    if not (up_g > 0.0 > down_g):
        raise ValueError(
            "up_g must be positive and down_g negative: the pair is the axis up, then turned "
            f"over (got up_g={up_g:+.6f} g, down_g={down_g:+.6f} g)"
        )
    if reading_resolution_g is not None and not (
        math.isfinite(reading_resolution_g) and reading_resolution_g > 0.0
    ):
        raise ValueError("reading_resolution_g must be a positive number of g")
    if not (math.isfinite(gravity_g) and gravity_g > 0.0):
        raise ValueError("gravity_g must be a positive number of g")
    bias = 0.5 * (up_g + down_g)
    component = 0.5 * (up_g - down_g)
    cos_beta = min(1.0, component / gravity_g)
    beta_arcmin = math.degrees(math.acos(cos_beta)) * 60.0
    return BiasEstimate(
        bias_g=bias,
        gravity_component_g=component,
        misalignment_arcmin=beta_arcmin,
        resolution_g=None if reading_resolution_g is None else 0.5 * reading_resolution_g,
    )
