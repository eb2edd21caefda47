"""energy [J]: the motors' work without recovery, int (|P1| + |P2|) dt.

Braking work is not recovered (a motor that brakes spends energy too), so the integrand is the
absolute power of each motor. The NLPs carry it exactly through slack variables (``abs_integral``
form, :mod:`.base`): sigma_i >= |P_i| at every quadrature point, the objective the quadrature of
sigma_1 + sigma_2; no smoothing of |P| changes its meaning.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..types import Sym
from .base import ObjectiveTerm, PointQuantities

if TYPE_CHECKING:
    from ..motion import Motion
    from ..problem import Objective


class Energy(ObjectiveTerm):
    def metric(self, motion: Motion, objective: Objective) -> np.ndarray:
        return motion.integral(motion.motor_sum("power", np.abs))

    def form(self, objective: Objective) -> str:
        return "abs_integral"

    def abs_rows(self, objective: Objective, q: PointQuantities) -> Sym:
        return q.power

    def slack_start(self, objective: Objective, power: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.abs(power)


TERM = Energy("energy", "J", "int (|P1| + |P2|) dt, the motors' work with braking not recovered")
