"""Simulated instruments: DVM, strip-chart recorder, synchro readout devices, spirit level, compass.

Each instrument is a frozen spec with a pure ``read``-style method taking the true value and
an explicit :class:`numpy.random.Generator` for the reading's noise.

Spec values
-----------
Digital voltmeter (Fig 14)
    10 µV resolution (6½ digits on the 10 V range, enough for ±1 g = ±4.95 V), 1 µV rms noise.
Strip-chart recorder (Fig 17: Sanborn 350 with 350-1500 low-level preamp)
    scale 0.2 mV/cm, chart speed 0.12 mm/s, 2 µV rms preamp noise, at most 2000 samples a run.
Readout devices (thesis VI.C)
    precision angle indicator (Clifton 394) 6′ 1σ, shown to 0.1′; synchro bridge (Theta SB-11)
    10″ 1σ, shown to 1″. The error is a property of the site's instrument (a per-site offset
    plus first and second harmonics of the angle read), so it is the same for every platform
    read at the same angle: a fixed error at a site (thesis VI.E).
Spirit level (Watts TB-19)
    5″ per division, read to 0.1 division, 0.1 division rms reading scatter, ±40 divisions
    visible; the vial zero is unknown (site truth), so the reversal method is needed.
Magnetic compass
    corrected for local variation; a site error of σ 1° (variation and the van's steel), read
    to 0.5°.

Examples
--------
>>> import numpy as np
>>> DVM.read(1.234567, np.random.default_rng(0))
1.23457
>>> READOUT_LABELS["synchro_bridge"]
'Synchro bridge (10″)'
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from app.physics.readout import READOUT_DEVICE_ERROR_ARCMIN
from app.physics.units import ARCMIN_RAD, ARCSEC_RAD

__all__ = [
    "COMPASS",
    "DEFAULT_READOUT_DEVICE",
    "DVM",
    "READOUT_DEVICES",
    "READOUT_LABELS",
    "SPIRIT_LEVEL",
    "STRIP_CHART",
    "CompassSpec",
    "DvmSpec",
    "ReadoutDeviceSpec",
    "SpiritLevelSpec",
    "StripChartSpec",
    "quantize",
]


def quantize(value: float, step: float) -> float:
    """Round ``value`` to a multiple of ``step`` (a display resolution).

    Examples
    --------
    >>> quantize(0.123, 0.05)
    0.1
    """
    return float(round(round(value / step) * step, 12))


@dataclass(frozen=True)
class DvmSpec:
    """Digital voltmeter.

    Parameters
    ----------
    resolution_v : float
        Least significant digit, V.
    noise_sigma_v : float
        1σ reading noise, V.
    range_v : float
        Full scale, V (readings beyond are clipped and flagged by the caller).
    """

    resolution_v: float = 10e-6
    noise_sigma_v: float = 1e-6
    range_v: float = 12.0

    def read(self, true_v: float, rng: np.random.Generator) -> float:
        """One reading of a true voltage: noise, clipping to range, rounding to the resolution."""
        return self.read_flagged(true_v, rng)[0]

    def read_flagged(self, true_v: float, rng: np.random.Generator) -> tuple[float, bool]:
        """One reading as :meth:`read` (the same draw) and whether the input was over range.

        Beyond ±``range_v`` the display shows full scale with the over-range sign, as a DVM
        does; the flag says the number shown is not the input.

        Examples
        --------
        >>> DVM.read_flagged(-13.0, np.random.default_rng(0))
        (-12.0, True)
        """
        v = true_v + self.noise_sigma_v * float(rng.standard_normal())
        over = abs(v) > self.range_v
        v = max(-self.range_v, min(self.range_v, v))
        return quantize(v, self.resolution_v), over


@dataclass(frozen=True)
class StripChartSpec:
    """Strip-chart recorder (thesis Fig 17).

    Parameters
    ----------
    scale_v_per_cm : float
        Chart sensitivity, V per cm (0.2 mV/cm).
    speed_mm_per_s : float
        Chart speed, mm/s (0.12 mm/s).
    noise_sigma_v : float
        1σ preamplifier noise per sample, V.
    max_samples : int
        Most samples recorded in one run.
    """

    scale_v_per_cm: float = 0.2e-3
    speed_mm_per_s: float = 0.12
    noise_sigma_v: float = 2e-6
    max_samples: int = 2000

    def sample_times_s(self, duration_s: float) -> np.ndarray:
        """Sample times of a run: 1 s apart, or evenly spread over ``max_samples``."""
        n = int(min(self.max_samples, math.floor(duration_s) + 1))
        return np.linspace(0.0, duration_s, max(n, 2))


@dataclass(frozen=True)
class ReadoutDeviceSpec:
    """A synchro readout device (thesis VI.C).

    Parameters
    ----------
    name : str
        ``"angle_indicator"`` or ``"synchro_bridge"``.
    sigma_rad : float
        1σ error at any angle, rad.
    resolution_rad : float
        Display resolution, rad.
    noise_sigma_rad : float
        1σ scatter of repeated readings, rad.
    label : str
        What the technician's pages call it (with its accuracy).
    """

    name: str
    sigma_rad: float
    resolution_rad: float
    noise_sigma_rad: float
    label: str = ""

    def draw_coefficients(self, rng: np.random.Generator) -> tuple[float, ...]:
        """Draw a site instrument's error curve ``(c0, s1, c1, s2, c2)``, rad.

        The offset carries half the variance and each harmonic a quarter, so the error has
        σ = ``sigma_rad`` at every angle.
        """
        c0 = float(rng.standard_normal()) * self.sigma_rad / math.sqrt(2.0)
        rest = rng.standard_normal(4) * self.sigma_rad / 2.0
        return (c0, *(float(x) for x in rest))


# The order matters: the site draws each device's error curve in this order (app.sim.table).
READOUT_DEVICES: Mapping[str, ReadoutDeviceSpec] = MappingProxyType(
    {
        "angle_indicator": ReadoutDeviceSpec(
            "angle_indicator",
            READOUT_DEVICE_ERROR_ARCMIN["angle_indicator"] * ARCMIN_RAD,
            0.1 * ARCMIN_RAD,
            0.05 * ARCMIN_RAD,
            label="Precision angle indicator (6′)",
        ),
        "synchro_bridge": ReadoutDeviceSpec(
            "synchro_bridge",
            READOUT_DEVICE_ERROR_ARCMIN["synchro_bridge"] * ARCMIN_RAD,
            1.0 * ARCSEC_RAD,
            0.5 * ARCSEC_RAD,
            label="Synchro bridge (10″)",
        ),
    }
)
"""The readout devices of thesis VI.C (1σ errors from :mod:`app.physics.readout`)."""

DEFAULT_READOUT_DEVICE: str = "synchro_bridge"
"""The readout device a bench has unless another is chosen."""

READOUT_LABELS: Mapping[str, str] = MappingProxyType(
    {name: READOUT_DEVICES[name].label for name in ("synchro_bridge", "angle_indicator")}
)
"""Each readout device's label by name, in the order the pages offer them (default first)."""


