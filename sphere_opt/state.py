"""Building state vectors from physical quantities (Euler angles, velocities, ...)."""
from __future__ import annotations

import numpy as np

from .models.base import Model
from .models.rotations import euler_xyz_to_quat

FULL_KEYS = {"x", "y", "phi", "theta", "psi", "lam", "xi", "omega", "lam_dot", "xi_dot", "velocity"}
PLANAR_KEYS = {"x", "v", "alpha", "alpha_dot"}


def initial_state(model: Model, spec: dict) -> np.ndarray:
    """State vector (nx,) from a dict of physical quantities; missing ones are zero (at rest,
    pendulum down).

    Full model keys: x, y [m]; phi, theta, psi [rad] (X-Y-Z Euler); lam, xi [rad]; omega (3,)
    world-axes shell angular velocity [rad/s]; lam_dot, xi_dot [rad/s]; velocity (vx, vy)
    [m/s], which must satisfy rolling: vx = Rs wy, vy = -Rs wx.
    Planar keys: x [m], v [m/s], alpha [rad], alpha_dot [rad/s].

    Raises:
        ValueError: on keys the model lacks, or a velocity that breaks the rolling constraint.
    """
    keys = PLANAR_KEYS if model.planar else FULL_KEYS
    bad = sorted(set(spec) - keys)
    if bad:
        raise ValueError(f"{bad[0]!r} is not a state quantity of model {model.name}; use {sorted(keys)}")
    g = lambda k: float(spec.get(k, 0.0))  # noqa: E731
    Rs = model.params.Rs
    if model.planar:
        return np.array([-g("x") / Rs, g("alpha"), -g("v") / Rs, g("alpha_dot")])
    omega = np.asarray(spec.get("omega", (0.0, 0.0, 0.0)), dtype=float)
    if "velocity" in spec:
        v = np.asarray(spec["velocity"], dtype=float)
        v_roll = np.array([Rs * omega[1], -Rs * omega[0]])
        if not np.allclose(v, v_roll, atol=1e-9):
            raise ValueError(f"velocity {v.tolist()} breaks the rolling constraint: with omega "
                             f"{omega.tolist()} it must be {v_roll.tolist()} m/s")
    q = euler_xyz_to_quat(g("phi"), g("theta"), g("psi"))
    return np.concatenate([[g("x"), g("y")], q, [g("lam"), g("xi")], omega, [g("lam_dot"), g("xi_dot")]])
