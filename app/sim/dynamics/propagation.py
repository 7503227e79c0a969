"""Exact propagation of the linear loops under constant inputs.

States evolve exactly under constant inputs (matrix exponential of the physics state-space
models, no fixed-step integration; :func:`discretize` caches the transition per model and
step, and ``tests/sim/test_dynamics.py`` checks it against
:func:`app.physics.response.alignment_response`). :func:`trajectory` samples the same exact
solution at equal intervals.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from app.physics.loops import LoopModel
from app.physics.response import power_orbit
from app.sim.dynamics.models import FloatArray

__all__ = ["discretize", "evolve", "trajectory"]

_DISCRETE_CACHE: dict[tuple[bytes, bytes, float], tuple[FloatArray, FloatArray]] = {}
_CACHE_LIMIT = 4096


def discretize(model: LoopModel, duration_s: float) -> tuple[FloatArray, FloatArray]:
    """Exact discretisation of ẋ = A x + B u over ``duration_s``: x⁺ = Φ x + Γ u.

    Φ and Γ come from one matrix exponential of [[A, B], [0, 0]]·t (the same exact solution
    as :func:`app.physics.response.constant_input_response`, with the input kept symbolic
    so the pair can be cached per model and step: the bench's manual actions reuse a few
    fixed steps, and every LAPACK call saved matters when a 1000-event replay must take well
    under a second).

    Parameters
    ----------
    model : LoopModel
        The loop (its A and B).
    duration_s : float
        Step, s (> 0).

    Returns
    -------
    tuple of numpy.ndarray
        (Φ, Γ), shapes (n, n) and (n, m).
    """
    key = (model.a.tobytes(), model.b.tobytes(), float(duration_s))
    hit = _DISCRETE_CACHE.get(key)
    if hit is not None:
        return hit
    n, m = model.b.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n] = model.a
    big[:n, n:] = model.b
    e = np.asarray(expm(big * duration_s), dtype=np.float64)
    pair = (np.ascontiguousarray(e[:n, :n]), np.ascontiguousarray(e[:n, n:]))
    if len(_DISCRETE_CACHE) >= _CACHE_LIMIT:
        _DISCRETE_CACHE.clear()
    _DISCRETE_CACHE[key] = pair
    return pair


def evolve(model: LoopModel, x0: FloatArray, u: FloatArray, duration_s: float) -> FloatArray:
    """State after ``duration_s`` under constant inputs (exact: x = Φ x0 + Γ u).

    Parameters
    ----------
    model : LoopModel
        The loop.
    x0 : numpy.ndarray
        Initial state.
    u : numpy.ndarray
        Constant inputs.
    duration_s : float
        Time, s (≥ 0).

    Returns
    -------
    numpy.ndarray
        x(duration_s).
    """
    x0 = np.asarray(x0, dtype=np.float64)
    if duration_s <= 0.0:
        return x0.copy()
    phi, gamma = discretize(model, duration_s)
    return np.asarray(phi @ x0 + gamma @ np.asarray(u, dtype=np.float64), dtype=np.float64)


def trajectory(
    model: LoopModel, x0: FloatArray, u: FloatArray, sample_interval_s: float, n_samples: int
) -> FloatArray:
    """States at t = 0, Δt, …, (n − 1)Δt under constant inputs (exact).

    The cached one-step pair (Φ, Γ) of :func:`discretize`, with Γu appended as a column,
    propagated by the physics library's :func:`app.physics.response.power_orbit` (the one
    repeated-doubling propagation).

    Parameters
    ----------
    model : LoopModel
        The loop.
    x0 : numpy.ndarray
        Initial state.
    u : numpy.ndarray
        Constant inputs.
    sample_interval_s : float
        Δt, s (> 0).
    n_samples : int
        Number of samples (≥ 1).

    Returns
    -------
    numpy.ndarray
        Shape (n_samples, n); row k is x(kΔt).
    """
    phi, gamma = discretize(model, sample_interval_s)
    n = phi.shape[0]
    step = np.eye(n + 1)
    step[:n, :n] = phi
    step[:n, n] = gamma @ np.asarray(u, dtype=np.float64)
    z0 = np.append(np.asarray(x0, dtype=np.float64), 1.0)
    return power_orbit(step, z0, n_samples)[:, :n]
