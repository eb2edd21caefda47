"""The full 3-D nonholonomic model (5 DOF), derived with Kane's method in CasADi.

Conventions (paper section 3, fixed for every tool in this package):

* World frame z up, ground z = 0, shell centre O = (x, y, Rs).
* Shell attitude R_s = Rx(phi) Ry(theta) Rz(psi) (intrinsic X-Y-Z); integrated as a unit
  quaternion so that theta = +-90 deg is harmless. Euler angles are outputs only.
* Pendulum frame R_p = R_s Ry(lam) Rx(xi); the point mass sits at O + R_p (0, 0, -l).
* Rolling without slip: v_O = omega_s x (0, 0, Rs), i.e. xdot = Rs wy, ydot = -Rs wx.
* Motor 1: torque tau1 between shell and link 1 about the shell's y axis, power tau1 * lam_dot.
  Motor 2: torque tau2 between link 1 and the pendulum about the link's x axis, power
  tau2 * xi_dot.

State x (13): [x, y, qw, qx, qy, qz, lam, xi, wx, wy, wz, lam_dot, xi_dot] where (wx, wy, wz) is
the shell's angular velocity in world axes [rad/s]. Control u (2): [tau1, tau2] [N m].
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..core.attitude import QUAT_NAMES
from ..core.params import RobotParams
from ..core.paths import safe_sqrt
from . import geodesic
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
from .kane import KaneSystem, solve_ldlt
from .rolling import ground_reference, rolling_states
from .rotations import euler_xyz_to_quat, matrix_to_euler_xyz, quat_rate_world, quat_to_matrix, rot_x, rot_y

if TYPE_CHECKING:
    from ..core.problem import PathSpec

STATE_NAMES = ("x", "y", "qw", "qx", "qy", "qz", "lam", "xi", "wx", "wy", "wz", "lam_dot", "xi_dot")
STATE_UNITS = ("m", "m", "-", "-", "-", "-", "rad", "rad", "rad/s", "rad/s", "rad/s", "rad/s", "rad/s")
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
    "wx",
    "wy",
    "wz",
    "vx",
    "vy",
    "v",
    "energy",
    "quat_norm",
    "pend_dx",
    "pend_dy",
    "pend_wx",
    "pend_wy",
    "pend_wz",
    "contact_N",
    "contact_Fx",
    "contact_Fy",
    *QUAT_NAMES,
)
STATE_FIELDS = (
    StateField("x", 1, "m", "position of the shell centre"),
    StateField("y", 1, "m", "position of the shell centre"),
    StateField("phi", 1, "rad", "shell attitude, X-Y-Z Euler angle about x"),
    StateField("theta", 1, "rad", "shell attitude, X-Y-Z Euler angle about y"),
    StateField("psi", 1, "rad", "shell attitude, X-Y-Z Euler angle about z"),
    StateField("lam", 1, "rad", "motor 1 joint angle"),
    StateField("xi", 1, "rad", "motor 2 joint angle"),
    StateField("omega", 3, "rad/s", "shell angular velocity, world axes"),
    StateField("lam_dot", 1, "rad/s", "motor 1 joint rate"),
    StateField("xi_dot", 1, "rad/s", "motor 2 joint rate"),
    StateField("velocity", 2, "m/s", "(vx, vy) of the shell centre, optional, checked against rolling"),
)
FULL_3D_KEYS = ("x", "y", "phi", "theta", "psi", "lam", "xi", "wx", "wy", "wz", "lam_dot", "xi_dot", "tau1", "tau2")


@dataclass(frozen=True)
class Full3DModel(Model):
    """The full 3-D model; see the module docstring for conventions and state layout."""

    state_fields = STATE_FIELDS

    def state_from(self, spec: Mapping[str, object]) -> np.ndarray:
        """The state from x, y [m]; phi, theta, psi [rad] (X-Y-Z Euler); lam, xi [rad]; omega (3,)
        world-axes shell angular velocity [rad/s]; lam_dot, xi_dot [rad/s]; velocity (vx, vy)
        [m/s], which must satisfy rolling: vx = Rs wy, vy = -Rs wx (scalars only)."""
        check_state_keys(self, spec)

        def g(k: str) -> float:
            return float(spec.get(k, 0.0))  # type: ignore[arg-type]  # a number, else float() raises

        Rs = self.params.Rs
        omega = np.asarray(spec.get("omega", (0.0, 0.0, 0.0)), dtype=float)
        if "velocity" in spec:
            v = np.asarray(spec["velocity"], dtype=float)
            v_roll = np.array([Rs * omega[1], -Rs * omega[0]])
            if not np.allclose(v, v_roll, atol=1e-9):
                raise ValueError(
                    f"velocity {v.tolist()} breaks the rolling constraint: with omega "
                    f"{omega.tolist()} it must be {v_roll.tolist()} m/s"
                )
        q = euler_xyz_to_quat(g("phi"), g("theta"), g("psi"))
        return np.concatenate([[g("x"), g("y")], q, [g("lam"), g("xi")], omega, [g("lam_dot"), g("xi_dot")]])

    def reference_motion(
        self,
        x0: np.ndarray,
        T: float,
        terminal: Mapping[str, float],
        path: PathSpec | None,
        attitude: np.ndarray | None = None,
    ) -> tuple[TimeFunction, TimeFunction]:
        """Rolling without slip from x0's position and attitude onto ``path``, or without one
        towards the ``terminal`` position and velocity (:func:`.rolling.ground_reference`),
        sampled every 5 ms (at least 3001 samples) and interpolated; the pendulum hangs straight
        down, offset to x0's lam and xi; zero torques. With a terminal ``attitude`` (unit
        quaternion (4,)) and terminal x, y, no path: the three geodesic legs that reach both
        (:mod:`.geodesic`, rest to rest, without spin), so the guess meets the attitude."""
        n = max(3001, int(T / 0.005) + 1)
        tf = np.linspace(0.0, T, n)
        legs = attitude is not None and path is None and "x" in terminal and "y" in terminal

        @functools.cache  # the states, rolled on the first call of x_of (a caller that reads
        def states() -> np.ndarray:  # only the torques, e.g. the GA's reference start, does not pay)
            v0 = self.params.Rs * np.array([x0[9], -x0[8]])  # rolling: vx = Rs wy, vy = -Rs wx
            if legs:
                p0, q0 = np.asarray(x0[:2], dtype=float), np.asarray(x0[2:6], dtype=float)
                dp = np.array([terminal["x"], terminal["y"]]) - p0
                ll = geodesic.plan_legs(dp, q0, np.asarray(attitude), self.params.Rs, 3, starts=24)
                pos = geodesic.legs_positions(p0, ll, geodesic.leg_durations(ll, T), tf)
            else:
                pos = ground_reference(np.asarray(x0[:2], dtype=float), path, T, tf, v0, terminal)
            X = rolling_states(self, tf, pos, np.asarray(x0[2:6], dtype=float), spin=not legs)
            X[6:8] += (x0[6:8] - X[6:8, 0])[:, None]  # keep the given initial joint angles
            return X

        def x_of(t: np.ndarray) -> np.ndarray:
            return self.normalize_state(np.vstack([np.interp(t, tf, row) for row in states()]))

        return x_of, lambda t: np.zeros((self.nu, np.size(t)))

    def to_full_3d(self, columns: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The columns themselves (those of :data:`FULL_3D_KEYS` given)."""
        return {k: np.asarray(columns[k], dtype=float) for k in FULL_3D_KEYS if k in columns}


