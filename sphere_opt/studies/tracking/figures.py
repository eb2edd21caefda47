"""The ``track/`` figures: the plan, the open loop and the closed loop overlaid. Imports
matplotlib only."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .plan import Plan
from .run import TrackRun, applied_torque, path_errors


def track_figures(plan: Plan, closed: TrackRun, open_loop: TrackRun | None, out: Path) -> list[Path]:
    """track_path.png (ground tracks), track_error.png (path error against time) and
    track_torque.png (the applied torques)."""
    from ...io.plots import _plt, _save

    plt = _plt()
    runs = [r for r in (open_loop, closed) if r is not None]
    style = {"open_loop": ("tab:red", "--"), closed.controller: ("k", "-")}
    title = f"{plan.problem} [{plan.solver}] on {closed.plant}"
    files = []
    fig, ax = plt.subplots(figsize=(5.5, 5))
    if plan.path is not None:
        s = np.linspace(0.0, plan.T, 2001)
        try:
            xr, yr = plan.path.path.reference(s, plan.T)
            ax.plot(xr, yr, color="0.7", lw=4, alpha=0.5, label="desired path")
        except (AttributeError, TypeError, ValueError):  # a path without a timed reference
            pass
    ax.plot(plan.X[0], plan.X[1], lw=2.5, alpha=0.6, label="plan")
    for r in runs:
        c, ls = style[r.controller]
        ax.plot(r.X[0], r.X[1], color=c, ls=ls, lw=1, label=r.controller)
    ax.set(xlabel="x [m]", ylabel="y [m]", title=f"{title}: path")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    files.append(_save(fig, out / "track_path.png"))

    fig, ax = plt.subplots(figsize=(7, 4))
    for r in runs:
        c, ls = style[r.controller]
        ax.plot(r.t, path_errors(plan, r.t, r.X), color=c, ls=ls, lw=1, label=r.controller)
    ax.set(xlabel="t [s]", ylabel="path error [m]", title=f"{title}: path error")
    ax.set_yscale("log")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    files.append(_save(fig, out / "track_error.png"))

    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    tp = np.linspace(0.0, plan.T, 3001)
    ff = plan.tau_at(tp)
    for i, ax in enumerate(axes):
        ax.plot(tp, ff[i], lw=2.5, alpha=0.6, label="plan")
        for r in runs:
            c, ls = style[r.controller]
            tf, tau = applied_torque(plan, r)
            ax.plot(tf, tau[i], color=c, ls=ls, lw=0.8, label=r.controller)
        ax.set(ylabel=f"tau{i + 1} [N m]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_title(f"{title}: applied torques")
    axes[1].set_xlabel("t [s]")
    files.append(_save(fig, out / "track_torque.png"))
    return files
