"""effort [N^2 m^2 s]: int of the motor torques squared, summed over the motors, dt."""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..types import Sym
from .base import ObjectiveTerm, PointQuantities

if TYPE_CHECKING:
    from ..motion import Motion
    from ..problem import Objective


class Effort(ObjectiveTerm):
    def metric(self, motion: Motion, objective: Objective) -> np.ndarray:
        return motion.integral(motion.motor_sum("torque", lambda tau: tau**2))

    def form(self, objective: Objective) -> str:
        return "integral"

    def integrand(self, objective: Objective, q: PointQuantities) -> Sym:
        return ca.sumsqr(q.u)


TERM = Effort("effort", "N^2 m^2 s", "int (tau1^2 + tau2^2 + ...) dt, the motor torques squared", quadrature="integral")
