"""From an NLP solution to trajectories: the collocation motion, the torque law it assumes, and
its CVODES replay with the agreement check.

Trust, but replay: the torques are interpolated exactly as the transcription assumed them
(piecewise linear through the mesh values when the torque is a state under a slew limit,
piecewise constant per interval otherwise), and integrated by CVODES from the initial state.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.problem import Problem
from ..core.torques import ControlLaw, Samples
from ..core.trajectory import Trajectory
from ..dynamics.simulate import simulate_cvodes
from .collocation import Transcription


@dataclass
class Solution:
    """The unscaled solution: T [s], states at every column X (nz, n_cols), controls W (nw, N),
    and the torque law with its parameters."""

    T: float
    X: np.ndarray
    W: np.ndarray
    law: ControlLaw
    law_params: np.ndarray
    law_desc: dict


def unscale(tr: Transcription, v, sz, sw, sT, T_fixed: float) -> Solution:
    parts = tr.unpack(v)
    T = float(sT * parts["T"].ravel()[0]) if tr.st.free_T else float(T_fixed)
    X = tr.columns(parts) * np.asarray(sz)[:, None]
    W = parts["W"] * np.asarray(sw)[:, None]
    N, nx = tr.st.N, tr.nx
    mesh = tr.layout.t_mesh * T
    if tr.st.continuous:
        times, vals, hold = mesh, X[nx:, :N + 1], "linear"
    else:
        times, vals, hold = mesh[:-1], W, "previous"
    law = ControlLaw(tuple(Samples(times, hold) for _ in range(tr.nu)))
    desc = {"type": "samples", "hold": hold, "times": times.tolist(), "values": vals.tolist()}
    return Solution(T, X, W, law, np.concatenate(list(vals)), desc)


def collocation_trajectory(tr: Transcription, sol: Solution) -> Trajectory:
    """The motion as the NLP saw it, at the trajectory points (mesh and inner collocation
    points); the work is the trapezoid integral of the motor powers."""
    lay, nx = tr.layout, tr.nx
    cols = lay.traj_cols
    x = tr.model.normalize_state(sol.X[:nx, cols])
    u = sol.X[nx:, cols] if tr.st.continuous else sol.W[:, lay.traj_ctrl]
    t = lay.traj_t * sol.T
    P = np.asarray(tr.model.power.map(t.size)(x, u)).sum(axis=0)
    work = np.concatenate([[0.0], np.cumsum(0.5 * (P[1:] + P[:-1]) * np.diff(t))])
    return Trajectory(tr.model, t, x, u, work)


def replay(problem: Problem, sol: Solution, dt_out: float, rtol: float, atol: float,
           method: str = "bdf") -> Trajectory:
    """The solution's torques through CVODES (``method``: ``bdf`` or ``adams``) from the problem's
    initial state."""
    return simulate_cvodes(problem.model, sol.law, sol.law_params, sol.T, problem.x0, dt_out=dt_out,
                           rtol=rtol, atol=atol, max_num_steps=200000, method=method)


def agreement(nlp: dict, rep: dict, boundary_tol: float, objective_rtol: float, path_tol: float,
              objective_atol: float = 0.0) -> tuple[bool, str, dict]:
    """Compare NLP metrics with replay metrics. Returns (ok, message, details).

    The replayed boundary error must be within ``boundary_tol`` (absolute, each quantity's own
    unit); the objectives must agree within ``objective_atol + objective_rtol * |J_nlp|`` (an
    absolute floor, so an objective near zero, such as a path error of 0.1 mm, is not judged by
    a relative tolerance alone); the largest path errors within ``path_tol`` [m] (absolute)."""
    checks = {}

    def diff(key):
        a, b = nlp.get(key), rep.get(key)
        return None if a is None or b is None else abs(float(a) - float(b))

    checks["boundary_error"] = (float(rep.get("boundary_error") or 0.0), boundary_tol)
    d_obj = diff("objective")
    if d_obj is not None:
        checks["objective"] = (d_obj, objective_atol + objective_rtol * abs(float(nlp["objective"])))
    d_path = diff("max_path_error")
    if d_path is not None:
        checks["max_path_error"] = (d_path, path_tol)
    bad = [f"{k} {'off by' if k != 'boundary_error' else '='} {v:.3g} (tolerance {tol:.3g})"
           for k, (v, tol) in checks.items() if not v <= tol]
    details = {k: {"value": v, "tolerance": tol, "ok": bool(v <= tol)} for k, (v, tol) in checks.items()}
    if bad:
        return False, "the CVODES replay disagrees with the NLP: " + "; ".join(bad), details
    return True, "replay agrees", details
