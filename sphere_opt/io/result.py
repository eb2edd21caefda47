"""The `Result` type and its result folder: result.json, trajectory.csv, figures.

Modelled on scipy's ``OptimizeResult``: ``success``, ``message``, a ``status``
(:class:`~sphere_opt.core.stats.Status`) and counters in ``stats`` (:class:`~sphere_opt.core.stats.Stats`).
A result folder is written whole into a temporary folder beside it, then renamed into place
(:func:`write_folder`), so an interrupted run never leaves a half-written result; JSON is strict
(non-finite numbers are written as null). :meth:`Result.load` reads a folder back
(:mod:`sphere_opt.io.reload`).
"""
from __future__ import annotations

import csv
import errno
import io
import json
import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.metrics import compute_metrics, to_jsonable
from ..core.problem import Problem
from ..dynamics.simulate import Trajectory
from ..core.stats import Stats, Status

CSV_COLUMNS = ("t", "x", "y", "phi", "theta", "psi", "lam", "xi", "lam_dot", "xi_dot",
               "tau1", "tau2", "power1", "power2")


def git_commit(where: str | Path | None = None, exclude: tuple[str, ...] = ()) -> str | None:
    """The git commit of the source tree (``+dirty`` when it has uncommitted changes outside the
    ``exclude`` paths, relative to the top of the checkout), or None outside a git checkout."""
    import subprocess

    cwd = Path(where or Path(__file__).resolve().parent)
    spec = ["--", ":(top)", *(f":(top,exclude){p}" for p in exclude)] if exclude else []
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=cwd, capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", *spec], cwd=cwd,
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None
    return head + ("+dirty" if dirty else "")


def provenance() -> dict:
    """What a results file records about how it was made: ``commit`` and ``versions``."""
    return {"commit": git_commit(), "versions": versions()}


def versions() -> dict[str, str]:
    """Versions of the package and its numerical dependencies."""
    import casadi
    import platform

    from .. import __version__

    out = {"sphere_opt": __version__, "casadi": casadi.__version__, "numpy": np.__version__,
           "python": platform.python_version()}
    try:
        import pymoo

        out["pymoo"] = pymoo.__version__
    except ImportError:  # pragma: no cover - pymoo is a core dependency
        pass
    return out


def trajectory_metrics(problem: Problem, traj: Trajectory) -> dict:
    """JSON-ready metrics of one trajectory, including the energy-work residual."""
    m = to_jsonable(compute_metrics(problem, traj.report, traj.t))
    m["energy_work_residual"] = traj.energy_work_residual()
    return m


