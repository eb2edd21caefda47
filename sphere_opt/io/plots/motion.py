"""Figures of where the robot went: the ground path against the desired one (full model) or the
motion along the line against its targets (planar), the path error against time with its
tolerance band, and the plan (the solver's own grid) against its CVODES replay."""

from __future__ import annotations

import numpy as np

from . import style
from .style import label, plan_replay_style, title


def curves(result) -> list[tuple[object, dict]]:
    """(trajectory, plot style) pairs: the plan and its replay, or the one trajectory there is."""
    if result.replay is None:
        return [(result.trajectory, dict(color="#1f77b4", lw=1.6, label=f"{result.solver}", zorder=2))]
    return [(result.replay, plan_replay_style("replay")), (result.trajectory, plan_replay_style("plan"))]


def desired(result, n: int = 600):
    """(x, y) of the desired path, or None."""
    spec = result.problem.path
    if spec is None:
        return None
    return spec.path.reference(np.linspace(0.0, 1.0, n), 1.0)


def path_figure(result):
    """A model that moves in the plane (full model): the ground path (x, y) with the desired
    path, start and end, and the reference point's position at the final time. One that rolls
    along a line (planar): x(t) and v(t) with the terminal targets of the problem (X at T, the
    arrival speed) and the horizon."""
    plt = style.plt()
    if len(result.problem.model.ground) == 1:
        return _line_figure(result, plt)
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    ref = desired(result)
    if ref is not None:
        ax.plot(*ref, color="0.45", ls=(0, (5, 3)), lw=1.0, label="desired path", zorder=1)
    for traj, st in curves(result):
        rep = traj.report
        ax.plot(rep["x"], rep["y"], **st)
    rep = result.best.report
    ax.plot(rep["x"][0], rep["y"][0], "o", color="green", ms=7, label="start", zorder=5)
    ax.plot(rep["x"][-1], rep["y"][-1], "s", color="firebrick", ms=6, label="end", zorder=5)
    spec = result.problem.path
    if spec is not None and spec.error == "reference":
        T = float(rep["t"][-1])
        xr, yr = spec.path.reference(np.array([T]), T)
        ax.plot(xr, yr, "x", color="k", ms=8, mew=2, label="reference at T", zorder=5)
    ax.set(xlabel=label("x"), ylabel=label("y"), title=title(result, "ground path of the shell centre"))
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best")
    return fig


def _line_figure(result, plt):
    prob = result.problem
    term = prob.terminal_conditions()
    fig, axes = plt.subplots(2, 1, figsize=(7, 5.6), sharex=True)
    for ax, key in zip(axes, ("x", "v")):
        for traj, st in curves(result):
            ax.plot(traj.report["t"], traj.report[key], **st)
        T = float(result.best.report["t"][-1])
        if key in term:
            ax.plot(
                [T],
                [term[key]],
                "*",
                color="firebrick",
                ms=12,
                zorder=6,
                label=f"target {style.symbol(key)}(T) = {term[key]:g} {style.SYMBOLS[key][1]}",
            )
            ax.axhline(term[key], color="firebrick", lw=0.8, ls=":", zorder=1)
        if key in prob.initial:
            ax.plot([0.0], [prob.initial[key]], "*", color="green", ms=10, zorder=6, label=f"{style.symbol(key)}(0)")
        ax.axvline(T, color="0.5", lw=0.8, ls=":", zorder=1)
        ax.set(ylabel=label(key))
        ax.legend(loc="best")
    axes[0].set_title(title(result, "motion along the line"))
    axes[-1].set_xlabel("t [s]")
    return fig


