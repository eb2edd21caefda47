"""One scalar from an objective and constraints, for a one-objective search that takes no
constraints (CMA-ES always; the GA with ``constraint_handling: penalty``).

With g the normalised constraints (:mod:`.fitness`; g <= 0 feasible) and cv = sum(max(g, 0)):

* ``feasibility_first`` (Deb's order written as a number):
  f = objective for a feasible candidate, f = INFEASIBLE_OFFSET + cv otherwise, so a feasible
  candidate beats any infeasible one and two infeasible ones compare by their total violation
  (pymoo's own CMAES would give +inf, blind while the whole population is infeasible).
  Every objective here (W, s, m) stays far below the offset.
* ``penalty``: f = objective + w cv, w = ``penalty_weight`` [objective unit per unit of
  normalised violation]. The candidate that is best by f need not be feasible: a run's answer
  is its best feasible candidate evaluated (least objective), else the best by f, reported on
  the true objective and constraints (:func:`sphere_opt.search.runner.run_once`; under
  feasibility first the best by f is that feasible candidate whenever there is one).

On circle_3p5 (RMS radial error [m], once around within sweep_tol; 4,000 rollouts, RK4 0.05 s)
feasibility first leaves the searches far off the circle (the feasible set is a thin band about
a swept angle of 2 pi, its boundary a cliff of the scalar), and the file's penalty (0.01 m per
unit, CMA-ES from the reference fit) comes within the paper's 3.14 % of the radius:
benchmarks/results/spline_ceiling.json, rows ga_paper (the penalty), ga_paper_operators
(feasibility first), ga_penalty_half / ga_penalty_double, and the seed spread.
"""

from __future__ import annotations

import numpy as np
from pymoo.core.problem import Problem as PymooProblem

from .fitness import BatchFitness

INFEASIBLE_OFFSET = 1e8


def feasibility_first(F: np.ndarray, cv: np.ndarray) -> np.ndarray:
    """Deb's order as one number (module docstring); F, cv of shape (B,)."""
    return np.where(cv <= 0, F, INFEASIBLE_OFFSET + cv)


def penalised(F: np.ndarray, cv: np.ndarray, weight: float) -> np.ndarray:
    """F + weight cv (module docstring); F, cv of shape (B,)."""
    return F + weight * cv


class ScalarProblem(PymooProblem):
    """An unconstrained pymoo Problem whose single objective is the scalar of ``handling``
    (``feasibility_first`` or ``penalty`` with ``weight``)."""

    def __init__(self, fitness: BatchFitness, handling: str = "feasibility_first", weight: float = 0.0):
        if len(fitness.objectives) != 1:
            raise ValueError("a scalarised search takes one objective")
        enc = fitness.encoding
        super().__init__(n_var=enc.n_var, n_obj=1, n_ieq_constr=0, xl=enc.lower, xu=enc.upper)
        self.fitness, self.handling, self.weight = fitness, handling, weight

    def _evaluate(self, x, out, *args, **kwargs):
        ev = self.fitness.evaluate(x)
        F, cv = ev.F[:, 0], ev.cv
        out["F"] = (penalised(F, cv, self.weight) if self.handling == "penalty" else feasibility_first(F, cv))[:, None]