def kinematics(p: RobotParams, q: ca.SX, u: ca.SX) -> dict[str, ca.SX]:
    """Positions and velocities of the full model, all in world axes.

    Args:
        q: [x, y, qw, qx, qy, qz, lam, xi] (8,).
        u: [wx, wy, wz, lam_dot, xi_dot] (5,).
    """
    quat, lam, xi = q[2:6], q[6], q[7]
    omega_s, lam_dot, xi_dot = u[0:3], u[3], u[4]
    R_s = quat_to_matrix(quat)
    R_link = R_s @ rot_y(lam)
    R_p = R_link @ rot_x(xi)
    ey, ex = ca.DM([0, 1, 0]), ca.DM([1, 0, 0])
    axis1 = R_s @ ey  # motor 1 axis, world
    axis2 = R_link @ ex  # motor 2 axis, world
    omega_link = omega_s + axis1 * lam_dot
    omega_p = omega_link + axis2 * xi_dot
    r_OP = R_p @ ca.DM([0, 0, -p.l])
    v_O = ca.cross(omega_s, ca.DM([0, 0, p.Rs]))
    v_P = v_O + ca.cross(omega_p, r_OP)
    return dict(
        R_s=R_s,
        axis1=axis1,
        axis2=axis2,
        omega_s=omega_s,
        omega_link=omega_link,
        omega_p=omega_p,
        r_OP=r_OP,
        v_O=v_O,
        v_P=v_P,
    )


