"""Planar straight-line models: the exact one (paper eqs 34-35) and the small-angle one (37-38).

Planar conventions (paper section 7): the shell rolls along x; phi is the shell's rotation and
alpha the pendulum's absolute angle from the downward vertical, both positive counter-clockwise
seen with x to the right and z up (that is, about -y). Then x = -Rs phi, the mass sits at
(x + l sin(alpha), Rs - l cos(alpha)), and the motor torque M acts +M on the pendulum and -M on
the shell, so the motor's relative angle is alpha - phi and its power is M (alpha_dot - phi_dot).

Mapping to the full model moving in the x-z plane (tau2 = 0, xi = 0, Euler phi = psi = 0):
theta_full = -phi, lam_full = -(alpha - phi), tau1_full = -M, and power is the same.

The exact model is derived with the same Kane helper as the full one; eq (35) of the paper
prints phi_dot where phi_ddot belongs, and the derivation confirms phi_ddot. The small-angle
model is eqs (37)-(38) as printed: sin(alpha) ~ alpha, cos(alpha) ~ 1, keeping alpha_dot^2 alpha.
Its ``energy`` is the quadratic energy of the linearised system, which that kept term does not
conserve exactly: use it for diagnostics only.

State x (4): [phi, alpha, phi_dot, alpha_dot] [rad, rad/s]. Control u (1): [M] [N m].
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..core.params import RobotParams
from ..core.types import Num
from .base import (
    Model,
    Motor,
    PlotGroup,
    StateField,
    TimeFunction,
    check_state_keys,
    contact_forces,
    contact_report,
    model_functions,
)
from .kane import KaneSystem
from .rolling import quintic_coefficients, rolling_inertia

if TYPE_CHECKING:
    from ..core.problem import PathSpec

STATE_NAMES = ("phi", "alpha", "phi_dot", "alpha_dot")
STATE_UNITS = ("rad", "rad", "rad/s", "rad/s")
STATE_FIELDS = (
    StateField("x", 1, "m", "position of the shell centre along the line"),
    StateField("v", 1, "m/s", "speed along the line"),
    StateField("alpha", 1, "rad", "pendulum angle from the vertical"),
    StateField("alpha_dot", 1, "rad/s", "pendulum rate"),
)
REPORT_NAMES = (
    "x",
    "y",
    "phi",
    "theta",
    "psi",
    "lam",
    "xi",
    "lam_dot",
    "xi_dot",
    "tau1",
    "tau2",
    "power1",
    "power2",
    "alpha",
    "alpha_dot",
    "v",
    "a_shell",
    "energy",
    "contact_N",
    "contact_Fx",
    "contact_Fy",
)


def line_position(p: RobotParams, phi: Num) -> Num:
    """The centre's position x = -Rs phi [m] along the line from the shell angle phi [rad]
    (also speed from rate, and acceleration from angular acceleration); NumPy or CasADi."""
    return -p.Rs * phi


def shell_angle(p: RobotParams, x: Num) -> Num:
    """The inverse of :func:`line_position`: phi = -x / Rs [rad] from x [m] (or rate from speed)."""
    return -x / p.Rs


def quasi_static_lean(p: RobotParams, phi_ddot: Num) -> Num:
    """The pendulum lean alpha [rad] that drives the shell at phi_ddot [rad/s^2] with the
    pendulum quasi-static (eqs 37-38 with alpha_ddot and the alpha_dot^2 term dropped):
    alpha = (c - J) phi_ddot / (Mp g l), c = Mp Rs l. Linear: a phi_dddot gives alpha_dot."""
    return (p.Mp * p.Rs * p.l - rolling_inertia(p)) * phi_ddot / (p.Mp * p.g * p.l)


def quasi_static_torque(p: RobotParams, phi_ddot: Num) -> Num:
    """The motor torque M = -J phi_ddot [N m] of the same quasi-static motion (eq 37)."""
    return -rolling_inertia(p) * phi_ddot


@dataclass(frozen=True)
class PlanarModel(Model):
    """A planar straight-line model: states [phi, alpha, phi_dot, alpha_dot], control [M]."""

    state_fields = STATE_FIELDS

    def state_from(self, spec: Mapping[str, object]) -> np.ndarray:
        """The state from x [m], v [m/s], alpha [rad], alpha_dot [rad/s]. Values may be arrays
        of one shape (n,): the states are then (4, n)."""
        check_state_keys(self, spec)
        g = {k: np.asarray(spec.get(k, 0.0), dtype=float) for k in self.state_keys}
        p = self.params
        return np.array([shell_angle(p, g["x"]), g["alpha"], shell_angle(p, g["v"]), g["alpha_dot"]])

    def reference_motion(
        self, x0: np.ndarray, T: float, terminal: Mapping[str, float], path: PathSpec | None
    ) -> tuple[TimeFunction, TimeFunction]:
        """Quintic X(t) from (x0, v0, 0) to the terminal (x, v, 0) (accelerations zero at both
        ends; missing targets: the uniform motion), the pendulum quasi-static; ``path`` unused."""
        p = self.params
        X0, V0 = line_position(p, x0[0]), line_position(p, x0[2])
        XT, VT = terminal.get("x", X0 + V0 * T), terminal.get("v", V0)
        c3, c4, c5 = quintic_coefficients(X0, V0, XT, VT, T)  # accelerations zero at both ends

        def kin(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
            t = np.asarray(t, dtype=float)
            X = X0 + V0 * t + c3 * t**3 + c4 * t**4 + c5 * t**5
            V = V0 + 3 * c3 * t**2 + 4 * c4 * t**3 + 5 * c5 * t**4
            Acc = 6 * c3 * t + 12 * c4 * t**2 + 20 * c5 * t**3
            Jrk = 6 * c3 + 24 * c4 * t + 60 * c5 * t**2
            return X, V, Acc, Jrk

        def x_of(t: np.ndarray) -> np.ndarray:
            X, V, Acc, Jrk = kin(t)
            phdd, phddd = shell_angle(p, Acc), shell_angle(p, Jrk)
            return self.state_from(
                {"x": X, "v": V, "alpha": quasi_static_lean(p, phdd), "alpha_dot": quasi_static_lean(p, phddd)}
            )  # alpha_ddot ~ 0

        def u_of(t: np.ndarray) -> np.ndarray:
            return np.atleast_2d(quasi_static_torque(p, shell_angle(p, kin(t)[2])))

        return x_of, u_of

    def to_full_3d(self, columns: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The motion in the full model's x-z plane: x = x, theta = -phi, lam = -lam
        (= -(alpha - phi)), lam_dot = -lam_dot, wy = v / Rs, tau1 = -M, each when its column is
        given; y, phi, psi, xi, wx, wz, xi_dot and tau2 are zero."""
        zero = np.zeros(np.size(next(iter(columns.values()))))
        sign = {
            "x": ("x", 1),
            "theta": ("phi", -1),
            "lam": ("lam", -1),
            "lam_dot": ("lam_dot", -1),
            "tau1": ("tau1", -1),
        }
        out = {k: zero for k in ("y", "phi", "psi", "xi", "wx", "wz", "xi_dot", "tau2")}
        out.update({k: s * np.asarray(columns[c], dtype=float) for k, (c, s) in sign.items() if c in columns})
        if "v" in columns:
            out["wy"] = -shell_angle(self.params, np.asarray(columns["v"], dtype=float))
        return out


