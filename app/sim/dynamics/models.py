"""The bench's loop models per mode and the constant inputs of its error sources.

Which state matrix applies depends on the mode (:class:`LoopMatrices`):

``align``
    the physics models themselves, :func:`app.physics.loops.north_south_level_model` and
    :func:`app.physics.loops.east_west_gyrocompass_model` (thesis Figs 10–13, 4.4–4.6);
``navigate``
    *adapter*: the same loops with the alignment gains removed — the undamped Schuler loops
    of thesis Fig 8 / eq 4.1 (K_R = 1, K_b = 0) and no gyrocompass input (K_N = 0). The
    physics :class:`~app.physics.loops.LoopGains` rejects zero gains, so these matrices are
    built here as :class:`~app.physics.loops.LoopModel` values;
gyro bias (switch S1, thesis Fig 16)
    *adapter*: the loop under test opened: the accelerometer signal no longer torques the gyro.

Constant inputs are the accelerometer biases and the gyro drifts plus the Earth-rate errors
of thesis 5.1–5.10, evaluated by :func:`app.physics.loops.earth_rate_errors` once per gyro
(each gyro has its own input-axis misalignments; the physics sources share λ_a, λ_n, λ_e
between gyro pairs). After the 90° slew the physics expressions, written for a platform
pointing north, do not apply; :func:`slewed_rate_errors` then evaluates the same Earth-rate
geometry exactly (ω_LP = U⁻¹c − Cᵀ Ω_L, as in :mod:`app.physics.response`'s nonlinear model)
and removes the first-order ψ term already in the state matrix. For a platform pointing north
it reproduces :func:`~app.physics.loops.earth_rate_errors` (``tests/sim/test_dynamics.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from app.physics.loops import (
    EAST_WEST_INPUTS,
    EAST_WEST_STATES,
    NORTH_SOUTH_INPUTS,
    NORTH_SOUTH_STATES,
    ErrorSources,
    LoopGains,
    LoopModel,
    check_latitude_deg,
    earth_rate_errors,
    east_west_gyrocompass_model,
    north_south_level_model,
)
from app.physics.response import gyro_input_axes
from app.sim.geometry import rot_z

__all__ = [
    "GyroErrors",
    "LoopMatrices",
    "north_aligned_inputs",
    "slewed_rate_errors",
    "world_inputs",
]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class GyroErrors:
    """The error sources acting on the platform now, in platform axes (SI).

    Parameters
    ----------
    accel_bias_m_s2 : tuple of float
        Biases of the (north, east, vertical) accelerometers, m/s².
    gyro_drift_rad_s : tuple of float
        Drifts of the (north, east, azimuth) gyros, rad/s.
    gyro_misalignment_rad : tuple of tuple of float
        Per gyro input-axis misalignments, see :class:`app.sim.platform.PlatformUnit`.
    latitude_error_rad : float
        Set minus true latitude, rad.
    """

    accel_bias_m_s2: tuple[float, ...]
    gyro_drift_rad_s: tuple[float, ...]
    gyro_misalignment_rad: tuple[tuple[float, float], ...]
    latitude_error_rad: float

    def per_gyro_sources(
        self, azimuth_rad: float
    ) -> tuple[ErrorSources, ErrorSources, ErrorSources]:
        """Physics error sources carrying each gyro's own misalignments (north, east, azimuth).

        ``azimuth_rad`` (the current ψ) enters the north gyro's sources as ψ₀ of thesis 5.2.
        """
        (na, ne), (ea, en), (ae, an) = self.gyro_misalignment_rad
        dphi = self.latitude_error_rad
        return (
            ErrorSources(
                latitude_error_rad=dphi,
                lambda_a_rad=na,
                lambda_e_rad=ne,
                initial_azimuth_rad=azimuth_rad,
            ),
            ErrorSources(lambda_a_rad=ea, lambda_n_rad=en),
            ErrorSources(latitude_error_rad=dphi, lambda_e_rad=ae, lambda_n_rad=an),
        )


@dataclass(frozen=True, eq=False)
class LoopMatrices:
    """State-space models of every mode at one site (see the module docstring).

    Parameters
    ----------
    latitude_deg : float
        True site latitude, degrees.
    gains : LoopGains
        Alignment gains and Earth model.
    align_ns, align_ew : LoopModel
        Physics alignment models.
    navigate_ns, navigate_ew : LoopModel
        Schuler (navigate) loops.
    open_ns, open_ew : LoopModel
        Navigate with the N/S or E/W loop opened by switch S1 (gyro bias).
    """

    latitude_deg: float
    gains: LoopGains
    align_ns: LoopModel
    align_ew: LoopModel
    navigate_ns: LoopModel
    navigate_ew: LoopModel
    open_ns: LoopModel
    open_ew: LoopModel

    @classmethod
    def build(cls, latitude_deg: float, gains: LoopGains) -> LoopMatrices:
        """Build the models for a true latitude and the alignment gains."""
        phi = check_latitude_deg(latitude_deg)
        g = gains.earth.gravity_m_s2
        r = gains.earth.earth_radius_m
        om_c = gains.earth.earth_rate_rad_s * math.cos(phi)

        def ns(a: list[list[float]], name: str) -> LoopModel:
            return LoopModel(name, NORTH_SOUTH_STATES, NORTH_SOUTH_INPUTS, np.array(a), np.eye(2))

        def ew(a: list[list[float]], name: str) -> LoopModel:
            return LoopModel(name, EAST_WEST_STATES, EAST_WEST_INPUTS, np.array(a), np.eye(3))

        return cls(
            latitude_deg=latitude_deg,
            gains=gains,
            align_ns=north_south_level_model(gains),
            align_ew=east_west_gyrocompass_model(latitude_deg, gains),
            navigate_ns=ns([[0.0, -g], [1.0 / r, 0.0]], "north_south_navigate"),
            navigate_ew=ew(
                [[0.0, g, 0.0], [-1.0 / r, 0.0, om_c], [0.0, 0.0, 0.0]], "east_west_navigate"
            ),
            open_ns=ns([[0.0, -g], [0.0, 0.0]], "north_south_gyro_bias"),
            open_ew=ew([[0.0, g, 0.0], [0.0, 0.0, om_c], [0.0, 0.0, 0.0]], "east_west_gyro_bias"),
        )


def north_aligned_inputs(
    latitude_deg: float, errors: GyroErrors, azimuth_rad: float, gains: LoopGains
) -> tuple[FloatArray, FloatArray]:
    """Constant loop inputs for a platform pointing north (thesis Figs 12–13, 5.1–5.10).

    Parameters
    ----------
    latitude_deg : float
        True latitude, degrees.
    errors : GyroErrors
        Error sources now.
    azimuth_rad : float
        Current azimuth error ψ (enters 5.2).
    gains : LoopGains
        Supplies the Earth model.

    Returns
    -------
    tuple of numpy.ndarray
        u_ns = (A_BE, ε_N + δω_N), u_ew = (A_BN, ε_E + δω_E, ε_AZ + δω_AZ).
    """
    src_n, src_e, src_az = errors.per_gyro_sources(azimuth_rad)
    earth = gains.earth
    d_n = earth_rate_errors(latitude_deg, src_n, earth).north_rad_s
    d_e = earth_rate_errors(latitude_deg, src_e, earth).east_rad_s
    d_az = earth_rate_errors(latitude_deg, src_az, earth).azimuth_rad_s
    b_n, b_e, _ = errors.accel_bias_m_s2
    e_n, e_e, e_az = errors.gyro_drift_rad_s
    return (
        np.array([b_e, e_n + d_n]),
        np.array([b_n, e_e + d_e, e_az + d_az]),
    )


def slewed_rate_errors(
    latitude_deg: float,
    errors: GyroErrors,
    heading_rad: float,
    azimuth_rad: float,
    gains: LoopGains,
) -> FloatArray:
    """Earth-rate errors of a level platform at a nominal heading, along the nominal axes.

    The computer torques each gyro with the Earth rate expected along its nominal input axis
    at the *set* latitude; the platform, turned by ψ from its nominal heading and with
    misaligned gyro input axes U (:func:`app.physics.response.gyro_input_axes`), then turns
    relative to the local-level frame at ω_LP = U⁻¹ c − Cᵀ Ω_L (thesis 5.1–5.10 without the
    small-angle expansion). The components are taken along the platform's own axes (what its
    accelerometers sense, the + sign of 5.2 adopted by :mod:`app.physics.loops`) and laid out
    along the nominal world axes. The first-order ψ Ω cos φ term about east (5.1), which the
    loop state matrices carry, is removed.

    Parameters
    ----------
    latitude_deg : float
        True latitude, degrees.
    errors : GyroErrors
        Supplies the misalignments and the latitude error.
    heading_rad : float
        Nominal heading of the platform's north axis, rad (0 or π/2).
    azimuth_rad : float
        Azimuth error ψ, rad.
    gains : LoopGains
        Supplies Ω.

    Returns
    -------
    numpy.ndarray
        (δω_N, δω_E, δω_AZ) along the nominal world axes, rad/s.
    """
    phi = check_latitude_deg(latitude_deg)
    om = gains.earth.earth_rate_rad_s
    phi_set = phi + errors.latitude_error_rad
    omega_true = om * np.array([math.cos(phi), 0.0, -math.sin(phi)])
    omega_set = om * np.array([math.cos(phi_set), 0.0, -math.sin(phi_set)])
    src = errors.per_gyro_sources(0.0)
    u = np.vstack([gyro_input_axes(s)[i] for i, s in enumerate(src)])
    nominal = rot_z(heading_rad)
    c = rot_z(heading_rad + azimuth_rad)
    command = nominal.T @ omega_set
    w_lp = np.linalg.solve(u, command) - c.T @ omega_true
    # Platform-axis rates, laid out along the nominal axes: what each accelerometer senses.
    w_world = nominal @ w_lp
    w_world[1] -= om * math.cos(phi) * azimuth_rad
    return np.asarray(w_world, dtype=np.float64)


def world_inputs(
    latitude_deg: float,
    errors: GyroErrors,
    heading_rad: float,
    azimuth_rad: float,
    gains: LoopGains,
) -> tuple[FloatArray, FloatArray]:
    """Constant inputs of the world-frame loops for a nominal heading of 0 or 90°.

    Heading 0: :func:`north_aligned_inputs` (the physics). Heading 90° (after the slew of the
    east-gyro test, thesis VI.A.2.b): the platform's north axis points east and its east axis
    south, so the world N/S loop is driven by −ε_E and sensed by the north accelerometer, the
    world E/W loop by +ε_N and sensed by the (south-pointing) east accelerometer.

    Parameters
    ----------
    latitude_deg : float
        True latitude, degrees.
    errors : GyroErrors
        Error sources now.
    heading_rad : float
        Nominal heading, rad (0 or π/2).
    azimuth_rad : float
        Azimuth error ψ, rad.
    gains : LoopGains
        Supplies the Earth model.

    Returns
    -------
    tuple of numpy.ndarray
        u_ns, u_ew in the order of the physics models' inputs.
    """
    if abs(heading_rad) < 1e-12:
        return north_aligned_inputs(latitude_deg, errors, azimuth_rad, gains)
    d = slewed_rate_errors(latitude_deg, errors, heading_rad, azimuth_rad, gains)
    b_n, b_e, _ = errors.accel_bias_m_s2
    e_n, e_e, e_az = errors.gyro_drift_rad_s
    h = rot_z(heading_rad)
    drift_world = h @ np.array([e_n, e_e, e_az])
    # Accelerometer outputs in the sense of the physics loops: the N/S loop's sensor reads
    # −g θ_N + A along world east, the E/W loop's reads +g θ_E + A along world north.
    bias_world = h @ np.array([b_n, b_e, 0.0])
    return (
        np.array([bias_world[1], drift_world[0] + d[0]]),
        np.array([bias_world[0], drift_world[1] + d[1], drift_world[2] + d[2]]),
    )
