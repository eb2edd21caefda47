"""Rolling without slip along a ground reference motion: the full model's initial-guess states.

Following the design notes: the shell rolls without slip along a smooth reference motion, so its
attitude is integrated from the rolling velocity ``omega = (-vy/Rs, vx/Rs, wz)`` (world axes), and
lam, xi are chosen so that the pendulum hangs straight down. A constant attitude with lam = 0 (a
naive guess) leaves IPOPT nowhere to go.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Mapping

    from ..core.params import RobotParams
    from ..core.problem import PathSpec
    from .base import Model

# the quintic rest-to-rest motion's peak acceleration over d / T^2: 10 sqrt(3) / 3
QUINTIC_PEAK_ACCELERATION = 10 * np.sqrt(3) / 3


def rolling_inertia(p: RobotParams) -> float:
    """J = Mp Rs^2 + Ms Rs^2 + Is [kg m^2]: the inertia of shell and mass about the contact
    line, the coefficient of phi_ddot in eq (34)."""
    return p.Mp * p.Rs**2 + p.Ms * p.Rs**2 + p.Is


def travel_distance(start: np.ndarray, terminal: Mapping[str, float], path: PathSpec | None) -> float:
    """How far [m] a motion from the ground position ``start`` (x, y) goes: along ``path`` its
    length (the reference point's, sampled), else the straight line to the ``terminal`` position
    (each coordinate it names)."""
    if path is not None:
        t = np.linspace(0.0, 1.0, 2001)
        x, y = path.path.reference(t, 1.0)
        return float(np.sum(np.hypot(np.diff(np.asarray(x)), np.diff(np.asarray(y)))))
    d = [terminal[q] - start[k] for k, q in enumerate(("x", "y")) if q in terminal]
    return float(np.hypot(*d)) if len(d) == 2 else float(abs(d[0])) if d else 0.0


def travel_time(p: RobotParams, distance: float, tau_max: float) -> float:
    """An estimate of the time [s] to roll ``distance`` [m] from rest to rest with torques up
    to ``tau_max`` [N m]: the quintic time law whose peak acceleration is the quasi-static
    rolling's tau_max Rs / J (eq 37), T = sqrt(QUINTIC_PEAK_ACCELERATION d / a)."""
    a = tau_max * p.Rs / rolling_inertia(p)
    return float(np.sqrt(QUINTIC_PEAK_ACCELERATION * distance / a))


def _smoothstep(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    out: np.ndarray = s * s * (3 - 2 * s)
    return out


def ground_reference(
    p0: np.ndarray,
    path: PathSpec | None,
    T: float,
    t: np.ndarray,
    v0: np.ndarray | None = None,
    terminal: Mapping[str, float] | None = None,
) -> np.ndarray:
    """Ground positions (2, n) [m] at times t (n,) of a smooth motion from p0 (2,) over [0, T]
    [s]: onto ``path`` from rest (the speed ramps up smoothly over min(3 s, T/5), then is
    uniform, and the offset from p0 decays over the join time, T/4 when the path has none);
    without a path, towards the ``terminal`` position (x, y) and velocity (vx, vy) from the
    velocity v0 (2,) [m/s]: a quintic in time per axis, accelerations zero at both ends; a
    missing target position is where the initial velocity leads, a missing target velocity zero
    (the speed the initial one when no position is asked either)."""
    if path is None:
        term = terminal or {}
        v0 = np.zeros(2) if v0 is None else np.asarray(v0, dtype=float)
        rows = []
        for k, (q, vq) in enumerate((("x", "vx"), ("y", "vy"))):
            X0, V0 = float(p0[k]), float(v0[k])
            XT = float(term.get(q, X0 + V0 * T))
            VT = float(term.get(vq, 0.0 if q in term else V0))
            rows.append(_quintic(X0, V0, XT, VT, T, t))
        return np.vstack(rows)
    t_r = min(3.0, T / 5)
    ramp = np.where(t < t_r, _smoothstep(t / t_r), 1.0)
    s = np.concatenate([[0.0], np.cumsum(0.5 * (ramp[1:] + ramp[:-1]) * np.diff(t))])
    s /= s[-1]
    xr, yr = path.path.reference(s * T, T)
    ref = np.vstack([xr, yr])
    off = p0 - ref[:, 0]
    t_j = path.join_time if path.join_time > 0 else T / 4
    decay = 1.0 - _smoothstep(t / t_j)
    out: np.ndarray = ref + off[:, None] * decay[None, :]
    return out


def quintic_coefficients(X0: float, V0: float, XT: float, VT: float, T: float) -> tuple[float, float, float]:
    """(c3, c4, c5) of X(t) = X0 + V0 t + c3 t^3 + c4 t^4 + c5 t^5, the quintic from (X0, V0) to
    (XT, VT) over [0, T] [s] with X'' = 0 at both ends (any one unit of length)."""
    A = np.array([[T**3, T**4, T**5], [3 * T**2, 4 * T**3, 5 * T**4], [6 * T, 12 * T**2, 20 * T**3]])
    c3, c4, c5 = np.linalg.solve(A, [XT - X0 - V0 * T, VT - V0, 0.0])
    return float(c3), float(c4), float(c5)


def _quintic(X0: float, V0: float, XT: float, VT: float, T: float, t: np.ndarray) -> np.ndarray:
    """X(t) of :func:`quintic_coefficients`' quintic."""
    c3, c4, c5 = quintic_coefficients(X0, V0, XT, VT, T)
    out: np.ndarray = X0 + V0 * t + c3 * t**3 + c4 * t**4 + c5 * t**5
    return out


def heading_rate(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    """d/dt of the direction of travel atan2(vy, vx) [rad/s] (zero while at rest)."""
    speed = np.hypot(v[0], v[1])
    moving = speed > 1e-3 * max(speed.max(), 1e-12)
    if not moving.any():
        return np.zeros(t.size)
    head = np.arctan2(v[1], v[0])
    head = np.where(moving, head, head[np.argmax(moving)])
    return np.where(moving, np.gradient(np.unwrap(head), t), 0.0)


def rolling_states(model: Model, t: np.ndarray, pos: np.ndarray, q0: np.ndarray, spin: bool = True) -> np.ndarray:
    """Full-model states (13, n) of the shell rolling without slip along ground
    positions ``pos`` (2, n) at times ``t`` (n,): attitude integrated exactly from
    omega = (-vy/Rs, vx/Rs, wz) (world axes) from the quaternion q0 (4,), and lam, xi with the
    pendulum hanging straight down (unwrapped in time).

    With ``spin`` the shell also spins about the vertical at the heading rate (wz), like a
    wheel that steers: its rolling axis then stays put in the shell, so xi stays away from
    +-90 deg, where the pendulum lies along motor 1's axis and the model is singular (lam has no
    inertia there). Without it (wz = 0) the rolling axis wanders through the shell as the
    heading turns, and the guess passes through that singularity on a circle."""
    Rs = model.params.Rs
    v = np.gradient(pos, t, axis=1)
    wz = heading_rate(t, v) if spin else np.zeros(t.size)
    omega = np.vstack([-v[1] / Rs, v[0] / Rs, wz])
    w = 0.5 * (omega[:, :-1] + omega[:, 1:]) * np.diff(t)  # (3, n-1) rotation increments [rad]
    Q = np.empty((4, t.size))
    Q[:, 0] = q0 / np.linalg.norm(q0)
    q = Q[:, 0].tolist()
    for i, wi in enumerate(w.T):  # q <- dq q, the world-axes increment, in floats: quat_mul_np's
        a = np.linalg.norm(wi)  # sums and products to the bit, 6000 steps in 0.07 s instead of 0.5 s
        w1, x1, y1, z1 = [np.cos(a / 2), *(np.sin(a / 2) * wi / a)] if a > 1e-15 else [1.0, 0.0, 0.0, 0.0]
        w2, x2, y2, z2 = q
        q = [
            w1 * w2 - (x1 * x2 + y1 * y2 + z1 * z2),
            (w1 * x2 + w2 * x1) + (y1 * z2 - z1 * y2),
            (w1 * y2 + w2 * y1) + (z1 * x2 - x1 * z2),
            (w1 * z2 + w2 * z1) + (x1 * y2 - y1 * x2),
        ]
        Q[:, i + 1] = q
    qw, qx, qy, qz = Q / np.array([np.linalg.norm(c) for c in Q.T])  # per column: quat_matrix_np's norm
    b = np.vstack([2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), qw * qw - qx * qx - qy * qy + qz * qz])
    xi = -np.arcsin(np.clip(b[1], -1, 1))  # b: world up in shell axes, R(q)^T e_z (quat_matrix_np's last row)
    lam = np.arctan2(b[0], b[2])
    lam = np.unwrap(lam)
    return np.vstack([pos, Q, lam, xi, omega, np.gradient(lam, t), np.gradient(xi, t)])
