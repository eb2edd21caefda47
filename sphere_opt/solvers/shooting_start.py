"""One start of the shooting solver (:mod:`sphere_opt.solvers.shooting`): the NLP of a problem
and its options, built once per process (:func:`nlp_for`), and one solve of it from a gene
vector by IPOPT or by penalised least squares (:func:`solve_start`), reported as plain data."""

from __future__ import annotations

import hashlib
import pickle
import time
from typing import TYPE_CHECKING

import numpy as np

from ..core import interrupts, objectives
from ..core.encoding import Encoding, EncodingSettings
from ..core.problem import Problem
from ..core.trajectory import Trajectory
from ..nlp.least_squares import PenalisedLeastSquares
from ..nlp.shooting import NLPSettings, ShootingNLP
from .ipopt_interface import iterations

if TYPE_CHECKING:
    from .shooting import Options

EVAL_KINDS = ("n_call_nlp_f", "n_call_nlp_g", "n_call_nlp_grad_f", "n_call_nlp_jac_g", "n_call_nlp_hess_l")


def encoding_for(problem: Problem, opts) -> Encoding:
    """The GA encoding of the same family, with three-piece knots in fraction coordinates."""
    profile = opts.profile if opts.profile != "auto" else problem.model.torque_profile
    return Encoding(
        problem,
        EncodingSettings(
            profile, opts.n_knots, "fractions", opts.min_knot_gap, opts.tau_bounds, None, opts.pin_torque_conditions
        ),
    )


# the largest expansion the exact Hessian gets: the model's ODE nodes x grid steps x genes.
# straight_power: 24 x 350 x 38 = 3e5 at 40 knots (expanded in ~50 s at load 30); circle_4p5_power:
# 572 x 1500 x 10 = 9e6, whose expansion had not ended after 6 min (measured, docs/log.md)
EXACT_HESSIAN_MAX_SIZE = 1e6


def hessian_of(problem: Problem, opts: Options) -> str:
    """The IPOPT Hessian ``hessian: auto`` stands for: exact when the objective has a peak term
    (a minimax epigraph: its Lagrangian's curvature is a sum over hundreds of active grid rows,
    which L-BFGS does not learn; straight_power's 20-knot spline stopped at its iteration limit,
    docs/log.md) and the expanded rollout is small enough (:data:`EXACT_HESSIAN_MAX_SIZE`), else
    limited-memory."""
    if opts.hessian != "auto":
        return str(opts.hessian)
    obj = problem.objective
    peak = any(t.name in obj.terms() and t.form(obj) == "peak" for t in objectives.TERMS)
    h = problem.horizon
    steps = max(1, round(float(h.T_max if h.free else h.T) / opts.dt))
    ode = problem.model.ode
    nodes = ode.n_nodes() if ode.is_a("SXFunction") else np.inf
    size = nodes * steps * encoding_for(problem, opts).n_var
    return "exact" if peak and size <= EXACT_HESSIAN_MAX_SIZE else "limited-memory"


def ipopt_options(opts: Options, problem: Problem) -> dict:
    base = {
        "hessian_approximation": hessian_of(problem, opts),
        "tol": opts.tol,
        "max_iter": opts.max_iter,
        "linear_solver": "mumps",
        "print_level": 0,
        "sb": "yes",
        "nlp_scaling_method": "gradient-based",
    }
    # an exact Hessian through CasADi's virtual machine costs ~65x its expanded (SX) form's (3.2 s
    # against 0.05 s an evaluation on straight_power's 20-knot spline, measured): expanded, when exact
    return {"ipopt": {**base, **opts.ipopt}, "print_time": False, "expand": base["hessian_approximation"] == "exact"}


_NLPS: dict[str, ShootingNLP] = {}


def nlp_for(problem: Problem, opts: Options, like: ShootingNLP | None = None) -> tuple[ShootingNLP, bool, float]:
    """The NLP of (problem, options), built once per process; (nlp, built now, build seconds).
    ``like``: an NLP of the same problem but for its bounds (a back-off round's), whose IPOPT
    the new one takes (:meth:`ShootingNLP.adopt_solver`)."""
    key = hashlib.sha256(pickle.dumps(problem) + opts.model_dump_json().encode()).hexdigest()
    if key in _NLPS:
        return _NLPS[key], False, 0.0
    t0 = time.perf_counter()
    nlp = ShootingNLP(
        problem,
        encoding_for(problem, opts),
        NLPSettings(
            opts.integrator,
            opts.dt,
            opts.segments,
            opts.rtol,
            opts.atol,
            opts.xi_guard,
            # an exact Hessian's C code is too large to compile (gcc over 4 GB on straight_power)
            opts.compiled and hessian_of(problem, opts) != "exact",
            opts.eq_tol,
            opts.sweep_tol,
        ),
        ipopt_options(opts, problem),
    )
    if like is not None:
        nlp.adopt_solver(like)
    _NLPS.clear()  # one NLP at a time: they hold large expression graphs
    _NLPS[key] = nlp
    return nlp, True, time.perf_counter() - t0


