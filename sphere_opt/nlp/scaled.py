"""Between a problem's units and a collocation NLP's scaled variables: the scales, where IPOPT
starts (a guess sampled on the grid, or an earlier result's own NLP point) and the unscaled
solution with its torque law and CVODES replay.

**Scales** (``x = s * z``), from the bounds where there are bounds, else from the guess:

* torques (as controls or states): the larger magnitude of the torque bounds;
* torque rates: the slew limit;
* every other state: the largest magnitude it takes along the guess, floored at ``floor`` so
  that a state the guess holds at zero (a pendulum angle) still gets a sensible unit;
* the final time: its guess.

The scales are NLP parameters, so a new guess changes them without a rebuild.

**Restarts.** A re-solve of the same NLP (the same structure; a changed bound, target or
weight) passed an earlier collocation result as its guess starts IPOPT from that result's own
variables and multipliers (``Result.nlp_point``), in the scaling they were solved in
(``warm_start_init_point``), rather than from its motion resampled and rescaled with the
multipliers estimated again.

**Replay.** Trust, but replay: the torques are interpolated exactly as the transcription assumed
them (piecewise linear through the mesh values when the torque is a state under a slew limit,
piecewise constant per interval otherwise), and integrated by CVODES from the initial state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core import guess as guesses
from ..core.problem import Problem
from ..core.result import Result
from ..core.torques import ControlLaw, Samples
from ..core.trajectory import Trajectory
from ..dynamics.simulate import simulate_cvodes
from ..models.base import Model
from .structure import Structure


@dataclass(frozen=True)
class Scales:
    """``x = s * z``: the states' ``z`` (nz,) and the controls' ``w`` (nw,) in their units, the
    final time's ``T`` [s]."""

    z: np.ndarray
    w: np.ndarray
    T: float

    @classmethod
    def of(cls, problem: Problem, X: np.ndarray, continuous: bool, T: float, floor: float = 1.0) -> Scales:
        """The scales (module docstring) for states ``X`` (nx, n) sampled along a guess of horizon T [s]."""
        b = problem.bounds
        s_tau = max(abs(b.tau[0]), abs(b.tau[1]))
        nu = problem.model.nu
        sx = np.maximum(np.max(np.abs(X), axis=1), floor)
        if problem.model.quat_slice is not None:
            sx[problem.model.quat_slice] = 1.0
        if continuous:
            assert b.tau_rate is not None  # torque states: there is a slew limit
            return cls(np.concatenate([sx, np.full(nu, s_tau)]), np.full(nu, float(b.tau_rate)), float(T))
        return cls(sx, np.full(nu, s_tau), float(T))


@dataclass(frozen=True)
class NlpPoint:
    """A solved NLP's point: its structure ``st``, the scaled variables ``v`` (nv,), the bound and
    constraint multipliers ``lam_x`` (nv,), ``lam_g`` (ng,), and the scales they are scaled by."""

    st: Structure
    v: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    scales: Scales


@dataclass(frozen=True)
class Start:
    """An IPOPT start: the scaled point ``v`` (nv,) (to be clipped to the bounds), its scales, the
    multipliers (``lam_x0``, ``lam_g0``; empty for a guess), the guess' final time ``T`` [s] and
    where the start comes from (``stats["guess"]``: ``interpolation``, ``trajectory`` or
    ``solution``, the last a warm start)."""

    v: np.ndarray
    scales: Scales
    duals: dict
    T: float
    source: str

    @property
    def warm(self) -> bool:
        return self.source == "solution"


def starting_point(st: Structure, problem: Problem, guess, floor: float, warm: bool) -> Start:
    """Where to start IPOPT on the NLP of ``st`` for ``problem`` from ``guess`` (a Result, a
    Trajectory or None: the interpolation along the path); ``floor``: the smallest state scale;
    ``warm``: whether the solver can start from a primal-dual point (then a Result of the same
    structure gives its own)."""
    traj0 = as_trajectory(guess)
    g = guesses.from_trajectory(traj0, problem) if traj0 is not None else guesses.along_path(problem)
    point = getattr(guess, "nlp_point", None) if warm else None
    if point is None or point.st != st:
        v, scales = _sampled(st, problem, g, floor)
        return Start(v, scales, {}, g.T, g.source)
    return Start(point.v, point.scales, {"lam_x0": point.lam_x, "lam_g0": point.lam_g}, g.T, "solution")


def as_trajectory(guess) -> Trajectory | None:
    """A guess as a trajectory: a result that holds its NLP's point (a converged collocation
    result) gives its own NLP motion (a coarse one's replay may have drifted far), any other
    result its trusted (replayed) trajectory."""
    if guess is None:
        return None
    if isinstance(guess, Trajectory):
        return guess
    if isinstance(guess, Result):
        return guess.trajectory if guess.nlp_point is not None else guess.best
    raise TypeError(f"a guess must be a Result or a Trajectory, not {type(guess).__name__}")