@dataclass(frozen=True)
class SpiritLevelSpec:
    """Precision spirit level (Watts TB-19).

    Parameters
    ----------
    division_rad : float
        Tilt per division, rad (5″).
    resolution_div : float
        Reading resolution, divisions.
    noise_sigma_div : float
        1σ reading scatter, divisions.
    range_div : float
        Bubble travel visible either side of the vial centre, divisions.
    vial_zero_sigma_div : float
        1σ of the unknown vial zero, divisions (site truth).
    """

    division_rad: float = 5.0 * ARCSEC_RAD
    resolution_div: float = 0.1
    noise_sigma_div: float = 0.1
    range_div: float = 40.0
    vial_zero_sigma_div: float = 2.0

    def read(
        self, rise_rad: float, vial_zero_div: float, rng: np.random.Generator
    ) -> tuple[float, str | None]:
        """Reading in divisions (positive: the level's far end is high) and an off-scale flag."""
        div = rise_rad / self.division_rad + vial_zero_div
        div += self.noise_sigma_div * float(rng.standard_normal())
        if div > self.range_div:
            return self.range_div, "high"
        if div < -self.range_div:
            return -self.range_div, "low"
        return quantize(div, self.resolution_div), None


@dataclass(frozen=True)
class CompassSpec:
    """Magnetic compass, corrected for local variation.

    Parameters
    ----------
    site_error_sigma_rad : float
        1σ of the site's compass error (variation uncertainty, deviation), rad.
    noise_sigma_rad : float
        1σ reading scatter, rad.
    resolution_rad : float
        Card graduation, rad.
    """

    site_error_sigma_rad: float = math.radians(1.0)
    noise_sigma_rad: float = math.radians(0.25)
    resolution_rad: float = math.radians(0.5)


DVM = DvmSpec()
"""The bench's digital voltmeter."""
STRIP_CHART = StripChartSpec()
"""The bench's strip-chart recorder."""
SPIRIT_LEVEL = SpiritLevelSpec()
"""The bench's precision spirit level."""
COMPASS = CompassSpec()
"""The bench's magnetic compass."""
