"""Exact propagation of the linear loops under piecewise-constant gyro drift.

Time-varying gyro drift (the short-term drift process of :mod:`app.sim.platform`) enters as
piecewise-constant inputs: :func:`evolve_piecewise` is the exact solution for inputs held
constant over equal sub-steps (each the process's exact average over its sub-step), with
the sum Σ Φ^{k−1−i} Γ u_i taken from a cached stack of Φ^j Γ; :func:`drift_input_maps` says
how each gyro's drift enters each loop's inputs at the nominal heading.
"""

from __future__ import annotations

import numpy as np

from app.physics.loops import LoopModel
from app.sim.dynamics.models import FloatArray
from app.sim.dynamics.propagation import _CACHE_LIMIT, discretize, trajectory
from app.sim.geometry import rot_z

__all__ = ["drift_input_maps", "evolve_piecewise", "trajectory_piecewise"]


def drift_input_maps(heading_rad: float) -> tuple[FloatArray, FloatArray]:
    """How the gyros' drifts enter the loops' inputs at a nominal heading (0 or 90°).

    :func:`world_inputs` is affine in the drifts (ε_N, ε_E, ε_AZ): u_ns = u_ns(0) + L_ns ε,
    u_ew = u_ew(0) + L_ew ε. Heading 0: ε_N drives the N/S loop, ε_E and ε_AZ the E/W loop;
    heading 90°: the drifts laid out along the world axes by the heading rotation.

    Parameters
    ----------
    heading_rad : float
        Nominal heading, rad (0 or π/2).

    Returns
    -------
    tuple of numpy.ndarray
        (L_ns, shape (2, 3); L_ew, shape (3, 3)).

    Examples
    --------
    >>> l_ns, l_ew = drift_input_maps(0.0)
    >>> l_ns.tolist(), l_ew[1:].tolist()
    ([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    """
    h = np.eye(3) if abs(heading_rad) < 1e-12 else rot_z(heading_rad)
    l_ns = np.zeros((2, 3))
    l_ew = np.zeros((3, 3))
    l_ns[1] = h[0]
    l_ew[1] = h[1]
    l_ew[2] = h[2]
    return l_ns, l_ew


_STACK_CACHE: dict[tuple[bytes, bytes, float, int], tuple[FloatArray, FloatArray]] = {}


def _stack(model: LoopModel, step_s: float, k: int) -> tuple[FloatArray, FloatArray]:
    """(Φ^k, [Φ^{k−1}Γ, …, ΦΓ, Γ]) for k equal steps, cached per model, step and k."""
    key = (model.a.tobytes(), model.b.tobytes(), float(step_s), int(k))
    hit = _STACK_CACHE.get(key)
    if hit is not None:
        return hit
    phi, gamma = discretize(model, step_s)
    n, m = gamma.shape
    stack = np.empty((k, n, m))
    acc = gamma.copy()
    for j in range(k - 1, -1, -1):
        stack[j] = acc
        acc = phi @ acc
    power = np.linalg.matrix_power(phi, k)
    pair = (np.ascontiguousarray(power), stack)
    if len(_STACK_CACHE) >= _CACHE_LIMIT:
        _STACK_CACHE.clear()
    _STACK_CACHE[key] = pair
    return pair


def evolve_piecewise(
    model: LoopModel, x0: FloatArray, inputs: FloatArray, step_s: float
) -> FloatArray:
    """State after k equal sub-steps with the input held constant over each (exact).

    x_k = Φ^k x_0 + Σ_{i<k} Φ^{k−1−i} Γ u_i, Φ and Γ from :func:`discretize`.

    Parameters
    ----------
    model : LoopModel
        The loop.
    x0 : numpy.ndarray
        Initial state.
    inputs : numpy.ndarray
        Inputs u_i of the sub-steps, shape (k, m).
    step_s : float
        Sub-step, s (> 0).

    Returns
    -------
    numpy.ndarray
        x after k sub-steps.

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops import design_loop_gains
    >>> from app.sim.dynamics import LoopMatrices, evolve
    >>> m = LoopMatrices.build(40.0, design_loop_gains(earth_model())).align_ns
    >>> u = np.array([[0.0, 1e-7]] * 4)
    >>> a = evolve_piecewise(m, np.zeros(2), u, 15.0)
    >>> bool(np.allclose(a, evolve(m, np.zeros(2), u[0], 60.0), rtol=1e-12, atol=0.0))
    True
    """
    u = np.asarray(inputs, dtype=np.float64)
    k = u.shape[0]
    power, stack = _stack(model, step_s, k)
    total = np.einsum("inm,im->n", stack, u)  # Σ_i (Φ^{k−1−i} Γ) u_i
    return np.asarray(power @ np.asarray(x0, dtype=np.float64) + total, dtype=np.float64)


