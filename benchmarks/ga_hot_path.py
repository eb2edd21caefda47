"""Where the GA's time goes on a circle: the rollout, the report, the NumPy metrics, pymoo.

On ``circle_3p5`` (full 3-D model, 30 s rollouts, the file's GA and RK4 step) at the paper's
budget (4,000 rollouts: 20 x 100 x 2 runs, or the same rollouts over the file's own runs,
``sphere_opt.solvers.ga.ga_budget``; the file's GA is one CMA-ES run of 20 x 200):

* per 20-candidate batch, CPU and wall time of: the compiled rollout alone
  (``RK4Rollout``, guarded model), the rollout plus the report outputs the metrics read
  (``BatchRollout.evaluate``, one compiled Function), the NumPy metrics the search reads and
  the constraints (``compute_metrics(names=...)`` and ``Motion.violations``, sharing one
  ``Motion``), and all of ``BatchFitness.evaluate``;
  with 1 and 2 threads;
* the SX instruction counts of the model's ODE and of the rollout's step (load-independent);
* the paper's whole budget (``solvers.ga``, the file's GA), with 1 and 2 threads, its
  wall and CPU time split into: the batched rollout with its report outputs
  (``BatchRollout.evaluate``), the fitness outside it (NumPy metrics and constraints, the
  failure checks: the rest of ``BatchFitness.evaluate``), the final RK4 trajectory, CVODES
  replay and result (``build_result``), and the rest: pymoo's algorithm (for the GA mating,
  duplicate elimination, survival; for CMA-ES the ``cma`` package's ask and tell), its
  Population objects, and the runner's history.

CPU time is reported next to wall time because the machine is shared (its load average is in
the results): CPU time is what the work costs, wall time what this run waited.

    python benchmarks/ga_hot_path.py [--repeats 10]

Writes ``benchmarks/results/ga_hot_path.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time

import numpy as np
from meta import RESULTS, ROOT, finish, header, timeit

from sphere_opt.core.metrics import compute_metrics
from sphere_opt.core.motion import Motion
from sphere_opt.dynamics.simulate import RK4Rollout
from sphere_opt.io.config import load_problem
from sphere_opt.search import fitness as fitness_mod
from sphere_opt.search.fitness import BatchFitness, guarded_model
from sphere_opt.solvers import ga
from sphere_opt.solvers.ga import PAPER_BUDGET, ga_budget


def search_metrics(fit, rep, t):
    """The metrics and the constraints a batch's fitness computes, sharing one Motion (as
    BatchFitness.evaluate does: only the objectives' metrics)."""
    with np.errstate(all="ignore"):
        motion = Motion(fit.problem, rep, t)
        return compute_metrics(fit.problem, rep, t, motion, fit.metric_names), motion.violations


class Clock:
    """Wall and CPU time [s] spent in a method while patched in (:meth:`on`); nested calls of
    other clocked methods are counted in both."""

    def __init__(self, owner, name: str):
        self.owner, self.name, self.inner = owner, name, getattr(owner, name)
        self.wall_s = self.cpu_s = 0.0
        self.calls = 0

    def on(self):
        inner = self.inner

        def timed(*args, **kwargs):
            w, c = time.perf_counter(), time.process_time()
            try:
                return inner(*args, **kwargs)
            finally:
                self.wall_s += time.perf_counter() - w
                self.cpu_s += time.process_time() - c
                self.calls += 1

        setattr(self.owner, self.name, timed)

    def off(self):
        setattr(self.owner, self.name, self.inner)


