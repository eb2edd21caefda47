"""The spline ceiling: how much of the GA's gap to collocation is the search, how much the family.

For each problem, side by side in one run:

* ``ga_paper``: the file's GA at the paper's budget (4,000 rollouts: 20 x 100 x 2 runs, or the
  same rollouts over the file's own runs, ``sphere_opt.solvers.ga.ga_budget``; the file's own
  algorithm, operators and repair);
* GA variants on the same budget of evaluations and the same seeds (``--variants``): CMA-ES
  (pymoo's CMAES over ``cma``, feasibility-first scalar), CMA-ES with IPOP restarts, and the
  paper's operators (pymoo's GA from a uniform random population, feasibility first, 2 runs),
  the file's GA with its splines kept within the torque bounds between the knots
  (``keep_in_bounds``), and, on a file whose GA has a penalty, its weight halved and doubled;
* ``shooting``: shooting over the same spline family (the file's GA profile) from a fit of the
  family to collocation's torques (its motion seeding the segment states);
* ``shooting_alone``: the file's own shooting (its ``shooting`` section: the fit to the model's
  reference motion, collocation's guess, then the file's Latin-hypercube starts), no solver's
  result as a guess, with the spread of the starts;
* ``shooting_box``: ``--starts`` seeded Latin-hypercube points over the whole gene box only
  (no reference start);

the family's ceiling is the best successful shooting row;
* ``ga_polish``: the paper-budget GA polished by shooting from its best (memetic; the file's
  ``polish_options`` with the shooting section's RK4 step and budget);
* ``collocation``: free torques (the file's collocation section).

Every number is the CVODES replay's. For each GA it reports the gap to the ceiling and to
collocation (in % of the ceiling / collocation objective) and the evaluations its best needed to
come within 5 % and 1 % of the ceiling (from the per-generation history, feasible bests only);
every solver's rollouts by kind (GA evaluations, repair steps and their Jacobians; IPOPT's
objective, constraint, gradient and Jacobian evaluations). Wall times are measured on a shared
2-core machine: compare them within one run only.

``circle_3p5`` is the file itself (radial error, once around, RMS objective; the table's figure
the largest radial error in % of the radius). ``ga_seed_spread``: the file's GA at the paper's
budget over ``--spread-seeds`` on ``--spread-problems``.

Usage: ``python benchmarks/spline_ceiling.py [--problems ...] [--starts 8] [--variants] [--only ROW ...] [--spread-seeds 1 2 3 4 5]``;
writes ``benchmarks/results/spline_ceiling.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np
from meta import RESULTS, ROOT
from meta import commit as tree_commit

from sphere_opt.core.jsondata import jsonable
from sphere_opt.core.provenance import versions
from sphere_opt.io.config import load_problem, solver_options
from sphere_opt.solvers import solve
from sphere_opt.solvers.ga import PAPER_BUDGET, ga_budget

OUT = RESULTS / "spline_ceiling.json"
PROBLEMS = ("straight_power", "straight_time", "straight_power_exact", "straight_time_exact", "circle_3p5")
SPREAD_PROBLEMS = ("straight_power", "straight_time", "circle_3p5")
VARIANTS = {
    "cmaes": {"algorithm": "cmaes", "repair": "none"},
    "cmaes_ipop": {"algorithm": "cmaes", "repair": "none", "restarts": 3},
    # the paper's operators over the file's family (pymoo's GA from a uniform random population,
    # feasibility first, two runs): what a file whose GA section is another algorithm departs from
    "paper_operators": {
        "algorithm": "ga",
        "sampling": "random",
        "constraint_handling": "feasibility_first",
        "n_runs": 2,
    },
    # the splines kept within the torque bounds between the knots (sphere_opt.core.torque_range)
    "keep_in_bounds": {"keep_in_bounds": True},
    # a penalised file's weight halved and doubled: how narrow the weight is (files with a penalty only)
    "penalty_half": lambda o: (
        {"penalty_weight": 0.5 * o.penalty_weight} if o.constraint_handling == "penalty" else None
    ),
    "penalty_double": lambda o: (
        {"penalty_weight": 2.0 * o.penalty_weight} if o.constraint_handling == "penalty" else None
    ),
}


def budgeted(opts, changes: dict, seed: int):
    """``opts`` with ``changes`` on the paper's budget of rollouts (split over the runs they ask for)."""
    runs = changes.get("n_runs", opts.n_runs)
    return opts.model_copy(update={**changes, **ga_budget(PAPER_BUDGET, runs), "seed": seed})


def load(name: str):
    """(problem, config) of ``problems/<name>.yaml``."""
    return load_problem(ROOT / "problems" / f"{name}.yaml")


