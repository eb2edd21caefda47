"""The `Result` type: what every solver returns.

Modelled on scipy's ``OptimizeResult``: ``success``, ``message``, a ``status``
(:class:`~sphere_opt.core.stats.Status`) and counters in ``stats``
(:class:`~sphere_opt.core.stats.Stats`). A Result is a value: writing it as a folder and reading
it back are :func:`sphere_opt.io.result.save_result` and :func:`~sphere_opt.io.result.load_result`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .jsondata import metrics_jsonable
from .metrics import compute_metrics
from .problem import Problem
from .provenance import versions
from .stats import Stats, Status
from .trajectory import Trajectory, interpolate


def trajectory_metrics(problem: Problem, traj: Trajectory) -> dict[str, Any]:
    """JSON-ready metrics of one trajectory, including the energy-work residual, measured on its
    :attr:`~sphere_opt.core.trajectory.Trajectory.measured` samples (a CVODES motion's dense copy:
    its peaks are the motion's, not its output grid's)."""
    mt = traj.measured
    m = metrics_jsonable(compute_metrics(problem, mt.report, mt.t))
    m["energy_work_residual"] = traj.energy_work_residual()
    return m


def agreement(
    nlp: dict[str, Any],
    rep: dict[str, Any],
    boundary_tol: float,
    objective_rtol: float,
    path_tol: float,
    objective_atol: float = 0.0,
) -> tuple[bool, str, dict[str, dict[str, Any]]]:
    """Compare NLP metrics with replay metrics. Returns (ok, message, details).

    The replayed boundary error must be within ``boundary_tol`` (absolute, each quantity's own
    unit); the objectives must agree within ``objective_atol + objective_rtol * |J_nlp|`` (an
    absolute floor, so an objective near zero, such as a path error of 0.1 mm, is not judged by
    a relative tolerance alone); the largest path errors within ``path_tol`` [m] (absolute)."""
    checks: dict[str, tuple[float, float]] = {}

    def diff(key: str) -> float | None:
        a, b = nlp.get(key), rep.get(key)
        return None if a is None or b is None else abs(float(a) - float(b))

    checks["boundary_error"] = (float(rep.get("boundary_error") or 0.0), boundary_tol)
    d_obj = diff("objective")
    if d_obj is not None:
        checks["objective"] = (d_obj, objective_atol + objective_rtol * abs(float(nlp["objective"])))
    d_path = diff("max_path_error")
    if d_path is not None:
        checks["max_path_error"] = (d_path, path_tol)
    bad = [
        f"{k} {'off by' if k != 'boundary_error' else '='} {v:.3g} (tolerance {tol:.3g})"
        for k, (v, tol) in checks.items()
        if not v <= tol
    ]
    details = {k: {"value": v, "tolerance": tol, "ok": bool(v <= tol)} for k, (v, tol) in checks.items()}
    if bad:
        return False, "the CVODES replay disagrees with the NLP: " + "; ".join(bad), details
    return True, "replay agrees", details


@dataclass(repr=False)
class Result:
    """What a solver returns.

    Attributes:
        problem: the problem solved. solver: solver name.
        message: one line saying why it stopped.
        status: how it ended (:class:`~sphere_opt.core.stats.Status`, a str-valued Enum); a solver
            may pass its own status string, which is coerced (``Status.coerce``).
            ``success`` is ``status is Status.SUCCESS``: converged, and the replay agrees.
        trajectory: the motion as the solver saw it (collocation points, RK4 grid, ...).
        replay: the same controls replayed through CVODES, or None.
        control_params: the control law's parameters (the GA's and shooting's torque profile,
            collocation's torque samples, a simulation's law), or None; ``control_params`` in
            result.json.
        stats: counters (:class:`~sphere_opt.core.stats.Stats`; a dict is converted).
        settings: solver settings used (IPOPT options, GA operators, ...).
        history: per-iteration or per-generation records (GA convergence), or None.
        extra: solver-specific JSON-able data (Pareto set, ...).
        solver_status: the solver's own status code (IPOPT's return status), default ``status``.
        nlp_point: the solved NLP's primal-dual point (collocation), from which a re-solve of the
            same NLP in this process starts; None otherwise, and in a Result read back from disk.
    """

    problem: Problem
    solver: str
    message: str
    status: Status
    trajectory: Trajectory
    replay: Trajectory | None = None
    control_params: np.ndarray | None = None
    stats: Stats = field(default_factory=Stats)
    settings: dict[str, Any] = field(default_factory=dict)
    history: dict[str, Any] | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    metrics_override: dict[str, Any] = field(default_factory=dict)
    solver_status: str = ""
    # the NLP's primal-dual point, for an exact restart of the same NLP in this process
    # (collocation's ``nlp.scaled.NlpPoint``); not written to result.json
    nlp_point: Any = field(default=None, repr=False, compare=False)

    _cache: dict[str, Any] = field(default_factory=dict, init=False, repr=False, compare=False)

    # The metrics are computed once; setting a field they depend on forgets them.
    _METRIC_INPUTS = frozenset({"problem", "trajectory", "replay", "metrics_override"})

    def __post_init__(self) -> None:
        raw = self.status
        self.status = Status.coerce(raw)
        if not self.solver_status:
            self.solver_status = str(raw.value if isinstance(raw, Status) else raw)
        if not isinstance(self.stats, Stats):
            self.stats = Stats.from_dict(dict(self.stats))

    def __setattr__(self, name: str, value: Any) -> None:
        if name in self._METRIC_INPUTS and "_cache" in self.__dict__:
            self._cache.clear()
        object.__setattr__(self, name, value)

    @property
    def success(self) -> bool:
        """True when the solver converged and the replay agrees (``status`` is success)."""
        return self.status is Status.SUCCESS

    @property
    def metrics(self) -> dict[str, Any]:
        """Metrics on ``trajectory``, with any solver-reported values (e.g. the NLP objective)."""
        if "metrics" not in self._cache:
            self._cache["metrics"] = {**trajectory_metrics(self.problem, self.trajectory), **self.metrics_override}
        return dict(self._cache["metrics"])

    @property
    def replay_metrics(self) -> dict[str, Any] | None:
        """Metrics on ``replay`` (the CVODES replay), or None without one."""
        if self.replay is None:
            return None
        if "replay_metrics" not in self._cache:
            self._cache["replay_metrics"] = trajectory_metrics(self.problem, self.replay)
        return dict(self._cache["replay_metrics"])

    @property
    def best(self) -> Trajectory:
        """The trajectory to trust: the replay when there is one."""
        return self.replay if self.replay is not None else self.trajectory

    def at(self, t: ArrayLike) -> Trajectory:
        """Dense output: the trusted trajectory (:attr:`best`) at times ``t`` [s] (a scalar or an
        array within [0, T]), as a Trajectory (``.x`` states, ``.u`` torques, ``.report`` every
        named quantity). States: cubic Hermite between samples (its measured samples: a CVODES
        motion's dense copy), with the model's xdot at each; torques: linear between samples
        (:func:`sphere_opt.core.trajectory.interpolate`)."""
        return interpolate(self.best.measured, t)

    def __repr__(self) -> str:
        """A short summary, like scipy's OptimizeResult."""
        m = self.metrics
        rm = self.replay_metrics
        rows = [
            ("problem", f"{self.problem.name} ({self.problem.model.name})"),
            ("solver", self.solver),
            ("success", self.success),
            (
                "status",
                self.status.value + (f" ({self.solver_status})" if self.solver_status != self.status.value else ""),
            ),
            ("message", self.message),
            ("objective", _num(m.get("objective"))),
        ]
        if rm is not None:
            rows.append(
                (
                    "replayed",
                    f"objective {_num(rm.get('objective'))}, constraint violation "
                    f"{_num(rm.get('constraint_violation'))} (CVODES)",
                )
            )
        rows.append(("final_time", _num(m.get("final_time"))))
        st = self.stats
        for k in ("iterations", "evaluations", "seed"):
            if st[k] is not None:
                rows.append((k, st[k]))
        rows.append(("wall_time", f"{st.wall_time_s:.3f} s"))
        w = max(len(k) for k, _ in rows)
        return "\n".join(f"{k:>{w}}: {v}" for k, v in rows)

    __str__ = __repr__

    def to_dict(self) -> dict[str, Any]:
        d = {
            "problem": self.problem.name,
            "model": self.problem.model.name,
            "solver": self.solver,
            "success": bool(self.success),
            "message": self.message,
            "status": self.status.value,
            "solver_status": self.solver_status,
            "wall_time_s": float(self.stats.wall_time_s),
            "versions": versions(),
            "params_robot": self.problem.model.params.as_dict(),
            "choices": list(self.problem.choices),
            "metrics": self.metrics,
            "stats": self.stats.to_dict(),
            "settings": self.settings,
        }
        if self.metrics_override:
            d["metrics_override"] = dict(self.metrics_override)
        if self.problem.source is not None:
            d["problem_source"] = dict(self.problem.source)
        if self.replay is not None:
            d["replay"] = {"integrator": "cvodes", "metrics": self.replay_metrics}
        if self.control_params is not None:
            d["control_params"] = [float(v) for v in np.ravel(self.control_params)]
        if self.extra:
            d["extra"] = self.extra
        return d


def _num(v: object) -> str:
    return "—" if v is None else f"{v:.6g}" if isinstance(v, float) else str(v)