@dataclass(repr=False)
class Result:
    """What a solver returns.

    Attributes:
        problem: the problem solved. solver: solver name.
        success: True when the solver converged and the replay agrees.
        message: one line saying why it stopped.
        status: how it ended (:class:`~sphere_opt.core.stats.Status`, a str-valued Enum); a solver
            may pass its own status string, which is coerced (``Status.coerce``).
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
    """

    problem: Problem
    solver: str
    success: bool
    message: str
    status: Status
    trajectory: Trajectory
    replay: Trajectory | None = None
    control_params: np.ndarray | None = None
    stats: Stats = field(default_factory=Stats)
    settings: dict = field(default_factory=dict)
    history: dict | None = None
    extra: dict = field(default_factory=dict)
    metrics_override: dict = field(default_factory=dict)
    solver_status: str = ""

    def __post_init__(self):
        raw = self.status
        self.status = Status.coerce(raw, self.success)
        if not self.solver_status:
            self.solver_status = str(raw.value if isinstance(raw, Status) else raw)
        if not isinstance(self.stats, Stats):
            self.stats = Stats.from_dict(dict(self.stats))

    @property
    def metrics(self) -> dict:
        """Metrics on ``trajectory``, with any solver-reported values (e.g. the NLP objective)."""
        return {**trajectory_metrics(self.problem, self.trajectory), **self.metrics_override}

    @property
    def replay_metrics(self) -> dict | None:
        return None if self.replay is None else trajectory_metrics(self.problem, self.replay)

    @property
    def best(self) -> Trajectory:
        """The trajectory to trust: the replay when there is one."""
        return self.replay if self.replay is not None else self.trajectory

    @classmethod
    def load(cls, folder: str | Path, problem: Problem | None = None) -> "Result":
        """Read a result folder written by :meth:`save` back: the problem (rebuilt from the file
        data saved with it, or ``problem``), the solver's trajectory and the replay, stats,
        history, settings (:func:`sphere_opt.io.reload.load_result`)."""
        from .reload import load_result

        return load_result(folder, problem)

    def at(self, t) -> Trajectory:
        """Dense output: the trusted trajectory (:attr:`best`) at times ``t`` [s] (a scalar or an
        array within [0, T]), as a Trajectory (``.x`` states, ``.u`` torques, ``.report`` every
        named quantity). States: cubic Hermite between samples, with the model's xdot at each;
        torques: linear between samples (:func:`sphere_opt.core.dense.interpolate`)."""
        from ..core.dense import interpolate

        return interpolate(self.best, t)

    def __repr__(self) -> str:
        """A short summary, like scipy's OptimizeResult."""
        m = self.metrics
        rm = self.replay_metrics
        rows = [("problem", f"{self.problem.name} ({self.problem.model.name})"), ("solver", self.solver),
                ("success", self.success),
                ("status", self.status.value + (f" ({self.solver_status})" if self.solver_status != self.status.value
                                                else "")),
                ("message", self.message), ("objective", _num(m.get("objective")))]
        if rm is not None:
            rows.append(("replayed", f"objective {_num(rm.get('objective'))}, constraint violation "
                                     f"{_num(rm.get('constraint_violation'))} (CVODES)"))
        rows.append(("final_time", _num(m.get("final_time"))))
        st = self.stats
        for k in ("iterations", "evaluations", "seed"):
            if st[k] is not None:
                rows.append((k, st[k]))
        rows.append(("wall_time", f"{st.wall_time_s:.3f} s"))
        w = max(len(k) for k, _ in rows)
        return "\n".join(f"{k:>{w}}: {v}" for k, v in rows)

    __str__ = __repr__

    def to_dict(self) -> dict:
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

    def save(self, out_dir: str | Path, figures: bool = True, replace: bool = True,
             formats: tuple[str, ...] = ("png",)) -> Path:
        """Write result.json, trajectory.csv (the trusted trajectory), history.json and PNG
        figures as one folder ``out_dir``, complete or not at all (see :func:`write_folder`).

        ``replace``: an existing result folder ``out_dir`` (one with a result.json) is replaced
        whole, so no file of an earlier run survives (any other non-empty folder there is a
        FileExistsError: it is never deleted); with False a folder that is there and not empty
        is left alone and the result goes to ``<out_dir>-2`` (``-3``, ...). ``formats``: the
        figures' file formats (``png``, ``pdf``, ``svg``). Returns the folder written."""
        from ..interrupts import checkpoint

        def write(tmp: Path) -> None:  # signals act at the checkpoints and between figures
            (tmp / "result.json").write_text(strict_json(self.to_dict(), indent=2))
            checkpoint()
            (tmp / "trajectory.csv").write_text(trajectory_csv(self.best))
            if self.replay is not None:
                (tmp / "trajectory_solver.csv").write_text(trajectory_csv(self.trajectory))
            if self.history is not None:
                (tmp / "history.json").write_text(strict_json(self.history, indent=1))
            checkpoint()
            if figures:
                from .plots import save_figures

                save_figures(self, tmp, formats=formats)  # a signal acts between figures, never inside one

        return write_folder(Path(out_dir), write, replace)


