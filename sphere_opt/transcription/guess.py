"""Initial guesses for collocation: from any trajectory (a simulation, GA or earlier collocation
result), or a kinematically consistent interpolation along the problem's path.

A :class:`Guess` is a horizon and two functions of time, the state ``x(t)`` (nx, n) and the
torques ``u(t)`` (nu, n); the transcription samples them where it needs them.

The full-model interpolation follows the design notes: the shell rolls without slip along a
smooth reference motion, so its attitude is integrated from the rolling velocity
``omega = (-vy/Rs, vx/Rs, 0)``, and lam, xi are chosen so that the pendulum hangs straight down.
A constant attitude with lam = 0 (a naive guess) leaves IPOPT nowhere to go.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..models.base import Model
from ..problem import Problem
from ..simulate import Trajectory


@dataclass
class Guess:
    T: float
    x: Callable[[np.ndarray], np.ndarray]
    u: Callable[[np.ndarray], np.ndarray]
    source: str


def _interp_rows(t_src: np.ndarray, Y: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    Y = np.atleast_2d(Y)
    return lambda t: np.vstack([np.interp(t, t_src, row) for row in Y])


def from_trajectory(traj: Trajectory, problem: Problem) -> Guess:
    """A guess from a sampled motion; its time axis is stretched onto the problem's horizon when
    that is fixed and differs (a free horizon takes the trajectory's own, clipped to bounds)."""
    model = problem.model
    if traj.x.shape[0] != model.nx or traj.u.shape[0] != model.nu:
        raise ValueError(f"the guess has {traj.x.shape[0]} states and {traj.u.shape[0]} torques; "
                         f"model {model.name} has {model.nx} and {model.nu}")
    Tg = float(traj.t[-1])
    h = problem.horizon
    T = float(np.clip(Tg, h.T_min, h.T_max)) if h.free else h.guess
    ts = traj.t * (T / Tg)
    xf, uf = _interp_rows(ts, traj.x), _interp_rows(ts, traj.u)
    return Guess(T, lambda t: model.normalize_state(xf(t)), uf, "trajectory")


def along_path(problem: Problem) -> Guess:
    """An interpolated guess: a smooth motion meeting the boundary conditions (planar) or
    following the path (full model), with a consistent attitude and a hanging pendulum."""
    T = problem.horizon.guess
    if problem.model.planar:
        return _planar_guess(problem, T)
    return _full_guess(problem, T)


def _smoothstep(s):
    s = np.clip(s, 0.0, 1.0)
    return s * s * (3 - 2 * s)


def _planar_guess(problem: Problem, T: float) -> Guess:
    """Quintic X(t) from (x0, v0, 0) to the terminal (x, v, 0), the pendulum quasi-static."""
    m, p = problem.model, problem.model.params
    x0 = problem.x0
    X0, V0 = -p.Rs * x0[0], -p.Rs * x0[2]
    term = problem.terminal_conditions()
    XT, VT = term.get("x", X0 + V0 * T), term.get("v", V0)
    # quintic with X, X', X'' given at both ends (accelerations zero)
    A = np.array([[T**3, T**4, T**5], [3 * T**2, 4 * T**3, 5 * T**4], [6 * T, 12 * T**2, 20 * T**3]])
    c3, c4, c5 = np.linalg.solve(A, [XT - X0 - V0 * T, VT - V0, 0.0])

    def kin(t):
        t = np.asarray(t, dtype=float)
        X = X0 + V0 * t + c3 * t**3 + c4 * t**4 + c5 * t**5
        V = V0 + 3 * c3 * t**2 + 4 * c4 * t**3 + 5 * c5 * t**4
        Acc = 6 * c3 * t + 12 * c4 * t**2 + 20 * c5 * t**3
        Jrk = 6 * c3 + 24 * c4 * t + 60 * c5 * t**2
        return X, V, Acc, Jrk

    J = p.Mp * p.Rs**2 + p.Ms * p.Rs**2 + p.Is
    c, mgl = p.Mp * p.Rs * p.l, p.Mp * p.g * p.l

    def x_of(t):
        X, V, Acc, Jrk = kin(t)
        phdd, phddd = -Acc / p.Rs, -Jrk / p.Rs
        al, ald = (c - J) * phdd / mgl, (c - J) * phddd / mgl  # quasi-static lean, alpha_ddot ~ 0
        return np.vstack([-X / p.Rs, al, -V / p.Rs, ald])

    def u_of(t):
        return np.atleast_2d(-J * (-kin(t)[2] / p.Rs))  # M = -J phi_ddot

    return Guess(T, x_of, u_of, "interpolation")


def _reference_motion(problem: Problem, T: float, t: np.ndarray) -> np.ndarray:
    """Ground positions (2, n) of a smooth motion from rest at x0 onto the path."""
    spec = problem.path
    p0 = np.asarray(problem.x0[:2], dtype=float)
    if spec is None:
        return np.tile(p0[:, None], (1, t.size))
    # time law: speed ramps up smoothly over t_r (start from rest), then is uniform
    t_r = min(3.0, T / 5)
    ramp = np.where(t < t_r, _smoothstep(t / t_r), 1.0)
    s = np.concatenate([[0.0], np.cumsum(0.5 * (ramp[1:] + ramp[:-1]) * np.diff(t))])
    s /= s[-1]
    xr, yr = spec.path.reference(s * T, T)
    ref = np.vstack([xr, yr])
    off = p0 - ref[:, 0]
    t_j = spec.join_time if spec.join_time > 0 else T / 4
    decay = 1.0 - _smoothstep(t / t_j)
    return ref + off[:, None] * decay[None, :]


def _quat_mul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    w1, v1, w2, v2 = p[0], p[1:], q[0], q[1:]
    return np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)])


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z]])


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
    """Full-model states (13, n) rolling without slip along ground positions ``pos`` (2, n)
    at times ``t``: attitude integrated exactly from omega = (-vy/Rs, vx/Rs, wz) (world axes),
    and lam, xi with the pendulum hanging straight down (unwrapped in time).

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
        Q[:, i + 1] = _quat_mul(dq, Q[:, i])  # world-axes rotation increment
    lam, xi = np.zeros(t.size), np.zeros(t.size)
    for i in range(t.size):
        b = _quat_matrix(Q[:, i]).T @ np.array([0.0, 0.0, 1.0])  # world up in shell axes
        xi[i] = -np.arcsin(np.clip(b[1], -1, 1))
        lam[i] = np.arctan2(b[0], b[2])
    lam = np.unwrap(lam)
    return np.vstack([pos, Q, lam, xi, omega, np.gradient(lam, t), np.gradient(xi, t)])


def _full_guess(problem: Problem, T: float) -> Guess:
    model = problem.model
    n = max(3001, int(T / 0.005) + 1)
    tf = np.linspace(0.0, T, n)
    pos = _reference_motion(problem, T, tf)
    X = rolling_states(model, tf, pos, np.asarray(problem.x0[2:6], dtype=float))
    X[6:8] += (problem.x0[6:8] - X[6:8, 0])[:, None]  # keep the given initial joint angles
    xf = _interp_rows(tf, X)
    return Guess(T, lambda t: model.normalize_state(xf(t)), lambda t: np.zeros((model.nu, np.size(t))),
                 "interpolation")

