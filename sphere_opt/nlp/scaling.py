"""Variable scaling: ``x = s * z`` with s from the bounds where there are bounds, else from the
guess.

* torques (as controls or states): the larger magnitude of the torque bounds;
* torque rates: the slew limit;
* every other state: the largest magnitude it takes along the guess, floored at ``floor`` so
  that a state the guess holds at zero (a pendulum angle) still gets a sensible unit;
* the final time: its guess.

The scales are NLP parameters, so a new guess changes them without a rebuild.
"""
from __future__ import annotations

import numpy as np

from ..core.problem import Problem


def scales(problem: Problem, X: np.ndarray, continuous: bool, T: float, floor: float = 1.0):
    """(sz, sw, sT) for states ``X`` (nx, n) sampled along the guess."""
    b = problem.bounds
    s_tau = max(abs(b.tau[0]), abs(b.tau[1]))
    nu = problem.model.nu
    sx = np.maximum(np.max(np.abs(X), axis=1), floor)
    if problem.model.quat_slice is not None:
        sx[problem.model.quat_slice] = 1.0
    if continuous:
        return np.concatenate([sx, np.full(nu, s_tau)]), np.full(nu, float(b.tau_rate)), float(T)
    return sx, np.full(nu, s_tau), float(T)