def paper_residuals(p: RobotParams, x: ca.SX, M: ca.SX, xdot: ca.SX, small_angle: bool) -> ca.SX:
    """Left-hand sides of eqs (34)-(35) (or (37)-(38) when ``small_angle``), = 0 on the motion."""
    _, al, _, ald = x[0], x[1], x[2], x[3]
    phdd, aldd = xdot[2], xdot[3]
    s, c = (al, 1) if small_angle else (ca.sin(al), ca.cos(al))
    J = rolling_inertia(p)
    e34 = J * phdd - p.Mp * p.Rs * p.l * aldd * c + p.Mp * p.Rs * p.l * ald**2 * s + M
    e35 = -p.Mp * p.g * p.l * s + p.Mp * p.Rs * p.l * phdd * c - p.Mp * p.l**2 * aldd + M
    return ca.vertcat(e34, e35)


def planar_momentum(p: RobotParams, x: ca.SX) -> ca.SX:
    """Total linear momentum (3,) [kg m/s] of shell and pendulum, world axes, with the exact
    kinematics (also for the small-angle model, whose own accelerations then give its contact
    force)."""
    phd, al, ald = x[2], x[1], x[3]
    v_O = -p.Rs * phd
    v_P = ca.vertcat(v_O + p.l * ca.cos(al) * ald, 0, p.l * ca.sin(al) * ald)
    return ca.vertcat(p.Ms * v_O, 0, 0) + p.Mp * v_P


