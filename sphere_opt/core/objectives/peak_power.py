"""peak_power [W]: max over t of the motor power, per motor (``each``) or summed (``sum``, paper eq 40)."""
from __future__ import annotations

import casadi as ca
import numpy as np

from .base import ObjectiveTerm, sum_combinations


def peak_of(mode: str, p1: np.ndarray, p2: np.ndarray) -> np.ndarray:
    """max over the last axis of |P1| + |P2| (``sum``) or of max(|P1|, |P2|) (``each``) [W]."""
    p1, p2 = np.abs(p1), np.abs(p2)
    return (p1 + p2).max(axis=-1) if mode == "sum" else np.maximum(p1.max(axis=-1), p2.max(axis=-1))


class PeakPower(ObjectiveTerm):
    def metric(self, motion, objective):
        return peak_of(objective.peak_power_mode, motion.rep["power1"], motion.rep["power2"])

    def form(self, objective) -> str:
        return "peak"

    def epigraph_start(self, objective, power) -> float:
        P = np.abs(power)
        return float(np.max(P.sum(axis=0) if objective.peak_power_mode == "sum" else P))

    def peak_rows(self, objective, q, e):
        p = q.power
        rows = sum_combinations(p) if objective.peak_power_mode == "sum" else ca.vertcat(p, -p)
        return rows - e, -np.inf, 0.0


TERM = PeakPower("peak_power", "W", "max over t of |P_i| over the motors (peak_power_mode each), or of "
                 "|P1| + |P2| (sum, paper eq 40)", rank=50, options=(("peak_power_mode", ("each", "sum"), "each"),))
