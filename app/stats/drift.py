"""Gyro drift from a strip-chart drift run: least-squares slope and its standard error.

Thesis VI.A.2 (Figs 16–18): at the end of alignment the platform is put in navigate and the
switch S1 moved to the gyro bias position. The gyro drift ε then tilts the opened loop
(θ̇ = ε), the test point's voltage ramps, and "the voltage change being monitored at T.P. by
a strip chart recorder ... is converted to drift rate in degrees per hour by using system
scale factors" (step 4). For the azimuth gyro the control transformer, nulled at the end of
alignment, gives the voltage (Fig 18).

:func:`fit_drift` reads that chart as a statistician would: the ordinary least-squares line
V(t) = a + b t through the samples, with

    b = Σ (t_i − t̄)(V_i − V̄) / S_tt,    S_tt = Σ (t_i − t̄)²,
    s² = Σ (V_i − a − b t_i)² / (n − 2),   SE(b) = s / √S_tt,

and converts the slope with the system scale factor k (test-point volts per radian of the
opened loop's angle): ε = b / k rad/s, SE(ε) = SE(b) / |k|, both also in °/h.

What the standard error assumes. SE(b) = s/√S_tt is honest for independent residuals of
equal variance: the chart's preamplifier noise. It is *not* honest for the gyro's short-term
drift (Table II), a correlated process: its integral curves the chart, the residuals about
the line are strongly autocorrelated, and s/√S_tt then neither measures the wander nor
shrinks as it should with the run length. The slope is the drift averaged over the run with
the parabolic weight 6 t (L − t)/L³; its spread about the gyro's long-run drift follows from
the process's σ and correlation time (:func:`app.stats.gauss_markov.slope_average_variance`,
≈ σ √(2.4 T / L) for runs long against T), and the run length a wanted resolution needs
from :func:`app.stats.gauss_markov.run_length_for_resolution`. Nor does SE(b) cover what the
run also measures besides the drift (Earth-rate coupling of the azimuth error, latitude error
and misalignments, thesis IV).

Examples
--------
>>> import numpy as np
>>> t = np.arange(0.0, 601.0, 1.0)
>>> k = -4.9475  # V/rad: the east accelerometer's 4.9475 V/g, sensing −1 g per rad of θ_N
>>> fit = fit_drift(t, 1e-3 + 2e-7 * t, scale_v_per_rad=k)
>>> round(fit.drift_deg_per_h, 5), fit.drift_std_error_deg_per_h < 1e-9
(-0.00834, True)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from app.physics.units import DEG_PER_H_RAD_S
from app.stats._validation import check_finite

__all__ = ["DriftFit", "fit_drift"]


@dataclass(frozen=True)
class DriftFit:
    """Least-squares line through a drift run's strip-chart samples, and the drift it gives.

    Parameters
    ----------
    slope_v_per_s : float
        Slope b of the fitted line, V/s.
    slope_std_error_v_per_s : float
        Standard error of the slope, V/s.
    intercept_v : float
        Intercept a (the line at t = 0), V.
    residual_sigma_v : float
        Residual standard deviation s (n − 2 degrees of freedom), V.
    samples : int
        Number of samples n.
    drift_rad_s : float
        Drift rate b / k, rad/s.
    drift_std_error_rad_s : float
        Its standard error SE(b) / |k|, rad/s.
    drift_deg_per_h : float
        Drift rate, °/h.
    drift_std_error_deg_per_h : float
        Its standard error, °/h.
    """

    slope_v_per_s: float
    slope_std_error_v_per_s: float
    intercept_v: float
    residual_sigma_v: float
    samples: int
    drift_rad_s: float
    drift_std_error_rad_s: float
    drift_deg_per_h: float
    drift_std_error_deg_per_h: float


def fit_drift(
    time_s: Sequence[float] | npt.NDArray[np.float64],
    volts: Sequence[float] | npt.NDArray[np.float64],
    scale_v_per_rad: float,
) -> DriftFit:
    """Fit the drift run's chart and convert the slope to a drift rate (thesis VI.A.2 step 4).

    Parameters
    ----------
    time_s : array_like
        Sample times, s (at least three, not all equal).
    volts : array_like
        Test-point voltages at those times, V.
    scale_v_per_rad : float
        System scale factor k: test-point volts per radian of the opened loop's angle
        (e.g. −g × accelerometer V per m/s² for the north gyro's east accelerometer, the
        control-transformer gradient for the azimuth gyro); nonzero.

    Returns
    -------
    DriftFit
        Slope, its standard error, and the drift rate with its standard error.

    Raises
    ------
    ValueError
        Mismatched, too short or non-finite samples, constant times, or a zero scale factor.

    Examples
    --------
    >>> fit = fit_drift([0.0, 1.0, 2.0, 3.0], [0.0, 1.1, 1.9, 3.0], scale_v_per_rad=2.0)
    >>> round(fit.slope_v_per_s, 6), round(fit.slope_std_error_v_per_s, 6)
    (0.98, 0.042426)
    >>> round(fit.drift_rad_s, 6)
    0.49
    """
    t = np.asarray(time_s, dtype=np.float64)
    v = np.asarray(volts, dtype=np.float64)
    if t.ndim != 1 or v.shape != t.shape:
        raise ValueError(
            f"time_s and volts must be 1-D of equal length, got shapes {t.shape} and {v.shape}"
        )
    n = int(t.size)
    if n < 3:
        raise ValueError(f"a drift fit needs at least 3 samples, got {n}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
        raise ValueError("time_s and volts must be finite")
    k = check_finite("scale_v_per_rad", scale_v_per_rad)
    if k == 0.0:
        raise ValueError("scale_v_per_rad must be nonzero")
    dt = t - t.mean()
    s_tt = float(dt @ dt)
    if s_tt <= 0.0:
        raise ValueError("time_s must not be all equal")
    v_mean = float(v.mean())
    slope = float(dt @ (v - v_mean)) / s_tt
    intercept = v_mean - slope * float(t.mean())
    resid = v - (intercept + slope * t)
    sigma = math.sqrt(float(resid @ resid) / (n - 2))
    se = sigma / math.sqrt(s_tt)
    drift = slope / k
    drift_se = se / abs(k)
    return DriftFit(
        slope_v_per_s=slope,
        slope_std_error_v_per_s=se,
        intercept_v=intercept,
        residual_sigma_v=sigma,
        samples=n,
        drift_rad_s=drift,
        drift_std_error_rad_s=drift_se,
        drift_deg_per_h=drift / DEG_PER_H_RAD_S,
        drift_std_error_deg_per_h=drift_se / DEG_PER_H_RAD_S,
    )
