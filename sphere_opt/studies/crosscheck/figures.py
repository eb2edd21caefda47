"""Figures: the MuJoCo overlays (in the style of the paper's Figs 4, 7, 14 and 17, where the
Kane model's motion is drawn over Visual Nastran's).

Imports matplotlib only, never MuJoCo.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def overlay_figures(summary: dict, res, run, out: Path) -> list[Path]:
    """crosscheck_path.png (ground tracks, Figs 4/14/17), crosscheck_velocity.png (centre
    velocity, Fig. 7), crosscheck_energy.png (energy change and motor work),
    crosscheck_angles.png (lam, xi) and crosscheck_contact.png (N, |F_t|)."""
    from ...io.plots import _plt, _save
    from ...io.plots.contact import contact_axes

    plt = _plt()
    c, t = res.columns, res.t
    lab_r, lab_m = f"sphere_opt ({summary['against']})", "MuJoCo"
    title = f"{res.problem} [{res.solver}]"
    files = []
    fig, ax = plt.subplots(figsize=(5.5, 5))
    ax.plot(c["x"], c.get("y", np.zeros_like(t)), lw=2.5, alpha=0.6, label=lab_r)
    ax.plot(run.x[0], run.x[1], "k--", lw=1, label=lab_m)
    ax.set(
        xlabel="x [m]", ylabel="y [m]", title=f"{title}: path\n(largest difference {summary['path_diff_max']:.2g} m)"
    )
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    files.append(_save(fig, out / "crosscheck_path.png"))

    v_mj = np.hypot(*np.gradient(run.x[:2], run.t, axis=1))
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(t, np.abs(c["v"]), lw=2.5, alpha=0.6, label=lab_r)
    ax.plot(run.t, v_mj, "k--", lw=1, label=lab_m)
    ax.set(xlabel="t [s]", ylabel="centre speed [m/s]", title=f"{title}: centre speed")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    files.append(_save(fig, out / "crosscheck_velocity.png"))

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(t, c["energy"] - c["energy"][0], lw=2.5, alpha=0.6, label=f"E - E(0), {lab_r}")
    ax.plot(run.t, run.energy - run.energy[0], "k--", lw=1, label="E - E(0), MuJoCo")
    ax.plot(run.t, run.work, "r:", lw=1.2, label="motor work W, MuJoCo")
    ax.set(
        xlabel="t [s]",
        ylabel="[J]",
        title=f"{title}: energy balance\n(MuJoCo: max |E - E(0) - W| = {summary['energy_work_residual_mujoco']:.2g} J)",
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    files.append(_save(fig, out / "crosscheck_energy.png"))

    lam, xi = res.full_columns["lam"], res.full_columns["xi"]
    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for ax, name, yr, ym in ((axes[0], "lam", lam, run.x[6]), (axes[1], "xi", xi, run.x[7])):
        ax.plot(t, yr, lw=2.5, alpha=0.6, label=lab_r)
        ax.plot(run.t, ym, "k--", lw=1, label=lab_m)
        ax.set(ylabel=f"{name} [rad]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_title(f"{title}: joint angles (full-model frame)")
    axes[1].set_xlabel("t [s]")
    files.append(_save(fig, out / "crosscheck_angles.png"))

    if "contact_N" in c:
        model_F = np.hypot(c["contact_Fx"], c["contact_Fy"])
        files.append(
            _save(
                contact_axes(
                    plt,
                    t,
                    c["contact_N"],
                    model_F,
                    f"{title}: contact force",
                    (run.t, run.N, np.hypot(*run.F_t)),
                    lab_r,
                ),
                out / "crosscheck_contact.png",
            )
        )
    return files