def solve_start(problem: Problem, opts: Options, z0: np.ndarray, motion: Trajectory | None = None) -> dict:
    """One IPOPT solve from genes ``z0`` (a task for an executor: plain data in and out). With
    multiple shooting the segment states start on ``motion`` (a guess's), else along the path
    (``segment_states: path``, collocation's own guess) or on the rollout of ``z0``."""
    nlp, built, t_build = nlp_for(problem, opts)
    if interrupts.requested():  # Ctrl-C in an earlier start: the remaining ones are not run
        return {
            "w": nlp.initial_w(z0),
            "z0": np.asarray(z0, dtype=float),
            "objective": None,
            "status": "not_run",
            "iterations": 0,
            "grid_violation": np.inf,
            "solve_time_s": 0.0,
            "build_time_s": t_build,
            "built": built,
            "evals": dict.fromkeys(EVAL_KINDS, 0),
        }
    if method_of(nlp, opts) == "least_squares":
        return _solve_least_squares(nlp, opts, z0, built, t_build)
    states = None
    if opts.segments > 1 and motion is not None:
        from ..core.guess import from_trajectory

        states = from_trajectory(motion, problem).x
    elif opts.segments > 1 and opts.segment_states == "path":
        from ..core.guess import along_path

        states = along_path(problem).x
    w0 = nlp.initial_w(z0, states)
    t0 = time.perf_counter()
    out, stopped = interrupts.call_ipopt(nlp.solver, x0=w0, lbx=nlp.lbw, ubx=nlp.ubw, lbg=nlp.lbg, ubg=nlp.ubg)
    t_solve = time.perf_counter() - t0
    st = {**nlp.solver.stats(), **({"return_status": "interrupted"} if stopped else {})}
    g = np.asarray(out["g"]).ravel()
    viol = float(np.max(np.concatenate([[0.0], nlp.lbg - g, g - nlp.ubg]))) if g.size else 0.0
    f = float(out["f"])
    return {
        "w": np.asarray(out["x"]).ravel(),
        "z0": np.asarray(z0, dtype=float),
        "objective": f if np.isfinite(f) else None,
        "status": str(st.get("return_status", "unknown")),
        "iterations": iterations(st),
        "grid_violation": viol,
        "solve_time_s": t_solve,
        "build_time_s": t_build,
        "built": built,
        "evals": {k: int(st.get(k, 0)) for k in EVAL_KINDS},
    }


def method_of(nlp: ShootingNLP, opts: Options) -> str:
    """The method ``auto`` stands for: least_squares when the objective is one sum of squares
    (:meth:`ShootingNLP._squares`) and the shooting is single, else ipopt."""
    if opts.method != "auto":
        return opts.method
    return "least_squares" if nlp.squares_fn is not None and nlp.M == 1 else "ipopt"


def _solve_least_squares(nlp: ShootingNLP, opts: Options, z0: np.ndarray, built: bool, t_build: float) -> dict:
    """One penalised least-squares solve (:mod:`sphere_opt.nlp.least_squares`), reported as
    :func:`solve_start` reports IPOPT's: residual evaluations count as objective evaluations,
    Jacobians as gradient evaluations (one rollout with sensitivities each)."""
    if nlp.lsq is None:
        nlp.lsq = PenalisedLeastSquares(nlp)
    t0 = time.perf_counter()
    out = nlp.lsq.solve(z0, opts.penalty, max_nfev=opts.max_iter, tol=opts.tol)
    w = nlp.initial_w(out["z"])
    f = float(nlp.f_fn(w))
    g = np.asarray(nlp.g_fn(w)).ravel()
    viol = float(np.max(np.concatenate([[0.0], nlp.lbg - g, g - nlp.ubg])))
    evals = dict.fromkeys(EVAL_KINDS, 0)
    evals.update(n_call_nlp_f=out["nfev"], n_call_nlp_grad_f=out["njev"])
    return {
        "w": w,
        "z0": np.asarray(z0, dtype=float),
        "objective": f if np.isfinite(f) else None,
        "status": out["status"],
        "iterations": out["nfev"],
        "grid_violation": viol,
        "solve_time_s": time.perf_counter() - t0,
        "build_time_s": t_build,
        "built": built,
        "evals": evals,
    }
