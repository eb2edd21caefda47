"""The contact figure of any result: the normal force, the tangential force and their ratio."""

from __future__ import annotations

import numpy as np

from .style import plt, title


def contact_axes(pyplot, t, N, F, heading, mujoco=None, label="model", mu=None):
    """Three stacked axes over t: N [N], |F_t| [N] and |F_t| / N, with MuJoCo's (t, N, |F_t|) dashed."""
    fig, axes = pyplot.subplots(3, 1, figsize=(7, 7.5), sharex=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        series = [
            (axes[0], N, "N [N]"),
            (axes[1], F, "|F_t| [N]"),
            (axes[2], np.where(N > 0, F / N, np.nan), "|F_t| / N"),
        ]
        for k, (ax, y, lab) in enumerate(series):
            ax.plot(t, y, lw=2.5 if mujoco else 1.2, alpha=0.6 if mujoco else 1.0, label=label)
            if mujoco is not None:
                tm, Nm, Fm = mujoco
                ym = (Nm, Fm, np.where(Nm > 0, Fm / Nm, np.nan))[k]
                ax.plot(tm, ym, "k--", lw=1, label="MuJoCo")
            ax.set(ylabel=lab)
            ax.grid(alpha=0.3)
    if mu is not None:
        axes[2].axhline(mu, color="r", lw=0.8, label=f"mu = {mu:g}")
    for ax in axes:
        ax.legend(fontsize=8)
    axes[0].set_title(heading)
    axes[-1].set_xlabel("t [s]")
    return fig


def contact_figure(result):
    """The contact figure (``contact``): the normal force N, the tangential force |F_t| and
    their ratio (the friction the plan needs at each instant) along the result's trusted
    trajectory, with the problem's friction bound when it has one."""
    rep = result.best.report
    F = np.hypot(rep["contact_Fx"], rep["contact_Fy"])
    return contact_axes(
        plt(), rep["t"], rep["contact_N"], F, title(result, "contact force"), mu=result.problem.bounds.friction
    )
