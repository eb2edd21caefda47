"""One pymoo run (GA for one objective, NSGA-II for several) with history, progress and interrupts.

The algorithm is driven through pymoo's object interface, ``algorithm.setup(problem,
termination=("n_gen", n), seed=seed)`` then ``while algorithm.has_next(): algorithm.next()``,
which is what ``pymoo.optimize.minimize`` does inside; driving it here lets a Ctrl-C
(KeyboardInterrupt) stop between or inside generations and still return the best found so far.
Selection is pymoo's feasibility first: a feasible candidate beats an infeasible one, two
infeasible ones compare by total constraint violation, two feasible ones by objective (GA) or
by non-domination rank and crowding (NSGA-II).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.algorithms.soo.nonconvex.ga import GA
from pymoo.core.callback import Callback
from pymoo.core.problem import Problem as PymooProblem
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM

from ..core import interrupts
from ..core.dominance import non_dominated
from .fitness import WORST_F, BatchFitness
from .sampling import initial_population, seed_rows
from .scalar import ScalarProblem


class RolloutProblem(PymooProblem):
    """pymoo's vectorised Problem: ``_evaluate(X, out)`` scores the whole population at once."""

    def __init__(self, fitness: BatchFitness):
        enc = fitness.encoding
        super().__init__(
            n_var=enc.n_var, n_obj=len(fitness.objectives), n_ieq_constr=fitness.n_constr, xl=enc.lower, xu=enc.upper
        )
        self.fitness = fitness

    def _evaluate(self, x, out, *args, **kwargs):
        ev = self.fitness.evaluate(x)
        out["F"] = ev.F
        out["G"] = ev.G


@dataclass
class RunOutput:
    """What one run found. X, F, G, cv: the algorithm's optimum (one row for GA, the feasible
    non-dominated set for NSGA-II); pop_X: the final population's genes."""

    X: np.ndarray
    F: np.ndarray
    G: np.ndarray
    cv: np.ndarray
    pop_X: np.ndarray
    seed: int
    generations: int
    interrupted: bool
    history: dict = field(default_factory=dict)


def make_algorithm(opts, n_obj: int, sampling, repair=None):
    """pymoo GA (n_obj == 1) or NSGA-II, with SBX crossover and polynomial mutation (and an
    optional pymoo Repair applied to every new candidate)."""
    crossover = SBX(prob=opts.crossover_prob, prob_var=opts.crossover_prob_var, eta=opts.crossover_eta)
    mutation = PM(prob=opts.mutation_prob, prob_var=opts.mutation_prob_var, eta=opts.mutation_eta)
    cls = GA if n_obj == 1 else NSGA2
    return cls(
        pop_size=opts.pop_size,
        sampling=sampling,
        crossover=crossover,
        mutation=mutation,
        eliminate_duplicates=True,
        repair=repair,
    )


