"""Where the GA's time goes on a circle: the rollout, the report, the NumPy metrics, pymoo.

On ``circle_3p5`` (full 3-D model, 30 s rollouts, RK4 dt = 0.02 s: 1,500 steps) at the paper's
budget per run (population 20 x 100 generations = 2,000 rollouts; the paper's budget is two
runs, 4,000 rollouts):

* per 20-candidate batch, CPU and wall time of: the compiled rollout alone
  (``RK4Rollout``, guarded model), the rollout plus the report outputs the metrics read
  (``BatchRollout.evaluate``, one compiled Function), the NumPy metrics and constraints
  (``compute_metrics`` + ``constraint_violations``, sharing one ``Motion``), and all of
  ``BatchFitness.evaluate``;
  with 1 and 2 threads;
* the SX instruction counts of the model's ODE and of the rollout's step (load-independent);
* one whole GA run (``solvers.ga``, one run of the budget): its wall and CPU time, and the part
  spent in ``BatchFitness.evaluate``; the rest is pymoo and the solver's own bookkeeping.

CPU time is reported next to wall time because the machine is shared (its load average is in
the results): CPU time is what the work costs, wall time what this run waited.

    python benchmarks/ga_hot_path.py [--repeats 10]

Writes ``benchmarks/results/ga_hot_path.json``.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import time

import numpy as np

from meta import RESULTS, ROOT, finish, header, timeit
from sphere_opt.io.config import load_problem
from sphere_opt.search import fitness as fitness_mod
from sphere_opt.search.fitness import BatchFitness, guarded_model
from sphere_opt.core.metrics import compute_metrics, constraint_violations
from sphere_opt.core.motion import Motion
from sphere_opt.dynamics.simulate import RK4Rollout
from sphere_opt.solvers import ga


def shared_metrics(problem, rep, t):
    """The metrics and the constraints of a batch, sharing one Motion (as BatchFitness does)."""
    motion = Motion(problem, rep, t)
    return compute_metrics(problem, rep, t, motion), constraint_violations(problem, rep, t, motion)


def clocked(fn, k: int) -> dict:
    """min wall and min CPU time [s] over k calls."""
    t = timeit(fn, k)
    return {"wall_s": t["best"], "cpu_s": t["cpu_best"]}


def instructions(problem, enc, s) -> dict:
    """SX instruction counts, a load-independent measure of the work: the model's ODE, and the
    RK4 rollout's Functions (its step, run every step; the law's parameter-only part, once per
    rollout; the law itself, once at the end)."""
    rk = RK4Rollout(guarded_model(problem.model, s.max_rate, s.max_position), enc.law, 10, compiled=False)
    fns = {f.name(): f.n_instructions() for f in rk.fn.find_functions() if f.is_a("SXFunction")}
    return {"ode": problem.model.ode.n_instructions(), **fns}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default="circle_3p5")
    ap.add_argument("--repeats", type=int, default=10)
    a = ap.parse_args()
    t0 = time.perf_counter()
    problem, cfg = load_problem(ROOT / "problems" / f"{a.problem}.yaml")
    opts = ga.Options.model_validate({**(cfg.ga or {}), "output_dt": cfg.output_dt, "n_runs": 1})
    enc = ga.encoding_for(problem, opts)
    base = ga.fitness_settings(opts)
    Z = enc.lower + np.random.default_rng(0).random((opts.pop_size, enc.n_var)) * (enc.upper - enc.lower)
    P, T = enc.decode(Z)
    out = {**header(), "description": __doc__.split("\n\n")[0], "problem": a.problem, "batch": opts.pop_size,
           "dt": base.dt, "repeats": a.repeats, "instructions": instructions(problem, enc, base), "per_batch": {}}
    for n in (1, 2):
        s = dataclasses.replace(base, n_threads=n)
        fit = BatchFitness(problem, enc, s)
        rk = RK4Rollout(guarded_model(problem.model, s.max_rate, s.max_position), enc.law, fit.rollout.n_steps,
                        compiled=True, n_threads=n)
        rep, t, _ = fit.rollout.evaluate(P, T)
        fit.evaluate(Z)
        rk.batch(problem.x0, P.T, T)
        out["per_batch"][f"{n}_threads"] = {
            "rollout_only": clocked(lambda: rk.batch(problem.x0, P.T, T), a.repeats),
            "rollout_and_report": clocked(lambda: fit.rollout.evaluate(P, T), a.repeats),
            "numpy_metrics": clocked(lambda: shared_metrics(problem, rep, t), a.repeats),
            "evaluate": clocked(lambda: fit.evaluate(Z), a.repeats)}
    spent = {"wall_s": 0.0, "cpu_s": 0.0, "calls": 0}
    inner = fitness_mod.BatchFitness.evaluate

    def timed_evaluate(self, Zb):
        w, c = time.perf_counter(), time.process_time()
        try:
            return inner(self, Zb)
        finally:
            spent["wall_s"] += time.perf_counter() - w
            spent["cpu_s"] += time.process_time() - c
            spent["calls"] += 1

    fitness_mod.BatchFitness.evaluate = timed_evaluate
    try:
        run = clocked(lambda: ga.solve(problem, opts), 1)
    finally:
        fitness_mod.BatchFitness.evaluate = inner
    out["ga_run"] = {**run, "evaluate": spent, "rest_wall_s": run["wall_s"] - spent["wall_s"],
                     "rest_cpu_s": run["cpu_s"] - spent["cpu_s"], "rollouts": opts.pop_size * opts.n_gen}
    finish(out, time.perf_counter() - t0)
    (RESULTS / "ga_hot_path.json").write_text(json.dumps(out, indent=2) + "\n")
    for n, rows in out["per_batch"].items():
        print(n + ": " + ", ".join(f"{k} {1e3 * v['cpu_s']:.1f} ms CPU / {1e3 * v['wall_s']:.1f} ms wall"
                                   for k, v in rows.items()))
    g = out["ga_run"]
    print(f"one GA run ({g['rollouts']} rollouts): {g['wall_s']:.2f} s wall, {g['cpu_s']:.2f} s CPU; in evaluate "
          f"{g['evaluate']['wall_s']:.2f} s wall / {g['evaluate']['cpu_s']:.2f} s CPU; the rest {g['rest_wall_s']:.2f} s wall")
    print(f"wrote {(RESULTS / 'ga_hot_path.json').relative_to(ROOT)}")


if __name__ == "__main__":
    main()
