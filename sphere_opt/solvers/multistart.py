"""Multi-start for the shooting solver: where its starts come from, how they rank, their spread.

The starts are gene vectors of the GA's encoding (:mod:`sphere_opt.core.encoding`): a guess's
(a GA result's own parameters, or the family fitted to any motion's torques, e.g.
collocation's, or the model's reference motion, :func:`reference_guess`), then seeded
Latin-hypercube points over the gene box or a box about the guess (:func:`starting_genes`).
"""

from __future__ import annotations

import numpy as np

from ..core.encoding import Encoding, fit_genes
from ..core.problem import Problem
from ..core.stats import IPOPT_CONVERGED
from ..core.trajectory import Trajectory

# A start converged: IPOPT, or the Gauss-Newton least squares (nlp.least_squares).
SUCCESS = IPOPT_CONVERGED | {"Least_Squares_Converged"}


def motion_of(guess) -> Trajectory | None:
    """A guess's motion: the Trajectory itself, or a Result's trajectory (None without one)."""
    if isinstance(guess, Trajectory):
        return guess
    return getattr(guess, "trajectory", None)


def reference_guess(problem: Problem, n: int = 1501) -> Trajectory:
    """The model's reference motion (:func:`sphere_opt.core.guess.along_path`, collocation's own
    initial guess) sampled at ``n`` times over [0, T]: the default start of a shooting solve
    given no guess (its torques fitted into the family; on the full model they are zero, the
    robot at rest)."""
    from ..core.guess import along_path

    g = along_path(problem)
    t = np.linspace(0.0, g.T, n)
    return Trajectory(problem.model, t, g.x(t), g.u(t), np.zeros(n))


def starting_genes(enc: Encoding, opts, guess=None) -> tuple[np.ndarray, int]:
    """((n, n_var), n_guess) from the shooting Options ``opts`` (n_starts, seed, start_radius):
    the guess's genes first (n_guess = 1) when a guess is given (its
    parameters when it has the family's layout, e.g. a GA result; else a least-squares fit to
    its torques, :func:`fit_genes`, e.g. of a :func:`reference_guess`), then ``n_starts`` seeded
    Latin-hypercube points: over the gene box (``start_radius`` 1), or, with a smaller radius
    and a guess, over the box of ``start_radius`` times the gene box's half-widths about the
    guess's genes (clipped to the gene box)."""
    from scipy.stats import qmc

    rows = []
    g = getattr(guess, "control_params", None)
    motion = motion_of(guess)
    if g is not None and np.size(g) == enc.law.n_params and (motion is not None or not enc.free_T):
        T = motion.t[-1] if enc.free_T and motion is not None else None
        rows.append(enc.encode(np.asarray(g, dtype=float)[None, :], None if T is None else [T])[0])
    elif motion is not None:
        rows.append(fit_genes(enc, motion))
    n_guess = len(rows)
    if opts.n_starts:
        u = qmc.LatinHypercube(d=enc.n_var, seed=np.random.default_rng(opts.seed)).random(opts.n_starts)
        if opts.start_radius < 1.0 and n_guess:
            half = 0.5 * opts.start_radius * (enc.upper - enc.lower)
            rows.extend(np.clip(rows[0] + (2.0 * u - 1.0) * half, enc.lower, enc.upper))
        else:
            rows.extend(enc.lower + u * (enc.upper - enc.lower))
    if not rows:
        raise ValueError("shooting needs n_starts >= 1 or a guess")
    return np.array(rows), n_guess


def rank(s: dict) -> tuple:
    """Converged first, then the least violation, then the objective; a start whose rollout is
    not finite (violation or objective NaN) ranks last."""
    ok = s["status"] in SUCCESS and s["objective"] is not None
    viol = s["grid_violation"] if np.isfinite(s["grid_violation"]) else np.inf
    obj = s["objective"] if s["objective"] is not None and np.isfinite(s["objective"]) else np.inf
    return (not ok, viol if not ok else 0.0, obj)


def spread(starts: list[dict]) -> dict:
    """Summary of the starts' objectives (converged ones): count, best, median, worst, and how
    many came within 1 % and 5 % of the best."""
    vals = np.array([s["objective"] for s in starts if s["status"] in SUCCESS and s["objective"] is not None])
    if vals.size == 0:
        return {"converged": 0, "n_starts": len(starts)}
    best = float(vals.min())
    tol = lambda frac: int(np.sum(vals <= best + frac * max(abs(best), 1e-12)))  # noqa: E731
    return {
        "converged": int(vals.size),
        "n_starts": len(starts),
        "best": best,
        "median": float(np.median(vals)),
        "worst": float(vals.max()),
        "within_1pct": tol(0.01),
        "within_5pct": tol(0.05),
    }