def ga_breakdown(problem, opts) -> dict:
    """One GA solve at ``opts``: total wall/CPU and its parts (see the module docstring)."""
    clocks = {
        "rollout": Clock(fitness_mod.BatchRollout, "evaluate"),
        "fitness": Clock(fitness_mod.BatchFitness, "evaluate"),
        "result_and_replay": Clock(ga, "build_result"),
    }
    for c in clocks.values():
        c.on()
    load0 = os.getloadavg()[0]
    try:
        run = clocked(lambda: ga.solve(problem, opts), 1)
    finally:
        for c in clocks.values():
            c.off()
    parts = {k: {"wall_s": c.wall_s, "cpu_s": c.cpu_s, "calls": c.calls} for k, c in clocks.items()}
    parts["fitness_outside_rollout"] = {k: parts["fitness"][k] - parts["rollout"][k] for k in ("wall_s", "cpu_s")}
    inside = {k: parts["fitness"][k] + parts["result_and_replay"][k] for k in ("wall_s", "cpu_s")}
    parts["pymoo_and_runner"] = {k: run[k] - inside[k] for k in ("wall_s", "cpu_s")}
    del parts["fitness"]
    return {
        **run,
        "rollouts": opts.pop_size * opts.n_gen * opts.n_runs,
        "n_threads": opts.n_threads,
        "loadavg_1min": [load0, os.getloadavg()[0]],
        "parts": parts,
    }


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
    opts = ga.Options.model_validate({**(cfg.ga or {}), "output_dt": cfg.output_dt})
    enc = ga.encoding_for(problem, opts)
    base = ga.fitness_settings(opts)
    Z = enc.lower + np.random.default_rng(0).random((opts.pop_size, enc.n_var)) * (enc.upper - enc.lower)
    P, T = enc.decode(Z)
    out = {
        **header(),
        "description": __doc__.split("\n\n")[0],
        "problem": a.problem,
        "batch": opts.pop_size,
        "dt": base.dt,
        "repeats": a.repeats,
        "instructions": instructions(problem, enc, base),
        "per_batch": {},
    }
    for n in (1, 2):
        s = dataclasses.replace(base, n_threads=n)
        fit = BatchFitness(problem, enc, s)
        rk = RK4Rollout(
            guarded_model(problem.model, s.max_rate, s.max_position),
            enc.law,
            fit.rollout.n_steps,
            compiled=True,
            n_threads=n,
        )
        rep, t, _ = fit.rollout.evaluate(P, T)
        fit.evaluate(Z)
        rk.batch(problem.x0, P.T, T)
        out["per_batch"][f"{n}_threads"] = {
            "rollout_only": clocked(lambda rk=rk: rk.batch(problem.x0, P.T, T), a.repeats),
            "rollout_and_report": clocked(lambda fit=fit: fit.rollout.evaluate(P, T), a.repeats),
            "numpy_metrics": clocked(lambda fit=fit, rep=rep, t=t: search_metrics(fit, rep, t), a.repeats),
            "evaluate": clocked(lambda fit=fit: fit.evaluate(Z), a.repeats),
        }
    budget = ga_budget(PAPER_BUDGET, opts.n_runs)
    out["paper_budget"] = [ga_breakdown(problem, opts.model_copy(update={**budget, "n_threads": n})) for n in (1, 2)]
    finish(out, time.perf_counter() - t0)
    (RESULTS / "ga_hot_path.json").write_text(json.dumps(out, indent=2) + "\n")
    for n, rows in out["per_batch"].items():
        print(
            n
            + ": "
            + ", ".join(f"{k} {1e3 * v['cpu_s']:.1f} ms CPU / {1e3 * v['wall_s']:.1f} ms wall" for k, v in rows.items())
        )
    for g in out["paper_budget"]:
        print(
            f"paper budget, {g['n_threads']} thread(s) ({g['rollouts']} rollouts): {g['wall_s']:.2f} s wall, "
            f"{g['cpu_s']:.2f} s CPU; "
            + ", ".join(f"{k} {v['cpu_s']:.2f} s CPU / {v['wall_s']:.2f} s wall" for k, v in g["parts"].items())
        )
    print(f"wrote {(RESULTS / 'ga_hot_path.json').relative_to(ROOT)}")


if __name__ == "__main__":
    main()
