"""A small, general Kane's-method helper over CasADi SX expressions.

Describe a holonomic or nonholonomic system by generalised coordinates ``q``, independent
generalised speeds ``u`` and the kinematic map ``qdot = K(q, u)``. Add bodies (mass, isotropic
or full inertia, velocity of the mass centre and angular velocity, each linear in ``u``), point
forces and torque pairs. :meth:`KaneSystem.equations` returns the mass matrix ``M(q)`` and the
forcing ``f(q, u, tau)`` such that Kane's equations Fr + Fr* = 0 read ``M(q) udot = f``.

Partial velocities are Jacobians with respect to ``u``; accelerations are obtained by
differentiating the velocity expressions along ``qdot`` (chain rule), so nothing is typed in by
hand.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import cast

import casadi as ca

from ..core.types import Sym


@dataclass
class _Body:
    mass: float
    inertia: ca.SX | None  # 3x3 in world axes, or None for a point mass
    v: ca.SX  # 3x1 velocity of the mass centre, world axes
    omega: ca.SX | None  # 3x1 angular velocity, world axes


@dataclass
class KaneSystem:
    """Kane's method for a system with coordinates ``q`` and speeds ``u``.

    Args:
        q: coordinates, SX column (nq x 1).
        u: independent generalised speeds, SX column (nu x 1).
        qdot: kinematic differential equations, SX column (nq x 1), functions of (q, u).
    """

    q: ca.SX
    u: ca.SX
    qdot: ca.SX
    _bodies: list[_Body] = field(default_factory=list)
    _forces: list[tuple[ca.SX | ca.DM, ca.SX]] = field(default_factory=list)
    _torques: list[tuple[ca.SX, ca.SX]] = field(default_factory=list)

    def add_body(self, mass: float, v: ca.SX, omega: ca.SX | None = None, inertia: ca.SX | None = None) -> None:
        """A rigid body (or a point mass when ``omega``/``inertia`` are None)."""
        self._bodies.append(_Body(mass, inertia, v, omega))

    def add_force(self, force: ca.SX | ca.DM, v_point: ca.SX) -> None:
        """A force (3x1, world) acting at a point whose velocity is ``v_point``."""
        self._forces.append((force, v_point))

    def add_torque(self, torque: ca.SX, omega: ca.SX) -> None:
        """A torque (3x1, world) acting on a body whose angular velocity is ``omega``.

        A motor between bodies A and B contributes ``add_torque(T, omega_B)`` and
        ``add_torque(-T, omega_A)``; equivalently ``add_torque(T, omega_B - omega_A)``.
        """
        self._torques.append((torque, omega))

    def _dt(self, expr: ca.SX, udot: ca.SX) -> ca.SX:
        """Time derivative of an expression in (q, u) along the motion."""
        return ca.jtimes(expr, self.q, self.qdot) + ca.jtimes(expr, self.u, udot)

    def equations(self) -> tuple[ca.SX, ca.SX, ca.SX]:
        """Return (M, f, udot) with Kane's equations written as ``M @ udot = f``."""
        nu = self.u.shape[0]
        udot = ca.SX.sym("udot", nu)
        Fr = ca.SX.zeros(nu, 1)
        for force, vp in self._forces:
            Fr += ca.jacobian(vp, self.u).T @ force
        for torque, om in self._torques:
            Fr += ca.jacobian(om, self.u).T @ torque
        Frs = ca.SX.zeros(nu, 1)
        for b in self._bodies:
            a = self._dt(b.v, udot)
            Frs += ca.jacobian(b.v, self.u).T @ (-b.mass * a)
            if b.omega is not None and b.inertia is not None:
                alpha = self._dt(b.omega, udot)
                tstar = -(b.inertia @ alpha) - ca.cross(b.omega, b.inertia @ b.omega)
                Frs += ca.jacobian(b.omega, self.u).T @ tstar
        residual = Fr + Frs  # = 0
        M = -ca.jacobian(residual, udot)
        f = ca.substitute(residual, udot, ca.SX.zeros(nu, 1))
        return M, f, udot

    def kinetic_energy(self) -> ca.SX:
        """Total kinetic energy [J]."""
        T: Sym = 0
        for b in self._bodies:
            T += 0.5 * b.mass * ca.dot(b.v, b.v)
            if b.omega is not None and b.inertia is not None:
                T += 0.5 * ca.dot(b.omega, b.inertia @ b.omega)
        return cast(ca.SX, T)  # an SX once a body is added


def solve_ldlt(M: ca.SX, b: ca.SX) -> ca.SX:
    """``M^-1 b`` for a symmetric positive definite ``M`` (n x n; a mass matrix), written out as
    a symbolic LDL^T factorisation without pivoting, then forward and back substitution.

    A mass matrix is positive definite wherever the model is regular, so no pivoting is needed;
    unrolled for a small n this costs about a third of the instructions of a general symbolic
    ``ca.solve`` (QR), with one division per row (by D_j, as a reciprocal).
    """
    n = M.shape[0]
    L: list[list[Sym]] = [[None] * n for _ in range(n)]
    inv_d: list[Sym] = [None] * n
    d: list[Sym] = [None] * n
    for j in range(n):
        d[j] = M[j, j] - sum((L[j][k] * L[j][k] * d[k] for k in range(j)), ca.SX(0))
        inv_d[j] = 1 / d[j]
        for i in range(j + 1, n):
            L[i][j] = (M[i, j] - sum((L[i][k] * L[j][k] * d[k] for k in range(j)), ca.SX(0))) * inv_d[j]
    y: list[Sym] = [None] * n
    for i in range(n):
        y[i] = b[i] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0))
    x: list[Sym] = [None] * n
    for i in reversed(range(n)):
        x[i] = y[i] * inv_d[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0))
    return cast(ca.SX, ca.vertcat(*x))  # SX rows (the stubs pick an overload for Any)
