"""Platform error dynamics on the bench: a thin adapter over :mod:`app.physics`.

The bench keeps the stable element's small errors in the local-level frame (conventions of
:mod:`app.physics.loops`): N/S loop states x_ns = (v, θ_N), E/W + gyrocompass states
x_ew = (v, θ_E, ψ), with ψ measured from the *nominal* heading (0°, or 90° after the slew of
the east-gyro test). States evolve exactly under constant inputs (matrix exponential of the physics state-space
models, no fixed-step integration; :func:`discretize` caches the transition per model and
step, and ``tests/sim/test_dynamics.py`` checks it against
:func:`app.physics.response.alignment_response`).

Its modules:

* :mod:`~app.sim.dynamics.models` — the state matrix of each mode (:class:`LoopMatrices`),
  the error sources acting now (:class:`GyroErrors`) and the constant loop inputs they make
  (:func:`world_inputs`, :func:`north_aligned_inputs`, :func:`slewed_rate_errors`);
* :mod:`~app.sim.dynamics.propagation` — exact propagation under constant inputs
  (:func:`discretize`, :func:`evolve`, :func:`trajectory`);
* :mod:`~app.sim.dynamics.piecewise` — exact propagation under piecewise-constant drift
  (:func:`drift_input_maps`, :func:`evolve_piecewise`, :func:`trajectory_piecewise`);
* :mod:`~app.sim.dynamics.nonlinear` — the finite-angle loops beyond the small-angle
  thresholds (:data:`NONLINEAR_AZIMUTH_RAD`, :func:`needs_nonlinear`,
  :func:`nonlinear_evolve`, :func:`nonlinear_trajectory`).

Every public name is re-exported here, so ``from app.sim.dynamics import X`` works for all
of them.

Examples
--------
>>> from app.physics.earth import earth_model
>>> from app.physics.loops import design_loop_gains
>>> m = LoopMatrices.build(40.0, design_loop_gains(earth_model()))
>>> m.navigate_ns.a.tolist()[0]
[0.0, -9.80665]
"""

from __future__ import annotations

from app.sim.dynamics.models import (
    GyroErrors,
    LoopMatrices,
    north_aligned_inputs,
    slewed_rate_errors,
    world_inputs,
)
from app.sim.dynamics.nonlinear import (
    NONLINEAR_AZIMUTH_RAD,
    NONLINEAR_TILT_RAD,
    needs_nonlinear,
    nonlinear_derivative,
    nonlinear_evolve,
    nonlinear_trajectory,
    stable_element_angles,
    stable_element_dcm,
)
from app.sim.dynamics.piecewise import drift_input_maps, evolve_piecewise, trajectory_piecewise
from app.sim.dynamics.propagation import discretize, evolve, trajectory

__all__ = [
    "NONLINEAR_AZIMUTH_RAD",
    "NONLINEAR_TILT_RAD",
    "GyroErrors",
    "LoopMatrices",
    "discretize",
    "drift_input_maps",
    "evolve",
    "evolve_piecewise",
    "needs_nonlinear",
    "nonlinear_derivative",
    "nonlinear_evolve",
    "nonlinear_trajectory",
    "north_aligned_inputs",
    "slewed_rate_errors",
    "stable_element_angles",
    "stable_element_dcm",
    "trajectory",
    "trajectory_piecewise",
    "world_inputs",
]
