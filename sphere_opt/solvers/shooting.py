"""The `shooting` solver: gradient search (IPOPT or Gauss-Newton, exact derivatives through the integrator) over
the GA's own torque family, from many starts.

* **Decision variables**: the genes of the GA's encoding (:mod:`sphere_opt.core.encoding`), by
  default the problem file's ``ga`` section's profile, knots, knot gap, torque-gene bounds and
  pins (:func:`defaults_from`), so that ``--solver shooting`` and ``--solver ga`` search the same
  family; with a free horizon T is a decision too. The NLP: :mod:`sphere_opt.nlp.shooting`.
* **Method** (``method``): ``ipopt``, the NLP with its constraints by IPOPT; ``least_squares``,
  penalised bounded Gauss-Newton over the genes (:mod:`sphere_opt.nlp.least_squares`), for
  objectives that are one sum of squares (RMS path error, effort) in single shooting; ``auto``
  (default) picks least_squares for those and IPOPT otherwise. On circle_3p5 (30 s open loop,
  RMS radial error) IPOPT with L-BFGS, single or multiple shooting, left every start it was
  given (RMS error 0.006 m to 1.3 m from a 0.41 % start; 30 segments from the fit to collocation's
  torques diverged)
  while Gauss-Newton converged from the fit (measured; benchmarks/spline_ceiling.py).
* **Integration**: ``rk4`` (``mapaccum``, exact AD derivatives of the RK4 map, step ``dt``) or
  ``cvodes`` (forward sensitivities); single shooting, or multiple shooting over ``segments``.
* **Multi-start**: ``n_starts`` gene vectors from a seeded Latin hypercube over the gene box
  (plus the ``guess``'s genes first: a GA result's, for the memetic GA + shooting, or a fit to
  any other guess's torques, e.g. collocation's; its motion then seeds the segment states; given
  no guess, with ``reference_start``, the fit to the model's reference motion, collocation's own
  initial guess: on circle_3p5 that start, the robot at rest, converged to a better spline than
  the fit to collocation's optimum, measured in benchmarks/spline_ceiling.py), solved
  independently through the current executor
  (:mod:`sphere_opt.core.executors`). The best start, IPOPT-converged and feasible first, is the
  family's ceiling; ``stats.starts`` lists every start and ``stats.spread`` their objectives.
* **Replay**: the best parameters are replayed by CVODES and accepted when the normalised
  constraints of the replay stay within ``replay_slack`` (as the GA's; equalities within
  ``replay_boundary_tol`` in their units) and the objective and largest path error agree
  (``replay_objective_rtol``, ``replay_path_tol`` [m]).

Counting: ``stats.rollouts`` is every integration IPOPT asked for (objective, constraints,
gradient and Jacobian evaluations; a Jacobian is one rollout with sensitivities, kept apart in
``stats.rollouts_by_kind``), over all starts.
"""

from __future__ import annotations

import hashlib
import pickle
import time
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field

from ..core import executors, interrupts
from ..core.encoding import Encoding, EncodingSettings
from ..core.metrics import constraint_violations
from ..core.problem import Problem
from ..core.result import Result, agreement, trajectory_metrics
from ..core.stats import Stats, Status
from ..core.trajectory import Trajectory
from ..dynamics.simulate import simulate_cvodes
from ..nlp.least_squares import PenalisedLeastSquares
from ..nlp.shooting import NLPSettings, ShootingNLP
from ..search.fitness import Constraints, FitnessSettings
from .ipopt_interface import IpoptOptions, iterations
from .multistart import SUCCESS, motion_of, rank, reference_guess, spread, starting_genes
from .registry import Interval, ReplayCheckOptions

INHERITED = ("profile", "n_knots", "min_knot_gap", "tau_bounds", "pin_torque_conditions", "dt")
EVAL_KINDS = ("n_call_nlp_f", "n_call_nlp_g", "n_call_nlp_grad_f", "n_call_nlp_jac_g", "n_call_nlp_hess_l")


