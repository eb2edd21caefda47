"""Pareto fronts of final time against peak power on the straight line (paper sections 8-9).

Two ways, compared on a common hypervolume reference point:

* :func:`collocation_front`: an epsilon-constraint sweep: minimum time under a peak-power cap,
  for caps across a range. Caps are split into contiguous chains; within a chain each solve is
  warm-started from its neighbour, and the chains run through any ``concurrent.futures``
  executor (a Dask ``Client.get_executor()`` works unchanged). Tasks carry only plain data (the
  problem file's path and the caps), so they pickle to any worker.
* :func:`nsga_front`: NSGA-II over the torque-spline parameters with T a gene
  (see :mod:`sphere_opt.solvers.ga`).
"""
from __future__ import annotations

import dataclasses
import time
from concurrent.futures import Executor, ThreadPoolExecutor
from pathlib import Path

import numpy as np


def _with_cap(problem, cap: float):
    """The minimum-time problem under peak-power cap ``cap`` [W] (objective: final time)."""
    from .problem import Objective

    return dataclasses.replace(problem, bounds=dataclasses.replace(problem.bounds, power=float(cap)),
                               objective=Objective(final_time=1.0))


def _chain(problem_path: str, caps: list[float], options: dict | None) -> list[dict]:
    """Solve a chain of caps in order, each warm-started from the previous solution."""
    from .config import load_problem, solver_options
    from .solvers import solve

    problem, cfg = load_problem(problem_path)
    _, opts = solver_options(cfg, "collocation")
    if options:
        opts = opts.model_copy(update=options)
    out, guess = [], None
    for cap in caps:
        t0 = time.perf_counter()
        res = solve(_with_cap(problem, cap), "collocation", opts, guess=guess)
        m = res.replay_metrics or res.metrics
        out.append({"cap": float(cap), "success": bool(res.success), "final_time": res.metrics["final_time"],
                    "peak_power": m["peak_power"], "peak_power_nlp": res.metrics["peak_power"],
                    "constraint_violation": m["constraint_violation"], "wall_time_s": time.perf_counter() - t0})
        if res.success:
            guess = res
    return out


def collocation_front(problem_path: str | Path, caps, executor: Executor | None = None, n_chains: int = 2,
                      options: dict | None = None) -> list[dict]:
    """Epsilon-constraint front: one record per cap (cap, final_time, peak_power, success, ...).

    Args:
        problem_path: a straight-line problem file (its bounds, model and boundary conditions).
        caps: peak-power caps [W], any order; solved from the largest down within each chain.
        executor: a process-based ``concurrent.futures.Executor`` (None: run in this process).
            Thread pools are refused: IPOPT's MUMPS is not thread-safe.
        n_chains: how many independent warm-started chains to split the caps into.
    """
    if isinstance(executor, ThreadPoolExecutor):
        raise ValueError("IPOPT with MUMPS is not thread-safe: pass a process-based executor "
                         "(ProcessPoolExecutor, a Dask Client's executor), not a ThreadPoolExecutor")
    caps = sorted((float(c) for c in caps), reverse=True)
    chains = [list(c) for c in np.array_split(np.array(caps), max(1, min(n_chains, len(caps)))) if len(c)]
    if executor is None:
        parts = [_chain(str(problem_path), c, options) for c in chains]
    else:
        futures = [executor.submit(_chain, str(problem_path), c, options) for c in chains]
        parts = [f.result() for f in futures]
    return sorted((r for part in parts for r in part), key=lambda r: r["cap"])


def non_dominated(points: np.ndarray) -> np.ndarray:
    """Boolean mask of the non-dominated rows of ``points`` (n, k), all objectives minimised."""
    P = np.asarray(points, dtype=float)
    keep = np.ones(len(P), dtype=bool)
    for i, p in enumerate(P):
        if np.any(np.all(P <= p, axis=1) & np.any(P < p, axis=1)):
            keep[i] = False
    return keep


def hypervolume(points: np.ndarray, ref) -> float:
    """Hypervolume dominated by ``points`` (n, 2) up to reference point ``ref`` (pymoo's HV)."""
    from pymoo.indicators.hv import HV

    P = np.asarray(points, dtype=float)
    P = P[np.all(P < np.asarray(ref), axis=1)]
    return float(HV(ref_point=np.asarray(ref, dtype=float))(P)) if len(P) else 0.0


def nsga_front(problem_path: str | Path, options: dict | None = None) -> tuple[list[dict], dict]:
    """NSGA-II front of (final_time, peak_power) over the torque spline with T a gene.

    The problem file's power cap is lifted (the front spans the caps instead) and its horizon must
    be free. Returns (the feasible non-dominated points as dicts, the GA's stats)."""
    from .config import load_problem, solver_options
    from .solvers import solve

    problem, cfg = load_problem(problem_path)
    if not problem.horizon.free:
        raise ValueError(f"{problem.name}: the time-power front needs a free horizon")
    problem = dataclasses.replace(problem, bounds=dataclasses.replace(problem.bounds, power=None))
    _, opts = solver_options(cfg, "ga")
    opts = opts.model_copy(update={"objectives": ["final_time", "peak_power"], **(options or {})})
    res = solve(problem, "ga", opts)
    pts = [p for p in res.extra.get("pareto", []) if p.get("feasible")]
    return pts, {**res.stats, "message": res.message}
