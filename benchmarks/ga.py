"""Benchmark of the GA solver at the paper's budget (4,000 rollouts: 20 x 100 x 2 runs, or the file's own split
of them) on ``circle_3p5`` (full 3-D model, 30 s rollouts) and ``straight_power`` (small-angle
planar model, 7 s).

For each problem it reports the wall and CPU time of the whole solve, the least of ``--repeats``
solves in one process (the same seed: the same result; the median and every solve's time too;
rollouts already compiled: the compile cache is warmed first, and the cold build time is reported
apart), the GA's
evaluations per second, the failed-rollout fraction, and the final objective replayed with
CVODES, next to the collocation optimum of the same problem when ``sphere_opt.solvers.collocation``
is available (the column is skipped otherwise, or with ``--no-collocation``). It also measures
the RK4 step's effect on speed, on the objective of the GA's best candidate (RK4 at dt vs
CVODES) and on the objectives of 200 candidates drawn over the gene box (RK4 at dt vs 0.005 s).

Goal: the paper's whole budget on the full model in under 10 s on a 2-core machine (issue 4), under
5 s (issue 13). Where that time goes (rollout, NumPy fitness, pymoo, replay; 1 and 2 threads):
``benchmarks/ga_hot_path.py``.
The load average is recorded, since other processes on the machine slow the rollouts down.

Usage: ``python benchmarks/ga.py [--problems circle_3p5 straight_power] [--no-collocation]
[--quick]``; writes ``benchmarks/results/ga.json`` and prints a table.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
from meta import RESULTS, finish, header

from sphere_opt.io.config import load_problem, solver_options
from sphere_opt.search.fitness import BatchFitness
from sphere_opt.solvers import available, ga, solve

ROOT = Path(__file__).resolve().parents[1]
OUT = RESULTS / "ga.json"
SAMPLE, FINE_DT = 200, 0.005  # dt_study's population sample and its reference RK4 step [s]


def ga_options(cfg, quick: bool) -> ga.Options:
    section = {**(cfg.ga or {}), "output_dt": cfg.output_dt}
    if quick:
        section.update(pop_size=10, n_gen=10, n_runs=1)
    return ga.Options.model_validate(section)


def warm_build(problem, opts) -> float:
    """Build (and compile, or load from the cache) the batched rollout; returns seconds."""
    t0 = time.perf_counter()
    BatchFitness(problem, ga.encoding_for(problem, opts), ga.fitness_settings(opts))
    return time.perf_counter() - t0


def dt_study(problem, opts, params, T: float, replay_obj: float) -> list[dict]:
    """Per RK4 step: evals/s of a 20-candidate batch, the best candidate's RK4 objective against
    CVODES, and the objective's relative error over ``SAMPLE`` candidates drawn uniformly over the
    gene box (seed 0: the GA's first population) against RK4 at ``FINE_DT`` (the RK4 step's own
    error; the floor 1e-3 in the denominator keeps a near-zero objective from inflating it). A
    candidate that fails (a rate or position beyond the GA's limits) at either step is counted apart."""
    rows = []
    enc = ga.encoding_for(problem, opts)
    z = enc.encode(np.asarray(params)[None, :], [T])
    Zs = enc.lower + (enc.upper - enc.lower) * np.random.default_rng(0).random((SAMPLE, enc.n_var))
    fine = BatchFitness(problem, enc, ga.fitness_settings(opts.model_copy(update={"dt": FINE_DT}))).evaluate(Zs)
    for dt in (0.01, 0.02, 0.04, 0.05):
        o = opts.model_copy(update={"dt": dt})
        fit = BatchFitness(problem, enc, ga.fitness_settings(o))
        Z = np.repeat(z, 20, axis=0)
        fit.evaluate(Z)
        t0 = time.perf_counter()
        for _ in range(5):
            ev = fit.evaluate(Z)
        el = (time.perf_counter() - t0) / 5
        obj = float(ev.metrics["objective"][0])
        pop = fit.evaluate(Zs)
        ok = ~pop.failed & ~fine.failed
        rel = np.abs(pop.F[ok, 0] - fine.F[ok, 0]) / np.maximum(np.abs(fine.F[ok, 0]), 1e-3)
        rows.append(
            {
                "dt": dt,
                "evals_per_s": 20 / el,
                "objective_rk4": obj,
                "rel_error_vs_cvodes": abs(obj - replay_obj) / max(abs(replay_obj), 1e-12),
                "sample": {
                    "n": SAMPLE,
                    "fine_dt": FINE_DT,
                    "compared": int(ok.sum()),
                    "failed_here_only": int((pop.failed & ~fine.failed).sum()),
                    "failed_at_fine_only": int((fine.failed & ~pop.failed).sum()),
                    "rel_error_median": float(np.median(rel)) if ok.any() else None,
                    "rel_error_p90": float(np.quantile(rel, 0.9)) if ok.any() else None,
                    "rel_error_max": float(rel.max()) if ok.any() else None,
                },
            }
        )
    return rows


def import_time(module: str, repeats: int = 3) -> float:
    """Seconds to import ``module`` (the least of ``repeats`` fresh processes) where numpy, casadi,
    pymoo's core and the GA solver are already imported: a cost the first solve of a process pays
    once (CMA-ES imports the ``cma`` package, which imports matplotlib.pyplot and scipy.stats)."""
    import subprocess
    import sys

    code = (
        "import time, numpy, casadi, pymoo.core.problem, sphere_opt.solvers.ga; t = time.perf_counter(); "
        f"import {module}; print(time.perf_counter() - t)"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    return min(
        float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env).stdout)
        for _ in range(repeats)
    )