def path_error_figure(result):
    """Tracking problems: the path error against time, with the tolerance band from the join
    time on; for a reference-point error also its along-track (lag) and cross-track parts.
    None without a path."""
    from ...core.metrics import path_errors

    spec = result.problem.path
    if spec is None:
        return None
    plt = style.plt()
    reference = spec.error == "reference"
    fig, axes = plt.subplots(
        2 if reference else 1, 1, figsize=(7, 5.6 if reference else 3.8), sharex=True, squeeze=False
    )
    ax = axes[0, 0]
    for traj, st in curves(result):
        rep = traj.report
        ax.plot(rep["t"], path_errors(result.problem, rep, rep["t"]), **st)
    tol = spec.tolerance
    T = float(result.best.report["t"][-1])
    if tol is not None:
        ax.fill_between(
            [spec.join_time, T],
            0.0,
            tol,
            color="green",
            alpha=0.15,
            lw=0,
            label=f"tolerance {tol:g} m from t = {spec.join_time:g} s",
            zorder=0,
        )
        ax.plot([spec.join_time, T], [tol, tol], color="green", lw=1.0)
    what = "distance to the reference point" if reference else "distance to the path"
    ax.set(ylabel="path error [m]", title=title(result, f"path error: {what}"))
    ax.set_ylim(bottom=0.0)
    ax.legend(loc="best")
    if reference:
        ax2 = axes[1, 0]
        rep = result.best.report
        t = rep["t"]
        xr, yr = spec.path.reference(t, T)
        tx, ty = spec.path.tangent(t, T)
        ex, ey = rep["x"] - xr, rep["y"] - yr
        ax2.plot(t, ex * tx + ey * ty, color="#1f77b4", lw=1.4, label="along-track (+ ahead)")
        ax2.plot(t, -ex * ty + ey * tx, color="#d62728", lw=1.4, ls=(0, (5, 2)), label="cross-track (+ left)")
        ax2.axhline(0.0, color="0.4", lw=0.7)
        ax2.set(ylabel="replay error [m]" if result.replay is not None else "error [m]")
        ax2.legend(loc="best")
    axes[-1, 0].set_xlabel("t [s]")
    return fig


def _g(x) -> str:
    """A number to 4 significant figures, or "n/a" where a failed run has none (None, NaN)."""
    return f"{x:.4g}" if isinstance(x, (int, float)) and np.isfinite(x) else "n/a"


def plan_replay_figure(result):
    """The plan (solver grid, markers) against its replay (line): the positions, and the
    distance between them against time; on a path, also the difference of their path errors, and
    the check the solver makes (their largest path errors, which must agree within its
    ``replay_path_tol``), as text: the open-loop position gap may grow past that tolerance (the
    heading drifts) while the path errors agree. None without a replay."""
    from ...core.metrics import path_errors

    if result.replay is None:
        return None
    plt = style.plt()
    ground = result.problem.model.ground
    keys = ground if len(ground) == 2 else (*ground, "v")
    fig, axes = plt.subplots(3, 1, figsize=(7, 7.2), sharex=True)
    for ax, key in zip(axes, keys):
        for traj, st in curves(result):
            ax.plot(traj.report["t"], traj.report[key], **st)
        ax.set(ylabel=label(key))
        ax.legend(loc="best")
    plan, rep = result.trajectory.report, result.replay.report
    t = plan["t"]
    gap = np.linalg.norm([plan[k] - np.interp(t, rep["t"], rep[k]) for k in ground], axis=0)
    ax = axes[2]
    ax.plot(t, np.maximum(gap, 1e-9), color="k", lw=1.2, label="|plan − replay| (position)")
    m, rm = result.metrics, result.replay_metrics
    text = [f"objective: plan {_g(m.get('objective'))}, replay {_g(rm.get('objective'))}"]
    if result.problem.path is not None:
        e_plan = path_errors(result.problem, plan, t)
        e_rep = np.interp(t, rep["t"], path_errors(result.problem, rep, rep["t"]))
        ax.plot(
            t,
            np.maximum(np.abs(e_plan - e_rep), 1e-9),
            color="#d62728",
            lw=1.0,
            ls=(0, (5, 2)),
            label="|path error: plan − replay|",
        )
        tol = result.settings.get("replay_path_tol")
        if tol is not None and m.get("max_path_error") is not None and rm.get("max_path_error") is not None:
            text.append(
                f"largest path error: plan {m['max_path_error']:.4g} m, replay {rm['max_path_error']:.4g} m "
                f"(to agree within {tol:g} m)"
            )
    ax.text(
        0.01,
        0.04,
        "\n".join(text),
        transform=ax.transAxes,
        fontsize=8,
        color="0.2",
        bbox=dict(fc="white", ec="0.8", alpha=0.9),
    )
    ax.set(yscale="log", ylabel="gap [m]", xlabel="t [s]")
    ax.legend(loc="center right")  # the text sits at the bottom left
    why = "the replay agrees" if result.success else result.message.split(", but ")[-1]
    axes[0].set_title(title(result, f"plan against replay: {why}"))
    return fig