def row(label: str, res, t0: float, c0: float) -> dict:
    m = res.replay_metrics or res.metrics
    keys = (
        "objective",
        "final_time",
        "peak_power",
        "max_path_error_pct",
        "swept_angle",
        "boundary_error",
        "constraint_violation",
    )
    return {
        "solver": label,
        "status": res.status,
        "success": bool(res.success),
        "message": res.message,
        **{k: m.get(k) for k in keys},
        "wall_time_s": time.perf_counter() - t0,
        "cpu_time_s": time.process_time() - c0,
        "load_average": os.getloadavg(),
        "rollouts": res.stats.get("rollouts"),
        "rollouts_by_kind": res.stats.get("rollouts_by_kind"),
        "evaluations": res.stats.get("evaluations"),
        "iterations": res.stats.get("iterations_total"),
        "spread": res.stats.get("spread"),
        "history": res.history if label.startswith("ga") else None,
        "params": None if res.control_params is None else [float(v) for v in np.ravel(res.control_params)],
    }


def evals_to_within(history: dict | None, target: float, frac: float) -> int | None:
    """Evaluations (the fitness counter, cumulative over the runs in order) at which a run's
    feasible best first came within ``frac`` of ``target``; None if never."""
    if not history or target is None:
        return None
    for run in history.get("runs", [history]):
        for best, cv, n in zip(run.get("best", []), run.get("best_cv", []), run.get("n_evals", [])):
            if cv <= 0 and best <= target + frac * abs(target):
                return int(n)
    return None


def gaps(rows: list[dict]) -> None:
    by = {r["solver"]: r for r in rows}
    ceil = min(
        (
            r["objective"]
            for r in rows
            if r["solver"].startswith("shooting") and r["success"] and r["objective"] is not None
        ),
        default=None,
    )
    col = by.get("collocation", {}).get("objective") if by.get("collocation", {}).get("success") else None
    for r in rows:
        ok = r["success"] and r["objective"] is not None
        r["gap_to_ceiling_pct"] = 100 * (r["objective"] - ceil) / abs(ceil) if ok and ceil else None
        r["gap_to_collocation_pct"] = 100 * (r["objective"] - col) / abs(col) if ok and col else None
        if r["solver"].startswith("ga") and r["solver"] != "ga_polish" and "history" in r:
            r["evals_to_5pct_of_ceiling"] = evals_to_within(r["history"], ceil, 0.05)
            r["evals_to_1pct_of_ceiling"] = evals_to_within(r["history"], ceil, 0.01)
        r.pop("history", None)


def run_problem(name: str, starts: int, variants: bool, seed: int, only: tuple[str, ...] = ()) -> dict:
    p, cfg = load(name)
    rows = []
    _, ga_opts = solver_options(cfg, "ga")
    ga_opts = budgeted(ga_opts, {}, seed)
    plan = [("ga_paper", "ga", ga_opts)]
    if variants:
        for k, v in VARIANTS.items():
            changes = v(ga_opts) if callable(v) else v
            if changes is not None:
                plan.append((f"ga_{k}", "ga", budgeted(ga_opts, changes, seed)))
    _, sh = solver_options(cfg, "shooting")
    # the ceiling over the GA's own feasible set: boundary conditions and sweep within its tolerances
    # (RK4 step and evaluation budget: the file's shooting section's, for the polish too)
    like = {"eq_tol": ga_opts.eq_tol, "sweep_tol": ga_opts.sweep_tol, "dt": sh.dt, "max_iter": sh.max_iter}
    plan.append(
        (
            "ga_polish",
            "ga",
            ga_opts.model_copy(update={"polish": "shooting", "polish_options": {**ga_opts.polish_options, **like}}),
        )
    )
    _, co = solver_options(cfg, "collocation")
    plan.append(("collocation", "collocation", co))
    # the ceiling: the family fitted to collocation's torques (its motion seeds the segments)
    plan.append(("shooting", "shooting", sh.model_copy(update={"n_starts": 0, "seed": seed, **like})))
    # shooting alone: the file's own starts, no solver's result as a guess (the "under a minute" target)
    plan.append(("shooting_alone", "shooting", sh.model_copy(update={"seed": seed, **like})))
    # the Latin-hypercube starts over the whole gene box only
    plan.append(
        (
            "shooting_box",
            "shooting",
            sh.model_copy(
                update={"n_starts": starts, "seed": seed, "start_radius": 1.0, "reference_start": False, **like}
            ),
        )
    )
    col = None
    for label, solver, opts in plan:
        if only and label not in only:
            continue
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            res = solve(p, solver, opts, guess=col if label == "shooting" else None)
            if solver == "collocation" and res.success:
                col = res
        except (ValueError, RuntimeError) as exc:
            rows.append({"solver": label, "success": False, "message": str(exc).splitlines()[0]})
            continue
        rows.append(row(label, res, t0, c0))
        r = rows[-1]
        print(
            f"{name:22s} {label:12s} {r['status']:18s} obj {r['objective']!s:.10} rollouts {r['rollouts']} "
            f"{r['wall_time_s']:.1f} s",
            flush=True,
        )
    gaps(rows)
    return {"problem": name, "model": p.model.name, "paper": cfg.paper, "rows": rows}


