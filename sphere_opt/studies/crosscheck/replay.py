"""Torques replayed open loop in MuJoCo, with the state mapped to the Kane model's layout.

The full model's state (13,) is [x, y, qw, qx, qy, qz, lam, xi, wx, wy, wz, lam_dot, xi_dot],
with the shell's angular velocity in world axes; MuJoCo's free joint carries it in shell axes.
The torque is held over each step at its value at the step's midpoint (second order in the
step for a smooth torque; exact for a torque that is constant over each step). The steps run in
C through ``mujoco.rollout``; the contact force and energy are then evaluated (``mj_forward``)
at the output samples.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ...core.params import RobotParams
from .mjmodel import MujocoSettings, build_model, joint_addresses, mujoco_quat_matrix


@dataclass
class MujocoRun:
    """A MuJoCo motion on the output grid.

    Attributes:
        t: times [s] (n,). x: full-model states (13, n). tau: torques [N m] (2, n).
        N: normal contact force on the shell [N] (n,). F_t: tangential contact force (2, n) [N].
        slip: speed of the shell's material point at the contact relative to the ground [m/s]
            (n,) (0 for rolling without slipping).
        energy: kinetic + potential energy [J] (n,) (MuJoCo's, potential zero at z = 0).
        work: motor work since t = 0 [J] (n,) (trapezoid over the steps).
        info: the model's radius, penetration, settings; wall_time_s of the stepping.
    """

    t: np.ndarray
    x: np.ndarray
    tau: np.ndarray
    N: np.ndarray
    F_t: np.ndarray
    slip: np.ndarray
    energy: np.ndarray
    work: np.ndarray
    info: dict

    def energy_work_residual(self) -> float:
        """max over t of |E(t) - E(0) - W(t)| [J]."""
        return float(np.max(np.abs(self.energy - self.energy[0] - self.work)))


def _set_state(model, data, x: np.ndarray, addr: dict, z0: float) -> None:
    qf, vf = addr["free"]
    quat = x[2:6] / np.linalg.norm(x[2:6])
    data.qpos[qf : qf + 7] = [x[0], x[1], z0, *quat]
    R = mujoco_quat_matrix(quat)
    omega = x[8:11]
    v = np.cross(omega, [0.0, 0.0, z0])  # rolling: v_O = omega x (O - contact)
    data.qvel[vf : vf + 6] = [v[0], v[1], 0.0, *(R.T @ omega)]
    for k, name in ((6, "lam"), (7, "xi")):
        qa, va = addr[name]
        data.qpos[qa] = x[k]
        data.qvel[va] = x[k + 5]


def _get_state(data, addr: dict) -> np.ndarray:
    qf, vf = addr["free"]
    quat = np.array(data.qpos[qf + 3 : qf + 7])
    omega = mujoco_quat_matrix(quat) @ np.array(data.qvel[vf + 3 : vf + 6])
    lam, xi = (data.qpos[addr[n][0]] for n in ("lam", "xi"))
    lamd, xid = (data.qvel[addr[n][1]] for n in ("lam", "xi"))
    return np.array([data.qpos[qf], data.qpos[qf + 1], *quat, lam, xi, *omega, lamd, xid])


def _contact(model, data, shell_geom: int) -> tuple[float, np.ndarray, float]:
    """(N, F_t (2,), slip speed) on the shell; zeros when it does not touch the ground."""
    import mujoco

    F = np.zeros(3)
    f6 = np.zeros(6)
    slip = 0.0
    for i in range(data.ncon):
        c = data.contact[i]
        mujoco.mj_contactForce(model, data, i, f6)
        frame = np.asarray(c.frame).reshape(3, 3)  # rows: normal (geom1 -> geom2), tangents
        f = frame.T @ f6[:3]  # force of geom1 on geom2, world axes
        F += f if c.geom2 == shell_geom else -f
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[shell_geom], vel, 0)
        r = np.asarray(c.pos) - data.xpos[model.geom_bodyid[shell_geom]]
        slip = float(np.linalg.norm((vel[3:] + np.cross(vel[:3], r))[:2]))
    return float(F[2]), F[:2], slip


def mujoco_replay(
    params: RobotParams,
    x0: np.ndarray,
    tau: Callable[[float], np.ndarray],
    T: float,
    dt_out: float,
    settings: MujocoSettings | None = None,
) -> MujocoRun:
    """Replay torques ``tau(t) -> (2,)`` [N m] from the full-model state ``x0`` (13,) to ``T``.

    The output step ``dt_out`` must be a whole number of MuJoCo steps (the step is shortened
    to make it one). Raises RuntimeError when MuJoCo's state becomes non-finite.
    """
    import mujoco
    from mujoco import rollout

    s = settings or MujocoSettings()
    k = max(1, int(round(dt_out / s.timestep)))
    s = s.with_changes(timestep=dt_out / k)
    model, info = build_model(params, s)
    data = mujoco.MjData(model)
    addr = joint_addresses(model)
    shell = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "shell")
    _set_state(model, data, np.asarray(x0, dtype=float), addr, info["centre_height"])
    n_out = int(round(T / dt_out))
    dof = [addr["lam"][1], addr["xi"][1]]
    h = s.timestep
    cols: dict[str, list] = {k_: [] for k_ in ("x", "tau", "N", "F", "slip", "E", "W")}

    def record(tnow: float, W: float) -> None:
        data.ctrl[:] = tau(tnow)  # the contact force at this instant, under this torque
        mujoco.mj_forward(model, data)
        N, F, slip = _contact(model, data, shell)
        cols["x"].append(_get_state(data, addr))
        cols["tau"].append(np.asarray(tau(tnow), dtype=float))
        cols["N"].append(N)
        cols["F"].append(F)
        cols["slip"].append(slip)
        cols["E"].append(float(data.energy[0] + data.energy[1]))
        cols["W"].append(W)

    t0 = time.perf_counter()
    n_steps = n_out * k
    ctrl = np.array([tau((i + 0.5) * h) for i in range(n_steps)], dtype=float).reshape(n_steps, -1)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.zeros(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state0, spec)
    # the steps in C (mujoco.rollout); the states after each step come back
    states = rollout.rollout(model, data, state0, ctrl[None], persistent_pool=False)[0][0]
    states = np.vstack([state0, states])
    if not np.all(np.isfinite(states)):
        bad = int(np.argmax(~np.all(np.isfinite(states), axis=1)))
        raise RuntimeError(f"MuJoCo state became non-finite at t = {bad * h:.3f} s")
    qv = states[:, 1 + model.nq + np.array(dof)]  # FULLPHYSICS: time, qpos, qvel, ...
    work = np.concatenate([[0.0], np.cumsum(h * np.sum(ctrl * (qv[:-1] + qv[1:]) / 2, axis=1))])
    for i in range(n_out + 1):
        mujoco.mj_setState(model, data, states[i * k], spec)
        record(i * dt_out, float(work[i * k]))
    wall = time.perf_counter() - t0
    t = np.arange(n_out + 1) * dt_out
    info = {**info, "settings": s.__dict__, "wall_time_s": wall, "steps": n_out * k}
    return MujocoRun(
        t,
        np.array(cols["x"]).T,
        np.array(cols["tau"]).T,
        np.array(cols["N"]),
        np.array(cols["F"]).T,
        np.array(cols["slip"]),
        np.array(cols["E"]),
        np.array(cols["W"]),
        info,
    )