class Options(ReplayCheckOptions):
    """The shooting solver's options, the problem file's ``shooting:`` section: the torque
    family (by default the file's ``ga`` section's, see :func:`defaults_from`), integration,
    multi-start, the method and IPOPT's settings, and the replay. Each option is described in its
    field (``sphere-opt schema``, or the docs' problem-file reference)."""

    profile: Literal["auto", "three_piece", "cubic_spline"] = Field(
        "auto",
        description="torque profile per motor (auto: three_piece on the 3-D model, cubic_spline on planar "
        "ones; default: the ga section's)",
    )
    n_knots: Annotated[int, Field(ge=2, le=80, strict=True)] = Field(8, description="cubic-spline knots K [-]")
    min_knot_gap: Annotated[float, Field(gt=0)] = Field(
        0.5, description="least gap between the three-piece spline's knot times [s]"
    )
    tau_bounds: Interval | None = Field(
        None, description="bounds of the torque values [N m] (null: the problem's torque bounds)"
    )
    pin_torque_conditions: bool = Field(
        True, description="write, not search, the profile values fixed by torque boundary conditions"
    )
    integrator: Literal["rk4", "cvodes"] = Field(
        "rk4", description="rk4: fixed-step RK4 (mapaccum) inside the NLP; cvodes: CVODES with forward sensitivities"
    )
    dt: Annotated[float, Field(gt=0, le=0.5)] = Field(
        0.02, description="grid step of the rollout, where path constraints act [s]"
    )
    segments: Annotated[int, Field(ge=1, le=200, strict=True)] = Field(
        1, description="multiple-shooting segments M (1: single shooting) [-]"
    )
    rtol: Annotated[float, Field(gt=0, lt=1)] = Field(1e-8, description="CVODES relative tolerance inside the NLP [-]")
    atol: Annotated[float, Field(gt=0, lt=1)] = Field(
        1e-10, description="CVODES absolute tolerance inside the NLP [state units]"
    )
    xi_guard: Annotated[float, Field(gt=0)] | None = Field(
        1.3, description="full model: keep |xi| <= xi_guard on the grid [rad] (null: off)"
    )
    segment_states: Literal["path", "rollout"] = Field(
        "path",
        description="initial segment states: along the path's reference (path) or from a rollout of the "
        "start (rollout)",
    )
    compiled: bool = Field(True, description="compile the NLP's functions with the system C compiler")
    eq_tol: Annotated[float, Field(ge=0)] = Field(
        0.0, description="boundary conditions within this (0: exact equalities) [each quantity's unit]"
    )
    sweep_tol: Annotated[float, Field(ge=0)] = Field(0.0, description="swept angle within this of its target [rad]")
    n_starts: Annotated[int, Field(ge=0, strict=True)] = Field(
        8, description="multi-start: Latin-hypercube starts besides the guess [-]"
    )
    seed: Annotated[int, Field(ge=0, strict=True)] = Field(1, description="seed of the Latin-hypercube starts")
    start_radius: Annotated[float, Field(gt=0, le=1)] = Field(
        1.0,
        description="Latin-hypercube starts within this fraction of the gene box's half-widths about the guess "
        "(1: over the whole gene box) [-]",
    )
    reference_start: bool = Field(
        True,
        description="given no guess, start first from the family fitted to the model's reference motion "
        "(collocation's initial guess; on the full model: at rest)",
    )
    method: Literal["auto", "ipopt", "least_squares"] = Field(
        "auto",
        description="ipopt: the NLP by IPOPT; least_squares: penalised Gauss-Newton (sphere_opt.nlp.least_squares); "
        "auto: least_squares for a sum-of-squares objective in single shooting, else ipopt",
    )
    penalty: Annotated[float, Field(gt=0)] = Field(
        1.0, description="least_squares: first penalty weight on the constraint violations [1 / row unit]"
    )
    hessian: Literal["limited-memory", "exact"] = Field(
        "limited-memory", description="IPOPT Hessian: limited-memory (L-BFGS) or exact"
    )
    tol: Annotated[float, Field(gt=0)] = Field(
        1e-8, description="IPOPT tol [scaled NLP units]; least_squares: scipy ftol = xtol = gtol"
    )
    max_iter: Annotated[int, Field(ge=1, strict=True)] = Field(
        300,
        description="IPOPT iteration limit per start (least_squares: residual evaluations per start, all "
        "penalty rounds) [-]",
    )
    ipopt: IpoptOptions = Field({}, description="raw IPOPT options, added last; checked with IPOPT when read")
    replay_boundary_tol: Annotated[float, Field(gt=0)] = Field(
        0.01, description="largest replayed boundary-condition error accepted [each condition's unit]"
    )
    replay_objective_rtol: Annotated[float, Field(gt=0)] = Field(
        0.02, description="largest relative difference of the replayed objective from the NLP's [-]"
    )
    replay_path_tol: Annotated[float, Field(gt=0)] = Field(
        0.02, description="largest difference of the replayed max path error from the NLP's [m]"
    )
    output_dt: Annotated[float, Field(gt=0)] = Field(0.02, description="replay output step [s]")


