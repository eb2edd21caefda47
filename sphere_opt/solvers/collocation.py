"""The `collocation` solver: direct collocation (Legendre or Radau) solved with IPOPT + MUMPS.

``solve(problem, options, guess=None)`` transcribes the problem (``sphere_opt.nlp``),
reusing an NLP already built for the same structure, starts from ``guess`` (any Result or
Trajectory: a simulation, a GA result for the hybrid GA -> collocation, an earlier collocation)
or from an interpolation along the path, solves, and replays the torques through CVODES. A
re-solve of the same NLP (same structure: a changed bound, target or weight) from an earlier
collocation result of this process starts IPOPT from that result's own primal-dual point
(``nlp/start.py``; ``stats["guess"]`` is then ``solution``). Where the time goes, in ``stats``:
``build_time_s`` (the NLP, 0 when reused), ``setup_time_s`` (guess, scales, bounds, parameters),
``solve_time_s`` (IPOPT), ``replay_time_s`` (CVODES) and ``check_time_s`` (the metrics of both
motions and their agreement), within ``wall_time_s``.

Replay tolerances (``replay_*``): the replay integrates the same torques open loop, so it
differs from the NLP by the collocation error, which an open-loop 30 s motion of the full model
amplifies (the heading drifts); the defaults flag a result whose replayed boundary conditions
are off by more than 1e-3 (in their own units), whose objective differs by more than
1e-3 + 2 % of it (``replay_objective_atol`` in the objective's unit, m, W, s or J, plus
``replay_objective_rtol``: the floor keeps a near-zero objective, a path error of 0.1 mm, from
being judged by its relative change alone), or whose largest path error differs by more than 2 cm.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import ConfigDict, Field, field_validator

from ..nlp import feasibility
from .. import interrupts
from ..dynamics.compile import announce
from ..core.problem import Problem
from ..io.result import Result, trajectory_metrics
from ..dynamics.simulate import Trajectory
from ..core.stats import Stats, Status
from ..nlp import start
from ..nlp.collocation import Transcription
from ..nlp.diagnostics import worst_message
from ..nlp.bounds import constraint_bounds, variable_bounds
from ..nlp.points import report_function
from ..nlp.solution import Solution, agreement, collocation_trajectory, replay, unscale
from ..nlp.structure import effective_angles, structure_of
from ..nlp.iterations import IpoptIterations, LiveIterations, chained, ipopt_listener
from .registry import SolverOptions

# IPOPT options fixed for reproducible iteration counts: no time limits, a fixed linear solver
# and its pivoting/scaling, exact Hessians, and a fixed barrier strategy. MUMPS's pivot tolerance
# is raised from IPOPT's default 1e-6 to 1e-3 (pivoting for stability over sparsity): at 1e-6 the
# full-model NLPs with N = 200 crept for thousands of iterations with the inertia correction at
# 1e2-1e8 (an inaccurate factorisation miscounts the inertia); at 1e-3 the correction is not
# needed and the circles converge in 30-170 iterations in all (README, "Full-model solve times").
IPOPT_FIXED = {
    "linear_solver": "mumps",
    "mumps_pivtol": 1e-3,
    "mumps_pivtolmax": 0.1,
    "mumps_permuting_scaling": 7,
    "mumps_scaling": 77,
    "mumps_mem_percent": 1000,
    "hessian_approximation": "exact",
    "nlp_scaling_method": "gradient-based",
    "bound_push": 1e-2,
    "bound_frac": 1e-2,
    "print_level": 0,
    "sb": "yes",
}
SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
STOPPED = ("interrupted", "User_Requested_Stop")  # a signal (interrupts.call_ipopt), or solve()'s callback


class Options(SolverOptions):
    """Collocation settings.

    scheme, degree, intervals: Legendre or Radau points of degree d on N uniform intervals.
    dynamics: ``implicit`` collocates ``model.implicit`` (Kane's M(q) udot = f), ``explicit``
    the explicit ``model.ode``; ``auto`` takes the model's ``dynamics_form``, the faster measured
    form (implicit on the full model, explicit on the planar ones; see the README). build: how IPOPT's derivatives are made
    (``transcription.collocation.BUILDS``): ``local`` assembles them from each interval's and
    point's own SX derivatives (measured fastest build + solve from a cold cache), ``codegen``
    compiles those to C (gcc, cached on disk: slow the first time, then the fastest), ``auto``
    (the default) takes ``codegen`` when its library is already cached and ``local`` otherwise,
    ``expand`` differentiates the whole NLP expanded to SX, ``mx`` the mapped MX graph (measured
    in ``benchmarks/nlp_builds.py``).
    tol, acceptable_tol, max_iter, mu_strategy, ipopt: IPOPT settings (``ipopt`` adds raw
    options). scale_floor: smallest state scale. regularization: weight of the mean square of
    the scaled control (torque / bound, or rate / slew limit) added to the NLP objective, and
    reported apart from it (``stats.regularization_term``). xi_guard: on the full model, keep
    |xi| <= xi_guard [rad] at every point (None: off). At xi = +-90 deg the point-mass pendulum
    lies along motor 1's axis, lam has no inertia and M(q) is singular; unguarded, IPOPT parks
    the pendulum there and spins lam at tens of rad/s, a motion no open-loop replay reproduces.
    check_points: path constraints (power, angles, path tolerance, peak epigraphs) are also
    enforced at this many points per interval between the collocation points, on the
    collocation polynomial, so that a peak cannot bulge between them.
    warm_up: stages solved first, coarse to fine, each a set of these options that differ (for
    example ``{intervals: 50}``); each stage starts from the previous one's NLP motion and the
    last warm-starts this solve (mesh sequencing). A stage's result is not replayed or checked;
    its status, iterations and times are kept in ``stats.warm_up``.
    tau_bounds: torque bounds (lo, hi) [N m] in place of the problem's, for a warm-up stage only:
    a continuation in the bounds (e.g. ``warm_up: [{tau_bounds: [-6, 6]}]`` before the paper's
    0 <= tau <= 6, a start IPOPT need not find from the path guess); the result is always solved,
    replayed and judged under the problem's own bounds.
    replay_method: the replay's CVODES method, ``bdf`` or ``adams``; ``auto`` (the default) takes the
    model's ``replay_method`` (Adams on the planar models, where it is as accurate at the same
    tolerances and half the cost; BDF on the full model). replay_*: CVODES tolerances of the replay and
    the agreement tolerances (module docstring): replay_boundary_tol and replay_path_tol [m] are
    absolute, the objective's is replay_objective_atol + replay_objective_rtol * |objective|. output_dt: replay output step [s].
    """

    model_config = ConfigDict(extra="forbid", frozen=True)
    scheme: Literal["radau", "legendre"] = Field("radau", description="collocation points: Radau IIA or Legendre")
    degree: Annotated[int, Field(ge=1, le=9, strict=True)] = Field(3, description="collocation degree d [-]")
    intervals: Annotated[int, Field(ge=2, le=5000, strict=True)] = Field(60, description="uniform mesh intervals "
                                                                                         "N [-]")
    dynamics: Literal["auto", "implicit", "explicit"] = Field(
        "auto", description="implicit: Kane's M(q) udot = f; explicit: the model's ode; auto: the model's "
                            "dynamics_form, implicit on the full model, explicit on planar ones")
    build: Literal["auto", "local", "codegen", "expand", "mx"] = Field(
        "auto", description="how IPOPT's derivatives are made: local (assembled from each interval's and point's "
                            "own), codegen (the same compiled with gcc, cached on disk), auto (codegen when cached, "
                            "else local), expand (AD of the whole NLP in SX), mx (AD of the MX graph)")
    tol: Annotated[float, Field(gt=0, lt=1)] = Field(1e-8, description="IPOPT tol [scaled NLP units]")
    acceptable_tol: Annotated[float, Field(gt=0, lt=1)] = Field(1e-6, description="IPOPT acceptable_tol [scaled NLP "
                                                                                  "units]")
    max_iter: Annotated[int, Field(ge=1, strict=True)] = Field(3000, description="IPOPT iteration limit [-]")
    mu_strategy: Literal["adaptive", "monotone"] = Field("adaptive", description="IPOPT barrier update strategy")
    ipopt: dict[str, float | int | str] = Field({}, description="raw IPOPT options, added last (e.g. mu_init, "
                                                                "print_level)")
    scale_floor: Annotated[float, Field(gt=0)] = Field(1.0, description="smallest state scale [state units]")
    regularization: Annotated[float, Field(ge=0)] = Field(
        0.0, description="weight of the mean square of the scaled control (torque / bound, or rate / slew limit) "
                         "added to the NLP objective [objective units]; reported as stats.regularization_term")
    xi_guard: Annotated[float, Field(gt=0, lt=1.5707963)] | None = Field(
        1.3, description="full model: keep |xi| <= xi_guard at every point [rad] (M(q) is singular at 90 deg); "
                         "null: off")
    check_points: Annotated[int, Field(ge=0, le=20, strict=True)] = Field(
        0, description="points per interval between the collocation points where path constraints are also "
                       "enforced [-]")
    replay_rtol: Annotated[float, Field(gt=0, lt=1)] = Field(1e-9, description="CVODES relative tolerance of the "
                                                                               "replay [-]")
    replay_atol: Annotated[float, Field(gt=0, lt=1)] = Field(1e-11, description="CVODES absolute tolerance of the "
                                                                                "replay [state units]")
    replay_method: Literal["auto", "bdf", "adams"] = Field(
        "auto", description="CVODES method of the replay: bdf, adams, or auto (the model's replay_method: adams on "
                            "the planar models, bdf on the full model)")
    replay_boundary_tol: Annotated[float, Field(gt=0)] = Field(
        1e-3, description="largest replayed boundary-condition error accepted [each condition's unit]")
    replay_objective_rtol: Annotated[float, Field(gt=0)] = Field(
        0.02, description="largest relative difference of the replayed objective from the NLP's [-]")
    replay_objective_atol: Annotated[float, Field(ge=0)] = Field(
        1e-3, description="absolute floor of that difference, so that an objective near zero is judged by it "
                          "[the objective's unit]")
    replay_path_tol: Annotated[float, Field(gt=0)] = Field(
        0.02, description="largest difference of the replayed max path error from the NLP's [m]")
    output_dt: Annotated[float, Field(gt=0)] = Field(0.02, description="replay output step [s]")
    tau_bounds: tuple[float, float] | None = Field(
        None, description="warm-up stages only: torque bounds (lo, hi) replacing the problem's [N m] (a continuation "
                          "in the bounds); null: the problem's")
    warm_up: tuple[dict[str, Any], ...] = Field(
        (), description="mesh sequencing: stages solved first, coarse to fine, each a set of changes to these "
                        "options (e.g. {intervals: 50}); each warm-starts the next")

    @field_validator("tau_bounds")
    @classmethod
    def _ordered(cls, b):
        if b is not None and not b[0] < b[1]:
            raise ValueError(f"tau_bounds must be (lo, hi) with lo < hi, got {list(b)}")
        return b

    @field_validator("warm_up")
    @classmethod
    def _stages_are_options(cls, stages):
        for k, stage in enumerate(stages):
            if "warm_up" in stage:
                raise ValueError(f"warm_up stage {k + 1} cannot have warm_up stages of its own")
            Options(**stage)  # same names, types and ranges as the options themselves
        return stages

    def stage(self, k: int) -> "Options":
        """The options of warm-up stage ``k``: these options with the stage's changes."""
        return Options(**{**self.model_dump(exclude={"warm_up"}), **self.warm_up[k]})

    def ipopt_options(self) -> dict:
        return {**IPOPT_FIXED, "tol": self.tol, "acceptable_tol": self.acceptable_tol,
                "max_iter": self.max_iter, "mu_strategy": self.mu_strategy, **self.ipopt}

    def replay_scheme(self, problem: Problem) -> str:
        """The replay's CVODES method (``replay_method``, ``auto`` resolved by the model)."""
        return problem.model.replay_method if self.replay_method == "auto" else self.replay_method

    def dynamics_form(self, problem: Problem) -> str:
        if self.dynamics != "auto":
            return self.dynamics
        return problem.model.dynamics_form


