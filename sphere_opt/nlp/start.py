"""Where IPOPT starts a collocation solve: a guess sampled on the grid and scaled, or, for a
re-solve, an earlier result's own NLP point.

A re-solve of the same NLP (the same structure; a changed bound, target or weight) passed an
earlier collocation result as its guess starts IPOPT from that result's own variables and
multipliers, in the scaling they were solved in (``Transcription.warm_solver``,
``warm_start_init_point``), rather than from its motion resampled and rescaled with the
multipliers estimated again. The points are kept here, not in the Result (which is saved as
JSON): those of the last ``MAX_KEPT`` results, held weakly, each with the structure of its NLP.
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..core import guess as guesses
from ..core.problem import Problem
from ..core.result import Result
from ..core.trajectory import Trajectory
from .collocation import Transcription
from .scaling import scales

MAX_KEPT = 16


@dataclass(frozen=True)
class NlpPoint:
    """A solved NLP's point: its structure key ``st``, the scaled variables ``v`` (nv,), the
    bound and constraint multipliers ``lam_x`` (nv,), ``lam_g`` (ng,), and the scales
    ``sz`` (nz,), ``sw`` (nw,), ``sT`` [s] they are scaled by."""

    st: object
    v: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    sz: np.ndarray
    sw: np.ndarray
    sT: float


@dataclass(frozen=True)
class Start:
    """An IPOPT start: the solver to call, the scaled point ``v`` (nv,) (to be clipped to the
    bounds), the scales, the multipliers (``lam_x0``, ``lam_g0``; empty for a guess), the
    guess' final time ``T`` [s] and where the start comes from (``stats["guess"]``:
    ``interpolation``, ``trajectory`` or ``solution``)."""

    solver: ca.Function
    v: np.ndarray
    sz: np.ndarray
    sw: np.ndarray
    sT: float
    duals: dict
    T: float
    source: str


_KEPT: dict[int, tuple[weakref.ref, NlpPoint]] = {}


def keep(result: Result, point: NlpPoint) -> None:
    """Remember ``point`` as ``result``'s, until the result is gone or ``MAX_KEPT`` newer ones are kept."""
    key = id(result)
    _KEPT.pop(key, None)
    while len(_KEPT) >= MAX_KEPT:
        _KEPT.pop(next(iter(_KEPT)))
    _KEPT[key] = (weakref.ref(result, lambda _, k=key: _KEPT.pop(k, None)), point)


def point_of(guess, st) -> NlpPoint | None:
    """The kept point of ``guess`` (a Result) when it solved an NLP of structure ``st``, else None."""
    entry = _KEPT.get(id(guess))
    if entry is None or entry[0]() is not guess or entry[1].st != st:
        return None
    return entry[1]


def starting_point(tr: Transcription, problem: Problem, guess, floor: float) -> Start:
    """Where to start ``tr``'s IPOPT for ``problem`` from ``guess`` (a Result, a Trajectory or
    None: the interpolation along the path); ``floor``: the smallest state scale."""
    traj0 = as_trajectory(guess)
    g = guesses.from_trajectory(traj0, problem) if traj0 is not None else guesses.along_path(problem)
    point = point_of(guess, tr.st)
    solver = tr.warm_solver() if point is not None else None
    if solver is None:
        return Start(tr.solver, *initial_point(tr, problem, g, floor), {}, g.T, g.source)
    return Start(solver, point.v, point.sz, point.sw, point.sT, {"lam_x0": point.lam_x, "lam_g0": point.lam_g},
                 g.T, "solution")


def as_trajectory(guess) -> Trajectory | None:
    """A guess as a trajectory: a collocation result gives its own NLP motion (a coarse one's
    replay may have drifted far), any other result its trusted (replayed) trajectory."""
    if guess is None:
        return None
    if isinstance(guess, Trajectory):
        return guess
    if isinstance(guess, Result):
        return guess.trajectory if guess.solver == "collocation" else guess.best
    raise TypeError(f"a guess must be a Result or a Trajectory, not {type(guess).__name__}")


def initial_point(tr: Transcription, problem: Problem, g: guesses.Guess, floor: float):
    """(v0, sz, sw, sT): the guess sampled on the transcription's grid, and the scales."""
    lay, N = tr.layout, tr.st.N
    b = problem.bounds
    t_cols = lay.t_cols * g.T
    X = g.x(t_cols)
    tau = np.clip(g.u(t_cols), *b.tau)
    sz, sw, sT = scales(problem, X, tr.st.continuous, g.T, floor)
    if tr.st.continuous:
        Z = np.vstack([X, tau]) / sz[:, None]
        mesh_tau = tau[:, :N + 1]
        W = np.clip(np.diff(mesh_tau, axis=1) / (g.T / N), -b.tau_rate, b.tau_rate)
    else:
        Z = X / sz[:, None]
        W = np.clip(g.u((np.arange(N) + 0.5) / N * g.T), *b.tau)
    parts = {"Zk": Z[:, :tr.mesh_vars], "Zc": Z[:, N + 1:], "W": W / sw[:, None], "T": 1.0}
    if tr.peak_terms or tr.slack_terms:  # each objective term's variables at the guess' value
        P = np.asarray(problem.model.power.map(t_cols.size)(X, tau))
        for t in tr.peak_terms:
            parts[tr.peak_part(t)] = t.epigraph_start(problem.objective, P)
        for t in tr.slack_terms:
            parts[tr.slack_part(t)] = t.slack_start(problem.objective, P[:, N + 1:])
    return tr.pack(**parts), sz, sw, sT