def defaults_from(cfg) -> dict:
    """The family keys of the file's ``ga`` section (profile, knots, gap, torque-gene bounds,
    pins, RK4 step), the defaults a ``shooting`` section overrides."""
    ga = dict(cfg.ga or {})
    return {k: ga[k] for k in INHERITED if k in ga}


def encoding_for(problem: Problem, opts) -> Encoding:
    """The GA encoding of the same family, with three-piece knots in fraction coordinates."""
    profile = opts.profile if opts.profile != "auto" else problem.model.torque_profile
    return Encoding(
        problem,
        EncodingSettings(
            profile, opts.n_knots, "fractions", opts.min_knot_gap, opts.tau_bounds, None, opts.pin_torque_conditions
        ),
    )


def ipopt_options(opts: Options) -> dict:
    base = {
        "hessian_approximation": opts.hessian,
        "tol": opts.tol,
        "max_iter": opts.max_iter,
        "linear_solver": "mumps",
        "print_level": 0,
        "sb": "yes",
        "nlp_scaling_method": "gradient-based",
    }
    return {"ipopt": {**base, **opts.ipopt}, "print_time": False}


_NLPS: dict[str, ShootingNLP] = {}


def nlp_for(problem: Problem, opts: Options) -> tuple[ShootingNLP, bool, float]:
    """The NLP of (problem, options), built once per process; (nlp, built now, build seconds)."""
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
            opts.compiled,
            opts.eq_tol,
            opts.sweep_tol,
        ),
        ipopt_options(opts),
    )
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


def grid_trajectory(nlp: ShootingNLP, w: np.ndarray) -> Trajectory:
    """The motion the NLP saw: states and torques on its grid, the work by the trapezoid rule."""
    X, U, T = (np.asarray(v) for v in nlp.motion(w))
    model = nlp.problem.model
    t = np.linspace(0.0, float(T.ravel()[0]), X.shape[1])
    P = np.asarray(model.power.map(t.size)(X, U)).sum(axis=0)
    work = np.concatenate([[0.0], np.cumsum(0.5 * (P[1:] + P[:-1]) * np.diff(t))])
    return Trajectory(model, t, model.normalize_state(X), U, work)


def solve(problem: Problem, options: Options, guess=None, progress: bool = False) -> Result:
    """Multi-start shooting over the GA family; see the module docstring."""
    if problem.law is not None:
        raise ValueError(f"problem {problem.name!r} prescribes its torques: use the simulate solver")
    say = (lambda msg: print(msg, flush=True)) if progress else (lambda msg: None)
    t_start = time.perf_counter()
    enc = encoding_for(problem, options)
    if guess is None and options.reference_start:
        guess = reference_guess(problem)
    Z0, n_guess = starting_genes(enc, options, guess)
    say(f"shooting: {len(Z0)} starts, {enc.n_var} genes, {options.integrator}, {options.segments} segment(s)")
    motion = motion_of(guess)
    with interrupts.handled():  # a signal in one start skips the rest (solve_start), replayed as interrupted
        starts = executors.run_all(
            solve_start, [(problem, options, z, motion if i < n_guess else None) for i, z in enumerate(Z0)]
        )
        for i, s in enumerate(starts):
            s["start"] = i
        best = min(starts, key=rank)
        say(f"shooting: best start {best['start']}: {best['status']}, objective {best['objective']}")
        return finish(problem, options, enc, best, starts, t_start)


