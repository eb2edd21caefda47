"""The plan a controller tracks, read from a result folder (result.json, trajectory.csv).

The reference is the full model's state (13, n) on the plan's output grid and the plan's torque
law as a CasADi Function of time (the feedforward); a planar plan is mapped onto the x-z plane
(:meth:`Model.to_full_3d`), as the MuJoCo cross-check maps it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from ...core.errors import ConfigError, one_line
from ...core.params import RobotParams
from ...core.problem import PathSpec
from ...models.rotations import euler_xyz_to_quat
from ..crosscheck.folder import ResultFolder, read_result_folder


@dataclass
class Plan:
    """A plan to track.

    Attributes:
        folder: the result folder. problem, solver: names from result.json.
        params: the robot parameters the plan was made with (the plant's nominal ones).
        t: the reference's times [s] (n,), uniform. X: the full model's reference state (13, n).
        tau: ``tau(t) -> (2, 1)`` [N m], the plan's torque law (CasADi, constant outside [0, T]).
        tau_bounds: (lo, hi) of every motor torque [N m], from the problem.
        path: the problem's path, or None.
    """

    folder: Path
    problem: str
    solver: str
    params: RobotParams
    t: np.ndarray
    X: np.ndarray
    tau: ca.Function
    tau_bounds: tuple[float, float]
    path: PathSpec | None

    @property
    def T(self) -> float:
        return float(self.t[-1])

    def tau_at(self, t: np.ndarray) -> np.ndarray:
        """The feedforward torque at times ``t`` (m,) -> (2, m) [N m]."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return np.asarray(self.tau.map(t.size)(t[None, :])).reshape(2, t.size)


def _reference_states(res: ResultFolder) -> np.ndarray:
    c = res.full_columns
    q = np.array([euler_xyz_to_quat(a, b, g) for a, b, g in zip(c["phi"], c["theta"], c["psi"])]).T
    for k in range(1, q.shape[1]):  # one sign along the motion (q and -q are one attitude)
        if q[:, k] @ q[:, k - 1] < 0:
            q[:, k] = -q[:, k]
    rows = [c["x"], c["y"], *q, c["lam"], c["xi"], c["wx"], c["wy"], c["wz"], c["lam_dot"], c["xi_dot"]]
    return np.vstack(rows)


def _torque_function(res: ResultFolder) -> ca.Function:
    """The plan's torque law as a CasADi Function of t: collocation's samples with their hold
    rule, else a cubic spline through trajectory.csv's torques (as ``ResultFolder.torque``)."""
    times, hold, vals = res.torque_samples()
    t = ca.MX.sym("t")
    tc = ca.fmin(ca.fmax(t, times[0]), times[-1])
    if hold == "previous":  # v0 + the sum of the jumps passed: exact zero-order hold
        jumps = np.diff(vals, axis=1)
        ts = ca.SX.sym("t")
        expr = ca.DM(vals[:, :1]) + ca.mtimes(ca.DM(jumps), ts >= ca.DM(times[1:]))
        return ca.Function("tau_ref", [ts], [expr])
    kind = "linear" if hold == "linear" else "bspline"
    F = ca.interpolant("tau_ref_data", kind, [times], vals.T.ravel().tolist())
    return ca.Function("tau_ref", [t], [F(tc)])


def read_plan(folder: str | Path) -> Plan:
    """The plan saved in ``folder``; a one-line ConfigError naming the file when it is not a
    result folder, has no uniform time grid, or its problem cannot be rebuilt."""
    from ...io.result import problem_from_source

    res = read_result_folder(folder)
    t = res.t
    dt = np.diff(t)
    if not np.allclose(dt, dt[0], rtol=1e-6, atol=1e-12):
        raise ConfigError(f"{res.path}/trajectory.csv: t is not a uniform grid")
    from ...io.files import read_result_json

    meta = read_result_json(res.path)
    try:
        problem = problem_from_source(meta["problem_source"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ConfigError(f"{res.path}/result.json: problem_source: {one_line(exc)}") from None
    return Plan(
        res.path,
        res.problem,
        str(res.solver),
        res.params,
        t,
        _reference_states(res),
        _torque_function(res),
        tuple(float(v) for v in problem.bounds.tau),  # type: ignore[arg-type]
        problem.path,
    )