def _sampled(st: Structure, problem: Problem, g: guesses.Guess, floor: float) -> tuple[np.ndarray, Scales]:
    """(v0 (nv,), scales): the guess sampled on the grid of ``st``, and the scales."""
    N = st.N
    b = problem.bounds
    t_cols = st.t_cols * g.T
    X = g.x(t_cols)
    tau = np.clip(g.u(t_cols), *b.tau)
    s = Scales.of(problem, X, st.continuous, g.T, floor)
    if st.continuous:
        assert b.tau_rate is not None  # torque states: there is a slew limit
        Z = np.vstack([X, tau]) / s.z[:, None]
        mesh_tau = tau[:, : N + 1]
        W = np.clip(np.diff(mesh_tau, axis=1) / (g.T / N), -b.tau_rate, b.tau_rate)
    else:
        Z = X / s.z[:, None]
        W = np.clip(g.u((np.arange(N) + 0.5) / N * g.T), *b.tau)
    parts = {"Zk": Z[:, : N + 1], "Zc": Z[:, N + 1 :], "W": W / s.w[:, None], "T": 1.0}
    if st.peak_terms or st.slack_terms:  # each objective term's variables at the guess' value
        P = np.asarray(problem.model.power.map(t_cols.size)(X, tau))
        for t in st.peak_terms:
            parts[st.peak_part(t)] = t.epigraph_start(problem.objective, P)
        for t in st.slack_terms:
            parts[st.slack_part(t)] = t.slack_start(problem.objective, P[:, N + 1 :])
    return st.pack(**parts), s


def rest_point(st: Structure, problem: Problem, scales: Scales) -> np.ndarray:
    """The scaled NLP point (nv,) of the robot resting at its initial state, torques zero."""
    z0 = (
        np.concatenate([problem.model.normalize_state(np.asarray(problem.x0, dtype=float)), np.zeros(st.nz - st.nx)])
        / scales.z
    )
    return st.pack(Zk=z0[:, None], Zc=z0[:, None], T=1.0)


@dataclass(frozen=True)
class Solution:
    """The unscaled solution: T [s], states at every column X (nz, n_cols), controls W (nw, N),
    the torque law with its parameters (and their JSON description), and the motion as the NLP
    saw it, ``traj``: at the trajectory points (mesh and inner collocation points), the work the
    trapezoid integral of the motor powers."""

    T: float
    X: np.ndarray
    W: np.ndarray
    law: ControlLaw
    law_params: np.ndarray
    law_desc: dict
    traj: Trajectory

    @classmethod
    def of(cls, st: Structure, model: Model, v, scales: Scales, T_fixed: float) -> Solution:
        """The solution at the scaled point ``v`` (nv,); ``T_fixed`` [s] the horizon when it is not free."""
        parts = st.unpack(v)
        T = float(scales.T * parts["T"].ravel()[0]) if st.free_T else float(T_fixed)
        X = np.hstack([parts["Zk"], parts["Zc"]]) * np.asarray(scales.z)[:, None]
        W = parts["W"] * np.asarray(scales.w)[:, None]
        mesh = st.t_mesh * T
        if st.continuous:
            times, vals, hold = mesh, X[st.nx :, : st.N + 1], "linear"
        else:
            times, vals, hold = mesh[:-1], W, "previous"
        # IPOPT can leave a torque held at 0 as a tiny number (-1e-152 measured), on which CVODES'
        # BDF replay stalls at its first step: what is below 1e-100 N m is zero
        vals = np.where(np.abs(vals) < 1e-100, 0.0, vals)
        law = ControlLaw(tuple(Samples(times, hold) for _ in range(st.nu)))
        desc = {"type": "samples", "hold": hold, "times": times.tolist(), "values": vals.tolist()}
        cols = st.traj_cols
        x = model.normalize_state(X[: st.nx, cols])
        u = X[st.nx :, cols] if st.continuous else W[:, st.traj_ctrl]
        t = st.t_cols[cols] * T
        P = np.asarray(model.power.map(t.size)(x, u)).sum(axis=0)
        work = np.concatenate([[0.0], np.cumsum(0.5 * (P[1:] + P[:-1]) * np.diff(t))])
        return cls(T, X, W, law, np.concatenate(list(vals)), desc, Trajectory(model, t, x, u, work))

    def replay(self, problem: Problem, dt_out: float, rtol: float, atol: float, method: str = "bdf") -> Trajectory:
        """The torques through CVODES (``method``: ``bdf`` or ``adams``) from the problem's
        initial state, sampled every ``dt_out`` [s]."""
        return simulate_cvodes(
            problem.model,
            self.law,
            self.law_params,
            self.T,
            problem.x0,
            dt_out=dt_out,
            rtol=rtol,
            atol=atol,
            max_num_steps=200000,
            method=method,
        )
