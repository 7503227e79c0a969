"""Level and gyrocompass loops: gain design, error sources and linear state-space models.

This package defines the sign and frame conventions used by the whole physics layer. Its
modules: :mod:`~app.physics.loops.gains` (gain design, 5.65–5.70),
:mod:`~app.physics.loops.sources` (error sources, the latitude check and the Earth-rate errors
of 5.1–5.10) and :mod:`~app.physics.loops.models` (state-space models, steady states,
characteristic polynomials and roots, transfer functions). Every public name is re-exported
here, so ``from app.physics.loops import X`` works for all of them.

Conventions
-----------
Frames
    L is the local-level frame at the site, axes north, east, down (NED, right-handed). The
    Earth rate in L is Ω_L = Ω (cos φ, 0, −sin φ) (thesis Fig 7: the azimuth gyro senses
    −Ω sin φ). P is the platform (stable element) frame defined by the accelerometer axes.
Platform error angles
    The small rotation of P relative to L, as a rotation vector (θ_N, θ_E, ψ) about the north,
    east and down axes (right-handed):

    * θ_N, tilt about the north/south axis: the east accelerometer senses −g sin θ_N
      (thesis IV.A); its level loop is the *north/south* loop;
    * θ_E, tilt about the east/west axis: the north accelerometer senses +g sin θ_E;
    * ψ, azimuth error: the platform is turned clockwise seen from above (east of north) by ψ,
      and the east gyro senses −Ω cos φ sin ψ (thesis IV.B).
Error sources (all constant, thesis Figs 12–13)
    Accelerometer biases add to the accelerometer outputs (A_BE to the east one, which feeds the
    N/S loop; A_BN to the north one, E/W loop). Gyro drifts ε add to the rate at which the
    platform turns about that gyro's axis. The latitude error δφ is *set latitude − true
    latitude*: Earth rate is compensated for φ + δφ. The interaxis coupling angles λ_a, λ_n,
    λ_e (thesis 5.5–5.10) turn a gyro input axis about the down, north and east axes; λ_a has
    the sense of ψ (it "behaves like an azimuth error", 5.5), λ_n and λ_e the senses that make
    the first-order terms 5.6, 5.8, 5.9 come out as printed.
Earth-rate errors δω (thesis 5.1–5.10)
    The rate of P relative to L, about each axis, caused by a source while the platform is
    otherwise aligned. They enter the loops as constant inputs (:func:`earth_rate_errors`). The
    printed expressions are used as they stand, except 5.2: the thesis prints
    δω_N = −(ψ₀²/2) Ω cos φ but its own 5.13 and 5.20 use +; the geometry (a platform turned by
    ψ₀ whose north gyro is torqued with Ω cos φ turns at Ω cos φ (1 − cos ψ₀) relative to L)
    gives +, which is used here. 5.1 (δω_E = ψ₀ Ω cos φ) is not a separate input: it is the
    Ω cos φ·ψ term of the state equations, with ψ(0) = ψ₀.

State-space realisation (DESIGN.md §3; v is the integrated accelerometer output)
    N/S level loop, x = (v, θ_N), u = (A_BE, w_N)::

        v̇  = −g θ_N − K_bN v + A_BE
        θ̇_N = (K_RN/R) v + w_N,                 w_N = ε_N + δω_N

    E/W level + gyrocompass loop, x = (v, θ_E, ψ), u = (A_BN, w_E, w_AZ)::

        v̇  = g θ_E − K_bE v + A_BN
        θ̇_E = −(K_RE/R) v + Ω cos φ ψ + w_E,     w_E = ε_E + δω_E
        ψ̇  = −(K_RE K_N/(R cos φ)) v + w_AZ,     w_AZ = ε_AZ + δω_AZ

    with characteristic polynomials s² + K_bN s + ω₀² K_RN and
    ρ = s³ + K_bE s² + ω₀² K_RE s + ω₀² K_RE K_N Ω (thesis 4.4, 4.5). Initial tilts and azimuth
    are initial states (v(0) = 0). Every transfer function of thesis 5.11–5.17, 5.25–5.34 and
    5.45–5.54 follows from this realisation (tests/physics/test_loops.py), with one sign
    difference: the thesis's accelerometer-bias transfer functions of the E/W loop (5.25,
    5.49) have the opposite sign, i.e. the thesis quotes θ_E1ss = +A_BN/g (5.35) where a north
    accelerometer reading g θ_E + A_BN is nulled by θ_E = −A_BN/g.

Examples
--------
>>> from app.physics.earth import earth_model
>>> gains = design_loop_gains(earth_model("bott1971"))
>>> round(gains.k_rn), round(gains.k_bn, 2), round(gains.k_re, 3)
(6898, 0.2, 2.555)
"""

from __future__ import annotations

from app.physics.loops.gains import LoopGains, design_loop_gains
from app.physics.loops.models import (
    EAST_WEST_INPUTS,
    EAST_WEST_STATES,
    NORTH_SOUTH_INPUTS,
    NORTH_SOUTH_STATES,
    LoopInputs,
    LoopModel,
    LoopRoots,
    TransferFunction,
    characteristic_polynomial,
    east_west_gyrocompass_model,
    initial_condition_transfer_function,
    initial_states,
    loop_inputs,
    loop_roots,
    north_south_level_model,
    steady_state,
    transfer_function,
)
from app.physics.loops.sources import (
    MAX_LATITUDE_DEG,
    EarthRateErrors,
    ErrorSources,
    check_latitude_deg,
    earth_rate_errors,
)

__all__ = [
    "EAST_WEST_INPUTS",
    "EAST_WEST_STATES",
    "MAX_LATITUDE_DEG",
    "NORTH_SOUTH_INPUTS",
    "NORTH_SOUTH_STATES",
    "EarthRateErrors",
    "ErrorSources",
    "LoopGains",
    "LoopInputs",
    "LoopModel",
    "LoopRoots",
    "TransferFunction",
    "characteristic_polynomial",
    "check_latitude_deg",
    "design_loop_gains",
    "earth_rate_errors",
    "east_west_gyrocompass_model",
    "initial_condition_transfer_function",
    "initial_states",
    "loop_inputs",
    "loop_roots",
    "north_south_level_model",
    "steady_state",
    "transfer_function",
]