_CACHE: dict = {}
_CACHE_MAX = 16
BUILD_COUNT = {"n": 0}  # NLPs built in this process (tests check reuse)


def cached_transcription(problem: Problem, options: Options, progress: bool = False) -> tuple[Transcription, bool, float]:
    """(transcription, built now?, build time [s]) for ``problem``, from the cache if possible;
    with ``progress``, a build longer than a second is announced on stderr."""
    st = structure_of(problem, options.scheme, options.degree, options.intervals,
                      options.dynamics_form(problem), options.build, options.ipopt_options(), options.xi_guard,
                      options.check_points)
    if st in _CACHE:
        return _CACHE[st], False, 0.0
    t0 = time.perf_counter()
    with interrupts.phase("build"), announce(f"the collocation NLP ({problem.model.name}, N = {options.intervals}, "
                                             f"{options.build})", progress):
        tr = Transcription(st, problem.model, problem.path)
        # one iteration callback per NLP: stops IPOPT on SIGINT/SIGTERM, routes iterates to solve()'s
        # callback and to the live iteration count
        tr.iterations = IpoptIterations(tr.nv, tr.ng, tr.np)
        tr.make_solver(options.ipopt_options(), options.build, tr.iterations, progress)
    BUILD_COUNT["n"] += 1
    if len(_CACHE) >= _CACHE_MAX:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[st] = tr
    return tr, True, time.perf_counter() - t0


