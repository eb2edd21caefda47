"""path_error [m]: the path error's max over t (``max``) or its RMS over time (``rms``)."""
from __future__ import annotations

import casadi as ca
import numpy as np

from .base import ObjectiveTerm


class PathError(ObjectiveTerm):
    def metric(self, motion, objective):
        return motion.path_error.max(axis=-1) if objective.path_measure == "max" else motion.rms_path_error

    def form(self, objective) -> str:
        return "peak" if objective.path_measure == "max" else "rms"

    def peak_rows(self, objective, q, e):
        if q.signed:  # -e <= e_signed <= e, as two smooth rows
            return ca.vertcat(q.errs - e, q.errs + e), np.array([-np.inf, 0.0]), np.array([0.0, np.inf])
        return q.err2 - e**2, -np.inf, 0.0

    def epigraph_level(self, objective, signed, excess):
        return excess if signed else float(np.sqrt(max(excess, 0.0)))  # rows err2 - e^2 <= 0

    def integrand(self, objective, q):
        return q.err2


TERM = PathError("path_error", "m", "the path error's max over t (path_measure max) or its RMS over time (rms)",
                 needs_path=True, quadrature="mean", rank=70, options=(("path_measure", ("max", "rms"), "rms"),))
