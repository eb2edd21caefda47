"""path_error [m]: the path error's max over t (``max``) or its RMS over time (``rms``)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from ..types import Sym
from .base import ObjectiveTerm, PointQuantities

if TYPE_CHECKING:
    from ..motion import Motion
    from ..problem import Objective


class PathError(ObjectiveTerm):
    def metric(self, motion: Motion, objective: Objective) -> np.ndarray:
        if objective.path_measure == "max":  # needs_path: the errors are there (not None)
            return motion.path_error.max(axis=-1)  # type: ignore[union-attr, no-any-return]
        return motion.rms_path_error  # type: ignore[return-value]

    def form(self, objective: Objective) -> str:
        return "peak" if objective.path_measure == "max" else "rms"

    def peak_rows(self, objective: Objective, q: PointQuantities, e: Sym) -> tuple[Sym, Any, Any]:
        if q.signed:  # -e <= e_signed <= e, as two smooth rows
            return ca.vertcat(q.errs - e, q.errs + e), np.array([-np.inf, 0.0]), np.array([0.0, np.inf])
        return q.err2 - e**2, -np.inf, 0.0

    def epigraph_level(self, objective: Objective, signed: bool, excess: float) -> float:
        return excess if signed else float(np.sqrt(max(excess, 0.0)))  # rows err2 - e^2 <= 0

    def integrand(self, objective: Objective, q: PointQuantities) -> Sym:
        return q.err2


TERM = PathError(
    "path_error",
    "m",
    "the path error's max over t (path_measure max) or its RMS over time (rms)",
    needs_path=True,
    quadrature="mean",
    rank=70,
    options=(("path_measure", ("max", "rms"), "rms"),),
)
