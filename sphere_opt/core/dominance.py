"""Pareto dominance: which points of a set no other point dominates (all objectives minimised)."""

from __future__ import annotations

import numpy as np


def non_dominated(points: np.ndarray) -> np.ndarray:
    """Boolean mask (n,) of the rows of ``points`` (n, k) that no other row dominates (no worse
    in every objective and better in one), all objectives minimised."""
    P = np.asarray(points, dtype=float)
    keep = np.ones(len(P), dtype=bool)
    for i, p in enumerate(P):
        keep[i] = not np.any(np.all(P <= p, axis=1) & np.any(P < p, axis=1))
    return keep
