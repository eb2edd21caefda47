"""Figures of the robot's signals against time: angles and rates, motor torques and powers, and
a GA's convergence. Bounds come from the Problem and are drawn; angles that stay bounded get
their own axes, angles that wind up (the shell's, and lambda as the shell rolls round the
pendulum) are shown as rates, so that alpha or xi is not flattened against them."""

from __future__ import annotations

import numpy as np

from . import style
from .style import hline_bounds, symbol, title

MOTOR_COLORS = ("#1f77b4", "#d62728")


def _motors(result):
    return result.problem.model.motors


def _signal(traj, name: str) -> np.ndarray:
    """A report quantity of the trajectory, else one of its states, (n,)."""
    rep = traj.report
    return rep[name] if name in rep else traj.x[traj.model.index(name)]


def angles_figure(result):
    """The model's plot groups (:attr:`Model.plot_groups`), one panel each, with the angle
    bounds on a single-angle panel and the solver's guard on the model's guarded angle. Planar:
    the pendulum angle alpha, then the rates phi_dot (shell) and lam_dot (motor). Full model:
    the pendulum angle xi, the joint rates lam_dot, xi_dot, and the shell's angular velocity
    (world axes)."""
    plt = style.plt()
    prob, traj = result.problem, result.best
    t = traj.report["t"]
    panels = [(g.names, g.caption, {n: _signal(traj, n) for n in g.names}) for g in prob.model.plot_groups]
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 2.6 * len(panels) + 0.6), sharex=True)
    guarded = prob.model.guard_angle
    guard = None if guarded is None else result.settings.get("xi_guard")
    for ax, (names, what, data) in zip(axes, panels):
        for k, name in enumerate(names):
            ax.plot(t, data[name], color=style.COLORS[k], ls=style.DASHES[k], lw=1.4, label=symbol(name))
        unit = style.SYMBOLS[names[0]][1]
        ax.set(ylabel=f"{', '.join(symbol(n) for n in names)} [{unit}]")
        ax.text(
            0.01,
            0.03,
            what,
            transform=ax.transAxes,
            va="bottom",
            fontsize=8,
            color="0.3",
            bbox=dict(fc="white", ec="none", alpha=0.8),
        )
        if len(names) == 1 and names[0] in prob.bounds.angles:
            lo, hi = prob.bounds.angles[names[0]]
            hline_bounds(ax, lo, hi, f"bound [{lo:g}, {hi:g}] rad")
        if names == (guarded,) and guard is not None:
            for v in (-guard, guard):
                ax.axhline(v, color="0.5", lw=0.8, ls=":", label=f"solver guard ±{guard:g} rad" if v < 0 else None)
        ax.legend(loc="upper right")
    axes[0].set_title(title(result, "angles and rates"))
    axes[-1].set_xlabel("t [s]")
    return fig


def torques_figure(result):
    """Motor torques with the torque bounds, and their rates with the slew limit if any."""
    plt = style.plt()
    prob = result.problem
    b = prob.bounds
    rep = result.best.report
    t = rep["t"]
    n = 2 if b.tau_rate is not None else 1
    fig, axes = plt.subplots(n, 1, figsize=(7, 3.4 * n + 0.4), sharex=True, squeeze=False)
    ax = axes[0, 0]
    for k, m in enumerate(_motors(result)):
        ax.plot(t, rep[m.torque], color=MOTOR_COLORS[k], ls=style.DASHES[k], lw=1.5, label=symbol(m.torque))
    lo, hi = b.tau
    hline_bounds(ax, lo, hi, f"bounds {lo:g} … {hi:g} N·m" if lo != -hi else f"bounds ±{hi:g} N·m")
    ax.set(ylabel="torque [N·m]", title=title(result, "motor torques"))
    ax.legend(loc="best")
    if n == 2:
        ax = axes[1, 0]
        for k, m in enumerate(_motors(result)):
            ax.plot(
                t,
                np.gradient(rep[m.torque], t),
                color=MOTOR_COLORS[k],
                ls=style.DASHES[k],
                lw=1.2,
                label=f"d{symbol(m.torque)}/dt",
            )
        hline_bounds(ax, -b.tau_rate, b.tau_rate, f"slew limit ±{b.tau_rate:g} N·m/s")
        ax.set(ylabel="torque rate [N·m/s]")
        ax.legend(loc="best")
    axes[-1, 0].set_xlabel("t [s]")
    return fig


def powers_figure(result):
    """Motor powers P_i = tau_i * joint rate, the power cap on each, |P1| + |P2| with its cap
    (full model), and each motor's peak marked."""
    plt = style.plt()
    prob = result.problem
    b = prob.bounds
    rep = result.best.report
    t = rep["t"]
    fig, ax = plt.subplots(figsize=(7, 4.2))
    motors = _motors(result)
    for k, m in enumerate(motors):
        p = rep[m.power]
        ax.plot(t, p, color=MOTOR_COLORS[k], ls=style.DASHES[k], lw=1.5, label=symbol(m.power))
        i = int(np.argmax(np.abs(p)))
        ax.plot(
            t[i],
            p[i],
            "o",
            color=MOTOR_COLORS[k],
            ms=6,
            zorder=5,
            label=f"peak |{symbol(m.power)}| = {abs(p[i]):.3g} W at t = {t[i]:.2f} s",
        )
    if len(motors) > 1 and (b.power_sum is not None or prob.objective.peak_power_mode == "sum"):
        ax.plot(
            t,
            sum(np.abs(rep[m.power]) for m in motors),
            color="0.3",
            lw=1.0,
            label=" + ".join(f"|{symbol(m.power)}|" for m in motors),
        )
        if b.power_sum is not None:
            ax.axhline(
                b.power_sum, color="darkorange", ls=(0, (4, 2)), lw=1.0, label=f"cap on |P₁| + |P₂|: {b.power_sum:g} W"
            )
    if b.power is not None:
        hline_bounds(ax, -b.power, b.power, f"power cap ±{b.power:g} W")
    ax.axhline(0.0, color="0.4", lw=0.6)
    ax.set(xlabel="t [s]", ylabel="power [W]", title=title(result, "motor powers"))
    ax.legend(loc="best")
    return fig


def convergence_figure(result):
    """A GA's best (and mean) objective per generation; None without such a history. The best
    is drawn solid where it is feasible (``best_cv`` 0) and grey dotted where it is not (its
    objective then says nothing of the problem's: e.g. the robot at rest, off the task)."""
    hist = result.history
    if not hist or "best" not in hist:
        return None
    plt = style.plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    best = np.asarray(hist["best"], dtype=float)
    gen = np.arange(1, best.size + 1)
    feasible = np.asarray(hist.get("best_cv", np.zeros(best.size)), dtype=float) <= 0
    ax.plot(gen, np.where(feasible, best, np.nan), color="#1f77b4", lw=1.6, label="best (feasible)")
    if not feasible.all():
        ax.plot(
            gen, np.where(feasible, np.nan, best), color="0.55", ls=(0, (1, 1.5)), lw=1.4, label="best (infeasible)"
        )
    if "mean" in hist:
        ax.plot(
            gen, np.asarray(hist["mean"], dtype=float), color="#ff7f0e", ls=(0, (5, 2)), lw=1.2, label="mean", alpha=0.8
        )
    ax.set(xlabel="generation", ylabel="objective", title=title(result, "GA convergence"))
    if np.all(best[np.isfinite(best)] > 0):
        ax.set_yscale("log")
    ax.legend(loc="best")
    return fig
