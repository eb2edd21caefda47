"""Initial guesses for collocation: from any trajectory (a simulation, GA or earlier collocation
result), or the model's own kinematically consistent reference motion.

A :class:`Guess` is a horizon and two functions of time, the state ``x(t)`` (nx, n) and the
torques ``u(t)`` (nu, n); the transcription samples them where it needs them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .problem import Problem
from .trajectory import Trajectory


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
        raise ValueError(
            f"the guess has {traj.x.shape[0]} states and {traj.u.shape[0]} torques; "
            f"model {model.name} has {model.nx} and {model.nu}"
        )
    Tg = float(traj.t[-1])
    h = problem.horizon
    T = float(np.clip(Tg, h.T_min, h.T_max)) if h.free else h.T
    ts = traj.t * (T / Tg)
    xf, uf = _interp_rows(ts, traj.x), _interp_rows(ts, traj.u)
    return Guess(T, lambda t: model.normalize_state(xf(t)), uf, "trajectory")


def along_path(problem: Problem) -> Guess:
    """An interpolated guess: the model's reference motion (:meth:`Model.reference_motion`) over
    the horizon's final time (a free horizon's starting value), e.g. a smooth motion meeting the
    terminal conditions (planar) or following the path (full model), with a consistent attitude
    and a hanging pendulum; on the way to a terminal attitude, the geodesic legs that reach it."""
    T = problem.horizon.T
    att = {} if problem.terminal_attitude is None else {"attitude": problem.terminal_attitude}  # the full model's
    x_of, u_of = problem.model.reference_motion(problem.x0, T, problem.terminal_conditions(), problem.path, **att)
    return Guess(T, x_of, u_of, "interpolation")