def jsonable(o):
    """``o`` as plain JSON data: numpy arrays and scalars converted, non-finite floats None."""
    if isinstance(o, dict):
        return {str(k): jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [jsonable(v) for v in o]
    if isinstance(o, np.ndarray):
        return jsonable(o.tolist())
    if isinstance(o, (np.bool_, bool)):
        return bool(o)
    if isinstance(o, (np.integer, int)):
        return int(o)
    if isinstance(o, (np.floating, float)):
        return float(o) if np.isfinite(o) else None
    return o


def strict_json(o, indent: int | None = None) -> str:
    """Strict JSON text (no NaN or Infinity tokens: those become null), newline-terminated."""
    return json.dumps(jsonable(o), indent=indent, allow_nan=False, default=_json_default) + "\n"


def _num(v) -> str:
    return "—" if v is None else f"{v:.6g}" if isinstance(v, float) else str(v)


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


RAW = "raw."  # prefix of the full-precision columns that :meth:`Result.load` reads


def raw_columns(traj: Trajectory) -> dict[str, np.ndarray]:
    """The trajectory itself at full precision: ``raw.t``, ``raw.<state>``, ``raw.<control>``
    and ``raw.work``, the columns from which :func:`sphere_opt.io.reload.trajectory_from_csv`
    rebuilds it exactly."""
    m = traj.model
    return {f"{RAW}t": traj.t, **{f"{RAW}{n}": traj.x[i] for i, n in enumerate(m.state_names)},
            **{f"{RAW}{n}": traj.u[i] for i, n in enumerate(m.control_names)}, f"{RAW}work": traj.work}


def trajectory_csv(traj: Trajectory) -> str:
    """The trajectory as CSV text: the standard columns, then the model's other report outputs
    (10 significant digits), then :func:`raw_columns` (17, so that a reload is exact)."""
    rep = traj.report
    cols = list(CSV_COLUMNS) + [k for k in rep if k not in CSV_COLUMNS]
    raw = raw_columns(traj)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols + list(raw))
    data = np.column_stack([np.asarray(rep[c], dtype=float) for c in cols])
    exact = np.column_stack([np.asarray(v, dtype=float) for v in raw.values()])
    for row, row_raw in zip(data, exact):
        w.writerow([f"{v:.10g}" for v in row] + [f"{v:.17g}" for v in row_raw])
    return buf.getvalue()


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a uniquely named temporary file and a rename; the
    file gets the user's umask (mkstemp alone would leave it 0600)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_folder(out: Path, write, replace: bool = True) -> Path:
    """Make the folder ``out`` by ``write(tmp)`` into a fresh, uniquely named temporary folder
    beside it, then a rename: ``out`` is complete or absent, whatever interrupts it.

    An existing ``out`` is replaced whole when ``replace`` (it is renamed aside, the new folder
    renamed in, the old one deleted), if it is a result folder (it holds a result.json: no other
    folder is ever deleted); otherwise, if it is not empty, the result goes to
    ``out-2``, ``out-3``, ... (two runs into one folder at once do not collide). An interrupt
    (KeyboardInterrupt) during ``write`` removes the temporary folder and propagates; the
    renames and the clean-up run with signals deferred. Returns the folder written.
    """
    from .. import interrupts

    if out.name in ("", ".", ".."):
        raise ValueError(f"{out}: name the result folder itself")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.tmp-"))
    try:
        os.chmod(tmp, 0o777 & ~_umask())
        with interrupts.phase("save"):
            write(tmp)
        with interrupts.phase("defer"):
            return _rename_into_place(tmp, out, replace)
    except BaseException as exc:
        with interrupts.phase("defer"):
            shutil.rmtree(tmp, ignore_errors=True)
        if isinstance(exc, KeyboardInterrupt):
            raise KeyboardInterrupt(f"while saving {out}: no folder was written") from None
        raise


def _rename_into_place(tmp: Path, out: Path, replace: bool) -> Path:
    target, n = out, 1
    while True:
        try:
            os.rename(tmp, target)  # succeeds onto nothing or onto an empty folder
            return target
        except OSError as exc:
            if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST, errno.ENOTDIR, errno.EISDIR):
                raise
        if not target.is_dir() or target.is_symlink():
            raise FileExistsError(f"{target} exists and is not a folder")
        if replace and not (target / "result.json").exists():
            raise FileExistsError(f"{target} is not empty and holds no result.json: not a result folder to replace")
        if replace:
            old = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.old-"))
            try:
                os.rename(target, old / "x")
            except FileNotFoundError:  # gone meanwhile: try again
                old.rmdir()
                continue
            try:
                os.rename(tmp, target)
                return target
            except OSError as exc:  # another run renamed its folder in meanwhile: replace that too
                if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
                    raise
            finally:
                shutil.rmtree(old, ignore_errors=True)
            continue
        n += 1
        target = out.with_name(f"{out.name}-{n}")
