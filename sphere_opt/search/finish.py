"""Turning the GA's chosen genes into a :class:`~sphere_opt.io.result.Result`: RK4 trajectory,
CVODES replay, status, stats.

The reported metrics are the replay's: ``Result.replay`` is the CVODES replay of the chosen
control law (same :class:`~sphere_opt.core.torques.ControlLaw` and parameters, tight tolerances),
``Result.trajectory`` the RK4 rollout the GA scored. The run succeeds when the chosen
candidate is feasible on the RK4 grid and the replay keeps the plan's promises: every equality
within its tolerance plus ``replay_slack`` (a replay differs from RK4 by the integration error;
the slack is in units of each constraint's scale, see :mod:`.fitness`), every bound, cap and
path tolerance (measured on the replay itself, between the RK4 grid's points too).
"""

from __future__ import annotations

import time

import numpy as np

from ..core import interrupts
from ..core.jsondata import jsonable
from ..core.metrics import compute_metrics, peak_power_names
from ..core.problem import Problem
from ..core.result import Result
from ..core.stats import Status
from ..core.trajectory import Trajectory
from ..dynamics.simulate import simulate_cvodes
from .fitness import BatchFitness


def replay(problem: Problem, fitness: BatchFitness, p, T: float, opts) -> tuple[Trajectory | None, str]:
    """CVODES replay of one candidate; (None, reason) when CVODES fails or is interrupted. A signal
    during it only sets a flag (the ``finish`` phase, :func:`build_result`), read when it is done."""
    try:
        with interrupts.phase("finish"):  # a KeyboardInterrupt inside CVODES: SUNDIALS' lines, a SystemError
            return simulate_cvodes(
                problem.model,
                fitness.encoding.law,
                p,
                float(T),
                problem.x0,
                opts.output_dt,
                opts.replay_rtol,
                opts.replay_atol,
            ), ""
    except RuntimeError as exc:
        return None, str(exc)
    except KeyboardInterrupt:
        interrupts.acknowledge()
        return None, "replay interrupted"


def constraint_dict(fitness: BatchFitness, G: np.ndarray) -> dict:
    return {k: float(g) for k, g in zip(fitness.constraints.keys, np.ravel(G))}


def scalar_metrics(problem: Problem, traj: Trajectory, names) -> dict:
    m = compute_metrics(problem, traj.measured.report, traj.measured.t)
    return {k: float(m[k]) for k in names if k in m}


def build_result(problem: Problem, opts, fitness: BatchFitness, z: np.ndarray, **kw) -> Result:
    """:func:`assemble` in the ``finish`` phase (:mod:`sphere_opt.core.interrupts`): a signal only
    sets a flag, and one that came after the last generation (the RK4 check, the CVODES replay, the
    Result's assembly) makes the result ``interrupted``, with the best of every generation run,
    replayed: raised inside CVODES it was a SystemError or SUNDIALS' lines, and the best lost."""
    with interrupts.phase("finish"):
        res = assemble(problem, opts, fitness, z, **kw)
    if interrupts.pending() and res.status != Status.INTERRUPTED:
        interrupts.acknowledge()
        res.message = (
            f"interrupted ({interrupts.signal_name() or 'SIGINT'}) after the last generation, during the final "
            f"CVODES replay: {res.message}"
        )
        res.status = Status.INTERRUPTED
    elif interrupts.pending():
        interrupts.acknowledge()
    return res