def _check_state_conditions(problem: Problem, tr: Transcription) -> None:
    """Initial conditions on quantities fixed by the initial state must already hold."""
    names = tuple(n for n in problem.initial if n not in tr.st.bc0)
    if not names:
        return
    vals = np.asarray(report_function(problem.model, names)(problem.x0, np.zeros(problem.model.nu))).ravel()
    for n, v in zip(names, vals):
        if abs(v - problem.initial[n]) > 1e-9:
            raise ValueError(f"problem {problem.name!r}: initial condition {n} = {problem.initial[n]} "
                             f"contradicts the initial state, where {n} = {v:.6g}")


def _silent(msg: str) -> None:
    """``say`` when progress is off."""


def solve(problem: Problem, options: Options, guess=None, progress: bool = False, callback=None) -> Result:
    """Solve ``problem`` by direct collocation, after any warm-up stages; see the module docstring.
    ``callback(Progress)`` is called after every IPOPT iteration (True stops IPOPT)."""
    if problem.law is not None:
        raise ValueError(f"problem {problem.name!r} prescribes its torques: use the simulate solver")
    if options.tau_bounds is not None:
        raise ValueError("collocation: tau_bounds is for warm_up stages only (the result is judged under the "
                         "problem's own bounds)")
    say = (lambda msg: print(msg, flush=True)) if progress else _silent
    t_start = time.perf_counter()
    stages, n_wu = [], len(options.warm_up)
    for k in range(n_wu):
        sk = options.stage(k)
        say(f"collocation: warm-up stage {k + 1}/{n_wu}: {options.warm_up[k]}")
        r = _solve_nlp(problem, sk, guess, say, callback)
        stages.append({"changes": dict(options.warm_up[k]), "status": r.status, **r.stats()})
        guess = r.traj
        if r.status in STOPPED:  # the stage's last iterate is what there is: reported as the solve
            stages.pop()
            stage = f" of warm-up stage {k + 1} of {n_wu}"
            break
    else:
        r = _solve_nlp(problem, options, guess, say, callback)
        stage = f" of the final stage, after {n_wu} warm-up stage{'s' if n_wu > 1 else ''}" if n_wu else ""
    res = _finish(problem, options, r, t_start, say, stage)
    if stages:
        res.stats["warm_up"] = stages
        res.stats["solve_time_total_s"] = res.stats["solve_time_s"] + sum(s["solve_time_s"] for s in stages)
        res.stats["iterations_total"] = res.stats["iterations"] + sum(s["iterations"] for s in stages)
    return res