def collocation(problem, cfg) -> dict:
    if "collocation" not in available():
        return {"status": "skipped: sphere_opt.solvers.collocation is not available"}
    try:
        _, opts = solver_options(cfg, "collocation")
        t0 = time.perf_counter()
        res = solve(problem, "collocation", opts)
        m = res.replay_metrics or res.metrics
        return {
            "status": res.status,
            "success": bool(res.success),
            "objective": m.get("objective"),
            "wall_time_s": time.perf_counter() - t0,
            "boundary_error": m.get("boundary_error"),
            "constraint_violation": m.get("constraint_violation"),
        }
    except Exception as exc:  # report, never stop the benchmark
        return {"status": f"error: {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"}


def run(name: str, quick: bool, with_colloc: bool, repeats: int = 3) -> dict:
    problem, cfg = load_problem(ROOT / "problems" / f"{name}.yaml")
    opts = ga_options(cfg, quick)
    build = warm_build(problem, opts)
    load0 = os.getloadavg()[0]
    walls, cpus = [], []
    for _ in range(repeats):  # the same seed each time: the same result, the spread is the machine's
        t0, c0 = time.perf_counter(), time.process_time()
        res = ga.solve(problem, opts)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    wall, cpu = min(walls), cpus[int(np.argmin(walls))]
    m = res.replay_metrics
    row = {
        "problem": name,
        "model": problem.model.name,
        "budget": {"pop_size": opts.pop_size, "n_gen": opts.n_gen, "n_runs": opts.n_runs},
        "n_threads": opts.n_threads,
        "status": res.status,
        "success": bool(res.success),
        "message": res.message,
        "wall_time_s": wall,
        "cpu_time_s": cpu,
        "repeats": repeats,
        "wall_time_all_s": walls,
        "wall_time_median_s": float(np.median(walls)),
        "ga_time_s": res.stats["ga_time_s"],
        "replay_time_s": res.stats["replay_time_s"],
        "build_time_s": build,
        "evaluations": res.stats["evaluations"],
        "evals_per_s": res.stats["evals_per_s"],
        "failed_fraction": res.stats["failed_fraction"],
        "rk4_dt_s": res.stats["rk4_dt_s"],
        "objective_replayed": m["objective"],
        "objective_rk4": res.metrics["objective"],
        "replayed_metrics": {
            k: m.get(k)
            for k in (
                "max_path_error",
                "max_path_error_pct",
                "rms_path_error",
                "peak_power1",
                "peak_power2",
                "peak_power_sum",
                "final_time",
                "boundary_error",
                "constraint_violation",
                "worst_constraint",
            )
        },
        "params": [float(v) for v in res.control_params],
        "loadavg_1min": [load0, os.getloadavg()[0]],
        "paper": dict(cfg.paper),
    }
    if opts.algorithm == "cmaes":  # the first of the repeats imported it; the rest did not
        row["first_solve_import_s"] = {
            "module": "sphere_opt.search.cmaes (cma, matplotlib.pyplot, scipy.stats)",
            "seconds": import_time("sphere_opt.search.cmaes"),
        }
    row["collocation"] = collocation(problem, cfg) if with_colloc else {"status": "skipped (--no-collocation)"}
    row["dt_study"] = dt_study(problem, opts, res.control_params, float(res.trajectory.t[-1]), m["objective"])
    return row


