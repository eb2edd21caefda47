"""effort [N^2 m^2 s]: int of the motor torques squared, summed over the motors, dt."""
from __future__ import annotations

import casadi as ca

from .base import ObjectiveTerm


class Effort(ObjectiveTerm):
    def metric(self, motion, objective):
        return motion.integral(motion.motor_sum("torque", lambda tau: tau**2))

    def form(self, objective) -> str:
        return "integral"

    def integrand(self, objective, q):
        return ca.sumsqr(q.u)


TERM = Effort("effort", "N^2 m^2 s", "int (tau1^2 + tau2^2 + ...) dt, the motor torques squared",
              quadrature="integral")
