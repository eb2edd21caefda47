"""The GA's initial population: pymoo's uniform random or Latin-hypercube sampling over the gene
box, or ``reference`` sampling about the spline fitted to the model's reference motion.

``reference`` uses the information collocation and the shooting solver start from
(the torques of the model's reference motion, fitted into the GA's family by
:func:`sphere_opt.core.encoding.reference_torque_genes`; on the full 3-D model the
robot at rest, so torques ~ 0): the reference genes z_ref are the first individual, the others
are drawn uniformly from the box of ``sampling_radius`` times the gene box's half-widths about
z_ref (the shooting solver's ``start_radius`` convention), clipped to the gene box. With
``algorithm: cmaes`` z_ref is CMA-ES's mean x0 (its spread is ``sigma``). A guess's genes, when
given, still come first. Every draw comes from ``numpy.random.default_rng(seed)``: the same seed
gives the same population.
"""

from __future__ import annotations

import numpy as np
from pymoo.operators.sampling.lhs import LHS
from pymoo.operators.sampling.rnd import FloatRandomSampling

from ..core.encoding import Encoding, reference_torque_genes


def about(centre: np.ndarray, enc: Encoding, radius: float, n: int, rng: np.random.Generator) -> np.ndarray:
    """(n, n_var) points uniform in the box of ``radius`` times the gene box's half-widths about
    ``centre``, clipped to the gene box."""
    half = 0.5 * radius * (enc.upper - enc.lower)
    return np.clip(centre + rng.uniform(-1.0, 1.0, size=(n, enc.n_var)) * half, enc.lower, enc.upper)


def seed_rows(opts, enc: Encoding, seeds: np.ndarray | None) -> np.ndarray | None:
    """The individuals placed first, (n, n_var) or None: a guess's genes (clipped to the box),
    then, for ``sampling: reference``, the reference genes (CMA-ES's x0 is the first row)."""
    rows = [] if seeds is None else list(np.clip(np.atleast_2d(seeds), enc.lower, enc.upper))
    if opts.sampling == "reference":
        rows.append(reference_torque_genes(enc))
    return np.array(rows) if rows else None


def initial_population(opts, enc: Encoding, problem, seed: int, seeds: np.ndarray | None):
    """What pymoo's GA starts from: a pymoo Sampling, or a (pop_size, n_var) array of genes.

    :func:`seed_rows` first; the rest, for ``sampling: reference``, ``sampling_radius`` draws
    about the reference genes, else pymoo's random or LHS sampling of the pymoo ``problem`` (its
    gene box), all from ``default_rng(seed)``."""
    base = LHS() if opts.sampling == "lhs" else FloatRandomSampling()
    first = seed_rows(opts, enc, seeds)
    if first is None:
        return base
    first = first[: opts.pop_size]
    n_rest = opts.pop_size - len(first)
    if n_rest <= 0:
        return first
    rng = np.random.default_rng(seed)
    if opts.sampling == "reference":
        rest = about(first[-1], enc, opts.sampling_radius, n_rest, rng)
    else:
        rest = base.do(problem, n_rest, random_state=rng).get("X")
    return np.vstack([first, rest])
