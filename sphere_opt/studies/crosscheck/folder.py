"""What the cross-check reads from a result folder (result.json, trajectory.csv).

:func:`read_result_folder` is the one place that parses a folder; once ``Result.load`` exists
it can be pointed there.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from ...core.attitude import QUAT_NAMES, quaternion
from ...core.errors import ConfigError, one_line
from ...core.params import RobotParams
from ...io.files import finite_columns, read_result_json, read_table
from ...models import Model, build_model
from ...models.rotations import euler_xyz_to_quat


@dataclass
class ResultFolder:
    """A saved result, as far as the cross-check needs it.

    Attributes:
        path: the folder. problem, model, solver: names from result.json.
        params: the robot parameters the result was computed with.
        columns: trajectory.csv, column name -> array (n,) (the CVODES replay when there is one).
        replayed: whether trajectory.csv is a CVODES replay (else the solver's own motion).
        control_law: result.json's ``extra.control_law`` (collocation's torque samples), or None.
        integrator: what made trajectory.csv (``cvodes replay``, ``simulate (rk4)``, ...).
        metrics: result.json's metrics of trajectory.csv (the replay's when replayed).
        targets: the problem's terminal position ``x``, ``y`` [m] and ``attitude`` (unit
            quaternion (4,)) where its file sets them (result.json's problem source).
    """

    path: Path
    problem: str
    model: str
    solver: str
    params: RobotParams
    columns: dict[str, np.ndarray]
    replayed: bool
    control_law: dict | None
    integrator: str
    metrics: dict
    targets: dict = field(default_factory=dict)

    @cached_property
    def robot_model(self) -> Model:
        """The model the result was computed with."""
        return build_model(self.model, self.params)

    @cached_property
    def full_columns(self) -> dict[str, np.ndarray]:
        """trajectory.csv as the full model's columns (:meth:`Model.to_full_3d`: a planar motion
        is mapped onto the x-z plane, theta = -phi, lam = -(alpha - phi), README "Conventions")."""
        return self.robot_model.to_full_3d(self.columns)

    @property
    def t(self) -> np.ndarray:
        return self.columns["t"]

    def full_state0(self) -> np.ndarray:
        """The initial state as a full-model state (13,), from :attr:`full_columns`."""
        c = {k: v[0] for k, v in self.full_columns.items()}
        if all(n in self.columns for n in QUAT_NAMES):  # the quaternion itself: no Euler singularity
            quat = np.array([self.columns[n][0] for n in QUAT_NAMES])
        else:
            quat = euler_xyz_to_quat(c["phi"], c["theta"], c["psi"])
        return np.array(
            [c["x"], c["y"], *quat, c["lam"], c["xi"], c["wx"], c["wy"], c["wz"], c["lam_dot"], c["xi_dot"]]
        )

    def torque_samples(self) -> tuple[np.ndarray, str, np.ndarray]:
        """(times [s] (m,), hold rule, the full model's torques [N m] (2, m)) of :meth:`torque`:
        collocation's samples and hold (``linear``, ``previous``), else trajectory.csv's
        torques with the hold ``spline``."""
        law = self.control_law
        if law is not None and law.get("type") == "samples":
            times, hold = np.asarray(law["times"], dtype=float), law.get("hold", "linear")
            vals = np.atleast_2d(np.asarray(law["values"], dtype=float))
        else:
            times, hold = self.t, "spline"
            vals = np.vstack([self.columns[m.torque] for m in self.robot_model.motors])
        full = self.robot_model.to_full_3d({m.torque: v for m, v in zip(self.robot_model.motors, vals)})
        return times, str(hold), np.vstack([full["tau1"], full["tau2"]])

    def torque(self):
        """``tau(t) -> (2,)``: the full model's torques [N m] as the result applied them.

        Collocation's own samples and hold rule where result.json saves them (``torques.Samples``:
        constant outside the samples); else a cubic spline through trajectory.csv's torques
        (CasADi's ``bspline`` interpolant): exact for constant torques and within 3e-8 N m of a
        3 N m, 1.3 rad/s sine sampled every 0.02 s, where linear interpolation's bias cost the
        cross-check 1.2 mm over 20 s. A torque with jumps between samples cannot be recovered
        from the CSV. A planar torque M is tau1 = -M, tau2 = 0.
        """
        times, hold, vals = self.torque_samples()
        if hold == "spline":
            F = ca.interpolant("tau", "bspline", [times], vals.T.ravel().tolist())
            return lambda t: np.asarray(F(min(max(t, times[0]), times[-1]))).ravel()
        if hold == "linear":
            return lambda t: np.array([np.interp(t, times, v) for v in vals])
        return lambda t: vals[:, max(int(np.searchsorted(times, t, side="right")) - 1, 0)]


def read_result_folder(folder: str | Path) -> ResultFolder:
    """Read result.json and trajectory.csv of a result folder.

    Raises:
        ValueError: a one-line message when the folder is not a result folder.
    """
    path = Path(folder)
    meta = read_result_json(path)  # the checks every reader of a folder makes (ConfigError, one line)
    head, data = read_table(path / "trajectory.csv")
    columns = {name: data[:, i] for i, name in enumerate(head)}
    try:
        params = RobotParams(**meta["params_robot"])
        model, problem, solver = str(meta["model"]), str(meta["problem"]), meta["solver"]
        build_model(model, params)
    except (KeyError, TypeError, ValueError) as exc:
        raise ConfigError(
            f"{path}/result.json: {'missing ' if isinstance(exc, KeyError) else ''}{one_line(exc)}"
        ) from None
    need = [n for n in ("t", *build_model(model, params).state_names) if n in head]
    finite_columns(path / "trajectory.csv", head, data, need)
    if "replay" in meta and not isinstance(meta["replay"], dict):
        raise ConfigError(f"{path}/result.json: replay must be a mapping")
    replayed = "replay" in meta
    integrator = "cvodes replay" if replayed else f"{solver} ({(meta.get('settings') or {}).get('method', 'own')})"
    metrics = (meta["replay"].get("metrics") if replayed else meta.get("metrics")) or {}
    return ResultFolder(
        path,
        problem,
        model,
        solver,
        params,
        columns,
        replayed,
        (meta.get("extra") or {}).get("control_law"),
        integrator,
        metrics,
        _targets(meta, path),
    )


def _targets(meta: dict, path: Path) -> dict:
    """The terminal position and attitude of the problem file behind result.json, where it sets them."""
    cfg = (meta.get("problem_source") or {}).get("config") or {}
    term, out = cfg.get("terminal") or {}, dict[str, Any]()
    if "x" in term and "y" in term:
        out["x"], out["y"] = float(term["x"]), float(term["y"])
    att = (cfg.get("attitude") or {}).get("terminal")
    if att is not None:
        try:
            out["attitude"] = quaternion(att, "attitude.terminal")
        except ConfigError as exc:
            raise ConfigError(f"{path}/result.json: problem_source: {exc}") from None
    return out
