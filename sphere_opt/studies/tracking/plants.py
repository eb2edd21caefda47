"""The plants a controller drives: the full model in CVODES with mismatched parameters, or the
MuJoCo model of the cross-check (:mod:`..crosscheck.mjmodel`) with its ground's friction.

Both advance one control period at a time under tau(t) = sat(tau_ff(t) + du): the plan's torque
law fed forward continuously, the controller's du held over the period, saturated at the
problem's torque bounds. A push is a horizontal force (Fx, Fy) [N] on the shell's centre; in the
Kane model it enters as the generalised force Q = (dv_O/du)^T F on the shell's rates.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ...core.errors import ConfigError
from ...core.params import RobotParams
from ...models import build_model
from .plan import Plan

PARAM_NAMES = ("Mp", "Ms", "Rs", "l", "Is")  # RobotParams a mismatch may scale; mu: MuJoCo's ground
MUJOCO_MU = "mu"


def mismatched(params: RobotParams, mismatch: dict[str, float]) -> RobotParams:
    """``params`` with each named field multiplied by its factor (``mu`` is left to MuJoCo)."""
    unknown = sorted(set(mismatch) - {*PARAM_NAMES, MUJOCO_MU})
    if unknown:
        raise ConfigError(f"--mismatch: unknown parameter {unknown[0]!r}; choose from {', '.join(PARAM_NAMES)}, mu")
    changes = {k: getattr(params, k) * f for k, f in mismatch.items() if k != MUJOCO_MU}
    try:
        return params.with_overrides(**changes)
    except ValueError as exc:
        raise ConfigError(f"--mismatch: {exc}") from None


def _saturate(u, lo: float, hi: float):
    return ca.fmin(ca.fmax(u, lo), hi)


@dataclass
class CvodesPlant:
    """The full model with ``params`` in CVODES (BDF, rtol 1e-8), one period per call."""

    params: RobotParams
    plan: Plan
    dt: float
    name: str = "cvodes"
    x: np.ndarray = field(default_factory=lambda: np.zeros(13))
    slip: list[float] = field(default_factory=list)

    def __post_init__(self) -> None:
        model = build_model("full_3d", self.params)
        x = ca.MX.sym("x", model.nx)
        s = ca.MX.sym("s")
        p = ca.MX.sym("p", 5)  # t0, du (2), push force (2)
        lo, hi = self.plan.tau_bounds
        u = _saturate(self.plan.tau(p[0] + s) + p[1:3], lo, hi)
        xs, us, xd = ca.SX.sym("x", model.nx), ca.SX.sym("u", model.nu), ca.SX.sym("xd", model.nx)
        F = ca.SX.sym("F", 2)
        M = ca.jacobian(model.implicit(xs, us, xd)[8:], xd[8:])  # the mass matrix (implicit is linear in udot)
        Rs = self.params.Rs
        Q = ca.vertcat(-Rs * F[1], Rs * F[0], 0, 0, 0)  # v_O = Rs (wy, -wx, 0): dv_O/du^T F
        push = ca.Function("push", [xs, us, F], [ca.vertcat(ca.DM.zeros(8), ca.solve(M, Q))])
        ode = model.ode(x, u) + push(x, u, p[3:5])
        opts = {"abstol": 1e-10, "reltol": 1e-8, "max_num_steps": 100000}
        self._F = ca.integrator("plant", "cvodes", {"x": x, "t": s, "p": p, "ode": ode}, 0.0, self.dt, opts)

    def reset(self, x0: np.ndarray) -> None:
        self.x = np.array(x0, dtype=float)

    def advance(self, t0: float, du: np.ndarray, force: np.ndarray) -> np.ndarray:
        try:
            xf = self._F(x0=self.x, p=np.concatenate([[t0], du, force]))["xf"]
        except RuntimeError as exc:
            raise RuntimeError(f"CVODES plant failed at t = {t0:.3f} s: {str(exc).splitlines()[-1]}") from None
        self.x = np.asarray(xf).ravel()
        self.x[2:6] /= np.linalg.norm(self.x[2:6])
        self.slip.append(0.0)  # the Kane model rolls without slip
        return self.x


@dataclass
class MujocoPlant:
    """The cross-check's MuJoCo model with ``params`` and ground friction ``mu``, one period per
    call (``dt`` a whole number of MuJoCo steps); records the slip speed [m/s] at each period's end."""

    params: RobotParams
    plan: Plan
    dt: float
    mu: float | None = None  # None: the cross-check's default
    name: str = "mujoco"
    x: np.ndarray = field(default_factory=lambda: np.zeros(13))
    slip: list[float] = field(default_factory=list)

    def __post_init__(self) -> None:
        import mujoco

        from ..crosscheck.mjmodel import MujocoSettings, build_model, joint_addresses

        s = MujocoSettings() if self.mu is None else MujocoSettings(mu=self.mu)
        self._k = max(1, int(round(self.dt / s.timestep)))
        s = s.with_changes(timestep=self.dt / self._k)
        self._model, info = build_model(self.params, s)
        self._data = mujoco.MjData(self._model)
        self._addr = joint_addresses(self._model)
        self._z0 = info["centre_height"]
        self._shell_body = mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_BODY, "shell")
        self._shell_geom = mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_GEOM, "shell")
        self._h = s.timestep

    def reset(self, x0: np.ndarray) -> None:
        import mujoco

        from ..crosscheck.replay import _set_state

        mujoco.mj_resetData(self._model, self._data)
        _set_state(self._model, self._data, np.asarray(x0, dtype=float), self._addr, self._z0)
        mujoco.mj_forward(self._model, self._data)
        self.x = np.array(x0, dtype=float)

    def advance(self, t0: float, du: np.ndarray, force: np.ndarray) -> np.ndarray:
        import mujoco

        from ..crosscheck.replay import _contact, _get_state

        lo, hi = self.plan.tau_bounds
        ff = self.plan.tau_at(t0 + (np.arange(self._k) + 0.5) * self._h)  # each step's midpoint
        u = np.clip(ff + du[:, None], lo, hi)
        d = self._data
        d.xfrc_applied[self._shell_body, :2] = force
        for i in range(self._k):
            d.ctrl[:] = u[:, i]
            mujoco.mj_step(self._model, d)
        d.xfrc_applied[self._shell_body, :2] = 0.0
        self.x = _get_state(d, self._addr)
        if not np.all(np.isfinite(self.x)):
            raise RuntimeError(f"MuJoCo state became non-finite at t = {t0 + self.dt:.3f} s")
        mujoco.mj_forward(self._model, d)
        self.slip.append(_contact(self._model, d, self._shell_geom)[2])
        return self.x


def make_plant(name: str, plan: Plan, dt: float, mismatch: dict[str, float]):
    """The plant ``name`` (``cvodes`` or ``mujoco``) with the plan's parameters mismatched."""
    params = mismatched(plan.params, mismatch)
    if name == "cvodes":
        if MUJOCO_MU in mismatch:
            raise ConfigError("--mismatch mu: ground friction is for --plant mujoco; CVODES rolls without slip")
        return CvodesPlant(params, plan, dt)
    if name == "mujoco":
        from ..crosscheck.mjmodel import MujocoSettings

        return MujocoPlant(params, plan, dt, mu=MujocoSettings().mu * mismatch.get(MUJOCO_MU, 1.0))
    raise ConfigError(f"--plant: unknown plant {name!r}; choose cvodes or mujoco")
