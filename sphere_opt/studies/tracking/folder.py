"""``track()``: the one call behind ``sphere-opt track`` and the library, and the ``track/``
folder it writes (track.json, track.csv, figures), complete or absent: written into a temporary
folder beside it and renamed into place; an existing ``track/`` (one holding a track.json) is
replaced whole.

track.json: the settings (controller, plant, mismatch, noise, push, seed, control period), the
closed loop's metrics (:func:`.run.run_metrics`) and, for a feedback controller, the open loop's
under the same plant, mismatch, noise and push (``open_loop``), and their ratio
``open_loop_error_ratio`` (open loop's max_path_error over the closed loop's).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...core.errors import ConfigError
from .plan import Plan, read_plan
from .run import Push, TrackRun, closed_loop, run_metrics


@dataclass
class Tracking:
    """What :func:`track` returns: the summary (track.json's content), the plan, the runs and
    the folder written (None when not written)."""

    summary: dict
    plan: Plan
    closed: TrackRun
    open_loop: TrackRun | None
    folder: Path | None


def _csv(run: TrackRun, prefix: str) -> dict[str, np.ndarray]:
    names = ("x", "y", "qw", "qx", "qy", "qz", "lam", "xi", "wx", "wy", "wz", "lam_dot", "xi_dot")
    cols = {f"{prefix}.{n}": run.X[i] for i, n in enumerate(names)}
    for i in range(2):
        cols[f"{prefix}.du{i + 1}"] = np.append(run.du[i], np.nan)
    return cols


def _write(out: Path, write) -> Path:
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.exists() and any(out.iterdir()) and not (out / "track.json").exists():
        raise ConfigError(f"{out}: exists, is not empty and holds no track.json: refused")
    tmp = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.tmp-"))
    from ...core import interrupts

    try:
        with interrupts.phase("save"):
            write(tmp)
        with interrupts.phase("defer"):
            if out.exists():
                old = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.old-"))
                os.replace(out, old / out.name)
                os.replace(tmp, out)
                shutil.rmtree(old, ignore_errors=True)
            else:
                os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def track(
    folder: str | Path,
    controller: str = "tvlqr",
    plant: str = "cvodes",
    mismatch: dict[str, float] | None = None,
    noise: float = 0.0,
    push: Push | None = None,
    seed: int = 0,
    out: str | Path | None = None,
    figures: bool = True,
    dt: float = 0.02,
    nmpc_options: dict | None = None,
    baseline: bool = True,
    write: bool = True,
) -> Tracking:
    """Track the plan saved in ``folder`` with ``controller`` on ``plant`` (module docstring);
    writes ``out`` (default ``folder/track``) when ``write``. The open-loop baseline is run too
    when ``baseline`` and the controller is not the open loop itself."""
    if noise < 0:
        raise ConfigError(f"--noise: must be at least 0, got {noise}")
    for k, f in (mismatch or {}).items():
        if not f > 0:
            raise ConfigError(f"--mismatch {k}: the factor must be positive, got {f}")
    plan = read_plan(folder)
    if push is not None and not 0 <= push.t < plan.T:
        raise ConfigError(f"--push: time {push.t} is outside the plan's [0, {plan.T:g}) s")
    args = dict(mismatch=mismatch, noise=noise, push=push, seed=seed, dt=dt)
    closed = closed_loop(plan, controller, plant, nmpc_options=nmpc_options, **args)  # type: ignore[arg-type]
    summary: dict = {
        "plan": str(plan.folder),
        "problem": plan.problem,
        "solver": plan.solver,
        "controller": controller,
        "plant": plant,
        "mismatch": dict(mismatch or {}),
        "noise": noise,
        "push": None if push is None else {"t": push.t, "fx": push.fx, "fy": push.fy},
        "seed": seed,
        "control_period": float(closed.t[1] - closed.t[0]),
        "controller_info": closed.info,
        **run_metrics(plan, closed),
    }
    ol = None
    if baseline and controller != "open_loop":
        args["dt"] = summary["control_period"]  # the baseline on the closed loop's grid
        ol = closed_loop(plan, "open_loop", plant, **args)  # type: ignore[arg-type]
        summary["open_loop"] = run_metrics(plan, ol)
        summary["open_loop_error_ratio"] = summary["open_loop"]["max_path_error"] / max(
            summary["max_path_error"], 1e-300
        )
    target = None
    if write:
        from ...core.jsondata import strict_json
        from ...core.provenance import provenance

        summary["provenance"] = provenance()
        target = Path(out) if out is not None else plan.folder / "track"

        def fill(tmp: Path) -> None:
            cols = {"t": closed.t, **_csv(closed, closed.controller)}
            if ol is not None:
                cols.update({k: np.interp(closed.t, ol.t, v) for k, v in _csv(ol, "open_loop").items()})
            head = ",".join(cols)
            body = np.column_stack(list(cols.values()))
            np.savetxt(tmp / "track.csv", body, delimiter=",", header=head, comments="", fmt="%.10g")
            if figures:
                from .figures import track_figures

                summary["figures"] = [p.name for p in track_figures(plan, closed, ol, tmp)]
            (tmp / "track.json").write_text(strict_json(summary, indent=2))

        target = _write(target, fill)
    return Tracking(summary, plan, closed, ol, target)