_STEP_RESPONSE_CACHE: dict[tuple[bytes, bytes, float, int], FloatArray] = {}


def _step_response(model: LoopModel, sample_interval_s: float, n: int) -> FloatArray:
    """R(m) = Σ_{i<m} Φ^i Γ for m = 0 … n − 1 (unit-step responses), cached."""
    key = (model.a.tobytes(), model.b.tobytes(), float(sample_interval_s), int(n))
    hit = _STEP_RESPONSE_CACHE.get(key)
    if hit is not None:
        return hit
    phi, gamma = discretize(model, sample_interval_s)
    out = np.empty((n, *gamma.shape))
    out[0] = 0.0
    for m in range(1, n):
        out[m] = phi @ out[m - 1] + gamma
    if len(_STEP_RESPONSE_CACHE) >= _CACHE_LIMIT:
        _STEP_RESPONSE_CACHE.clear()
    _STEP_RESPONSE_CACHE[key] = out
    return out


def trajectory_piecewise(
    model: LoopModel,
    x0: FloatArray,
    u: FloatArray,
    block_inputs: FloatArray,
    block_starts: list[int],
    sample_interval_s: float,
    n_samples: int,
) -> FloatArray:
    """Samples under a base input plus extra inputs held constant over blocks of samples.

    Between samples j and j + 1 the input is u + d_b, b the block containing j (block b
    starts at sample ``block_starts[b]``, the first at 0). By superposition the samples are
    :func:`trajectory` under u plus Σ_b R(k − s_b)(d_b − d_{b−1}), R(m) = Σ_{i<m} Φ^i Γ the
    cached step response (exact for such inputs).

    Parameters
    ----------
    model : LoopModel
        The loop.
    x0 : numpy.ndarray
        Initial state.
    u : numpy.ndarray
        Base input.
    block_inputs : numpy.ndarray
        Extra input d_b of each block, shape (blocks, m).
    block_starts : list of int
        First sample of each block (increasing, the first 0).
    sample_interval_s : float
        Δt, s.
    n_samples : int
        Number of samples.

    Returns
    -------
    numpy.ndarray
        Shape (n_samples, n).

    Examples
    --------
    >>> from app.physics.earth import earth_model
    >>> from app.physics.loops import design_loop_gains
    >>> from app.sim.dynamics import LoopMatrices
    >>> m = LoopMatrices.build(40.0, design_loop_gains(earth_model())).open_ns
    >>> x = trajectory_piecewise(m, np.zeros(2), np.zeros(2), np.array([[0.0, 1.0], [0.0, 3.0]]),
    ...                          [0, 2], 1.0, 5)
    >>> [round(float(v), 9) for v in x[:, 1]]  # θ integrates the drift: 1 per step, then 3
    [0.0, 1.0, 2.0, 5.0, 8.0]
    """
    xs = trajectory(model, x0, u, sample_interval_s, n_samples).copy()
    resp = _step_response(model, sample_interval_s, n_samples)
    d = np.asarray(block_inputs, dtype=np.float64)
    prev = np.zeros(d.shape[1])
    for start, extra in zip(block_starts, d, strict=True):
        delta = extra - prev
        prev = extra
        if start < n_samples and np.any(delta):
            xs[start:] += resp[: n_samples - start] @ delta
    return xs
