"""A result's torques in MuJoCo against the result's own (CVODES) motion.

The agreement figures, all maxima over the run unless said otherwise:

* ``path_diff_max``, ``path_diff_final`` [m]: distance between the two centres' ground tracks
  at equal times;
* ``lam_diff_max``, ``xi_diff_max`` [rad] (full-model frame; a planar result is mapped onto
  the x-z plane, lam = -(alpha - phi));
* ``energy_work_residual_mujoco`` and ``energy_work_residual_result`` [J]: max |E - E0 - W|,
  each in its own simulation (MuJoCo: motor work by the trapezoid rule over its steps; the
  result: as saved in result.json, from the integrator's own work quadrature);
* ``normal_force_diff_max``, ``tangential_force_diff_max`` [N]: MuJoCo's contact force against
  the model's ``contact`` Function on the result's motion; ``slip_max`` [m/s]: MuJoCo's slip
  speed at the contact; ``friction_required_mujoco``: max |F_t| / N in MuJoCo;
* ``attitude_diff_max``, ``attitude_diff_final`` [rad]: the geodesic angle between the two
  shells' attitudes (a result that reports its quaternion); ``attitude_error_mujoco`` [rad] and
  ``position_error_mujoco`` [m]: MuJoCo's final attitude and position against the problem's
  terminal ones, where its file sets them.
"""

from __future__ import annotations

import time

import numpy as np

from ...core.attitude import QUAT_NAMES, geodesic_angle
from ...core.metrics import contact_metrics
from .folder import ResultFolder, read_result_folder
from .mjmodel import MujocoSettings
from .replay import MujocoRun, mujoco_replay


def _on(t: np.ndarray, run: MujocoRun, y: np.ndarray) -> np.ndarray:
    return np.interp(t, run.t, y)


def run_mujoco(res: ResultFolder, settings: MujocoSettings | None = None) -> MujocoRun:
    """The result's torques from its initial state, in MuJoCo, over its horizon; the output
    step is the result's (uniform) sample step, else 0.01 s."""
    t = res.t
    dt = np.diff(t)
    dt_out = float(dt[0]) if np.allclose(dt, dt[0], rtol=1e-6, atol=1e-12) else 0.01
    return mujoco_replay(res.params, res.full_state0(), res.torque(), float(t[-1]), dt_out, settings)


def _angle_between(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The geodesic angle [rad] between attitudes p and q (4, n), sample by sample, either sign."""
    p, q = p / np.linalg.norm(p, axis=0), q / np.linalg.norm(q, axis=0)
    dot = np.abs(np.sum(p * q, axis=0))
    out: np.ndarray = 2 * np.arctan2(np.sqrt(np.clip(1 - dot**2, 0, None)), dot)
    return out


def compare_runs(res: ResultFolder, run: MujocoRun) -> dict:
    """The agreement figures (module docstring) of a MuJoCo run against the result."""
    c, t = res.columns, res.t
    x, y = _on(t, run, run.x[0]), _on(t, run, run.x[1])
    d = np.hypot(x - c["x"], y - c.get("y", np.zeros_like(t)))
    lam, xi = res.full_columns["lam"], res.full_columns["xi"]
    out = {
        "path_diff_max": float(d.max()),
        "path_diff_final": float(d[-1]),
        "lam_diff_max": float(np.max(np.abs(_on(t, run, run.x[6]) - lam))),
        "xi_diff_max": float(np.max(np.abs(_on(t, run, run.x[7]) - xi))),
        "energy_work_residual_mujoco": run.energy_work_residual(),
        "energy_work_residual_result": res.metrics.get("energy_work_residual"),
        "slip_max": float(run.slip.max()),
    }
    if all(n in c for n in QUAT_NAMES):
        q_run = np.vstack([_on(t, run, run.x[2 + k]) for k in range(4)])
        q_res = np.vstack([c[n] for n in QUAT_NAMES])
        ang = _angle_between(q_run, q_res)
        out["attitude_diff_max"], out["attitude_diff_final"] = float(ang.max()), float(ang[-1])
    if "attitude" in res.targets:
        out["attitude_error_mujoco"] = float(geodesic_angle(res.targets["attitude"], run.x[2:6, -1]))
    if "x" in res.targets:
        out["position_error_mujoco"] = float(np.hypot(run.x[0, -1] - res.targets["x"], run.x[1, -1] - res.targets["y"]))
    mj = contact_metrics({"contact_N": run.N, "contact_Fx": run.F_t[0], "contact_Fy": run.F_t[1]})
    out["friction_required_mujoco"] = float(mj["friction_required"])
    if "contact_N" in c:
        out["normal_force_diff_max"] = float(np.max(np.abs(_on(t, run, run.N) - c["contact_N"])))
        Fm = np.vstack([_on(t, run, run.F_t[0]), _on(t, run, run.F_t[1])])
        Fr = np.vstack([c["contact_Fx"], c["contact_Fy"]])  # world axes in both (planar x = full x)
        out["tangential_force_diff_max"] = float(np.max(np.hypot(*(Fm - Fr))))
        keys = ("contact_N", "contact_Fx", "contact_Fy")
        out["friction_required_result"] = float(contact_metrics({k: c[k] for k in keys})["friction_required"])
    return out


def crosscheck(
    folder, settings: MujocoSettings | None = None, tolerance: float | None = None
) -> tuple[dict, ResultFolder, MujocoRun]:
    """Cross-check a result folder: (summary dict, the folder read, the MuJoCo run).

    The summary has the agreement figures, ``ok`` (path_diff_max <= tolerance, or None without
    a tolerance), MuJoCo's settings, model radius and penetration, and the wall time per
    simulated second (all of it, model build and settling included; and the stepping alone).
    """
    res = folder if isinstance(folder, ResultFolder) else read_result_folder(folder)
    t0 = time.perf_counter()
    run = run_mujoco(res, settings)
    wall = time.perf_counter() - t0
    summary = {
        "problem": res.problem,
        "model": res.model,
        "solver": res.solver,
        "against": res.integrator,
        **compare_runs(res, run),
        "tolerance": tolerance,
    }
    summary["ok"] = None if tolerance is None else bool(summary["path_diff_max"] <= tolerance)
    T = float(res.t[-1])
    summary["mujoco"] = {
        "wall_time_s": wall,
        "wall_time_per_sim_s": wall / T,
        "steps": run.info["steps"],
        "step_wall_time_per_sim_s": run.info["wall_time_s"] / T,
        "radius": run.info["radius"],
        "penetration": run.info["penetration"],
        "settings": run.info["settings"],
    }
    return summary, res, run