class _Recorder(Callback):
    """Per-generation history, progress bar and the user's callback."""

    def __init__(self, fitness: BatchFitness, bar, label: str, user_callback, t0: float):
        super().__init__()
        self.fitness, self.bar, self.label, self.user_callback, self.t0 = fitness, bar, label, user_callback, t0
        self.ev0 = fitness.n_evals
        self.hist: dict[str, list] = {
            k: [] for k in ("best", "mean", "best_cv", "feasible_fraction", "n_evals", "wall_time_s")
        }
        # scalarised search: (X (1, n_var), F, G) of its best feasible candidate
        self.best_feasible: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def _keep_best_feasible(self, X: np.ndarray) -> None:
        """Keep the least-objective row of the feasible genes X if it beats the one kept (a
        penalised search's optimum need not be feasible; feasibility first's is this one)."""
        if len(X) == 0:
            return
        F, G = self.fitness.recall(X)
        i = int(np.argmin(F[:, 0]))
        if self.best_feasible is None or F[i, 0] < self.best_feasible[1][0, 0]:
            self.best_feasible = (X[i : i + 1].copy(), F[i : i + 1], G[i : i + 1])

    def notify(self, algorithm):
        pop = algorithm.pop
        X = pop.get("X")
        obj, cv, failed = self.fitness.lookup(X)
        ok = ~failed & np.isfinite(obj)
        feas = ok & (cv <= 0)
        scalar = isinstance(algorithm.problem, ScalarProblem)
        if scalar:
            self._keep_best_feasible(X[feas])
        if scalar and self.best_feasible is not None:
            best_F, best_cv = float(self.best_feasible[1][0, 0]), 0.0
        elif scalar:  # none feasible yet: the search's best by its scalar, on the true objective and violation
            o_best, cv_best, _ = self.fitness.lookup(algorithm.opt.get("X")[:1])
            best_F, best_cv = float(o_best[0]), float(cv_best[0])
        elif len(self.fitness.objectives) == 1:
            best_F = float(algorithm.opt[0].F[0])
            best_cv = float(algorithm.opt[0].CV[0])
        else:  # several objectives: the problem's objective, best among the feasible, else that of
            # the least violating (feasibility first, as the selection)
            best_cv = float(np.min(cv[ok])) if ok.any() else float("inf")
            pick = feas if feas.any() else ok & (cv <= best_cv)
            best_F = float(np.min(obj[pick])) if pick.any() else WORST_F
        if len(self.fitness.objectives) == 1 and not scalar:
            F = pop.get("F")[:, 0]
            mean = float(np.mean(F[ok])) if ok.any() else WORST_F
        else:
            mean = float(np.mean(obj[ok])) if ok.any() else WORST_F
        h = self.hist
        h["best"].append(best_F)
        h["mean"].append(mean)
        h["best_cv"].append(best_cv)
        h["feasible_fraction"].append(float(feas.mean()))
        h["n_evals"].append(int(self.fitness.n_evals))
        h["wall_time_s"].append(time.perf_counter() - self.t0)
        self.fitness.prune(np.vstack([X, algorithm.opt.get("X")]))  # the optimum kept for recall
        if self.bar is not None:
            el = time.perf_counter() - self.t0
            self.bar.update(1)
            self.bar.set_postfix_str(
                f"{self.label} gen {algorithm.n_gen} best {best_F:.5g}"
                f"{'' if best_cv <= 0 else f' (cv {best_cv:.3g})'} "
                f"{(self.fitness.n_evals - self.ev0) / max(el, 1e-9):.0f} evals/s"
            )
        if self.user_callback is not None:
            self.user_callback(algorithm, h)


