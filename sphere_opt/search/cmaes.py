"""CMA-ES (pymoo's ``CMAES`` over Hansen's ``cma`` package) on the GA's genes, with
feasibility-first constraint handling.

pymoo's CMAES sets an infeasible candidate's objective to +inf, which leaves CMA-ES blind as long
as the whole population is infeasible (the straight-line and circle problems start so). Here the
algorithm sees one scalar instead, the feasibility-first (Deb) order written as a number:

    f = objective                      for a feasible candidate,
    f = INFEASIBLE_OFFSET + sum(max(g, 0))   otherwise (g the normalised constraints),

so a feasible candidate beats any infeasible one, and two infeasible ones compare by their total
violation. CMA-ES is rank-based, so the scalar changes nothing else. (Every objective here, W, s,
m, stays far below the offset.) Genes are normalised to [0, 1] by pymoo (``normalize=True``);
``sigma`` is the initial step in those units. ``restarts`` are IPOP restarts (population doubled
each time) or, with ``bipop``, BIPOP restarts, all inside the one evaluation budget.
"""
from __future__ import annotations

import numpy as np
from pymoo.algorithms.soo.nonconvex.cmaes import CMAES
from pymoo.core.problem import Problem as PymooProblem

from .fitness import BatchFitness

INFEASIBLE_OFFSET = 1e8


class FeasibilityFirstProblem(PymooProblem):
    """An unconstrained pymoo Problem whose single objective is the feasibility-first scalar."""

    def __init__(self, fitness: BatchFitness):
        enc = fitness.encoding
        super().__init__(n_var=enc.n_var, n_obj=1, n_ieq_constr=0, xl=enc.lower, xu=enc.upper)
        self.fitness = fitness

    def _evaluate(self, x, out, *args, **kwargs):
        ev = self.fitness.evaluate(x)
        out["F"] = feasibility_first(ev.F[:, 0], ev.cv)[:, None]


def feasibility_first(F: np.ndarray, cv: np.ndarray) -> np.ndarray:
    """Deb's order as one number (module docstring); F, cv of shape (B,)."""
    return np.where(cv <= 0, F, INFEASIBLE_OFFSET + cv)


def make_cmaes(opts, fitness: BatchFitness, seed: int, seeds: np.ndarray | None) -> CMAES:
    """pymoo CMAES from GA Options (``pop_size``, ``sigma``, ``restarts``, ``bipop``); x0 is the
    first seed gene vector when given, else a uniform draw from ``seed``."""
    enc = fitness.encoding
    if seeds is not None and len(seeds):
        x0 = np.clip(np.asarray(seeds, dtype=float)[0], enc.lower, enc.upper)
    else:
        x0 = enc.lower + np.random.default_rng(seed).uniform(size=enc.n_var) * (enc.upper - enc.lower)
    return CMAES(x0=x0, sigma=opts.sigma, normalize=True, restarts=opts.restarts, bipop=opts.bipop,
                 pop_size=opts.pop_size, tolfun=1e-12, tolx=1e-12)
