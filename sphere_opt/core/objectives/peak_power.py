"""peak_power [W]: max over t of the motor power, per motor (``each``) or summed (``sum``, paper eq 40)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from ..types import Sym
from .base import ObjectiveTerm, PointQuantities, sum_combinations

if TYPE_CHECKING:
    from ..motion import Motion
    from ..problem import Objective


class PeakPower(ObjectiveTerm):
    def metric(self, motion: Motion, objective: Objective) -> np.ndarray:
        return motion.peak_power(objective.peak_power_mode)

    def form(self, objective: Objective) -> str:
        return "peak"

    def epigraph_start(self, objective: Objective, power: NDArray[np.float64]) -> float:
        P = np.abs(power)
        return float(np.max(P.sum(axis=0) if objective.peak_power_mode == "sum" else P))

    def peak_rows(self, objective: Objective, q: PointQuantities, e: Sym) -> tuple[Sym, Any, Any]:
        p = q.power
        rows = sum_combinations(p) if objective.peak_power_mode == "sum" else ca.vertcat(p, -p)
        return rows - e, -np.inf, 0.0


TERM = PeakPower(
    "peak_power",
    "W",
    "max over t of |P_i| over the motors (peak_power_mode each), or of |P1| + |P2| (sum, paper eq 40)",
    rank=50,
    options=(("peak_power_mode", ("each", "sum"), "each"),),
)