@dataclass
class _Solve:
    """One IPOPT solve: its transcription, solution and motion, status, constraint values and
    bounds (for the failure message), and its figures."""

    tr: Transcription
    sol: Solution
    traj: Trajectory
    status: str
    iters: int
    g: object
    lbg: np.ndarray
    ubg: np.ndarray
    built: bool
    t_build: float
    t_setup: float
    t_solve: float
    nlp_obj: float
    term_vals: dict
    reg: float
    guess: str
    ipopt_t_wall_total: float
    n_f: int = -1
    diagnosis: str = ""  # for an infeasible problem: the constraint groups to blame
    point: start.NlpPoint | None = None  # the solution's NLP point, for an exact restart

    def stats(self) -> dict:
        """The solve's figures under their ``stats`` names (a warm-up stage's and the final's)."""
        return {"build_time_s": self.t_build, "setup_time_s": self.t_setup, "solve_time_s": self.t_solve,
                "iterations": self.iters,
                "evaluations": self.n_f,
                "nlp_built": self.built, "n_variables": self.tr.nv, "n_constraints": self.tr.ng,
                "nlp_objective": self.nlp_obj, "regularization_term": self.reg, "guess": self.guess,
                "ipopt_t_wall_total": self.ipopt_t_wall_total}


def _solve_nlp(problem: Problem, options: Options, guess, say, callback=None) -> _Solve:
    """One IPOPT solve: the transcription (cached), the guess, the bounds, the solution."""
    if options.tau_bounds is not None:  # a warm-up stage's continuation in the torque bounds
        problem = replace(problem, bounds=replace(problem.bounds, tau=tuple(options.tau_bounds)))
    tr, built, t_build = cached_transcription(problem, options, say is not _silent)
    t_setup = time.perf_counter()
    say(f"collocation: {'built' if built else 'reused'} NLP ({tr.nv} variables, {tr.ng} constraints"
        f"{f', {t_build:.2f} s' if built else ''})")
    _check_state_conditions(problem, tr)
    s0 = start.starting_point(tr, problem, guess, options.scale_floor)
    solver, sz, sw, sT, duals = s0.solver, s0.sz, s0.sw, s0.sT, s0.duals
    lbx, ubx = variable_bounds(tr, problem, sz, sw, sT)
    v0 = np.clip(s0.v, lbx, ubx)
    lbg, ubg = constraint_bounds(tr, problem, s0.T, effective_angles(problem, options.xi_guard))
    weights = problem.objective.terms()
    p = tr.nlp_parameters(weights, sz, sw, sT, problem.horizon.T, options.regularization)

    t0 = time.perf_counter()
    t_setup = t0 - t_setup
    user = ipopt_listener(callback, lbg, ubg)
    live = LiveIterations(lbg, ubg) if say is not _silent else None  # the iteration count, live on stderr
    try:
        with tr.iterations.listening(chained(user, live)):
            out, interrupted = interrupts.call_ipopt(solver, x0=v0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, **duals)
    finally:
        if live is not None:
            live.close()
    if user is not None and user.error is not None:
        raise user.error
    t_solve = time.perf_counter() - t0
    ist = solver.stats()
    status = "interrupted" if interrupted else str(ist.get("return_status", "unknown"))
    iters = int(ist.get("iter_count", -1))
    say(f"collocation: IPOPT {status} after {iters} iterations in {t_solve:.2f} s")
    diagnosis = ""
    if status in feasibility.INFEASIBLE:
        say("collocation: feasibility checks, one constraint group removed at a time")
        diagnosis = feasibility.diagnose(tr, problem, (feasibility.rest_point(tr, problem, sz), v0),
                                         tr.nlp_parameters({}, sz, sw, sT, problem.horizon.T, 0.0), lbx, ubx, lbg, ubg)
    v = np.asarray(out["x"]).ravel()
    sol = unscale(tr, v, sz, sw, sT, problem.horizon.T)
    terms_v, reg_v = tr.terms_fn(v, p)
    terms = np.asarray(terms_v).ravel()
    term_vals = dict(zip(tr.term_names, terms.tolist()))
    nlp_obj = float(sum(w * term_vals[k] for k, w in weights.items()))
    point = start.NlpPoint(tr.st, v, np.asarray(out["lam_x"]).ravel(), np.asarray(out["lam_g"]).ravel(), sz, sw, sT)
    return _Solve(tr, sol, collocation_trajectory(tr, sol), status, iters, out["g"], lbg, ubg, built, t_build, t_setup,
                  t_solve, nlp_obj, term_vals, float(options.regularization * float(reg_v)), s0.source,
                  float(ist.get("t_wall_total", np.nan)), int(ist.get("n_call_nlp_f", -1)), diagnosis, point)


