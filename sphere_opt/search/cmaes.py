"""CMA-ES (pymoo's ``CMAES`` over Hansen's ``cma`` package) on the GA's genes.

pymoo's CMAES sets an infeasible candidate's objective to +inf, which leaves CMA-ES blind as long
as the whole population is infeasible (the straight-line and circle problems start so). Here the
algorithm sees one scalar instead (:mod:`.scalar`): the feasibility-first (Deb) order written as
a number (default), or the objective plus a penalty on the violation. CMA-ES is rank-based, so
the scalar changes nothing else. Genes are normalised to [0, 1] by pymoo (``normalize=True``);
``sigma`` is the initial step in those units. ``restarts`` are IPOP restarts (population doubled
each time) or, with ``bipop``, BIPOP restarts, all inside the one evaluation budget.
"""

from __future__ import annotations

import numpy as np
from pymoo.algorithms.soo.nonconvex.cmaes import CMAES

from .fitness import BatchFitness


def make_cmaes(opts, fitness: BatchFitness, seed: int, seeds: np.ndarray | None) -> CMAES:
    """pymoo CMAES from GA Options (``pop_size``, ``sigma``, ``restarts``, ``bipop``); x0 is the
    first seed gene vector when given, else a uniform draw from ``seed``."""
    enc = fitness.encoding
    if seeds is not None and len(seeds):
        x0 = np.clip(np.asarray(seeds, dtype=float)[0], enc.lower, enc.upper)
    else:
        x0 = enc.lower + np.random.default_rng(seed).uniform(size=enc.n_var) * (enc.upper - enc.lower)
    return CMAES(
        x0=x0,
        sigma=opts.sigma,
        normalize=True,
        restarts=opts.restarts,
        bipop=opts.bipop,
        pop_size=opts.pop_size,
        tolfun=1e-12,
        tolx=1e-12,
    )