def run_once(
    fitness: BatchFitness,
    opts,
    seed: int,
    n_gen: int,
    seeds: np.ndarray | None = None,
    bar=None,
    label: str = "",
    callback=None,
) -> RunOutput:
    """One seeded run of ``n_gen`` generations. A KeyboardInterrupt (Ctrl-C, or raised by
    ``callback(algorithm, history)``) ends the run early with ``interrupted=True``; it propagates
    only when not even the initial population had been evaluated."""
    n_obj = len(fitness.objectives)
    cmaes = getattr(opts, "algorithm", "ga") == "cmaes"
    handling = getattr(opts, "constraint_handling", "feasibility_first")
    scalar = cmaes or handling == "penalty"  # the search sees one scalar (search.scalar)
    problem = (
        ScalarProblem(fitness, handling, getattr(opts, "penalty_weight", 0.0)) if scalar else RolloutProblem(fitness)
    )
    if cmaes:  # the budget pop_size x n_gen as a cap on evaluations: pymoo scores x0, then whole
        # generations of pop_size until n_evals reaches the limit, so the limit budget - pop_size + 1
        # stops at the last generation that fits (IPOP's doubled generations excepted)
        from .cmaes import make_cmaes

        x0 = seed_rows(opts, fitness.encoding, seeds)
        cap = max(1, opts.pop_size * n_gen - opts.pop_size + 1)
        algorithm, termination = make_cmaes(opts, fitness, seed, x0), ("n_evals", cap)
    else:
        repair = None
        if opts.repair == "terminal":
            from .repair import TerminalRepair

            repair = TerminalRepair(fitness, opts.repair_iters, shared=opts.repair_jacobian == "shared")
        sampling = initial_population(opts, fitness.encoding, problem, seed, seeds)
        algorithm = make_algorithm(opts, n_obj, sampling, repair)
        termination = ("n_gen", n_gen)
    rec = _Recorder(fitness, bar, label, callback, time.perf_counter())
    algorithm.setup(problem, termination=termination, seed=seed, callback=rec, verbose=False)
    interrupted = False
    try:
        with interrupts.phase("generations"):  # as ``raise``; named for the signal tests' aim
            while algorithm.has_next():
                interrupts.checkpoint()  # a signal whose KeyboardInterrupt was swallowed (interrupts' docstring)
                algorithm.next()
    except KeyboardInterrupt:
        interrupts.acknowledge()
        interrupted = True
        if algorithm.opt is None or len(algorithm.opt) == 0:
            raise
    opt = algorithm.opt
    X, F, G = opt.get("X"), opt.get("F"), opt.get("G")
    if scalar and rec.best_feasible is not None:  # the best feasible candidate evaluated
        X, F, G = rec.best_feasible
    elif scalar:  # its F is the scalar: the optimum's true objective and constraints
        X = X[:1]
        try:
            F, G = fitness.recall(X)
        except KeyError:  # not on record (pruned): score it once more (counted)
            ev = fitness.evaluate(X)
            F, G = ev.F, ev.G
    cv = np.sum(np.maximum(G, 0), axis=1)
    return RunOutput(
        X=X,
        F=F,
        G=G,
        cv=cv,
        pop_X=algorithm.pop.get("X"),
        seed=seed,
        generations=len(rec.hist["best"]),
        interrupted=interrupted,
        history=rec.hist,
    )


CHOSEN_RULE = "least problem objective among the feasible non-dominated points of all runs"


def progress_bar(total: int, enabled: bool, desc: str):
    """A tqdm bar over generations (disabled unless ``enabled``)."""
    from tqdm.auto import tqdm

    return tqdm(total=total, disable=not enabled, desc=desc, unit="gen", leave=True)


def pick_best(runs) -> int:
    """Index of the run whose optimum is best, feasibility first: (cv, objective) lexicographic."""
    keys = [(float(r.cv[0]), float(r.F[0, 0])) for r in runs]
    return min(range(len(runs)), key=lambda i: keys[i])


def choose_from_front(fitness: BatchFitness, runs) -> tuple[np.ndarray, int, list[dict]]:
    """The Pareto set of several multi-objective runs and its chosen point.

    The runs' optima are re-scored together; the set is the non-dominated feasible ones (the
    least violating ones when none is feasible), sorted by the first objective. The chosen
    point is the least problem objective among them (:data:`CHOSEN_RULE`).
    Returns (genes of the chosen point, index of the run it came from, the set as dicts)."""
    Z = np.vstack([r.X for r in runs])
    src = np.concatenate([np.full(len(r.X), i) for i, r in enumerate(runs)])
    ev = fitness.evaluate(Z)
    feas = ev.cv <= 0
    if feas.any():
        idx = np.flatnonzero(feas)[non_dominated(ev.F[feas])]
    else:
        idx = np.flatnonzero(ev.cv == ev.cv.min())
    obj = np.asarray(ev.metrics["objective"], dtype=float)
    j = int(idx[np.argmin(obj[idx])])
    order = idx[np.argsort(ev.F[idx, 0], kind="stable")]
    pareto = [
        {
            **{k: float(ev.F[i, n]) for n, k in enumerate(fitness.objectives)},
            "objective": float(obj[i]),
            "feasible": bool(feas[i]),
            "chosen": bool(i == j),
            "run": int(src[i]),
            "params": ev.P[i].tolist(),
            "T": float(ev.T[i]),
        }
        for i in order
    ]
    return Z[j], int(src[j]), pareto
