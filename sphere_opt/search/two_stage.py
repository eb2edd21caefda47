"""The paper's section 11: two stages on the circle, then a Pareto set and a chosen point.

* **Stage 1** (the GA's ``algorithm``: pymoo's GA, or CMA-ES; its ``sampling`` and
  ``constraint_handling``): minimise the path error (the problem's path metric, ``path_error``)
  under every constraint of the problem, the 0.05 m path tolerance after ``join_time`` included.
  Feasibility first makes the GA bring the late error within the tolerance before it polishes
  the RMS error; a penalty lets the path error guide the search while it is infeasible.
* **Stage 2** (NSGA-II, SBX and polynomial mutation, feasibility first, whatever stage 1 used):
  minimise ``stage2_objectives`` (default: peak power of motor 1, peak power of motor 2) under
  the same constraints, starting from stage 1's final population with stage 1's best first (a
  CMA-ES population is its last generation: its best so far need not be in it).
* Each of ``n_runs`` runs does both stages (seeds: ``run_seeds``). The Pareto set reported is the
  non-dominated set of the feasible stage-2 optima of all runs; the **chosen point** is its
  least problem objective (peak of |P1| + |P2|, paper eq 40). The table against the paper's
  Table 4 compares stage 1's best ("before") with the chosen point ("after"), both replayed
  with CVODES.
"""

from __future__ import annotations

import time

import numpy as np

from ..core import interrupts
from ..core.metrics import compute_metrics, peak_power_names
from ..core.seeds import run_seeds
from .finish import build_result, replay
from .fitness import BatchFitness
from .runner import choose_from_front, pick_best, progress_bar, run_once


def solve_two_stage(problem, opts, enc, fset, seeds, progress, callback, t_start):
    fit1 = BatchFitness(problem, enc, fset, ("path_error",))
    fit2 = BatchFitness(problem, enc, fset, tuple(opts.stage2_objectives), rollout=fit1.rollout)
    n2 = opts.stage2_n_gen or opts.n_gen
    opts2 = opts.model_copy(update={"algorithm": "ga", "constraint_handling": "feasibility_first"})
    stage1 = "CMA-ES" if opts.algorithm == "cmaes" else "GA"
    bar = progress_bar(opts.n_runs * (opts.n_gen + n2), progress, f"{problem.name} {stage1} + NSGA-II")
    s1, s2 = [], []
    t_ga = time.perf_counter()
    try:
        for r, run_seed in enumerate(run_seeds(opts.seed, opts.n_runs)):
            o1 = run_once(fit1, opts, run_seed, opts.n_gen, seeds, bar, f"run {r + 1} stage 1", callback)
            s1.append(o1)
            if o1.interrupted:
                break
            start = np.vstack([o1.X[:1], o1.pop_X])[: opts.pop_size]
            o2 = run_once(fit2, opts2, run_seed, n2, start, bar, f"run {r + 1} stage 2", callback)
            s2.append(o2)
            if o2.interrupted:
                break
    except KeyboardInterrupt:
        if not s1:
            raise
        interrupts.acknowledge()
        (s2 or s1)[-1].interrupted = True
    finally:
        bar.close()
    t_ga = time.perf_counter() - t_ga
    interrupted = any(o.interrupted for o in s1 + s2)
    b1 = pick_best(s1)
    z_before = s1[b1].X[0]
    extra: dict = {}
    if s2:
        z, best, extra["pareto"] = choose_from_front(fit2, s2)
        extra["chosen_rule"] = "least peak_power_sum (the problem objective) among the feasible Pareto points"
        hist = {
            **s2[best].history,
            "objective_name": "objective (stage 2)",
            "best_run": best,
            "stage1": s1[best].history,
            "runs": [{"stage1": a.history, "stage2": c.history} for a, c in zip(s1, s2)],
        }
    else:  # interrupted in stage 1
        z, best = z_before, b1
        hist = {
            **s1[b1].history,
            "objective_name": "path_error (stage 1)",
            "best_run": b1,
            "runs": [{"stage1": a.history} for a in s1],
        }
    extra["table4"] = table4(problem, opts, fit1, z_before, z)
    evals = fit1.n_evals + fit2.n_evals
    res = build_result(
        problem,
        opts,
        fit2,
        z,
        t_start=t_start,
        t_ga=t_ga,
        generations=sum(o.generations for o in s1 + s2),
        runs=s1,
        best_run=best,
        interrupted=interrupted,
        history=hist,
        algorithm=f"{stage1} (stage 1) + NSGA-II (stage 2)",
        extra=extra,
    )
    nf = fit1.n_failed + fit2.n_failed
    rep = fit1.n_repair_rollouts + fit2.n_repair_rollouts
    res.stats.update(
        evaluations=evals,
        rollouts=evals + rep,  # every rollout of both stages, repairs included
        rollouts_by_kind={"evaluations": evals, "repair_and_repair_jacobians": rep},
        repair_rollouts=rep,
        evals_per_s=evals / t_ga if t_ga > 0 else None,
        failed_rollouts=nf,
        failed_fraction=nf / evals if evals else 0.0,
        evaluations_stage1=fit1.n_evals,
        evaluations_stage2=fit2.n_evals,
    )
    return res


def table4(problem, opts, fitness, z_before, z_after) -> dict:
    """Peak powers before (stage 1's best) and after (the chosen point), replayed with CVODES,
    next to the paper's Table 4."""
    paper = {
        "motor1": {"before": 5.3260, "after": 5.2535, "reduction_pct": 1.36},
        "motor2": {"before": 1.4507, "after": 1.3502, "reduction_pct": 6.93},
    }
    ours: dict = {}  # label -> its metrics, or None
    for label, z in (("before", z_before), ("after", z_after)):
        P, T = fitness.encoding.decode(np.asarray(z)[None, :])
        tr, _ = replay(problem, fitness, P[0], T[0], opts)
        if tr is None:
            ours[label] = None
            continue
        m = compute_metrics(problem, tr.measured.report, tr.measured.t)
        ours[label] = {
            k: float(m[k])
            for k in (
                *peak_power_names(problem.model),
                "peak_power_sum",
                "max_path_error",
                "max_path_error_after_join",
                "rms_path_error",
            )
        }
        G = fitness.replay_constraints(tr)
        ours[label]["feasible"] = bool(fitness.constraints.kept(G, opts.replay_slack))
        ours[label]["worst_constraint"] = fitness.constraints.keys[
            int(np.argmax(G - fitness.constraints.replay_limits(opts.replay_slack)))
        ]
    out: dict = {
        "paper": paper,
        "ours_replayed": ours,
        "note": "before = stage 1's best (least path error), after = the chosen stage-2 point; a reduction "
        "means something only when both are feasible",
    }
    if ours.get("before") and ours.get("after"):

        def reduction(key: str) -> float | None:  # None where stage 1's best has no power (at rest)
            b, a = ours["before"][key], ours["after"][key]
            return 100 * (1 - a / b) if b > 0 else None

        out["ours_reduction_pct"] = {f"motor{k}": reduction(f"peak_power{k}") for k in (1, 2)}
        out["ours_reduction_pct"]["sum"] = reduction("peak_power_sum")
    return out
