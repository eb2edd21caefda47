"""The `collocation` solver: direct collocation (Legendre or Radau) solved with IPOPT + MUMPS.

``solve(problem, options, guess=None)`` transcribes the problem (``sphere_opt.nlp``),
reusing an NLP already built for the same structure, starts from ``guess`` (any Result or
Trajectory: a simulation, a GA result for the hybrid GA -> collocation, an earlier collocation)
or from an interpolation along the path, solves, and replays the torques through CVODES. A
re-solve of the same NLP (same structure: a changed bound, target or weight) from an earlier
collocation result of this process starts IPOPT from that result's own primal-dual point
(``Result.nlp_point``, ``nlp/scaled.py``; ``stats["guess"]`` is then ``solution``). Where the time goes, in ``stats``:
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
from typing import Any

import numpy as np

from ..core import interrupts
from ..core.constraints import effective_angles, replay_breaks, widened
from ..core.motion import Motion
from ..core.problem import Problem
from ..core.result import Result, agreement, trajectory_metrics
from ..core.stats import IPOPT_CONVERGED, Stats, Status
from ..dynamics.compile import announce
from ..nlp import feasibility
from ..nlp.collocation import Bounds, IpoptSolver, Transcription
from ..nlp.fatrop import AUTO_MODELS, FatropSolver, NotStageable
from ..nlp.iterations import StallWatch
from ..nlp.point_functions import report_function
from ..nlp.scaled import NlpPoint, Solution, Start, rest_point, starting_point
from ..nlp.structure import Structure, structure_of
from .collocation_options import Options
from .ipopt_interface import iterations
from .registry import Cost

STOPPED = ("interrupted", "User_Requested_Stop")  # a signal (interrupts.call_ipopt), or solve()'s callback
EVALUATIONS = ("t_wall_nlp_f", "t_wall_nlp_g", "t_wall_nlp_grad_f", "t_wall_nlp_jac_g", "t_wall_nlp_hess_l")
# ``auto`` running local derivatives compiles them in the background once the solves of the NLP
# have spent this long [s] evaluating them in CasADi's virtual machine: after one solve of a full-
# model circle (3-10 s each), after 10-50 re-solves of a planar problem (0.01-0.05 s each)
BACKGROUND_MIN_EVAL_S = 0.5


class TranscriptionCache:
    """The NLPs built in this process, by structure, each with its IPOPT (:class:`IpoptSolver`):
    a problem of the same structure as an earlier one reuses them. Holds the ``maxsize`` most
    recently built; ``builds`` counts the NLPs it has built."""

    def __init__(self, maxsize: int = 16):
        self.maxsize, self.builds = maxsize, 0
        self._entries: dict[tuple[Structure, str], IpoptSolver] = {}
        self.refused: dict[Structure, str] = {}  # why fatrop cannot take a structure's NLP

    def get_or_build(
        self, problem: Problem, options: Options, progress: bool = False, nlpsol: str | None = None
    ) -> tuple[IpoptSolver, bool, float]:
        """(the NLP's solver, built now?, build time [s]) for ``problem``; with ``progress``, a
        build longer than a second is announced on stderr. ``nlpsol`` (default the options'):
        ``ipopt``, ``fatrop`` (:class:`~sphere_opt.nlp.fatrop.NotStageable` when it cannot take the
        NLP) or ``auto`` (on ``AUTO_MODELS`` fatrop, or IPOPT on the same stage-ordered NLP where fatrop
        cannot take it; elsewhere IPOPT on its own NLP: :attr:`refused` says why)."""
        nlpsol = nlpsol or options.nlpsol
        st = structure_of(
            problem,
            options.scheme,
            options.degree,
            options.N,
            options.dynamics_form(problem),
            options.build,
            options.ipopt_options(),
            options.xi_guard,
            options.check_points,
            # the stage-ordered NLP only where fatrop may run: auto's IPOPT is IPOPT's own NLP
            staged=options.nlpsol == "fatrop" or (options.nlpsol == "auto" and problem.model.name in AUTO_MODELS),
        )
        if nlpsol == "auto" and st.model not in AUTO_MODELS:
            self.refused.setdefault(st, f"measured on the {st.model} model: IPOPT's optima are better (nlp.fatrop)")
        if nlpsol == "auto":
            nlpsol = "ipopt" if st in self.refused else "fatrop"
        key = (st, nlpsol)
        if key in self._entries:
            ip = self._entries[key]
            if not ip.compiled_since():
                return ip, False, 0.0
            t0 = time.perf_counter()  # a background compile has ended since: load its library
            with interrupts.phase("build"):
                ip.upgrade()
            return ip, False, time.perf_counter() - t0
        t0 = time.perf_counter()
        with (
            interrupts.phase("build"),
            announce(f"the collocation NLP ({problem.model.name}, N = {options.intervals}, {options.build})", progress),
        ):
            kind = FatropSolver if nlpsol == "fatrop" else IpoptSolver
            try:
                ip = kind(st, problem.model, problem.path, options.ipopt_options(), options.build, progress)
            except NotStageable as e:
                if options.nlpsol != "auto":
                    raise ValueError(f"collocation: nlpsol fatrop cannot take this NLP: {e}") from None
                self.refused[st] = f"fatrop cannot take this NLP: {e}"
                return self.get_or_build(problem, options, progress, "auto")
        self.builds += 1
        if len(self._entries) >= self.maxsize:
            self._entries.pop(next(iter(self._entries)))
        self._entries[key] = ip
        return ip, True, time.perf_counter() - t0

    def solvers(self) -> list[IpoptSolver]:
        """The cached NLPs' solvers, oldest first."""
        return list(self._entries.values())

    def clear(self) -> None:
        self._entries.clear()


CACHE = TranscriptionCache()  # this solver's: every solve() goes through it


def _check_state_conditions(problem: Problem, st: Structure) -> None:
    """Initial conditions on quantities fixed by the initial state must already hold."""
    names = tuple(n for n in problem.initial if n not in st.bc0)
    if not names:
        return
    vals = np.asarray(report_function(problem.model, names)(problem.x0, np.zeros(problem.model.nu))).ravel()
    for n, v in zip(names, vals):
        if abs(v - problem.initial[n]) > 1e-9:
            raise ValueError(
                f"problem {problem.name!r}: initial condition {n} = {problem.initial[n]} "
                f"contradicts the initial state, where {n} = {v:.6g}"
            )


def _silent(msg: str) -> None:
    """``say`` when progress is off."""


def solve(problem: Problem, options: Options, guess=None, progress: bool = False, callback=None) -> Result:
    """Solve ``problem`` by direct collocation, after any warm-up stages; see the module docstring.
    ``callback(Progress)`` is called after every IPOPT iteration (True stops IPOPT)."""
    if problem.law is not None:
        raise ValueError(f"problem {problem.name!r} prescribes its torques: use the simulate solver")
    if options.tau_bounds is not None:
        raise ValueError(
            "collocation: tau_bounds is for warm_up stages only (the result is judged under the problem's own bounds)"
        )
    say = (lambda msg: print(msg, flush=True)) if progress else _silent
    t_start = time.perf_counter()
    options = options.resolved(problem)  # N from the horizon and fastest mode, the regulariser, unless given
    stages, n_wu = [], len(options.warm_up)
    for k in range(n_wu):
        sk = options.stage(k)
        say(f"collocation: warm-up stage {k + 1}/{n_wu}: {options.warm_up[k]}")
        r = _solve_nlp(problem, sk, guess, say, callback)
        stages.append({"changes": dict(options.warm_up[k]), "status": r.status, **r.stats()})
        guess = r.sol.traj
        if r.status in STOPPED:  # the stage's last iterate is what there is: reported as the solve
            stages.pop()
            stage = f" of warm-up stage {k + 1} of {n_wu}"
            break
    else:
        r = _solve_nlp(problem, options, guess, say, callback)
        stage = f" of the final stage, after {n_wu} warm-up stage{'s' if n_wu > 1 else ''}" if n_wu else ""
    res = _finish(problem, options, r, t_start, say, stage)
    res = _refine(problem, options, res, t_start, say, callback)
    rounds = stages + res.stats.get("refinements", []) + res.stats.get("back_off", [])
    if stages:
        res.stats["warm_up"] = stages
    if rounds:
        res.stats["solve_time_total_s"] = res.stats["solve_time_s"] + sum(s["solve_time_s"] for s in rounds)
        res.stats["iterations_total"] = res.stats["iterations"] + sum(s["iterations"] for s in rounds)
    return res


def _replay_verdict(res: Result) -> tuple[bool, dict[str, float]]:
    """(whether the replay agrees with the plan, the inequalities it breaks) of a result made
    by :func:`_finish`."""
    return all(d["ok"] for d in res.extra.get("replay_check", {}).values()), res.extra.get("replay_breaks") or {}


def _refine(problem: Problem, options: Options, res: Result, t_start: float, say, callback) -> Result:
    """While IPOPT converged but the replay does not keep the plan's promises, solve again from
    the last solution: where the replay breaks an inequality the plan met at its points
    (bounds, caps, the path tolerance), with that constraint tightened by twice the breach
    (back-off, at most ``options.back_off`` rounds; the margins add up); where it disagrees with
    the plan otherwise (the mesh too coarse for the motion), on twice the intervals (uniform
    h-refinement, at most ``options.refine`` rounds). The result is judged under the problem's
    own constraints; each round replaced is recorded in ``stats.refinements`` or ``stats.back_off``."""
    rounds: dict[str, list[dict[str, Any]]] = {"refinements": [], "back_off": []}
    margins: dict[str, float] = {}
    planned = problem  # the problem the NLP is solved on: the problem, its inequalities backed off
    while res.status is Status.REPLAY_DISAGREES and not interrupts.requested():
        coarse = res
        agrees, breaks = _replay_verdict(res)
        if agrees and breaks and len(rounds["back_off"]) < options.back_off:
            try:
                planned, margins = widened(problem, margins, breaks)
            except ValueError as exc:  # a breach as large as the bound: no margin plans inside it
                say(f"collocation: no back-off: {exc}")
                break
            kind = "back_off"
            say(f"collocation: {coarse.message}; planning with margins {margins}")
            where = f" of back-off round {len(rounds['back_off']) + 1}"
        elif not agrees and len(rounds["refinements"]) < options.refine and options.N < 5000:
            options, kind = options.refined(), "refinements"
            say(f"collocation: {coarse.message}; refining the mesh to N = {options.intervals}")
            where = f" of mesh refinement {len(rounds['refinements']) + 1} (N = {options.intervals})"
        else:
            break
        r = _solve_nlp(planned, options, coarse, say, callback)
        res = _finish(problem, options, r, t_start, say, where)  # judged under the problem's own constraints
        if res.status is Status.INTERRUPTED:  # the last round's replayed solution is the best so far
            coarse.status = Status.INTERRUPTED
            coarse.message = f"interrupted during {where.removeprefix(' of ')}; the result before it: {coarse.message}"
            return coarse
        rounds[kind].append(
            {
                "intervals": coarse.settings["intervals"],
                "margins": dict(margins),
                "status": coarse.status.value,
                "message": coarse.message,
                **{k: coarse.stats[k] for k in ("iterations", "build_time_s", "solve_time_s", "replay_time_s")},
            }
        )
    notes = []
    if rounds["refinements"]:
        n = len(rounds["refinements"])
        notes.append(
            f"on N = {options.intervals}, after {n} mesh refinement{'s' if n > 1 else ''} from "
            f"N = {rounds['refinements'][0]['intervals']}"
        )
    if rounds["back_off"]:
        notes.append("planned with margins " + ", ".join(f"{k} {v:.3g}" for k, v in margins.items()))
    for kind, done in rounds.items():
        if done:
            res.stats[kind] = done
    if res.status is Status.REPLAY_DISAGREES:  # what is left to try, by the user
        agrees, breaks = _replay_verdict(res)
        notes.append(
            "next: more back_off rounds, or a bound with room to spare"
            if agrees and breaks
            else f"next: more intervals than {options.intervals}, or a small collocation.regularization "
            "to pick a gentler motion of nearly equal cost"
        )
    if notes:
        res.message = f"{res.message} ({'; '.join(notes)})"
    if margins:
        res.extra["back_off_margins"] = margins
    return res


@dataclass(frozen=True)
class _Solve:
    """One IPOPT solve: its transcription, start, bounds, IPOPT's stats, the solution and its
    motion, status, constraint values (for the failure message), the NLP's objective and terms,
    and its times [s]."""

    tr: Transcription
    build: str  # the derivatives IPOPT ran (``IpoptSolver.build``)
    start: Start
    bounds: Bounds
    ist: dict  # IPOPT's stats()
    sol: Solution
    status: str
    iters: int
    g: object
    nlp_obj: float
    term_vals: dict
    reg: float
    built: bool
    t_build: float
    t_setup: float
    t_solve: float
    t_eval: float  # IPOPT's time in the NLP's functions
    diagnosis: str = ""  # for an infeasible problem: the constraint groups to blame
    point: NlpPoint | None = None  # the solution's NLP point, for an exact restart
    compiling: bool = False  # this solve started compiling the NLP's derivatives in the background
    nlpsol: str = "IPOPT"  # the NLP solver that ran: IPOPT or fatrop

    def stats(self) -> dict:
        """The solve's figures under their ``stats`` names (a warm-up stage's and the final's)."""
        return {
            "build_time_s": self.t_build,
            "setup_time_s": self.t_setup,
            "solve_time_s": self.t_solve,
            "iterations": self.iters,
            "evaluations": int(self.ist.get("n_call_nlp_f", -1)),
            "nlp_built": self.built,
            "n_variables": self.tr.nv,
            "n_constraints": self.tr.ng,
            "nlp_objective": self.nlp_obj,
            "regularization_term": self.reg,
            "guess": self.start.source,
            "ipopt_t_wall_total": float(self.ist.get("t_wall_total", np.nan)),
            "function_evaluations_time_s": self.t_eval,
            "nlp_background_compile": self.compiling,
            "nlpsol": self.nlpsol,
        }


def _solve_nlp(problem: Problem, options: Options, guess, say, callback=None, nlpsol: str | None = None) -> _Solve:
    """One IPOPT (or fatrop) solve: the transcription (cached), the guess, the bounds, the solution.
    Under ``nlpsol: auto`` a fatrop solve that does not converge is solved again by IPOPT."""
    if options.tau_bounds is not None:  # a warm-up stage's continuation in the torque bounds
        lo, hi = options.tau_bounds
        problem = replace(problem, bounds=replace(problem.bounds, tau=(lo, hi)))
    ip, built, t_build = CACHE.get_or_build(problem, options, say is not _silent, nlpsol)
    tr = ip.tr
    name = "fatrop" if isinstance(ip, FatropSolver) else "IPOPT"
    if options.nlpsol == "auto" and tr.st in CACHE.refused and nlpsol is None:
        say(f"collocation: nlpsol auto: IPOPT ({CACHE.refused[tr.st]})")
    t_setup = time.perf_counter()
    say(
        f"collocation: {'built' if built else 'reused'} NLP ({tr.nv} variables, {tr.ng} constraints"
        f"{f', {t_build:.2f} s' if built else ''})"
    )
    _check_state_conditions(problem, tr.st)
    s0 = starting_point(tr.st, problem, guess, options.scale_floor, warm=ip.can_warm_start)
    solver = ip.warm_solver() if s0.warm else ip.solver
    assert solver is not None  # s0 is warm only where the NLP can warm-start (ip.can_warm_start)
    bounds = tr.bounds(problem, s0.scales, s0.T, effective_angles(problem, options.xi_guard))
    weights = problem.objective.terms()
    p = tr.parameters(weights, s0.scales, problem.horizon.T, options.weight)
    v0 = np.clip(s0.v, bounds.lbx, bounds.ubx)
    if not s0.warm:
        v0 = tr.with_sweep_state(v0, p)

    t0 = time.perf_counter()
    t_setup = t0 - t_setup
    watch = None
    if options.stall_iterations is not None:
        watch = StallWatch(bounds.lbg, bounds.ubg, options.stall_iterations, options.stall_factor, options.stall_floor)
    with ip.iterations.reporting(callback, bounds.lbg, bounds.ubg, live=say is not _silent, watch=watch) as user:
        out, interrupted = interrupts.call_ipopt(
            solver, x0=v0, p=p, lbx=bounds.lbx, ubx=bounds.ubx, lbg=bounds.lbg, ubg=bounds.ubg, **s0.duals
        )
    if user is not None and user.error is not None:
        raise user.error
    t_solve = time.perf_counter() - t0
    ist = solver.stats()
    status = "interrupted" if interrupted else str(ist.get("return_status", "unknown"))
    stalled = watch is not None and watch.stalled and status == "User_Requested_Stop"
    if stalled:  # stopped by the watch, not by the user: a failure that says why
        status = "Stalled"
    iters = iterations(ist)
    say(f"collocation: {name} {status} after {iters} iterations in {t_solve:.2f} s")
    if name == "fatrop" and options.nlpsol == "auto" and status not in IPOPT_CONVERGED and not interrupted:
        say(f"collocation: nlpsol auto: fatrop ended {ist.get('fatrop_return_status')}; IPOPT on the same NLP")
        return _solve_nlp(problem, options, guess, say, callback, "ipopt")
    t_eval = sum(float(v) for k, v in ist.items() if k in EVALUATIONS and v is not None)
    ip.eval_time += t_eval
    started = (
        ip.eval_time >= BACKGROUND_MIN_EVAL_S
        and not interrupted
        and not interrupts.requested()
        and ip.compile_in_background()
    )
    if started is True:
        say(
            f"collocation: compiling the NLP's derivatives in the background (its solves have spent "
            f"{ip.eval_time:.1f} s evaluating them in CasADi's virtual machine); later solves of it load them"
        )
    elif started:  # the reason a background compile of them failed, less than a day ago
        say(
            f"collocation: not compiling the NLP's derivatives in the background: the last attempt failed "
            f"({started[:160]}); build: codegen shows the compiler's output"
        )
    diagnosis = ""
    if status in feasibility.INFEASIBLE:
        say("collocation: feasibility checks, one constraint group removed at a time")
        diagnosis = feasibility.diagnose(
            ip.solver,
            tr,
            problem,
            (rest_point(tr.st, problem, s0.scales), v0),
            tr.parameters({}, s0.scales, problem.horizon.T, 0.0),
            bounds,
        )
    v = np.asarray(out["x"]).ravel()
    sol = Solution.of(tr.st, tr.model, v, s0.scales, problem.horizon.T)
    if stalled:
        assert watch is not None
        diagnosis = f"{watch.describe()}; {feasibility.stall_advice(tr, out['g'], bounds, sol.T)}"
    terms_v, reg_v = tr.terms_fn(v, p)
    term_vals = dict(zip(tr.term_names, np.asarray(terms_v).ravel().tolist()))
    nlp_obj = float(sum(w * term_vals[k] for k, w in weights.items()))
    point = NlpPoint(tr.st, v, np.asarray(out["lam_x"]).ravel(), np.asarray(out["lam_g"]).ravel(), s0.scales)
    return _Solve(
        tr=tr,
        build=ip.build,
        start=s0,
        bounds=bounds,
        ist=ist,
        sol=sol,
        status=status,
        iters=iters,
        g=out["g"],
        nlp_obj=nlp_obj,
        term_vals=term_vals,
        reg=float(options.weight * float(reg_v)),
        built=built,
        t_build=t_build,
        t_setup=t_setup,
        t_solve=t_solve,
        t_eval=t_eval,
        diagnosis=diagnosis,
        point=point,
        compiling=started is True,
        nlpsol=name,
    )


def _finish(problem: Problem, options: Options, r: _Solve, t_start: float, say, stage: str = "") -> Result:
    """Replay a solve's torques through CVODES, check agreement, and make the Result. ``stage``
    names the solve among warm-up stages in an interrupt's message (" of warm-up stage 1 of 1")."""
    tr, sol, traj, status, iters = r.tr, r.sol, r.sol.traj, r.status, r.iters
    cvodes = options.replay_cvodes_method(problem)
    interrupted = status in STOPPED
    # by a signal (call_ipopt says "interrupted"), or by solve()'s callback (IPOPT's own code)
    why = (interrupts.signal_name() or "SIGINT") if status == "interrupted" else "stopped by the callback"
    if interrupted:
        status = "User_Requested_Stop"
    t0 = time.perf_counter()
    rep_traj, rep_msg, breaks = None, "", {}
    try:
        if not interrupted:  # an interrupted iterate is no solution: not replayed
            with interrupts.phase("replay"):
                rep_traj = sol.replay(problem, options.output_dt, options.replay_rtol, options.replay_atol, cvodes)
    except RuntimeError as exc:
        rep_msg = f"replay failed: {exc}"
    except KeyboardInterrupt:  # IPOPT's answer stands, not replayed
        rep_msg, interrupted = f"{r.nlpsol}: {status} in {iters} iterations, interrupted during the CVODES replay", True
    t_replay = time.perf_counter() - t0

    ok = status in IPOPT_CONVERGED and not interrupted
    verdict = Status.INTERRUPTED if interrupted else Status.of_ipopt(status)
    details: dict[str, dict[str, Any]] = {}
    if interrupted:
        message = f"interrupted ({why}): " + (
            rep_msg
            or f"the last iterate after {iters} IPOPT iterations{stage}, not replayed (it need not satisfy the "
            f"dynamics); "
            + tr.worst_message(r.g, r.bounds, sol.T)
        )
    elif ok:
        message = f"{r.nlpsol}: {status} in {iters} iterations"
    else:
        why_not = r.diagnosis or tr.worst_message(r.g, r.bounds, sol.T)
        message = f"{r.nlpsol}: {status} after {iters} iterations; {why_not}"
    t_check = time.perf_counter()
    if rep_traj is not None:
        nlp_m = {**trajectory_metrics(problem, traj), "objective": r.nlp_obj}
        rep_m = trajectory_metrics(problem, rep_traj)
        agree, amsg, details = agreement(
            nlp_m,
            rep_m,
            options.replay_boundary_tol,
            options.replay_objective_rtol,
            options.replay_path_tol,
            options.replay_objective_atol,
        )
        if ok and not agree:
            ok, message, verdict = False, f"{message}, but {amsg}", Status.REPLAY_DISAGREES
        breaks = replay_breaks(
            problem, Motion(problem, rep_traj.measured.report, rep_traj.measured.t), options.replay_bound_tol
        )
        if ok and breaks:
            ok, verdict = False, Status.REPLAY_DISAGREES
            message = (
                f"{message}, but the CVODES replay breaks "
                + "; ".join(f"{k} by {v:.3g}" for k, v in breaks.items())
                + f" (tolerance {options.replay_bound_tol:g})"
            )
    elif ok:
        ok, message, verdict = False, f"{message}, but the {rep_msg}", Status.REPLAY_FAILED
    t_check = time.perf_counter() - t_check
    say(f"collocation: {message}")

    stats = Stats.from_dict(
        {"wall_time_s": time.perf_counter() - t_start, **r.stats(), "replay_time_s": t_replay, "check_time_s": t_check}
    )
    controls = "torque rate (torque as state)" if tr.st.continuous else "torque, piecewise constant"
    settings = {
        **options.model_dump(),
        "ipopt_options": options.ipopt_options(),
        "dynamics_form": tr.st.dynamics,
        "nlp_build": r.build,
        "controls": controls,
        "replay_integrator": {
            "method": "cvodes",
            "rtol": options.replay_rtol,
            "atol": options.replay_atol,
            "scheme": cvodes,
        },
    }
    extra: dict[str, Any] = {"nlp_terms": r.term_vals, "control_law": sol.law_desc, "replay_check": details}
    if rep_traj is not None:
        extra["replay_breaks"] = breaks
    if not problem.horizon.free:
        extra["horizon"] = "fixed"
    converged = status in IPOPT_CONVERGED and not interrupted  # a re-solve of the same NLP starts at its point
    return Result(
        problem=problem,
        solver="collocation",
        message=message,
        status=verdict,
        solver_status=status,
        trajectory=traj,
        replay=rep_traj,
        control_params=sol.law_params,
        stats=stats,
        settings=settings,
        extra=extra,
        metrics_override={"objective": r.nlp_obj},
        nlp_point=r.point if converged else None,
    )


def costs(problem: Problem, options: Options) -> list[Cost]:
    """The NLP of each stage (the warm-up stages' and the final one), about 4 kB per point and
    state held while it is built."""
    nz = problem.model.nx + problem.model.nu
    out = []
    options = options.resolved(problem)
    finest = options
    for _ in range(options.refine):  # a refinement round may double the intervals
        finest = finest.refined()
    for o in (finest, *(options.stage(k) for k in range(len(options.warm_up)))):
        pts = o.N * (o.degree + 1 + o.check_points)
        out.append(
            Cost(
                f"an NLP of {o.N} intervals x {o.degree + 1 + o.check_points} points x {nz} states "
                f"(about 4 kB each built)",
                values=pts * nz,
                bytes_per_value=4000.0,
            )
        )
    return out


def phase_times(res: Result) -> dict:
    """build_s (the NLP builds, warm-up stages included), solve_s (IPOPT, every stage) and
    replay_s (the final CVODES replay) [s]."""
    st = res.stats
    stages = st.get("warm_up") or []
    stages = [*stages, *(st.get("refinements") or []), *(st.get("back_off") or [])]
    return {
        "build_s": st.get("build_time_s", 0.0) + sum(s.get("build_time_s", 0.0) for s in stages),
        "solve_s": st.get("solve_time_total_s", st.get("solve_time_s")),
        "replay_s": st.get("replay_time_s"),
    }