def _kane_planar(p: RobotParams, q: ca.SX, u: ca.SX, M: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
    """Kane's equations of the exact planar robot; returns (Mmat, f, udot, kinetic energy)."""
    al = q[1]
    ey = ca.DM([0, 1, 0])
    omega_s = -ey * u[0]  # counter-clockwise about -y
    omega_p = -ey * u[1]
    v_O = ca.vertcat(-p.Rs * u[0], 0, 0)
    v_P = v_O + ca.cross(omega_p, ca.vertcat(p.l * ca.sin(al), 0, -p.l * ca.cos(al)))
    sys = KaneSystem(q, u, u)
    sys.add_body(p.Ms, v_O, omega_s, p.Is * ca.SX.eye(3))
    sys.add_body(p.Mp, v_P)
    sys.add_force(ca.vertcat(0, 0, -p.Mp * p.g), v_P)
    sys.add_torque(-ey * M, omega_p - omega_s)
    Mm, f, udot = sys.equations()
    return Mm, f, udot, sys.kinetic_energy()


def _planar(p: RobotParams, small_angle: bool) -> Model:
    x = ca.SX.sym("x", 4)
    xdot = ca.SX.sym("xdot", 4)
    M = ca.SX.sym("u", 1)
    phi, al, phd, ald = x[0], x[1], x[2], x[3]
    c = p.Mp * p.Rs * p.l
    J = rolling_inertia(p)
    if small_angle:
        res = paper_residuals(p, x, M, xdot, small_angle=True)
        A = ca.jacobian(res, xdot[2:])
        b = -ca.substitute(res, xdot[2:], ca.SX.zeros(2))
        acc = ca.solve(A, b)
        kin = 0.5 * (J * phd**2 - 2 * c * phd * ald + p.Mp * p.l**2 * ald**2)
        pot = 0.5 * p.Mp * p.g * p.l * al**2 - p.Mp * p.g * p.l
        implicit = ca.vertcat(xdot[:2] - x[2:], res)
    else:
        Mm, f, udot, kin = _kane_planar(p, x[:2], x[2:], M)
        pot = -p.Mp * p.g * p.l * ca.cos(al)
        acc = ca.solve(Mm, f)
        implicit = ca.vertcat(xdot[:2] - x[2:], Mm @ xdot[2:] - ca.substitute(f, udot, xdot[2:]))
    ode = ca.vertcat(x[2:], acc)
    contact = contact_forces(p, x, ode, planar_momentum(p, x))
    energy = kin + pot
    power = M * (ald - phd)
    z = ca.SX.zeros(1)
    rep = dict(
        x=line_position(p, phi),
        y=z,
        phi=phi,
        theta=z,
        psi=z,
        lam=al - phi,
        xi=z,
        lam_dot=ald - phd,
        xi_dot=z,
        tau1=M,
        tau2=z,
        power1=power,
        power2=z,
        alpha=al,
        alpha_dot=ald,
        v=line_position(p, phd),
        a_shell=line_position(p, acc[0]),
        energy=energy,
        **contact_report(*contact),
    )
    assert tuple(rep) == REPORT_NAMES
    return PlanarModel(
        name="planar_small_angle" if small_angle else "planar_exact",
        params=p,
        state_names=STATE_NAMES,
        state_units=STATE_UNITS,
        control_names=("M",),
        control_units=("N m",),
        **model_functions(x, M, xdot, ode, implicit, energy, power, rep, contact),
        motors=(Motor("tau1", "power1", "lam_dot"),),
        ground=("x",),
        steady={"alpha": 0.0, "alpha_dot": 0.0, "tau1": 0.0},
        position_scale={"phi": p.Rs},
        guard_angle=None,
        unwrap=(),
        dynamics_form="explicit",
        torque_profile="cubic_spline",
        replay_method="adams",  # non-stiff: as accurate as BDF at the replay's tolerances, half the cost
        plot_groups=(
            PlotGroup(("alpha",), "pendulum angle from the vertical"),
            PlotGroup(("phi_dot", "lam_dot"), "rates (φ winds up as the shell rolls)"),
        ),
    )


def planar_exact(params: RobotParams | None = None) -> Model:
    """The exact planar model, eqs (34)-(35) with the phi_ddot typo fixed, derived by Kane."""
    return _planar(params or RobotParams(), small_angle=False)


def planar_small_angle(params: RobotParams | None = None) -> Model:
    """The small-angle planar model, eqs (37)-(38)."""
    return _planar(params or RobotParams(), small_angle=True)
