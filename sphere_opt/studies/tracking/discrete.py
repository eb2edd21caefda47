"""The full model over one control period with the plan's torque fed forward: the map both
controllers are built on.

x_next = Phi(x, du, U_ff): ``substeps`` classical RK4 steps over the period ``dt`` [s] of the
model's ode under tau(s) = tau_ff(s) + du, du held over the period; ``U_ff`` (2, 2 substeps + 1)
holds the feedforward at the RK4 stage times (each substep's start, midpoint; the period's end),
so the Function is pure SX (compilable, no interpolant inside).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ...models.base import Model


def stage_times(t0: float, dt: float, substeps: int) -> np.ndarray:
    """The times [s] (2 substeps + 1,) at which :func:`period_map` reads the feedforward."""
    return t0 + np.linspace(0.0, dt, 2 * substeps + 1)


def period_map(model: Model, dt: float, substeps: int) -> ca.Function:
    """``Phi(x[13], du[2], U_ff[2, 2 substeps + 1]) -> x_next[13]`` (module docstring)."""
    x = ca.SX.sym("x", model.nx)
    du = ca.SX.sym("du", model.nu)
    Uff = ca.SX.sym("U_ff", model.nu, 2 * substeps + 1)
    h = dt / substeps
    xk = x
    for i in range(substeps):
        u0, um, u1 = (Uff[:, 2 * i + j] + du for j in range(3))
        k1 = model.ode(xk, u0)
        k2 = model.ode(xk + h / 2 * k1, um)
        k3 = model.ode(xk + h / 2 * k2, um)
        k4 = model.ode(xk + h * k3, u1)
        xk = xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("period_map", [x, du, Uff], [xk], ["x", "du", "U_ff"], ["x_next"])
