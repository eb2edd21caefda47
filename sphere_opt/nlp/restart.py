"""Exact restarts: a collocation result's NLP point, primal and dual, kept for a re-solve.

A re-solve of the same NLP (the same structure; a changed bound, target or weight) passed an
earlier result as its guess starts IPOPT from that result's own variables and multipliers, in
the scaling they were solved in (``warm_start_init_point``), rather than from its motion
resampled and rescaled, with the multipliers estimated again. The points are kept here, not in
the Result (which is saved as JSON): the last ``MAX_KEPT`` results, held weakly, each with the
structure of the NLP it solves.
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

MAX_KEPT = 16


@dataclass(frozen=True)
class NlpPoint:
    """A solved NLP's point: its structure key ``st``, the scaled variables ``v`` (nv,), the
    bound and constraint multipliers ``lam_x`` (nv,), ``lam_g`` (ng,), and the scales
    ``sz`` (nz,), ``sw`` (nw,), ``sT`` [s] they are scaled by."""

    st: object
    v: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    sz: np.ndarray
    sw: np.ndarray
    sT: float


_KEPT: dict[int, tuple[weakref.ref, NlpPoint]] = {}


def keep(result, point: NlpPoint) -> None:
    """Remember ``point`` as ``result``'s, until the result is gone or ``MAX_KEPT`` newer ones are kept."""
    key = id(result)
    _KEPT.pop(key, None)
    while len(_KEPT) >= MAX_KEPT:
        _KEPT.pop(next(iter(_KEPT)))
    _KEPT[key] = (weakref.ref(result, lambda _, k=key: _KEPT.pop(k, None)), point)


def point_of(guess, st) -> NlpPoint | None:
    """The kept point of ``guess`` (a Result) when it solved an NLP of structure ``st``, else None."""
    entry = _KEPT.get(id(guess))
    if entry is None or entry[0]() is not guess or entry[1].st != st:
        return None
    return entry[1]
