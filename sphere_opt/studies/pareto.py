"""Pareto fronts of final time against peak power on the straight line (paper sections 8-9).

Two ways, compared on a common hypervolume reference point:

* :func:`collocation_front`: an epsilon-constraint sweep: minimum time under a peak-power cap,
  for caps across a range. It starts from the front's low-power end, the least peak power at any
  horizon in [T_min, T_max] (no cap; a cap below it is infeasible and is reported so, unsolved),
  and climbs: caps are split into contiguous chains, each solve warm-started from its lower
  neighbour (the first from that end point). Going down instead, from a fast solution to a cap
  that needs a much longer horizon, was measured to strand IPOPT at infeasible points. The
  chains run through any ``concurrent.futures`` executor (a Dask ``Client.get_executor()``
  works unchanged); tasks carry only plain data (the problem file's path, the caps, the end
  point's trajectory), so they pickle to any worker.
* :func:`nsga_front`: NSGA-II over the torque-spline parameters with T a gene
  (see :mod:`sphere_opt.solvers.ga`).
"""

from __future__ import annotations

import dataclasses
import time
from concurrent.futures import Executor, ThreadPoolExecutor
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..core.result import Result


def _with_cap(problem, cap: float | None):
    """The minimum-time problem under peak-power cap ``cap`` [W] (objective: final time), or,
    with ``cap=None``, the least-peak-power problem with no cap (the front's low-power end)."""
    from ..core.problem import Objective

    obj = Objective(final_time=1.0) if cap is not None else Objective(peak_power=1.0)
    return dataclasses.replace(problem, bounds=dataclasses.replace(problem.bounds, power=cap), objective=obj)


def _record(cap: float, res, t0: float, **extra) -> dict:
    m = res.replay_metrics or res.metrics
    return {
        "cap": float(cap),
        "success": bool(res.success),
        "final_time": res.metrics["final_time"],
        "peak_power": m["peak_power"],
        "peak_power_nlp": res.metrics["peak_power"],
        "constraint_violation": m["constraint_violation"],
        "message": res.message,
        "wall_time_s": time.perf_counter() - t0,
        **extra,
    }


def _load(problem_path: str, solver: str, options: dict | None):
    """(problem, the file's options for ``solver`` updated by ``options``); the front needs a
    free horizon."""
    from ..io.config import load_problem

    problem, _ = load_problem(problem_path)
    if not problem.horizon.free:
        raise ValueError(f"{problem.name}: the time-power front needs a free horizon")
    opts = problem.solver_options[solver]
    return problem, (opts.model_copy(update=options) if options else opts)


def _chain(problem_path: str, caps: list[float], options: dict | None, guess) -> list[dict]:
    """Solve a chain of caps in increasing order, each warm-started from the previous solution
    (the first from ``guess``)."""
    from ..solvers import solve

    problem, opts = _load(problem_path, "collocation", options)
    out = []
    for cap in caps:
        t0 = time.perf_counter()
        res = solve(_with_cap(problem, cap), "collocation", opts, guess=guess)
        out.append(_record(cap, res, t0))
        if res.success:
            guess = res.trajectory
    return out


def least_power_point(problem_path: str | Path, options: dict | None = None) -> tuple[dict, Result]:
    """The front's low-power end: least peak power over the horizons the problem allows.
    Returns (its record, with ``cap`` = its peak power; the collocation Result)."""
    from ..solvers import solve

    problem, opts = _load(str(problem_path), "collocation", options)
    t0 = time.perf_counter()
    res = solve(_with_cap(problem, None), "collocation", opts)
    return _record(res.metrics["peak_power"], res, t0, end_point=True), res


def collocation_front(
    problem_path: str | Path, caps, executor: Executor | None = None, n_chains: int = 2, options: dict | None = None
) -> list[dict]:
    """Epsilon-constraint front: one record per cap (cap, final_time, peak_power, success,
    message, ...), plus the low-power end point (``end_point: True``), sorted by cap.

    Args:
        problem_path: a straight-line problem file with a free horizon (its bounds, model and
            boundary conditions; its own power cap is replaced by each of ``caps``).
        caps: peak-power caps [W], any order. Caps below the end point's peak power are
            infeasible within [T_min, T_max] and come back unsolved, ``success: False``.
        executor: a process-based ``concurrent.futures.Executor`` (None: run in this process).
            Thread pools are refused: IPOPT's MUMPS is not thread-safe.
        n_chains: how many independent warm-started chains to split the feasible caps into.
    """
    if isinstance(executor, ThreadPoolExecutor):
        raise ValueError(
            "IPOPT with MUMPS is not thread-safe: pass a process-based executor "
            "(ProcessPoolExecutor, a Dask Client's executor), not a ThreadPoolExecutor"
        )
    end, end_res = least_power_point(problem_path, options)
    if not end_res.success:
        raise RuntimeError(f"the least-peak-power end of the front did not solve: {end_res.message}")
    p_min = end["peak_power_nlp"]
    caps = sorted(float(c) for c in caps)
    below = [
        {
            "cap": c,
            "success": False,
            "final_time": None,
            "peak_power": None,
            "message": f"infeasible: below the least peak power {p_min:.4g} W over the allowed horizons",
        }
        for c in caps
        if c < p_min
    ]
    feasible = [c for c in caps if c >= p_min]
    chains = [list(c) for c in np.array_split(np.array(feasible), max(1, min(n_chains, len(feasible)))) if len(c)]
    guess = end_res.trajectory
    if executor is None:
        parts = [_chain(str(problem_path), c, options, guess) for c in chains]
    else:
        futures = [executor.submit(_chain, str(problem_path), c, options, guess) for c in chains]
        parts = [f.result() for f in futures]
    return sorted([*below, end, *(r for part in parts for r in part)], key=lambda r: r["cap"])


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
    from ..solvers import solve

    problem, opts = _load(str(problem_path), "ga", {"objectives": ["final_time", "peak_power"], **(options or {})})
    problem = dataclasses.replace(problem, bounds=dataclasses.replace(problem.bounds, power=None))
    res = solve(problem, "ga", opts)
    pts = [p for p in res.extra.get("pareto", []) if p.get("feasible")]
    return pts, {**res.stats, "message": res.message}