def assemble(
    problem: Problem,
    opts,
    fitness: BatchFitness,
    z: np.ndarray,
    *,
    t_start: float,
    t_ga: float,
    generations: int,
    runs: list,
    best_run: int,
    interrupted: bool,
    history: dict,
    algorithm: str,
    extra: dict | None = None,
) -> Result:
    """Replay the chosen genes ``z`` and assemble the Result (status, message, stats, settings).

    ``stats.compile_and_setup_time_s`` is the run's time outside the search (``t_ga``) before
    this call: the rollout's compile (or its load from the disk cache) and the fitness set-up
    (for the two-stage GA also Table 4's replays); ``replay_time_s`` the final CVODES replay."""
    t_setup = time.perf_counter() - t_start - t_ga
    P, T = fitness.encoding.decode(np.asarray(z, dtype=float)[None, :])
    p, Tf = P[0], float(T[0])
    traj = fitness.rollout.trajectory(p, Tf)
    G_rk4 = fitness.replay_constraints(traj) if traj.finite else np.full(len(fitness.constraints.keys), np.inf)
    feasible = bool(traj.finite and np.all(G_rk4 <= 0))
    t_rep = time.perf_counter()
    rep, why = replay(problem, fitness, p, Tf, opts)
    t_rep = time.perf_counter() - t_rep
    G_rep = fitness.replay_constraints(rep) if rep is not None and rep.finite else None
    rep_ok = G_rep is not None and bool(fitness.constraints.kept(G_rep, opts.replay_slack))
    worst = fitness.constraints.keys[int(np.argmax(G_rk4))] if len(G_rk4) and not feasible else None
    if interrupted:
        status, msg = Status.INTERRUPTED, f"interrupted after {generations} generations: best found so far"
    elif not feasible:
        status, msg = Status.INFEASIBLE, f"no feasible candidate found (worst constraint on RK4: {worst})"
    elif rep is None or G_rep is None:  # no replay, or a non-finite one
        status, msg = Status.REPLAY_FAILED, f"the CVODES replay failed: {why or 'non-finite state'}"
    elif not rep_ok:
        bad = fitness.constraints.keys[int(np.argmax(G_rep - fitness.constraints.replay_limits(opts.replay_slack)))]
        status, msg = Status.REPLAY_DISAGREES, f"feasible on RK4 but the CVODES replay violates {bad}"
    else:
        status, msg = Status.SUCCESS, f"{algorithm}: {generations} generations, feasible, replay agrees"
    if interrupted and not feasible:
        msg += " (infeasible)"
    wall = time.perf_counter() - t_start
    n_ev = fitness.n_evals
    stats = {
        "evaluations": int(n_ev),
        "iterations": int(generations),
        "generations": int(generations),
        "wall_time_s": wall,
        "ga_time_s": t_ga,
        "evals_per_s": n_ev / t_ga if t_ga > 0 else None,
        "compile_and_setup_time_s": t_setup,
        "replay_time_s": t_rep,
        "seed": int(opts.seed),
        "seeds": [int(r.seed) for r in runs],
        "n_runs": len(runs),
        "best_run": int(best_run),
        "failed_fraction": fitness.failed_fraction,
        "failed_rollouts": int(fitness.n_failed),
        "repair_rollouts": int(fitness.n_repair_rollouts),
        "rollouts": int(n_ev + fitness.n_repair_rollouts),
        "rollouts_by_kind": {"evaluations": int(n_ev), "repair_and_repair_jacobians": int(fitness.n_repair_rollouts)},
        "rk4_steps": fitness.rollout.n_steps,
        "rk4_dt_s": Tf / fitness.rollout.n_steps,
        "feasible_rk4": feasible,
        "replay_within_slack": rep_ok,
    }
    settings = {
        **opts.model_dump(),
        "algorithm": algorithm,
        "encoding": fitness.encoding.describe(),
        "constraints": fitness.constraints.describe(),
    }
    keys = (
        "objective",
        "final_time",
        "path_error",
        *peak_power_names(problem.model),
        "peak_power_sum",
        "boundary_error",
        "constraint_violation",
        "max_path_error",
    )
    ex = {
        "rk4": {
            "metrics": scalar_metrics(problem, traj, keys) if traj.finite else None,
            "constraints": constraint_dict(fitness, G_rk4),
        },
        "replay_constraints": None if G_rep is None else constraint_dict(fitness, G_rep),
        "final_time": Tf,
        "genes": [float(v) for v in np.ravel(z)],
        "param_names": list(fitness.encoding.law.param_names),
    }
    ex.update(extra or {})
    return Result(
        problem=problem,
        solver="ga",
        message=msg,
        status=status,
        trajectory=traj,
        replay=rep,
        control_params=p,
        stats=jsonable(stats),
        settings=jsonable(settings),
        history=jsonable(history),
        extra=jsonable(ex),
    )
