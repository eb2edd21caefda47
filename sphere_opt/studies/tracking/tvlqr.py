"""Time-varying LQR along the plan: the full model linearised (CasADi's Jacobians of the period
map, :mod:`.discrete`) in the minimal error coordinates (:mod:`.errors`) about the plan's states,
a discrete Riccati recursion backwards from T, torque saturation.

Feedback: every error component (position, attitude, joint angles, all rates) is fed back; the
gain is zero where the linearisation cannot act, so no state is left out by hand. Weights by
Bryson's rule, 1 / (largest acceptable error)^2: 1 cm of position, 0.1 rad of attitude and joint
angle, 0.5 rad/s of rate, 1 N m of torque; the terminal weight is ten times the running one.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...models.base import Model
from .discrete import period_map, stage_times
from .errors import NE, local, retract
from .plan import Plan

# Largest acceptable errors (Bryson's rule): position [m], attitude [rad], joint angles [rad], rates [rad/s]
ERROR_SCALES = np.array([0.01, 0.01, 0.1, 0.1, 0.1, 0.1, 0.1, 0.5, 0.5, 0.5, 0.5, 0.5])
TORQUE_SCALE = 1.0  # [N m]
TERMINAL_FACTOR = 10.0


def linearisation(model: Model, plan: Plan, dt: float, substeps: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """(A (N, 12, 12), B (N, 12, 2)) of the error map e_{k+1} = A_k e_k + B_k du_k along the plan,
    N = T / dt periods, the reference sampled at t_k = k dt."""
    Phi = period_map(model, dt, substeps)
    xk, xk1 = ca.SX.sym("xk", model.nx), ca.SX.sym("xk1", model.nx)
    e, du = ca.SX.sym("e", NE), ca.SX.sym("du", model.nu)
    Uff = ca.SX.sym("U_ff", model.nu, 2 * substeps + 1)
    e_next = local(xk1, Phi(retract(xk, e), du, Uff))
    J = ca.Function("lin", [xk, xk1, Uff, e, du], [ca.jacobian(e_next, e), ca.jacobian(e_next, du)])
    tk = np.arange(int(round(plan.T / dt)) + 1) * dt
    Xr = reference_at(plan, tk)
    N = tk.size - 1
    U = np.hstack([plan.tau_at(stage_times(t, dt, substeps)) for t in tk[:-1]])
    A, B = J.map(N, "thread", 2)(Xr[:, :-1], Xr[:, 1:], U, np.zeros((NE, N)), np.zeros((model.nu, N)))
    A = np.asarray(A).reshape(NE, NE, N, order="F").transpose(2, 0, 1)  # N blocks side by side
    B = np.asarray(B).reshape(NE, model.nu, N, order="F").transpose(2, 0, 1)
    return A, B


def reference_at(plan: Plan, t: np.ndarray) -> np.ndarray:
    """The plan's state (13, m) at times ``t`` (linear interpolation, quaternion normalised)."""
    X = np.vstack([np.interp(t, plan.t, row) for row in plan.X])
    X[2:6] /= np.linalg.norm(X[2:6], axis=0)
    return X


def riccati(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, Qf: np.ndarray) -> np.ndarray:
    """The gains K (N, nu, ne) of the finite-horizon discrete LQR, du_k = -K_k e_k."""
    N = A.shape[0]
    K = np.empty((N, B.shape[2], A.shape[1]))
    P = Qf
    for k in range(N - 1, -1, -1):
        Ak, Bk = A[k], B[k]
        BtP = Bk.T @ P
        K[k] = np.linalg.solve(R + BtP @ Bk, BtP @ Ak)
        P = Q + Ak.T @ P @ (Ak - Bk @ K[k])
        P = (P + P.T) / 2  # keep it symmetric against round-off over thousands of steps
    return K


@dataclass
class TVLQR:
    """The TVLQR controller (module docstring). ``step(k, x)`` returns du (2,) [N m] for period k
    from the measured state x (13,), clipped so that the feedforward plus du stays in bounds."""

    plan: Plan
    dt: float
    K: np.ndarray
    Xr: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    name: str = "tvlqr"

    @classmethod
    def build(cls, model: Model, plan: Plan, dt: float) -> TVLQR:
        A, B = linearisation(model, plan, dt)
        Q = np.diag(1.0 / ERROR_SCALES**2)
        R = np.eye(model.nu) / TORQUE_SCALE**2
        K = riccati(A, B, Q, R, TERMINAL_FACTOR * Q)
        tk = np.arange(A.shape[0] + 1) * dt
        ff = plan.tau_at(tk)
        lo, hi = plan.tau_bounds
        return cls(plan, dt, K, reference_at(plan, tk), lo - ff, hi - ff)

    def step(self, k: int, x: np.ndarray) -> np.ndarray:
        k = min(k, self.K.shape[0] - 1)
        du = -self.K[k] @ local(self.Xr[:, k], x)
        return np.clip(du, self.lo[:, k], self.hi[:, k])