def seed_spread(name: str, seeds: list[int]) -> dict:
    """The file's GA at the paper's budget over ``seeds`` (each run's seeds from
    ``sphere_opt.core.seeds.run_seeds``): every seed's replayed objective, and best, median, worst."""
    p, cfg = load(name)
    _, ga_opts = solver_options(cfg, "ga")
    runs = []
    for s in seeds:
        t0, c0 = time.perf_counter(), time.process_time()
        res = solve(p, "ga", budgeted(ga_opts, {}, s))
        m = res.replay_metrics or res.metrics
        runs.append(
            {
                "seed": s,
                "status": res.status,
                "success": bool(res.success),
                "objective": m.get("objective"),
                "max_path_error_pct": m.get("max_path_error_pct"),
                "wall_time_s": time.perf_counter() - t0,
                "cpu_time_s": time.process_time() - c0,
            }
        )
        print(f"{name:22s} GA seed {s}: {res.status} obj {m.get('objective')}", flush=True)
    ok = np.array([r["objective"] for r in runs if r["success"] and r["objective"] is not None])
    summary = {"seeds": seeds, "n_success": int(ok.size)}
    if ok.size:
        summary.update(best=float(ok.min()), median=float(np.median(ok)), worst=float(ok.max()))
    return {"runs": runs, "summary": summary}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", nargs="+", default=list(PROBLEMS))
    ap.add_argument("--starts", type=int, default=8, help="Latin-hypercube starts of shooting_box")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--variants", action="store_true", help="also the CMA-ES variants")
    ap.add_argument("--only", nargs="+", default=(), help="run only these rows (e.g. ga_paper collocation)")
    ap.add_argument(
        "--spread-seeds", type=int, nargs="*", default=[1, 2, 3, 4, 5], help="seeds of the GA's spread (none: skip)"
    )
    ap.add_argument("--spread-problems", nargs="*", default=list(SPREAD_PROBLEMS), help="problems of the GA's spread")
    args = ap.parse_args()
    commit = tree_commit()
    old = json.loads(OUT.read_text()) if OUT.exists() else {}
    results = dict(old.get("results", {}))
    for name in args.problems:
        t1 = time.perf_counter()
        new = run_problem(name, args.starts, args.variants, args.seed, tuple(args.only))
        for r in new["rows"]:
            r.update(commit=commit, versions=versions())
        if args.only and name in results:  # rerun rows replace their old selves, the others stay
            kept = [
                {"commit": results[name].get("commit"), "versions": results[name].get("versions"), **r}
                for r in results[name]["rows"]
                if r["solver"] not in args.only
            ]
            new["rows"] = kept + new["rows"]
            gaps(new["rows"])
        if results.get(name, {}).get("ga_seed_spread"):  # kept (with its own commit) unless rerun below
            new["ga_seed_spread"] = results[name]["ga_seed_spread"]
        results[name] = {**new, "wall_time_s": time.perf_counter() - t1, "commit": commit, "versions": versions()}
    for name in args.spread_problems if args.spread_seeds else ():
        t1 = time.perf_counter()
        results.setdefault(name, {"problem": name, "rows": []})["ga_seed_spread"] = {
            **seed_spread(name, list(args.spread_seeds)),
            "wall_time_s": time.perf_counter() - t1,
            "commit": commit,
            "versions": versions(),
        }
    # what this run computed, merged into the file as it is now (another run of other problems
    # may have written it meanwhile)
    ran = set(args.problems) | (set(args.spread_problems) if args.spread_seeds else set())
    latest = json.loads(OUT.read_text()).get("results", {}) if OUT.exists() else {}
    results = {**latest, **{k: v for k, v in results.items() if k in ran}}
    results.pop("circle_3p5_radial", None)  # superseded: circle_3p5 itself is radial now
    out = {
        "benchmark": "spline_ceiling",
        "commit": commit,
        "versions": versions(),
        "seed": args.seed,
        "note_commits": "each problem records the commit and versions it was run at (--problems reruns only those)",
        "starts": args.starts,
        "cpu_count": os.cpu_count(),
        "load_average": os.getloadavg(),
        "note": "wall times on a shared 2-core machine; compare within one problem's rows only",
        "results": results,
    }
    OUT.write_text(json.dumps(jsonable(out), indent=1) + "\n")
    print(f"written {OUT}")


if __name__ == "__main__":
    main()