def _finish(problem: Problem, options: Options, r: _Solve, t_start: float, say, stage: str = "") -> Result:
    """Replay a solve's torques through CVODES, check agreement, and make the Result. ``stage``
    names the solve among warm-up stages in an interrupt's message (" of warm-up stage 1 of 1")."""
    tr, sol, traj, status, iters = r.tr, r.sol, r.traj, r.status, r.iters
    interrupted = status in STOPPED
    if interrupted:  # by a signal, or by solve()'s callback: IPOPT's code says which way it stopped
        status = "User_Requested_Stop"
    t0 = time.perf_counter()
    rep_traj, rep_msg = None, ""
    try:
        if not interrupted:  # an interrupted iterate is no solution: not replayed
            with interrupts.phase("replay"):
                rep_traj = replay(problem, sol, options.output_dt, options.replay_rtol, options.replay_atol,
                                  options.replay_scheme(problem))
    except RuntimeError as exc:
        rep_msg = f"replay failed: {exc}"
    except KeyboardInterrupt:  # IPOPT's answer stands, not replayed
        rep_msg, interrupted = f"IPOPT: {status} in {iters} iterations, interrupted during the CVODES replay", True
    t_replay = time.perf_counter() - t0

    ok = status in SUCCESS and not interrupted
    verdict = Status.INTERRUPTED if interrupted else Status.of_ipopt(status)
    details = {}
    if interrupted:
        message = (f"interrupted ({interrupts.signal_name() or 'SIGINT'}): " + (
            rep_msg or f"the last iterate after {iters} IPOPT iterations{stage}, not replayed (it need not satisfy the "
                       f"dynamics); " + worst_message(tr, r.g, r.lbg, r.ubg, sol.T)))
    elif ok:
        message = f"IPOPT: {status} in {iters} iterations"
    else:
        message = f"IPOPT: {status} after {iters} iterations; " + (r.diagnosis or worst_message(tr, r.g, r.lbg,
                                                                                                  r.ubg, sol.T))
    t_check = time.perf_counter()
    if rep_traj is not None:
        nlp_m = {**trajectory_metrics(problem, traj), "objective": r.nlp_obj}
        rep_m = trajectory_metrics(problem, rep_traj)
        agree, amsg, details = agreement(nlp_m, rep_m, options.replay_boundary_tol,
                                         options.replay_objective_rtol, options.replay_path_tol,
                                         options.replay_objective_atol)
        if ok and not agree:
            ok, message, verdict = False, f"{message}, but {amsg}", Status.REPLAY_DISAGREES
    elif ok:
        ok, message, verdict = False, f"{message}, but the {rep_msg}", Status.REPLAY_FAILED
    t_check = time.perf_counter() - t_check
    say(f"collocation: {message}")

    stats = Stats.from_dict({"wall_time_s": time.perf_counter() - t_start, **r.stats(), "replay_time_s": t_replay,
                             "check_time_s": t_check})
    settings = {**options.model_dump(), "ipopt_options": options.ipopt_options(),
                "dynamics_form": tr.st.dynamics, "nlp_build": tr.build, "controls": "torque rate (torque as state)" if tr.st.continuous
                else "torque, piecewise constant", "replay_integrator": {"method": "cvodes", "rtol": options.replay_rtol,
                                                                       "atol": options.replay_atol,
                                                                       "scheme": options.replay_scheme(problem)}}
    extra = {"nlp_terms": r.term_vals, "control_law": sol.law_desc, "replay_check": details}
    if not problem.horizon.free:
        extra["horizon"] = "fixed"
    res = Result(problem=problem, solver="collocation", success=ok, message=message, status=verdict, solver_status=status,
                 trajectory=traj, replay=rep_traj, control_params=sol.law_params, stats=stats, settings=settings,
                 extra=extra, metrics_override={"objective": r.nlp_obj})
    if status in SUCCESS and not interrupted:  # a re-solve of the same NLP from this result starts at its point
        start.keep(res, r.point)
    return res
