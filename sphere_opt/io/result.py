"""A result folder: :func:`save_result` writes it, :func:`load_result` reads it back.

The folder holds result.json (status, stats, settings, metrics, and the problem's file data as
``problem_source``), trajectory.csv (the trusted trajectory: the replay when there is one),
trajectory_solver.csv (the solver's own motion, when there is a replay), history.json and the
figures. The CSVs' ``raw.*`` columns hold time, state, torques and work at full precision, so the
reloaded trajectories, and every metric computed from them, equal the saved ones. A trajectory
measured densely (a CVODES motion's ``dense`` copy, on which its metrics are taken) has its dense
samples beside its CSV, at full precision in NumPy's format: trajectory_dense.npz (and
trajectory_solver_dense.npz). A folder is
written whole into a temporary folder beside it, then renamed into place (:func:`write_folder`),
so an interrupted run never leaves a half-written result; JSON is strict (non-finite numbers are
written as null).
"""

from __future__ import annotations

import csv
import errno
import io
import json
import math
import os
import shutil
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from ..core import interrupts
from ..core.errors import ConfigError, one_line
from ..core.jsondata import strict_json
from ..core.result import Result
from ..core.trajectory import Trajectory


def save_result(
    result: Result, out_dir: str | Path, figures: bool = True, replace: bool = True, formats: tuple[str, ...] = ("png",)
) -> Path:
    """Write ``result``'s result.json, trajectory.csv (the trusted trajectory), history.json and PNG
    figures as one folder ``out_dir``, complete or not at all (see :func:`write_folder`).

    ``replace``: an existing result folder ``out_dir`` (one with a result.json) is replaced
    whole, so no file of an earlier run survives (any other non-empty folder there is a
    FileExistsError: it is never deleted); with False a folder that is there and not empty
    is left alone and the result goes to ``<out_dir>-2`` (``-3``, ...). ``formats``: the
    figures' file formats (``png``, ``pdf``, ``svg``). Returns the folder written."""
    from ..core.interrupts import checkpoint

    def write(tmp: Path) -> None:  # signals act at the checkpoints and between figures
        (tmp / "result.json").write_text(strict_json(result.to_dict(), indent=2))
        checkpoint()
        (tmp / "trajectory.csv").write_text(trajectory_csv(result.best))
        write_dense(tmp / "trajectory.csv", result.best)
        if result.replay is not None:
            (tmp / "trajectory_solver.csv").write_text(trajectory_csv(result.trajectory))
            write_dense(tmp / "trajectory_solver.csv", result.trajectory)
        if result.history is not None:
            (tmp / "history.json").write_text(strict_json(result.history, indent=1))
        checkpoint()
        if figures:
            from .plots import save_figures

            save_figures(result, tmp, formats=formats)  # a signal acts between figures, never inside one

    return write_folder(Path(out_dir), write, replace)


RAW = "raw."  # prefix of the full-precision columns that :func:`load_result` reads


def raw_columns(traj: Trajectory) -> dict[str, np.ndarray]:
    """The trajectory itself at full precision: ``raw.t``, ``raw.<state>``, ``raw.<control>``
    and ``raw.work``, the columns from which :func:`trajectory_from_csv`
    rebuilds it exactly."""
    m = traj.model
    return {
        f"{RAW}t": traj.t,
        **{f"{RAW}{n}": traj.x[i] for i, n in enumerate(m.state_names)},
        **{f"{RAW}{n}": traj.u[i] for i, n in enumerate(m.control_names)},
        f"{RAW}work": traj.work,
    }


def trajectory_csv(traj: Trajectory) -> str:
    """The trajectory as CSV text: ``t`` and the model's report outputs in its order (10
    significant digits), then :func:`raw_columns` (17, so that a reload is exact)."""
    rep = traj.report
    cols = list(rep)
    raw = raw_columns(traj)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols + list(raw))
    data = np.column_stack([np.asarray(rep[c], dtype=float) for c in cols])
    exact = np.column_stack([np.asarray(v, dtype=float) for v in raw.values()])
    for row, row_raw in zip(data, exact):
        w.writerow([f"{v:.10g}" for v in row] + [f"{v:.17g}" for v in row_raw])
    return buf.getvalue()


def dense_path(csv_path: Path) -> Path:
    """Where the dense samples of the trajectory written to ``csv_path`` go: ``<stem>_dense.npz``."""
    return csv_path.with_name(f"{csv_path.stem}_dense.npz")


def write_dense(csv_path: Path, traj: Trajectory) -> None:
    """Write ``traj.dense`` (if it has one) beside ``csv_path``: t, x, u and work at full
    precision, with the model's state and control names."""
    d = traj.dense
    if d is None:
        return
    m = d.model
    with open(dense_path(csv_path), "wb") as fh:
        np.savez(
            fh,
            t=d.t,
            x=d.x,
            u=d.u,
            work=d.work,
            state_names=np.array(m.state_names, dtype=str),
            control_names=np.array(m.control_names, dtype=str),
        )