def table(rows: list[dict]) -> str:
    head = (
        f"{'problem':16s} {'wall s':>7s} {'CPU s':>6s} {'GA s':>6s} {'evals':>6s} {'evals/s':>8s} {'failed':>7s} "
        f"{'GA obj (CVODES)':>16s} {'colloc obj':>11s} {'status':>10s}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        c = r["collocation"].get("objective")
        lines.append(
            f"{r['problem']:16s} {r['wall_time_s']:7.2f} {r['cpu_time_s']:6.2f} {r['ga_time_s']:6.2f} {r['evaluations']:6d} "
            f"{r['evals_per_s']:8.0f} {r['failed_fraction']:7.3f} {r['objective_replayed']:16.5g} "
            f"{(f'{c:.5g}' if c is not None else r['collocation']['status'][:11]):>11s} {r['status']:>10s}"
        )
    lines.append("")
    for r in rows:
        lines.append(f"{r['problem']}: RK4 step vs evals/s and objective error against CVODES (best candidate)")
        for d in r["dt_study"]:
            lines.append(
                f"  dt {d['dt']:.2f} s: {d['evals_per_s']:7.0f} evals/s, objective {d['objective_rk4']:.6g} "
                f"(rel. error {d['rel_error_vs_cvodes']:.1e}); {d['sample']['n']} uniform candidates vs "
                f"RK4 at {d['sample']['fine_dt']} s: median {d['sample']['rel_error_median']:.1e}, 90 % "
                f"{d['sample']['rel_error_p90']:.1e}, max {d['sample']['rel_error_max']:.1e}, "
                f"{d['sample']['failed_here_only']} more failed"
            )
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", nargs="+", default=["circle_3p5", "straight_power"])
    ap.add_argument("--no-collocation", action="store_true")
    ap.add_argument("--quick", action="store_true", help="10 x 10, one run (a smoke test, not the benchmark)")
    ap.add_argument("--repeats", type=int, default=3, help="solves per problem: the min and the median wall time")
    args = ap.parse_args()
    t0, out = time.perf_counter(), header()
    rows = [run(n, args.quick, not args.no_collocation, args.repeats) for n in args.problems]
    OUT.parent.mkdir(parents=True, exist_ok=True)
    doc = finish(
        {
            "benchmark": "ga",
            **out,
            "quick": args.quick,
            "results": rows,
            "goal": "paper budget (4,000 rollouts) on the full model under 5 s (issue 13); wall_time_s: the min of repeats",
        },
        time.perf_counter() - t0,
    )
    OUT.write_text(json.dumps(doc, indent=2, default=float) + "\n")
    print(table(rows))
    print(f"\nwritten {OUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
