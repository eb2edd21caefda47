"""Rolling without slip along a ground reference motion: the full model's initial-guess states.

Following the design notes: the shell rolls without slip along a smooth reference motion, so its
attitude is integrated from the rolling velocity ``omega = (-vy/Rs, vx/Rs, wz)`` (world axes), and
lam, xi are chosen so that the pendulum hangs straight down. A constant attitude with lam = 0 (a
naive guess) leaves IPOPT nowhere to go.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .rotations import quat_matrix_np, quat_mul_np

if TYPE_CHECKING:
    from ..core.problem import PathSpec
    from .base import Model


def _smoothstep(s):
    s = np.clip(s, 0.0, 1.0)
    return s * s * (3 - 2 * s)


def ground_reference(p0: np.ndarray, path: PathSpec | None, T: float, t: np.ndarray) -> np.ndarray:
    """Ground positions (2, n) [m] at times t (n,) of a smooth motion from rest at p0 (2,) onto
    ``path`` over [0, T] [s] (staying at p0 without one): the speed ramps up smoothly over
    min(3 s, T/5), then is uniform, and the offset from p0 decays over the join time (T/4 when
    the path has none)."""
    if path is None:
        return np.tile(p0[:, None], (1, t.size))
    t_r = min(3.0, T / 5)
    ramp = np.where(t < t_r, _smoothstep(t / t_r), 1.0)
    s = np.concatenate([[0.0], np.cumsum(0.5 * (ramp[1:] + ramp[:-1]) * np.diff(t))])
    s /= s[-1]
    xr, yr = path.path.reference(s * T, T)
    ref = np.vstack([xr, yr])
    off = p0 - ref[:, 0]
    t_j = path.join_time if path.join_time > 0 else T / 4
    decay = 1.0 - _smoothstep(t / t_j)
    return ref + off[:, None] * decay[None, :]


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
    Q = np.zeros((4, t.size))
    Q[:, 0] = q0 / np.linalg.norm(q0)
    for i in range(t.size - 1):
        w = 0.5 * (omega[:, i] + omega[:, i + 1]) * (t[i + 1] - t[i])
        a = np.linalg.norm(w)
        dq = np.concatenate([[np.cos(a / 2)], np.sin(a / 2) * w / a]) if a > 1e-15 else np.array([1.0, 0, 0, 0])
        Q[:, i + 1] = quat_mul_np(dq, Q[:, i])  # world-axes rotation increment
    lam, xi = np.zeros(t.size), np.zeros(t.size)
    for i in range(t.size):
        b = quat_matrix_np(Q[:, i]).T @ np.array([0.0, 0.0, 1.0])  # world up in shell axes
        xi[i] = -np.arcsin(np.clip(b[1], -1, 1))
        lam[i] = np.arctan2(b[0], b[2])
    lam = np.unwrap(lam)
    return np.vstack([pos, Q, lam, xi, omega, np.gradient(lam, t), np.gradient(xi, t)])
