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
* **Replay**: the best parameters are replayed by CVODES and accepted when the equalities of
  the replay (boundary conditions, the sweep) stay within ``replay_slack`` of their tolerances
  (as the GA's; ``replay_boundary_tol`` in their units), every inequality (torque and slew
  bounds, angles, caps, the path tolerance) within ``replay_bound_tol``
  (:func:`sphere_opt.core.constraints.replay_breaks`, collocation's check), and the objective
  and largest path error agree (``replay_objective_rtol``, ``replay_path_tol`` [m]).
* **Back-off** (:func:`back_off`): a replay that breaks an inequality the NLP met on its grid
  is planned again from its genes with that constraint tightened by twice the breach, as
  collocation's (``back_off`` rounds), and judged under the problem's own constraints.
* **Hessian** (``hessian: auto``): exact, in CasADi's expanded form, for a peak objective (an
  epigraph over hundreds of grid rows, whose curvature L-BFGS does not learn); L-BFGS otherwise.

Counting: ``stats.rollouts`` is every integration IPOPT asked for (objective, constraints,
gradient and Jacobian evaluations; a Jacobian is one rollout with sensitivities, kept apart in
``stats.rollouts_by_kind``), over all starts.
"""

from __future__ import annotations

import time
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field

from ..core import executors, interrupts
from ..core.constraints import replay_breaks, widened
from ..core.encoding import Encoding
from ..core.motion import Motion
from ..core.problem import Problem
from ..core.result import Result, agreement, trajectory_metrics
from ..core.stats import Stats, Status
from ..core.trajectory import Trajectory
from ..dynamics.simulate import simulate_cvodes
from ..nlp.shooting import ShootingNLP
from ..search.fitness import Constraints, FitnessSettings
from .ipopt_interface import IpoptOptions
from .multistart import SUCCESS, motion_of, rank, reference_guess, spread, starting_genes
from .registry import BackOffOptions, Interval, ReplayCheckOptions
from .shooting_start import EVAL_KINDS, encoding_for, ipopt_options, method_of, nlp_for, solve_start

INHERITED = ("profile", "n_knots", "min_knot_gap", "tau_bounds", "pin_torque_conditions", "dt")


class Options(ReplayCheckOptions, BackOffOptions):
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
    hessian: Literal["auto", "limited-memory", "exact"] = Field(
        "auto",
        description="IPOPT Hessian: limited-memory (L-BFGS), exact (expanded, not compiled), or auto: exact "
        "for an objective with a peak term whose expanded rollout is small (ODE nodes x steps x genes <= 1e6), "
        "else limited-memory",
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
        res = finish(problem, options, enc, best, starts, t_start)
        return back_off(problem, options, enc, res, best, starts, t_start, say)


def back_off(
    problem: Problem, opts: Options, enc: Encoding, res: Result, best: dict, starts: list, t_start: float, say
) -> Result:
    """While the replay keeps the equalities but breaks an inequality the plan met on its grid (a
    spline's torque or slope overshoots between grid points, the power between them), solve
    again from the last genes with that constraint tightened by twice the breach
    (:func:`sphere_opt.core.constraints.widened`, at most ``opts.back_off`` rounds, the margins
    adding up), each judged under the problem's own constraints; each round replaced is in
    ``stats.back_off``. An interrupt in a round keeps the round before it, replayed."""
    margins: dict[str, float] = {}
    rounds: list[dict[str, Any]] = []
    last = problem  # the problem the last NLP was solved on
    while res.extra.get("replay_verdict") == "breaks" and len(rounds) < opts.back_off and not interrupts.requested():
        try:
            planned, margins = widened(problem, margins, res.extra["replay_breaks"])
        except ValueError as exc:  # a breach as large as the bound: no margin plans inside it
            say(f"shooting: no back-off: {exc}")
            break
        say(f"shooting: {res.message}; planning with margins {margins}")
        _, _, t_build = nlp_for(planned, opts, like=nlp_for(last, opts)[0])  # the same NLP but for its bounds
        last = planned
        s = {**solve_start(planned, opts, best["w"][: enc.n_var]), "start": best["start"], "round": len(rounds) + 1}
        s["build_time_s"] += t_build
        new = finish(problem, opts, enc, s, [*starts, s], t_start, planned)
        if new.status is Status.INTERRUPTED:
            res.status = Status.INTERRUPTED
            res.message = f"interrupted during back-off round {len(rounds) + 1}; the result before it: {res.message}"
            break
        rounds.append({"margins": dict(margins), "status": res.status.value, "message": res.message})
        rounds[-1].update({k: res.stats[k] for k in ("iterations", "solve_time_total_s", "replay_time_s")})
        res, best, starts = new, s, [*starts, s]
    if rounds:
        res.stats["back_off"] = rounds
        res.extra["back_off_margins"] = margins
        res.message += " (planned with margins " + ", ".join(f"{k} {v:.3g}" for k, v in margins.items()) + ")"
    if res.extra.get("replay_verdict") == "breaks":
        res.message += "; next: more back_off rounds, or a bound with room to spare"
    return res


def finish(
    problem: Problem,
    opts: Options,
    enc: Encoding,
    best: dict,
    starts: list[dict],
    t_start: float,
    planned: Problem | None = None,
) -> Result:
    """Replay the best start's parameters with CVODES, check agreement, make the Result.
    ``planned``: the problem the NLP was solved on (a back-off round's, its inequalities
    tightened), if not ``problem``; the result is judged under ``problem``'s own constraints."""
    nlp, _, _ = nlp_for(planned or problem, opts)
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
    G_rep, breaks = None, {}
    converged = best["status"] in SUCCESS
    if rep is not None and rep.finite:
        motion = Motion(problem, rep.measured.report, rep.measured.t)
        G_rep = cons.normalised(motion.violations)
        # the equalities within their tolerances (plus the slack); the inequalities as collocation's
        breaks = replay_breaks(problem, motion, opts.replay_bound_tol)
        agree, amsg, details = agreement(
            nlp_m, trajectory_metrics(problem, rep), bt, opts.replay_objective_rtol, opts.replay_path_tol
        )
    rounds = [s for s in starts if "round" in s]  # back-off rounds: their costs count, not as starts
    starts = [s for s in starts if "round" not in s]
    stopped = [s["start"] for s in starts + rounds if s["status"] in ("interrupted", "not_run")]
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
    elif G_rep is not None and np.any(eq := (cons.offset != 0) & (G_rep > opts.replay_slack)):
        status, msg = "replay_infeasible", f"IPOPT converged but the CVODES replay violates {cons.keys[np.argmax(eq)]}"
    elif breaks:
        status = "breaks"
        msg = (
            "IPOPT converged but the CVODES replay breaks "
            + "; ".join(f"{k} by {v:.3g}" for k, v in breaks.items())
            + f" (tolerance {opts.replay_bound_tol:g})"
        )
    elif not agree:
        status, msg = "replay_disagrees", amsg
    else:
        status, msg = "ok", f"shooting: best of {len(starts)} starts ({best['status']}), replay agrees"
    evals = {k.removeprefix("n_call_nlp_"): int(sum(s["evals"][k] for s in starts + rounds)) for k in EVAL_KINDS}
    stats = {
        "wall_time_s": time.perf_counter() - t_start,
        "replay_time_s": t_rep,
        "seed": int(opts.seed),
        "n_starts": len(starts),
        "best_start": int(best["start"]),
        "iterations": int(best["iterations"]),
        "iterations_total": int(sum(s["iterations"] for s in starts + rounds)),
        "solve_time_total_s": float(sum(s["solve_time_s"] for s in starts + rounds)),
        "build_time_s": float(sum(s["build_time_s"] for s in starts + rounds)),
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
        "ipopt_options": ipopt_options(opts, problem)["ipopt"],
        "replay_integrator": {"method": "cvodes", "rtol": opts.replay_rtol, "atol": opts.replay_atol},
    }
    extra = {
        "genes": w[: nlp.n_z].tolist(),
        "param_names": list(enc.law.param_names),
        "final_time": T,
        "replay_check": details,
        "replay_constraints": None if G_rep is None else {k: float(v) for k, v in zip(cons.keys, G_rep)},
        "replay_breaks": breaks,
        "replay_verdict": status,
    }
    verdict = {
        "ok": Status.SUCCESS,
        "interrupted": Status.INTERRUPTED,
        "not_converged": Status.FAILED,
        "replay_failed": Status.REPLAY_FAILED,
        "replay_infeasible": Status.REPLAY_DISAGREES,
        "breaks": Status.REPLAY_DISAGREES,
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
