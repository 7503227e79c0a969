"""What the simulated bench's own statistics predict, in closed form (DESIGN §3, σ_x).

The bench draws its units' errors and runs their short-term drift processes; the Monte Carlo
tests (``tests/sim/test_consistency.py``) check that what emerges from those draws is what
these closed forms predict. :func:`table_azimuth_sigma` is the tilt table's azimuth σ after
one platform validated and used by the thesis's procedure (VI.A–VI.C): trim, "shut down and
re-aligned" (VI.B), gyrocompass, read the azimuth synchro.

After the shut-down the final run's short-term drift is a fresh stationary Gauss–Markov
process (:mod:`app.sim.platform`), independent of the one the trims were made in, so the
platform's azimuth error is the sum of

* the gyrocompass loop (5.45–5.64) driven by the process: the stationary covariance of loop
  and process (:func:`app.stats.gauss_markov.filtered_stationary_covariance`; the final
  alignment of hours ≫ the loop's 900 s time constant);
* the trims' constant residual: each drift-trim pot removed the last drift run's slope, the
  process's parabolic-weighted average over the run
  (:func:`app.stats.gauss_markov.slope_average_variance`), with the pot's gain
  (E g² = 1 + σ_g²), through the steady-state gains 5.57–5.58. Neglected: the first trim's
  residual after the second (a (1 − g) fraction), the pots' backlash (≈ 0.001 °/h) and the
  chart noise, together under 2 % of the variance;
* the other sources at their spec 1σ through the closed forms 5.59–5.64: the turn-on bias
  change (√2: nulled in the first run, redrawn in the second), latitude error (1′), gyro
  input-axis misalignments;

combined with the pickoff synchro, the readout device and the mounting as in 6.3–6.4.

Examples
--------
>>> b = table_azimuth_sigma("synchro_bridge")
>>> 10.0 < b.total_arcmin < 12.0, round(b.pickoff_arcmin, 1)
(True, 6.0)
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from app.physics.budget import error_budget
from app.physics.earth import EarthModel, earth_model
from app.physics.loops import ErrorSources, design_loop_gains, east_west_gyrocompass_model
from app.physics.readout import readout_error_budget
from app.physics.units import ARCMIN_RAD, ARCSEC_RAD
from app.sim.instruments import READOUT_DEVICES
from app.sim.platform import PLATFORM_MODELS, PlatformSpec
from app.sim.table import TABLE_MODELS
from app.stats.gauss_markov import filtered_stationary_covariance, slope_average_variance

__all__ = ["TableAzimuthSigma", "table_azimuth_sigma"]


@dataclass(frozen=True)
class TableAzimuthSigma:
    """The table's azimuth σ after one platform, and its parts, arc minutes.

    Parameters
    ----------
    process_arcmin : float
        The final run's short-term drift through the gyrocompass loop.
    trim_arcmin : float
        The trims' residual (the drift runs' wander) through the steady-state gains.
    other_platform_arcmin : float
        The platform's other sources (turn-on bias, latitude error, misalignments).
    platform_arcmin : float
        The platform's azimuth alignment σ (RSS of the three above).
    pickoff_arcmin, device_arcmin, mounting_arcmin : float
        Pickoff synchro, readout device and mounting.
    total_arcmin : float
        σ_x, the table's azimuth misalignment σ after one platform (6.4).
    """

    process_arcmin: float
    trim_arcmin: float
    other_platform_arcmin: float
    platform_arcmin: float
    pickoff_arcmin: float
    device_arcmin: float
    mounting_arcmin: float
    total_arcmin: float


def table_azimuth_sigma(
    readout_device: str,
    *,
    drift_run_s: float = 600.0,
    latitude_deg: float = 40.0,
    spec: PlatformSpec | None = None,
    earth: EarthModel | None = None,
) -> TableAzimuthSigma:
    """σ_x of the thesis's procedure on the simulated bench (see the module docstring).

    Parameters
    ----------
    readout_device : {"synchro_bridge", "angle_indicator"}
        The site's readout device (VI.C).
    drift_run_s : float, optional
        Length of the last drift run of each gyro before its trim, s.
    latitude_deg : float, optional
        Site latitude, degrees.
    spec : PlatformSpec, optional
        Platform model (default the LN-12).
    earth : EarthModel, optional
        Earth constants (default ``wgs84``, the bench's default).

    Returns
    -------
    TableAzimuthSigma
        σ_x and its parts.

    Examples
    --------
    >>> short = table_azimuth_sigma("synchro_bridge", drift_run_s=600.0).trim_arcmin
    >>> long = table_azimuth_sigma("synchro_bridge", drift_run_s=3600.0).trim_arcmin
    >>> long < short  # longer drift runs average the wander out of the trim
    True
    """
    spec = spec if spec is not None else PLATFORM_MODELS["LN-12"]
    gains = design_loop_gains(earth if earth is not None else earth_model())
    run_sigma = spec.accel_bias_run_sigma_m_s2 * math.sqrt(2.0)
    lam = spec.gyro_misalignment_sigma_rad
    sources = ErrorSources(
        accel_bias_north_m_s2=run_sigma,
        accel_bias_east_m_s2=run_sigma,
        latitude_error_rad=ARCMIN_RAD,
        lambda_a_rad=lam,
        lambda_n_rad=lam * math.sqrt(2.0),  # the east and azimuth gyros' λ_n
        lambda_e_rad=lam,
    )
    budget = error_budget(latitude_deg, sources, gains)
    loop = east_west_gyrocompass_model(latitude_deg, gains)
    corr = spec.short_term_drift_correlation_time_s
    steady = -np.linalg.solve(loop.a, loop.b)[2]  # ψ per unit constant input (5.57, 5.58)
    var_process = var_trim = 0.0
    for gyro, column in ((1, 1), (2, 2)):  # east gyro → ε_E input, azimuth gyro → ε_AZ
        sigma = spec.gyro_short_term_sigma_rad_s[gyro]
        p = filtered_stationary_covariance(loop.a, loop.b[:, column], sigma, corr)
        var_process += float(p[2, 2])
        gain_sq = 1.0 + spec.pot_gain_error_sigma**2
        var_trim += (
            float(steady[column]) ** 2 * gain_sq * slope_average_variance(sigma, corr, drift_run_s)
        )
    other = budget.azimuth.rss_arcmin * ARCMIN_RAD
    platform = math.sqrt(other**2 + var_process + var_trim)
    mounting_arcsec = TABLE_MODELS["PI-2"].mounting_repeatability_rad / ARCSEC_RAD / math.sqrt(3)
    azimuth = dataclasses.replace(budget.azimuth, rss_arcmin=platform / ARCMIN_RAD)
    readout = readout_error_budget(
        dataclasses.replace(budget, azimuth=azimuth),
        readout_device,
        pickoff_synchro_arcmin=spec.pickoff_sigma_rad / ARCMIN_RAD,
        readout_device_arcmin=READOUT_DEVICES[readout_device].sigma_rad / ARCMIN_RAD,
        mounting_repeatability_arcsec=mounting_arcsec,
    ).azimuth
    return TableAzimuthSigma(
        process_arcmin=math.sqrt(var_process) / ARCMIN_RAD,
        trim_arcmin=math.sqrt(var_trim) / ARCMIN_RAD,
        other_platform_arcmin=other / ARCMIN_RAD,
        platform_arcmin=platform / ARCMIN_RAD,
        pickoff_arcmin=readout.pickoff_synchro_arcmin,
        device_arcmin=readout.readout_device_arcmin,
        mounting_arcmin=readout.mounting_arcmin,
        total_arcmin=readout.total_arcmin,
    )