def read_dense(csv_path: Path, model) -> Trajectory | None:
    """The dense samples written by :func:`write_dense` beside ``csv_path``, or None (no file)."""
    path = dense_path(csv_path)
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            names = (tuple(str(n) for n in z["state_names"]), tuple(str(n) for n in z["control_names"]))
            if names != (tuple(model.state_names), tuple(model.control_names)):
                raise ValueError(f"{path}: the states and controls of another model than {model.name}")
            return Trajectory(model, z["t"], z["x"], z["u"], z["work"])
    except (OSError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        raise ValueError(f"{path}: not a dense trajectory file ({exc})") from None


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


def trajectory_from_csv(path: Path, model) -> Trajectory:
    """The trajectory written to ``path`` by :func:`trajectory_csv`."""
    from .files import finite_columns, read_table

    head, data = read_table(path)  # a regular file, bounded, >= 2 numeric rows; else a ConfigError
    if f"{RAW}t" not in head:
        raise ConfigError(f"{path}: no {RAW}* columns (written by an older sphere_opt); cannot reload it")
    col = {name: data[:, i] for i, name in enumerate(head)}
    names = [f"{RAW}{n}" for n in ("t", *model.state_names, *model.control_names, "work")]
    missing = [n for n in names if n not in col]
    if missing:
        raise ConfigError(f"{path}: column {missing[0]} missing for model {model.name}")
    finite_columns(path, head, data, names[:-1])  # the work may be NaN where a solver did not compute it
    x = np.vstack([col[f"{RAW}{n}"] for n in model.state_names]) if model.nx else np.zeros((0, len(data)))
    u = np.vstack([col[f"{RAW}{n}"] for n in model.control_names])
    return Trajectory(model, col[f"{RAW}t"], x, u, col[f"{RAW}work"])


def problem_from_source(source: dict):
    """The Problem rebuilt from result.json's ``problem_source`` (the file's validated data)."""
    from pydantic import ValidationError

    from .config import _format, build_problem
    from .schema import ProblemCfg

    try:
        cfg = ProblemCfg.model_validate(source["config"])
    except ValidationError as exc:
        raise ConfigError(f"problem_source: {_format(exc)}") from None
    return build_problem(cfg, source.get("base_dir", "."))


def _history(path: Path):
    """history.json, or None when there is none; a ConfigError naming it when it is damaged."""
    if not path.exists():
        return None
    from .files import RESULT_MAX_BYTES, read_text

    try:
        return json.loads(read_text(path, RESULT_MAX_BYTES))
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{path}: invalid JSON ({exc.msg})") from None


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
    from .files import read_result_json

    folder = Path(folder)
    path = folder / "result.json"
    d = read_result_json(folder)  # a JSON object with the keys read below, of their types; else a ConfigError
    try:
        return _result_from(folder, d, problem)
    except ConfigError:
        raise
    except (KeyError, TypeError, IndexError, AttributeError, ValueError) as exc:  # damage the checks did not foresee
        raise ConfigError(f"{path}: a damaged result ({type(exc).__name__}: {one_line(exc)})") from None


def _result_from(folder: Path, d: dict, problem) -> Result:
    path = folder / "result.json"
    if problem is None:
        if "problem_source" not in d:
            raise ConfigError(
                f"{path}: no problem_source (a problem built in Python, or an older sphere_opt); "
                f"pass the problem: load_result(folder, problem)"
            )
        try:
            problem = problem_from_source(d["problem_source"])
        except ConfigError as exc:
            raise ConfigError(f"{path}: {exc}") from None
    best = trajectory_from_csv(folder / "trajectory.csv", problem.model)
    best.dense = read_dense(folder / "trajectory.csv", problem.model)
    solver_csv = folder / "trajectory_solver.csv"
    trajectory, replay = (trajectory_from_csv(solver_csv, problem.model), best) if solver_csv.exists() else (best, None)
    if replay is not None:
        trajectory.dense = read_dense(solver_csv, problem.model)
    hist = folder / "history.json"
    control_params = d.get("control_params")
    try:
        control_params = None if control_params is None else np.asarray(control_params, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{path}: control_params must be a list of numbers") from None
    res = Result(
        problem=problem,
        solver=d["solver"],
        message=d["message"],
        status=d["status"],
        solver_status=d.get("solver_status", ""),
        trajectory=trajectory,
        replay=replay,
        control_params=control_params,
        stats=d.get("stats", {}),
        settings=d.get("settings", {}),
        history=_history(hist),
        extra=d.get("extra", {}),
        metrics_override=d.get("metrics_override", {}),
    )
    if not same_numbers(json.loads(json.dumps(res.metrics)), d["metrics"]):
        raise ConfigError(
            f"{path}: its metrics differ when recomputed on the problem "
            f"{'given' if 'problem_source' not in d else 'rebuilt from problem_source'}: not the "
            f"problem solved (changed in Python after loading?); pass it: load_result(folder, problem)"
        )
    return res
