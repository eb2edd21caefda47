"""A toy model with three motors, in the tests only: proof that a model is one file.

A shell of radius Rs rolls without slip along x and carries three reaction wheels on its axis,
each driven by its own motor against the shell. With the shell's angle phi (x = -Rs phi, as the
planar models) and the wheels' rates w_k relative to the shell, Lagrange's equations are

    J phi_ddot + sum_k Jw_k (phi_ddot + w_k_dot) = 0,    Jw_k (phi_ddot + w_k_dot) = tau_k,

so phi_ddot = -(tau_1 + tau_2 + tau_3) / J and w_k_dot = tau_k / Jw_k - phi_ddot, where
J = (Ms + Mp) Rs^2 + Is rolls the whole mass. Motor k's power is tau_k w_k, and the kinetic
energy changes by exactly their sum (the wheels sit on the axis: no potential energy).

State x (5): [phi, phi_dot, w1, w2, w3] [rad, rad/s x 4]. Control u (3): [tau1, tau2, tau3] [N m].
Nothing outside this file names it: the tests build it, or register it for a while with
:func:`registered`.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Mapping

import casadi as ca
import numpy as np

from sphere_opt.core.params import RobotParams
from sphere_opt.models import MODELS, Model, ModelEntry, Motor, PlotGroup, StateField
from sphere_opt.models.base import check_state_keys, contact_forces, contact_report, model_functions
from sphere_opt.models.rolling import quintic_coefficients

NAME = "toy_three_wheels"
WHEEL_INERTIA = (0.2, 0.3, 0.5)  # Jw_k [kg m^2]: unequal, so that the motors are not interchangeable
STATE_NAMES = ("phi", "phi_dot", "w1", "w2", "w3")
STATE_FIELDS = (
    StateField("x", 1, "m", "position of the shell centre along the line"),
    StateField("v", 1, "m/s", "speed along the line"),
    StateField("w", 3, "rad/s", "the wheels' rates relative to the shell"),
)


def _rolling_inertia(p: RobotParams) -> float:
    return (p.Ms + p.Mp) * p.Rs**2 + p.Is


class ToyModel(Model):
    state_fields = STATE_FIELDS

    def state_from(self, spec: Mapping[str, object]) -> np.ndarray:
        check_state_keys(self, spec)
        x = np.asarray(spec.get("x", 0.0), dtype=float)
        v = np.asarray(spec.get("v", 0.0), dtype=float)
        w = np.asarray(spec.get("w", (0.0, 0.0, 0.0)), dtype=float).reshape(3, *[1] * x.ndim)
        w = np.broadcast_to(w, (3, *x.shape))
        Rs = self.params.Rs
        return np.array([-x / Rs, -v / Rs, *w])

    def reference_motion(self, x0, T, terminal, path):
        """A quintic x(t) to the terminal position and speed (accelerations zero at both ends),
        the torque the shell needs shared equally by the motors, and the wheel rates that
        torque gives: exactly the dynamics."""
        p, Rs = self.params, self.params.Rs
        J = _rolling_inertia(p)
        X0, V0 = -Rs * x0[0], -Rs * x0[1]
        XT, VT = terminal.get("x", X0 + V0 * T), terminal.get("v", V0)
        c3, c4, c5 = quintic_coefficients(X0, V0, XT, VT, T)

        def kin(t):
            t = np.asarray(t, dtype=float)
            V = V0 + 3 * c3 * t**2 + 4 * c4 * t**3 + 5 * c5 * t**4
            return X0 + V0 * t + c3 * t**3 + c4 * t**4 + c5 * t**5, V, 6 * c3 * t + 12 * c4 * t**2 + 20 * c5 * t**3

        def x_of(t):
            X, V, _ = kin(t)
            dphi_dot = -(V - V0) / Rs
            w = [x0[2 + k] + (-J / (3 * Jw) - 1.0) * dphi_dot for k, Jw in enumerate(WHEEL_INERTIA)]
            return np.array([-X / Rs, -V / Rs, *w])

        def u_of(t):
            phi_ddot = -kin(t)[2] / Rs
            return np.tile(-J * phi_ddot / 3, (3, 1))

        return x_of, u_of


def toy_three_wheels(params: RobotParams | None = None) -> Model:
    """The toy model of the module docstring, with Table 1's shell unless ``params``."""
    p = params or RobotParams()
    x, xdot, u = ca.SX.sym("x", 5), ca.SX.sym("xdot", 5), ca.SX.sym("u", 3)
    J = _rolling_inertia(p)
    phi_ddot = -ca.sum1(u) / J
    ode = ca.vertcat(x[1], phi_ddot, *(u[k] / WHEEL_INERTIA[k] - phi_ddot for k in range(3)))
    power = ca.vertcat(*(u[k] * x[2 + k] for k in range(3)))
    energy = 0.5 * J * x[1] ** 2 + sum(0.5 * Jw * (x[1] + x[2 + k]) ** 2 for k, Jw in enumerate(WHEEL_INERTIA))
    momentum = ca.vertcat(-(p.Ms + p.Mp) * p.Rs * x[1], 0, 0)
    contact = contact_forces(p, x, ode, momentum)
    z = ca.SX.zeros(1)
    rep = dict(
        x=-p.Rs * x[0],
        y=z,
        phi=x[0],
        v=-p.Rs * x[1],
        tau1=u[0],
        tau2=u[1],
        tau3=u[2],
        power1=power[0],
        power2=power[1],
        power3=power[2],
        w1=x[2],
        w2=x[3],
        w3=x[4],
        energy=energy,
        **contact_report(*contact),
    )
    return ToyModel(
        name=NAME,
        params=p,
        state_names=STATE_NAMES,
        state_units=("rad", "rad/s", "rad/s", "rad/s", "rad/s"),
        control_names=("tau1", "tau2", "tau3"),
        control_units=("N m",) * 3,
        **model_functions(x, u, xdot, ode, xdot - ode, energy, power, rep, contact),
        motors=tuple(Motor(f"tau{k}", f"power{k}", f"w{k}") for k in (1, 2, 3)),
        ground=("x",),
        steady={"tau1": 0.0, "tau2": 0.0, "tau3": 0.0},
        position_scale={"phi": p.Rs},
        guard_angle=None,
        unwrap=(),
        dynamics_form="explicit",
        torque_profile="cubic_spline",
        plot_groups=(PlotGroup(("w1", "w2", "w3"), "the wheels' rates relative to the shell"),),
    )


ENTRY = ModelEntry(ToyModel, toy_three_wheels)


@contextlib.contextmanager
def registered() -> Iterator[None]:
    """The toy in the model registry (``MODELS``) for the block's duration, as its registry line
    would put it."""
    MODELS[NAME] = ENTRY
    try:
        yield
    finally:
        MODELS.pop(NAME, None)