def full_3d(params: RobotParams | None = None) -> Model:
    """The full 3-D model by Kane's method: the shell rolling without slip on the plane, the pendulum
    on two motor joints (lam about the shell's y axis, xi about the link's x axis), the attitude
    integrated as a unit quaternion; see the module docstring for conventions and state layout."""
    p = params or RobotParams()
    q = ca.SX.sym("q", 8)
    u = ca.SX.sym("u", 5)
    tau = ca.SX.sym("tau", 2)
    k = kinematics(p, q, u)
    qdot = ca.vertcat(p.Rs * u[1], -p.Rs * u[0], quat_rate_world(q[2:6], k["omega_s"]), u[3], u[4])

    sys = KaneSystem(q, u, qdot)
    sys.add_body(p.Ms, k["v_O"], k["omega_s"], p.Is * ca.SX.eye(3))
    sys.add_body(p.Mp, k["v_P"])
    sys.add_force(ca.vertcat(0, 0, -p.Mp * p.g), k["v_P"])  # shell weight does no work
    sys.add_torque(tau[0] * k["axis1"], k["omega_link"] - k["omega_s"])
    sys.add_torque(tau[1] * k["axis2"], k["omega_p"] - k["omega_link"])
    M, f, udot = sys.equations()

    x = ca.vertcat(q, u)
    xdot = ca.SX.sym("xdot", 13)
    ode = ca.cse(ca.vertcat(qdot, solve_ldlt(M, f)))  # shared terms merged: same arithmetic, fewer steps
    implicit = ca.vertcat(xdot[:8] - qdot, M @ xdot[8:] - ca.substitute(f, udot, xdot[8:]))
    contact = contact_forces(p, x, ode, p.Ms * k["v_O"] + p.Mp * k["v_P"])
    z_P = k["r_OP"][2]
    energy = sys.kinetic_energy() + p.Mp * p.g * z_P
    power = ca.vertcat(tau[0] * u[3], tau[1] * u[4])
    phi, theta, psi = matrix_to_euler_xyz(k["R_s"])
    rep = dict(
        x=q[0],
        y=q[1],
        phi=phi,
        theta=theta,
        psi=psi,
        lam=q[6],
        xi=q[7],
        lam_dot=u[3],
        xi_dot=u[4],
        tau1=tau[0],
        tau2=tau[1],
        power1=power[0],
        power2=power[1],
        wx=u[0],
        wy=u[1],
        wz=u[2],
        vx=k["v_O"][0],
        vy=k["v_O"][1],
        v=safe_sqrt(ca.sumsqr(k["v_O"])),
        energy=energy,
        quat_norm=ca.norm_2(q[2:6]),
        pend_dx=k["r_OP"][0],
        pend_dy=k["r_OP"][1],  # mass offset from below the centre [m]
        pend_wx=k["omega_p"][0],
        pend_wy=k["omega_p"][1],
        pend_wz=k["omega_p"][2],
        **contact_report(*contact),
        # the unit attitude quaternion, for the attitude conditions and error (core.attitude)
        **dict(zip(QUAT_NAMES, ca.vertsplit(q[2:6] / ca.norm_2(q[2:6])))),
    )
    assert tuple(rep) == REPORT_NAMES
    return Full3DModel(
        name="full_3d",
        params=p,
        state_names=STATE_NAMES,
        state_units=STATE_UNITS,
        control_names=("tau1", "tau2"),
        control_units=("N m", "N m"),
        **model_functions(x, tau, xdot, ode, implicit, energy, power, rep, contact),
        motors=(Motor("tau1", "power1", "lam_dot"), Motor("tau2", "power2", "xi_dot")),
        ground=("x", "y"),
        steady={"pend_dx": 0.0, "pend_dy": 0.0, "pend_wx": 0.0, "pend_wy": 0.0, "tau1": 0.0, "tau2": 0.0},
        position_scale={"x": 1.0, "y": 1.0},
        guard_angle="xi",
        unwrap=("phi", "psi"),
        dynamics_form="implicit",
        torque_profile="three_piece",
        plot_groups=(
            PlotGroup(("xi",), "pendulum angle ξ (λ winds up: see its rate)"),
            PlotGroup(("lam_dot", "xi_dot"), "joint rates"),
            PlotGroup(("wx", "wy", "wz"), "shell angular velocity (world axes)"),
        ),
        quat_slice=slice(2, 6),
        norms={"v": ("vx", "vy")},
    )
