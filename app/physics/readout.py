"""Readout error combination: what a tilt table aligned to one platform inherits (thesis VI.C, VI.E).

The table's alignment error after one platform is the platform's self-alignment error
(chapter V, :func:`app.physics.budget.error_budget`) plus the errors of getting that
orientation out of the platform (thesis 6.3–6.4, 1σ values combined by root-sum-square):

* gyro pickoff synchros, ≈ 6′ (thesis ref 8);
* the readout device showing the synchro angle: a precision angle indicator (Clifton 394), 6′,
  or a synchro bridge (Theta SB-11), 10″;
* the mounting repeatability of platform on adapter plate, < 20″ (VI.E; 0.0001 in over 10 in).

What 6.3–6.4 assume. The thesis prints (level) θ_ss = 6′ and (azimuth)
ψ_ss = √(6² + 6²) = 8.5′: the two 6′ terms of 6.4 are the platform's gyrocompass error
(6.07′, 5.91, rounded) and the pickoff synchros; 6.3 is the pickoff alone (the platform's level
error, ≈ 3″, is negligible). Neither contains a readout-device term, so both hold only with
the synchro bridge (10″ is negligible: √(6.07² + 6² + (1/6)²) = 8.54′). With the 6′ angle
indicator the same combination gives ≈ 8.5′ in level and ≈ √(6.07² + 6² + 6²) ≈ 10.4′ in
azimuth. Mounting repeatability is introduced only later (VI.E); it is included here by default
(it changes the totals by < 0.01′).

What averages out over several platforms (VI.D–VI.E). The platform's own errors, its pickoff
synchros and the mounting vary from platform to platform; the latitude error and the readout
device are "fixed errors for a particular test site and test equipment" and form a floor that
averaging cannot remove: σ_mean(n) = √(σ_random²/n + σ_fixed²).

Examples
--------
>>> from app.physics.earth import earth_model
>>> from app.physics.loops import ErrorSources, design_loop_gains
>>> from app.physics.budget import error_budget
>>> b = error_budget(40.0, ErrorSources.from_api_units(), design_loop_gains(earth_model()))
>>> r = readout_error_budget(b, "synchro_bridge", mounting_repeatability_arcsec=0.0)
>>> round(r.azimuth.total_arcmin, 1)
8.5
>>> round(readout_error_budget(b, "angle_indicator").azimuth.total_arcmin, 1)
10.4
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from app.physics.budget import ErrorBudget

__all__ = [
    "MOUNTING_REPEATABILITY_ARCSEC",
    "PICKOFF_SYNCHRO_ERROR_ARCMIN",
    "READOUT_DEVICE_ERROR_ARCMIN",
    "AxisReadoutError",
    "ReadoutDevice",
    "ReadoutErrorBudget",
    "readout_error_budget",
    "rss",
]

ReadoutDevice = Literal["angle_indicator", "synchro_bridge"]

PICKOFF_SYNCHRO_ERROR_ARCMIN: float = 6.0
"""1σ error of the gyro pickoff synchros (thesis VI.C, ref 8)."""

READOUT_DEVICE_ERROR_ARCMIN: dict[str, float] = {
    "angle_indicator": 6.0,
    "synchro_bridge": 10.0 / 60.0,
}
"""1σ error of the readout devices: precision angle indicator 6′, synchro bridge 10″ (VI.C)."""

MOUNTING_REPEATABILITY_ARCSEC: float = 20.0
"""Platform-to-adapter-plate mounting repeatability bound (thesis VI.E)."""


def rss(*components: float) -> float:
    """Root-sum-square of independent 1σ components.

    Parameters
    ----------
    *components : float
        The components (any one unit).

    Returns
    -------
    float
        √(Σ cᵢ²).

    Examples
    --------
    >>> round(rss(6.0, 6.0), 2)  # thesis 6.4
    8.49
    """
    return math.sqrt(math.fsum(c * c for c in components))


@dataclass(frozen=True)
class AxisReadoutError:
    """Tilt-table alignment error of one axis after one platform, in arc minutes.

    Parameters
    ----------
    platform_alignment_arcmin : float
        The platform's steady-state self-alignment RSS (chapter V).
    latitude_error_arcmin : float
        |latitude-error term| of that budget: fixed at a site.
    pickoff_synchro_arcmin : float
        Gyro pickoff synchro error.
    readout_device_arcmin : float
        Readout device error.
    mounting_arcmin : float
        Mounting repeatability.
    total_arcmin : float
        RSS of platform, pickoff, device and mounting (thesis 6.3/6.4 style).
    random_arcmin : float
        The part that varies between platforms (averages out, VI.D).
    fixed_floor_arcmin : float
        The part that does not: latitude error and readout device (VI.E).

    Examples
    --------
    >>> a = AxisReadoutError(6.0, 0.15, 6.0, 0.17, 0.0, 8.49, 8.48, 0.23)
    >>> round(a.sigma_of_mean_arcmin(4), 2)
    4.25
    """

    platform_alignment_arcmin: float
    latitude_error_arcmin: float
    pickoff_synchro_arcmin: float
    readout_device_arcmin: float
    mounting_arcmin: float
    total_arcmin: float
    random_arcmin: float
    fixed_floor_arcmin: float

    def sigma_of_mean_arcmin(self, platforms: int) -> float:
        """σ of the mean of ``platforms`` alignments: √(σ_random²/n + σ_fixed²)."""
        if isinstance(platforms, bool) or not isinstance(platforms, int) or platforms < 1:
            raise ValueError(f"platforms must be an integer >= 1, got {platforms!r}")
        return math.sqrt(self.random_arcmin**2 / platforms + self.fixed_floor_arcmin**2)


@dataclass(frozen=True)
class ReadoutErrorBudget:
    """Tilt-table alignment error after one platform, per axis (thesis 6.3–6.4).

    Parameters
    ----------
    readout_device : str
        ``"angle_indicator"`` or ``"synchro_bridge"`` (or ``"custom"``).
    level_north_south : AxisReadoutError
        Level about the north/south axis.
    level_east_west : AxisReadoutError
        Level about the east/west axis.
    azimuth : AxisReadoutError
        Azimuth.

    Examples
    --------
    >>> z = AxisReadoutError(0, 0, 6, 0, 0, 6, 6, 0)
    >>> ReadoutErrorBudget("synchro_bridge", z, z, z).level_arcmin
    6
    """

    readout_device: str
    level_north_south: AxisReadoutError
    level_east_west: AxisReadoutError
    azimuth: AxisReadoutError

    @property
    def level_arcmin(self) -> float:
        """The larger of the two level totals (thesis 6.3 quotes one level figure)."""
        return max(self.level_north_south.total_arcmin, self.level_east_west.total_arcmin)


def _axis(
    platform_arcmin: float,
    latitude_arcmin: float,
    pickoff_arcmin: float,
    device_arcmin: float,
    mounting_arcmin: float,
) -> AxisReadoutError:
    latitude_arcmin = abs(latitude_arcmin)
    random_platform_sq = max(platform_arcmin**2 - latitude_arcmin**2, 0.0)
    return AxisReadoutError(
        platform_alignment_arcmin=platform_arcmin,
        latitude_error_arcmin=latitude_arcmin,
        pickoff_synchro_arcmin=pickoff_arcmin,
        readout_device_arcmin=device_arcmin,
        mounting_arcmin=mounting_arcmin,
        total_arcmin=rss(platform_arcmin, pickoff_arcmin, device_arcmin, mounting_arcmin),
        random_arcmin=math.sqrt(random_platform_sq + pickoff_arcmin**2 + mounting_arcmin**2),
        fixed_floor_arcmin=rss(latitude_arcmin, device_arcmin),
    )


def readout_error_budget(
    budget: ErrorBudget,
    readout_device: str = "synchro_bridge",
    *,
    pickoff_synchro_arcmin: float = PICKOFF_SYNCHRO_ERROR_ARCMIN,
    readout_device_arcmin: float | None = None,
    mounting_repeatability_arcsec: float = MOUNTING_REPEATABILITY_ARCSEC,
) -> ReadoutErrorBudget:
    """Combine a platform's alignment errors with the readout errors (thesis 6.3–6.4, VI.E).

    Parameters
    ----------
    budget : ErrorBudget
        The platform's steady-state self-alignment budget (its full RSS is used).
    readout_device : {"synchro_bridge", "angle_indicator", "custom"}, optional
        Readout device; ``"custom"`` requires ``readout_device_arcmin``. Default the synchro
        bridge, the device 6.3–6.4 implicitly assume.
    pickoff_synchro_arcmin : float, optional
        Gyro pickoff synchro error, arc minutes (default 6).
    readout_device_arcmin : float, optional
        Override of the device error, arc minutes.
    mounting_repeatability_arcsec : float, optional
        Mounting repeatability, arc seconds (default 20; 0 reproduces 6.3–6.4 exactly).

    Returns
    -------
    ReadoutErrorBudget
        Per-axis components, totals, random part and fixed floor, arc minutes.

    Raises
    ------
    ValueError
        For an unknown device or a negative / non-finite error.

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops import ErrorSources, design_loop_gains
    >>> from app.physics.budget import error_budget
    >>> b = error_budget(40.0, ErrorSources.from_api_units(), design_loop_gains(earth_model()))
    >>> round(readout_error_budget(b).level_arcmin, 2)  # thesis 6.3: 6′ (+ 20″ mounting)
    6.01
    """
    if readout_device_arcmin is None:
        try:
            device = READOUT_DEVICE_ERROR_ARCMIN[readout_device]
        except KeyError:
            allowed = ", ".join(repr(k) for k in READOUT_DEVICE_ERROR_ARCMIN)
            raise ValueError(
                f"unknown readout_device {readout_device!r}; allowed: {allowed} "
                "(or give readout_device_arcmin)"
            ) from None
    else:
        device = readout_device_arcmin
    for name, value in (
        ("pickoff_synchro_arcmin", pickoff_synchro_arcmin),
        ("readout_device_arcmin", device),
        ("mounting_repeatability_arcsec", mounting_repeatability_arcsec),
    ):
        if not (math.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    mounting = mounting_repeatability_arcsec / 60.0
    ns, ew, az = budget.level_north_south, budget.level_east_west, budget.azimuth
    return ReadoutErrorBudget(
        readout_device=readout_device,
        level_north_south=_axis(
            ns.rss_arcsec / 60.0,
            ns.terms_arcsec["latitude_error"] / 60.0,
            pickoff_synchro_arcmin,
            device,
            mounting,
        ),
        level_east_west=_axis(
            ew.rss_arcsec / 60.0,
            ew.terms_arcsec["latitude_error"] / 60.0,
            pickoff_synchro_arcmin,
            device,
            mounting,
        ),
        azimuth=_axis(
            az.rss_arcmin,
            az.terms_arcmin["latitude_error"],
            pickoff_synchro_arcmin,
            device,
            mounting,
        ),
    )
