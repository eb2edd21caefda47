"""energy [J]: the motors' work without recovery, int (|P1| + |P2|) dt.

Braking work is not recovered (a motor that brakes spends energy too), so the integrand is the
absolute power of each motor. The NLPs carry it exactly through slack variables (``abs_integral``
form, :mod:`.base`): sigma_i >= |P_i| at every quadrature point, the objective the quadrature of
sigma_1 + sigma_2; no smoothing of |P| changes its meaning.
"""
from __future__ import annotations

import numpy as np

from .base import ObjectiveTerm


class Energy(ObjectiveTerm):
    def metric(self, motion, objective):
        return motion.integral(motion.motor_sum("power", np.abs))

    def form(self, objective) -> str:
        return "abs_integral"

    def abs_rows(self, objective, q):
        return q.power

    def slack_start(self, objective, power):
        return np.abs(power)


TERM = Energy("energy", "J", "int (|P1| + |P2|) dt, the motors' work with braking not recovered")
