"""Reading a result folder back: :meth:`Result.load <sphere_opt.io.result.Result.load>`.

The folder holds result.json (status, stats, settings, metrics, and the problem's file data as
``problem_source``), trajectory.csv (the trusted trajectory: the replay when there is one),
trajectory_solver.csv (the solver's own motion, when there is a replay) and history.json. The
CSVs' ``raw.*`` columns hold time, state, torques and work at full precision, so the reloaded
trajectories, and every metric computed from them, equal the saved ones.
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from .result import RAW, Result
from ..dynamics.simulate import Trajectory


def trajectory_from_csv(path: Path, model) -> Trajectory:
    """The trajectory written to ``path`` by :func:`~sphere_opt.io.result.trajectory_csv`."""
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    head = rows[0]
    if f"{RAW}t" not in head:
        raise ValueError(f"{path}: no {RAW}* columns (written by an older sphere_opt); cannot reload it")
    data = np.array(rows[1:], dtype=float).reshape(-1, len(head))
    col = {name: data[:, i] for i, name in enumerate(head)}
    try:
        x = np.vstack([col[f"{RAW}{n}"] for n in model.state_names]) if model.nx else np.zeros((0, len(data)))
        u = np.vstack([col[f"{RAW}{n}"] for n in model.control_names])
    except KeyError as exc:
        raise ValueError(f"{path}: column {exc.args[0]} missing for model {model.name}") from None
    return Trajectory(model, col[f"{RAW}t"], x, u, col[f"{RAW}work"])


def problem_from_source(source: dict):
    """The Problem rebuilt from result.json's ``problem_source`` (the file's validated data)."""
    from .config import ConfigError, _format, build_problem
    from .schema import ProblemCfg
    from pydantic import ValidationError

    try:
        cfg = ProblemCfg.model_validate(source["config"])
    except ValidationError as exc:
        raise ConfigError(f"problem_source: {_format(exc)}") from None
    return build_problem(cfg, source.get("base_dir", "."))


def same_numbers(a, b, rtol: float = 1e-9, atol: float = 1e-12) -> bool:
    """Nested metric dicts/lists equal, floats to ``rtol`` (absolute floor ``atol``), NaN and None
    alike (result.json may write either for a missing number)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same_numbers(a[k], b[k], rtol, atol) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same_numbers(x, y, rtol, atol) for x, y in zip(a, b))
    missing = [v is None or (isinstance(v, float) and math.isnan(v)) for v in (a, b)]
    if any(missing):
        return all(missing)
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return math.isclose(a, b, rel_tol=rtol, abs_tol=atol) or a == b
    return a == b


def load_result(folder: str | Path, problem=None) -> Result:
    """A :class:`Result` read back from ``folder`` (see the module docstring). ``problem``: the
    problem it solved, when it is not the one its ``problem_source`` rebuilds (a problem changed
    in Python after loading, or built in Python). The metrics recomputed on the reloaded motion
    must equal the saved ones, else ValueError: the rebuilt problem is not the one solved."""
    folder = Path(folder)
    path = folder / "result.json"
    try:
        d = json.loads(path.read_text())
    except FileNotFoundError:
        raise ValueError(f"{folder}: no result.json (not a result folder)") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: invalid JSON: {exc}") from None
    if problem is None:
        if "problem_source" not in d:
            raise ValueError(f"{path}: no problem_source (a problem built in Python, or an older sphere_opt); "
                             f"pass the problem: Result.load(folder, problem)")
        problem = problem_from_source(d["problem_source"])
    best = trajectory_from_csv(folder / "trajectory.csv", problem.model)
    solver_csv = folder / "trajectory_solver.csv"
    trajectory, replay = (trajectory_from_csv(solver_csv, problem.model), best) if solver_csv.exists() else (best, None)
    hist = folder / "history.json"
    control_params = d.get("control_params")
    res = Result(problem=problem, solver=d["solver"], success=bool(d["success"]), message=d["message"],
                  status=d["status"], solver_status=d.get("solver_status", ""), trajectory=trajectory, replay=replay,
                  control_params=None if control_params is None else np.asarray(control_params, dtype=float),
                  stats=d.get("stats", {}), settings=d.get("settings", {}),
                  history=json.loads(hist.read_text()) if hist.exists() else None, extra=d.get("extra", {}),
                  metrics_override=d.get("metrics_override", {}))
    if not same_numbers(json.loads(json.dumps(res.metrics)), d["metrics"]):
        raise ValueError(f"{path}: its metrics differ when recomputed on the problem "
                         f"{'given' if 'problem_source' not in d else 'rebuilt from problem_source'}: not the "
                         f"problem solved (changed in Python after loading?); pass it: Result.load(folder, problem)")
    return res