def finish(problem: Problem, opts: Options, enc: Encoding, best: dict, starts: list[dict], t_start: float) -> Result:
    """Replay the best start's parameters with CVODES, check agreement, make the Result."""
    nlp, _, _ = nlp_for(problem, opts)
    w = best["w"]
    p, T_row = (np.asarray(v).ravel() for v in nlp.param_fn(w[: nlp.n_z]))
    T = float(T_row[0])
    traj = grid_trajectory(nlp, w)
    t0 = time.perf_counter()
    try:
        with interrupts.phase("replay"):
            rep, why = (
                simulate_cvodes(
                    problem.model,
                    enc.law,
                    p,
                    T,
                    problem.x0,
                    opts.output_dt,
                    opts.replay_rtol,
                    opts.replay_atol,
                    max_num_steps=200000,
                ),
                "",
            )
    except RuntimeError as exc:
        rep, why = None, str(exc)
    t_rep = time.perf_counter() - t0
    # the replay may be off what the NLP met (within eq_tol, sweep_tol) by the replay tolerances
    bt = opts.replay_boundary_tol + opts.eq_tol
    cons = Constraints(problem, FitnessSettings(eq_tol=bt, sweep_tol=0.05 + opts.sweep_tol))
    nlp_m = {**trajectory_metrics(problem, traj), "objective": best["objective"]}
    details: dict[str, Any] = {}
    G_rep = None
    converged = best["status"] in SUCCESS
    if rep is not None and rep.finite:
        G_rep = cons.normalised(constraint_violations(problem, rep.measured.report, rep.measured.t))
        agree, amsg, details = agreement(
            nlp_m, trajectory_metrics(problem, rep), bt, opts.replay_objective_rtol, opts.replay_path_tol
        )
    stopped = [s["start"] for s in starts if s["status"] == "interrupted"]
    if stopped:
        status = "interrupted"
        msg = (
            f"interrupted ({interrupts.signal_name() or 'SIGINT'}) in start {stopped[0]} of {len(starts)}: "
            f"the best start so far (start {best['start']}, {best['status']})"
        )
    elif not converged:
        who = "least squares" if method_of(nlp, opts) == "least_squares" else "IPOPT"
        status, msg = "not_converged", f"{who}: {best['status']} on every start (best start {best['start']})"
    elif rep is None or not rep.finite:
        status, msg = "replay_failed", f"the CVODES replay failed: {why or 'non-finite state'}"
    elif G_rep is not None and not cons.kept(G_rep, opts.replay_slack):  # G_rep is set with a finite replay
        bad = cons.keys[int(np.argmax(G_rep - cons.replay_limits(opts.replay_slack)))]
        status, msg = "replay_infeasible", f"IPOPT converged but the CVODES replay violates {bad}"
    elif not agree:
        status, msg = "replay_disagrees", amsg
    else:
        status, msg = "ok", f"shooting: best of {len(starts)} starts ({best['status']}), replay agrees"
    evals = {k.removeprefix("n_call_nlp_"): int(sum(s["evals"][k] for s in starts)) for k in EVAL_KINDS}
    stats = {
        "wall_time_s": time.perf_counter() - t_start,
        "replay_time_s": t_rep,
        "seed": int(opts.seed),
        "n_starts": len(starts),
        "best_start": int(best["start"]),
        "iterations": int(best["iterations"]),
        "iterations_total": int(sum(s["iterations"] for s in starts)),
        "solve_time_total_s": float(sum(s["solve_time_s"] for s in starts)),
        "build_time_s": float(sum(s["build_time_s"] for s in starts)),
        "rollouts": int(sum(evals.values())),
        "rollouts_by_kind": evals,
        "grid_steps": nlp.N,
        "segments": nlp.M,
        "n_genes": nlp.n_z,
        "spread": spread(starts),
        "starts": [
            {k: s[k] for k in ("start", "status", "objective", "iterations", "grid_violation", "solve_time_s")}
            for s in starts
        ],
    }
    settings = {
        **opts.model_dump(),
        "encoding": enc.describe(),
        "ipopt_options": ipopt_options(opts)["ipopt"],
        "replay_integrator": {"method": "cvodes", "rtol": opts.replay_rtol, "atol": opts.replay_atol},
    }
    extra = {
        "genes": w[: nlp.n_z].tolist(),
        "param_names": list(enc.law.param_names),
        "final_time": T,
        "replay_check": details,
        "replay_constraints": None if G_rep is None else {k: float(v) for k, v in zip(cons.keys, G_rep)},
    }
    verdict = {
        "ok": Status.SUCCESS,
        "interrupted": Status.INTERRUPTED,
        "not_converged": Status.FAILED,
        "replay_failed": Status.REPLAY_FAILED,
        "replay_infeasible": Status.REPLAY_DISAGREES,
        "replay_disagrees": Status.REPLAY_DISAGREES,
    }[status]
    return Result(
        problem=problem,
        solver="shooting",
        message=msg,
        status=verdict,
        solver_status=str(best["status"]),
        trajectory=traj,
        replay=rep,
        control_params=p,
        stats=Stats.from_dict(stats),
        settings=settings,
        extra=extra,
        metrics_override={"objective": best["objective"]},
    )
